# Paper dataset table, Translation x Low x 1200 lx: 6 sequences, 378.37 s in all (63.1 s each on average).
# Use: evlc-sim generate --config configs/scenarios/translation-z-low-1200.yaml --out DIR [--duration S] [--seed N]
scenario: translation-z
sensitivity: low
lux: 1200
duration_s: 63.1
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
