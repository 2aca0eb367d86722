# Paper dataset table, Rotation x Medium x 600 lx: 4 sequences, 208.7 s in all (52.2 s each on average).
# Use: evlc-sim generate --config configs/scenarios/rotation-medium-600.yaml --out DIR [--duration S] [--seed N]
scenario: rotation
sensitivity: medium
lux: 600
duration_s: 52.2
# The frame camera's settings are those of 1200 lx (the paper reports no change between 600 and 1200 lx):
# the frames are half as bright, not exposed longer.
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
