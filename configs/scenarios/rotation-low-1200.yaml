# Paper dataset table, Rotation x Low x 1200 lx: 4 sequences, 168.9 s in all (42.2 s each on average).
# Use: evlc-sim generate --config configs/scenarios/rotation-low-1200.yaml --out DIR [--duration S] [--seed N]
scenario: rotation
sensitivity: low
lux: 1200
duration_s: 42.2
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
