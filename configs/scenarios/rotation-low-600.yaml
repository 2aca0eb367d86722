# Paper dataset table, Rotation x Low x 600 lx: 4 sequences, 168.9 s in all (42.2 s each on average).
# Use: evlc-sim generate --config configs/scenarios/rotation-low-600.yaml --out DIR [--duration S] [--seed N]
scenario: rotation
sensitivity: low
lux: 600
duration_s: 42.2
frame_camera: {exposure_us: 8000}
