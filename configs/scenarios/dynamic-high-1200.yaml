# Paper dataset table, Dynamic x High x 1200 lx: 3 sequences, 221 s in all (73.7 s each on average).
# Use: evlc-sim generate --config configs/scenarios/dynamic-high-1200.yaml --out DIR [--duration S] [--seed N]
scenario: dynamic
sensitivity: high
lux: 1200
duration_s: 73.7
frame_camera: {exposure_us: 5000}
