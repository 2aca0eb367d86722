# Paper dataset table, Static x Low x 1200 lx: 27 sequences, 128.543 s in all (4.8 s each on average).
# Use: evlc-sim generate --config configs/scenarios/static-low-1200.yaml --out DIR [--duration S] [--seed N]
scenario: static
sensitivity: low
lux: 1200
duration_s: 4.8
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
