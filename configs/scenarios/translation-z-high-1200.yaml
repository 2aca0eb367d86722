# Paper dataset table, Translation x High x 1200 lx: 2 sequences, 90.2 s in all (45.1 s each on average).
# Use: evlc-sim generate --config configs/scenarios/translation-z-high-1200.yaml --out DIR [--duration S] [--seed N]
scenario: translation-z
sensitivity: high
lux: 1200
duration_s: 45.1
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
