# Paper dataset table, Rotation x High x 600 lx: 4 sequences, 252 s in all (63.0 s each on average).
# Use: evlc-sim generate --config configs/scenarios/rotation-high-600.yaml --out DIR [--duration S] [--seed N]
scenario: rotation
sensitivity: high
lux: 600
duration_s: 63.0
frame_camera: {exposure_us: 8000}
