# Rate calibration (evlc_sim.synth.calibrated), fitted 2026-12-16 by
#   evlc-sim calibrate --start none --remeasure --iterations 4 (bounded knobs), then from that file (its best point
#   picked by the sum of squared ln residuals) evlc-sim calibrate --start FIT.yaml --iterations 2
# to the E-VLC paper's dataset table (events / duration per row); 0.1 s per cell, seed 7, 36 runs. Rerun the command after a model change
# and commit this file; do not edit it by hand.
knobs:
  threshold_scale.low: 2.0
  threshold_scale.medium: 2.0
  threshold_scale.high: 2.0
  texture_contrast.wall_markers: 1.3
  texture_contrast.floor_markers: 0.45
  texture_contrast.objects: 1.179223
exponents:
  threshold_scale.low:
    static-low-1200: -0.9647
    translation-z-low-1200: -1.3095
    rotation-low-1200: -2.2851
    dynamic-low-1200: -1.2541
  threshold_scale.medium:
    static-medium-1200: -0.7789
    translation-z-medium-1200: -1.4562
    rotation-medium-1200: -1.2243
    dynamic-medium-1200: -1.2648
  threshold_scale.high:
    static-high-1200: -0.7522
    translation-z-high-1200: -1.2401
    rotation-high-1200: -1.1343
    dynamic-high-1200: -1.1813
  texture_contrast.wall_markers:
    translation-z-low-1200: 0.0639
    translation-z-medium-1200: 0.8705
    translation-z-high-1200: 0.7566
  texture_contrast.floor_markers:
    rotation-low-1200: 0.1962
    rotation-medium-1200: 1.4276
    rotation-high-1200: 1.1903
  texture_contrast.objects:
    dynamic-low-1200: 0.21
    dynamic-medium-1200: 0.6469
    dynamic-high-1200: 0.8283
fit:
  targets: the E-VLC paper's dataset table (events / duration per row)
  duration_s: 0.1
  seed: 7
  at_bound:
    threshold_scale.low: hi
    threshold_scale.medium: hi
    threshold_scale.high: hi
    texture_contrast.wall_markers: hi
    texture_contrast.floor_markers: lo
  cells:
    static-low-1200:
      target_mev_s: 0.1711
      synthetic_mev_s: 0.7736
      ratio: 4.52
      fitted: true
    static-medium-1200:
      target_mev_s: 1.1439
      synthetic_mev_s: 1.8636
      ratio: 1.629
      fitted: true
    static-high-1200:
      target_mev_s: 2.0863
      synthetic_mev_s: 2.2932
      ratio: 1.099
      fitted: true
    translation-z-low-1200:
      target_mev_s: 0.1084
      synthetic_mev_s: 0.3394
      ratio: 3.132
      fitted: true
    translation-z-medium-1200:
      target_mev_s: 4.6518
      synthetic_mev_s: 2.6349
      ratio: 0.566
      fitted: true
    translation-z-high-1200:
      target_mev_s: 8.5033
      synthetic_mev_s: 3.9978
      ratio: 0.47
      fitted: true
    rotation-low-1200:
      target_mev_s: 0.148
      synthetic_mev_s: 0.502
      ratio: 3.392
      fitted: true
    rotation-medium-1200:
      target_mev_s: 5.4384
      synthetic_mev_s: 5.759
      ratio: 1.059
      fitted: true
    rotation-high-1200:
      target_mev_s: 8.0595
      synthetic_mev_s: 9.8426
      ratio: 1.221
      fitted: true
    dynamic-low-1200:
      target_mev_s: 0.1741
      synthetic_mev_s: 0.5501
      ratio: 3.16
      fitted: true
    dynamic-medium-1200:
      target_mev_s: 2.5466
      synthetic_mev_s: 2.4014
      ratio: 0.943
      fitted: true
    dynamic-high-1200:
      target_mev_s: 4.4253
      synthetic_mev_s: 3.5081
      ratio: 0.793
      fitted: true
