# Paper dataset table, Translation x Medium x 1200 lx: 4 sequences, 242.7 s in all (60.7 s each on average).
# Use: evlc-sim generate --config configs/scenarios/translation-z-medium-1200.yaml --out DIR [--duration S] [--seed N]
scenario: translation-z
sensitivity: medium
lux: 1200
duration_s: 60.7
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
