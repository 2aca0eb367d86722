# Paper dataset table, Dynamic x Medium x 600 lx: 5 sequences, 386 s in all (77.2 s each on average).
# Use: evlc-sim generate --config configs/scenarios/dynamic-medium-600.yaml --out DIR [--duration S] [--seed N]
scenario: dynamic
sensitivity: medium
lux: 600
duration_s: 77.2
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
