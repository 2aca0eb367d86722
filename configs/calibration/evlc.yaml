# Rate calibration (evlc_sim.synth.calibrated), fitted 2026-12-17 by
#   evlc-sim calibrate --json /tmp/lead/fit.json
# to the E-VLC paper's dataset table (events / duration per row); 0.1 s per cell (rotation 1 s; translation-z 6 runs over its leg, time-weighted), seed 7, 44 runs. Rerun the command after a model change
# and commit this file; do not edit it by hand.
knobs:
  threshold_scale.low: 2.0
  threshold_scale.medium: 1.300609
  threshold_scale.high: 1.653082
  texture_contrast.wall_markers: 0.952275
  texture_contrast.floor_markers: 0.45
  texture_contrast.objects: 1.3
exponents:
  threshold_scale.low:
    static-low-1200: -0.6137
    translation-z-low-1200: -0.9226
    rotation-low-1200: -1.0299
    dynamic-low-1200: -1.1506
  threshold_scale.medium:
    static-medium-1200: -0.7296
    translation-z-medium-1200: -0.8689
    rotation-medium-1200: -2.349
    dynamic-medium-1200: -1.4307
  threshold_scale.high:
    static-high-1200: -1.0975
    translation-z-high-1200: -0.9406
    rotation-high-1200: -1.9643
    dynamic-high-1200: -1.3451
  texture_contrast.wall_markers:
    translation-z-low-1200: 0.0378
    translation-z-medium-1200: 1.6619
    translation-z-high-1200: 1.4681
  texture_contrast.floor_markers:
    rotation-low-1200: 0.1962
    rotation-medium-1200: 1.4276
    rotation-high-1200: 1.1903
  texture_contrast.objects:
    dynamic-low-1200: 0.1089
    dynamic-medium-1200: 1.1747
    dynamic-high-1200: 0.8573
fit:
  targets: the E-VLC paper's dataset table (events / duration per row)
  duration_s: 0.1
  motion_duration_s:
    rotation: 1.0
  walk_windows:
    translation-z: 6
  seed: 7
  at_bound:
    threshold_scale.low: hi
    texture_contrast.floor_markers: lo
    texture_contrast.objects: hi
  cells:
    static-low-1200:
      target_mev_s: 0.1711
      synthetic_mev_s: 0.2864
      ratio: 1.673
      fitted: true
      sampling: 0.1 s
    static-medium-1200:
      target_mev_s: 1.1439
      synthetic_mev_s: 2.2667
      ratio: 1.982
      fitted: true
      sampling: 0.1 s
    static-high-1200:
      target_mev_s: 2.0863
      synthetic_mev_s: 3.028
      ratio: 1.451
      fitted: true
      sampling: 0.1 s
    translation-z-low-1200:
      target_mev_s: 0.1084
      synthetic_mev_s: 0.1562
      ratio: 1.442
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    translation-z-medium-1200:
      target_mev_s: 4.6518
      synthetic_mev_s: 5.1493
      ratio: 1.107
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    translation-z-high-1200:
      target_mev_s: 8.5033
      synthetic_mev_s: 7.4816
      ratio: 0.88
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    rotation-low-1200:
      target_mev_s: 0.148
      synthetic_mev_s: 0.181
      ratio: 1.223
      fitted: true
      sampling: 1 s
    rotation-medium-1200:
      target_mev_s: 5.4384
      synthetic_mev_s: 6.1355
      ratio: 1.128
      fitted: true
      sampling: 1 s
    rotation-high-1200:
      target_mev_s: 8.0595
      synthetic_mev_s: 9.8622
      ratio: 1.224
      fitted: true
      sampling: 1 s
    dynamic-low-1200:
      target_mev_s: 0.1741
      synthetic_mev_s: 0.1211
      ratio: 0.696
      fitted: true
      sampling: 0.1 s
    dynamic-medium-1200:
      target_mev_s: 2.5466
      synthetic_mev_s: 1.5421
      ratio: 0.606
      fitted: true
      sampling: 0.1 s
    dynamic-high-1200:
      target_mev_s: 4.4253
      synthetic_mev_s: 2.3501
      ratio: 0.531
      fitted: true
      sampling: 0.1 s
