# Rate calibration (evlc_sim.synth.calibrated), fitted 2026-12-17 by
#   evlc-sim calibrate --json /tmp/lead/fit2.json
# to the E-VLC paper's dataset table (events / duration per row); 0.1 s per cell (rotation 1 s; translation-z 6 runs over its leg, time-weighted; static 5 runs at 2, 5, 8, 11, 14 m, equally weighted), seed 7, 42 runs. Rerun the command after a model change
# and commit this file; do not edit it by hand.
knobs:
  threshold_scale.low: 2.0
  threshold_scale.medium: 1.278189
  threshold_scale.high: 1.560839
  texture_contrast.wall_markers: 0.928815
  texture_contrast.floor_markers: 0.45
  texture_contrast.objects: 1.3
exponents:
  threshold_scale.low:
    static-low-1200: -0.6137
    translation-z-low-1200: -0.9226
    rotation-low-1200: -1.0299
    dynamic-low-1200: -1.1506
  threshold_scale.medium:
    static-medium-1200: -0.6475
    translation-z-medium-1200: -1.8486
    rotation-medium-1200: -1.9868
    dynamic-medium-1200: -1.2856
  threshold_scale.high:
    static-high-1200: -0.9259
    translation-z-high-1200: -1.402
    rotation-high-1200: -2.1871
    dynamic-high-1200: -1.023
  texture_contrast.wall_markers:
    translation-z-low-1200: 0.0294
    translation-z-medium-1200: 1.5393
    translation-z-high-1200: 1.0504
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
      synthetic_mev_s: 0.1863
      ratio: 1.088
      fitted: true
      sampling: 5 x 0.1 s at 2, 5, 8, 11, 14 m
    static-medium-1200:
      target_mev_s: 1.1439
      synthetic_mev_s: 1.4882
      ratio: 1.301
      fitted: true
      sampling: 5 x 0.1 s at 2, 5, 8, 11, 14 m
    static-high-1200:
      target_mev_s: 2.0863
      synthetic_mev_s: 2.1317
      ratio: 1.022
      fitted: true
      sampling: 5 x 0.1 s at 2, 5, 8, 11, 14 m
    translation-z-low-1200:
      target_mev_s: 0.1084
      synthetic_mev_s: 0.1561
      ratio: 1.441
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    translation-z-medium-1200:
      target_mev_s: 4.6518
      synthetic_mev_s: 5.0815
      ratio: 1.092
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    translation-z-high-1200:
      target_mev_s: 8.5033
      synthetic_mev_s: 7.7931
      ratio: 0.916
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
      synthetic_mev_s: 6.3594
      ratio: 1.169
      fitted: true
      sampling: 1 s
    rotation-high-1200:
      target_mev_s: 8.0595
      synthetic_mev_s: 11.1218
      ratio: 1.38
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
      synthetic_mev_s: 1.5782
      ratio: 0.62
      fitted: true
      sampling: 0.1 s
    dynamic-high-1200:
      target_mev_s: 4.4253
      synthetic_mev_s: 2.5025
      ratio: 0.565
      fitted: true
      sampling: 0.1 s
