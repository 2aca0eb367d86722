# Paper dataset table, Translation x Medium x 600 lx: 4 sequences, 242.7 s in all (60.7 s each on average).
# Use: evlc-sim generate --config configs/scenarios/translation-xyz-medium-600.yaml --out DIR [--duration S] [--seed N]
scenario: translation-xyz
sensitivity: medium
lux: 600
duration_s: 60.7
# The frame camera's settings are those of 1200 lx (the paper reports no change between 600 and 1200 lx):
# the frames are half as bright, not exposed longer.
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
