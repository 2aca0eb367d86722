# Paper dataset table, Rotation x High x 1200 lx: 4 sequences, 252 s in all (63.0 s each on average).
# Use: evlc-sim generate --config configs/scenarios/rotation-high-1200.yaml --out DIR [--duration S] [--seed N]
scenario: rotation
sensitivity: high
lux: 1200
duration_s: 63.0
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
