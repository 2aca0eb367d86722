# Paper dataset table, Translation x High x 600 lx: 2 sequences, 90.2 s in all (45.1 s each on average).
# Use: evlc-sim generate --config configs/scenarios/translation-z-high-600.yaml --out DIR [--duration S] [--seed N]
scenario: translation-z
sensitivity: high
lux: 600
duration_s: 45.1
# The frame camera's settings are those of 1200 lx (the paper reports no change between 600 and 1200 lx):
# the frames are half as bright, not exposed longer.
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
