# Paper dataset table, Dynamic x High x 10 lx: 3 sequences, 221 s in all (73.7 s each on average).
# Use: evlc-sim generate --config configs/scenarios/dynamic-high-10.yaml --out DIR [--duration S] [--seed N]
scenario: dynamic
sensitivity: high
lux: 10
duration_s: 73.7
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
