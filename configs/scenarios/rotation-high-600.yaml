# Paper dataset table, Rotation x High x 600 lx: 4 sequences, 252 s in all (63.0 s each on average).
# Use: evlc-sim generate --config configs/scenarios/rotation-high-600.yaml --out DIR [--duration S] [--seed N]
scenario: rotation
sensitivity: high
lux: 600
duration_s: 63.0
# The frame camera's settings are those of 1200 lx (the paper reports no change between 600 and 1200 lx):
# the frames are half as bright, not exposed longer.
# A cell of the paper is a recording: its ground truth carries a recording's error budget
# (configs/errors/realistic.yaml); --set errors.profile=ideal gives exact ground truth.
errors: {profile: realistic}
