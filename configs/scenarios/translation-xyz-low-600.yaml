# Paper dataset table, Translation x Low x 600 lx: 6 sequences, 378.37 s in all (63.1 s each on average).
# Use: evlc-sim generate --config configs/scenarios/translation-xyz-low-600.yaml --out DIR [--duration S] [--seed N]
scenario: translation-xyz
sensitivity: low
lux: 600
duration_s: 63.1
# The frame camera's settings are those of 1200 lx (the paper reports no change between 600 and 1200 lx):
# the frames are half as bright, not exposed longer.
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
