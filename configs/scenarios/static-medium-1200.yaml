# Paper dataset table, Static x Medium x 1200 lx: 23 sequences, 71.686 s in all (3.1 s each on average).
# Use: evlc-sim generate --config configs/scenarios/static-medium-1200.yaml --out DIR [--duration S] [--seed N]
scenario: static
sensitivity: medium
lux: 1200
duration_s: 3.1
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
