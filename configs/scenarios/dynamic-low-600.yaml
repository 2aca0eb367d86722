# Paper dataset table, Dynamic x Low x 600 lx: 5 sequences, 356.1 s in all (71.2 s each on average).
# Use: evlc-sim generate --config configs/scenarios/dynamic-low-600.yaml --out DIR [--duration S] [--seed N]
scenario: dynamic
sensitivity: low
lux: 600
duration_s: 71.2
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
