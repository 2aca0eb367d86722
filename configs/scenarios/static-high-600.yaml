# Paper dataset table, Static x High x 600 lx: 23 sequences, 107.846 s in all (4.7 s each on average).
# Use: evlc-sim generate --config configs/scenarios/static-high-600.yaml --out DIR [--duration S] [--seed N]
scenario: static
sensitivity: high
lux: 600
duration_s: 4.7
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
