# Paper dataset table, Rotation x Medium x 1200 lx: 4 sequences, 208.7 s in all (52.2 s each on average).
# Use: evlc-sim generate --config configs/scenarios/rotation-medium-1200.yaml --out DIR [--duration S] [--seed N]
scenario: rotation
sensitivity: medium
lux: 1200
duration_s: 52.2
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
