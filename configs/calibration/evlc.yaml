# Rate calibration (evlc_sim.synth.calibrated), fitted 2026-12-17 by
#   evlc-sim calibrate --json /tmp/lead/fit.json
# to the E-VLC paper's dataset table (events / duration per row); 0.1 s per cell (rotation 1 s; translation-z 6 runs over its leg, time-weighted), seed 7, 12 runs. Rerun the command after a model change
# and commit this file; do not edit it by hand.
knobs:
  threshold_scale.low: 1.730881
  threshold_scale.medium: 1.165952
  threshold_scale.high: 1.426361
  texture_contrast.wall_markers: 0.850319
  texture_contrast.floor_markers: 0.45
  texture_contrast.objects: 1.3
exponents:
  threshold_scale.low:
    static-low-1200: -1.3013
    translation-z-low-1200: -0.9597
    rotation-low-1200: -0.8049
    dynamic-low-1200: -0.9478
  threshold_scale.medium:
    static-medium-1200: -1.6266
    translation-z-medium-1200: -1.2925
    rotation-medium-1200: -1.2289
    dynamic-medium-1200: -1.2327
  threshold_scale.high:
    static-high-1200: -0.2598
    translation-z-high-1200: -1.1229
    rotation-high-1200: -1.2027
    dynamic-high-1200: -0.9747
  texture_contrast.wall_markers:
    translation-z-low-1200: 0.0091
    translation-z-medium-1200: 1.1756
    translation-z-high-1200: 0.9809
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
    texture_contrast.floor_markers: lo
    texture_contrast.objects: hi
  cells:
    static-low-1200:
      target_mev_s: 0.1711
      synthetic_mev_s: 0.3132
      ratio: 1.83
      fitted: true
      sampling: 0.1 s
    static-medium-1200:
      target_mev_s: 1.1439
      synthetic_mev_s: 2.4419
      ratio: 2.135
      fitted: true
      sampling: 0.1 s
    static-high-1200:
      target_mev_s: 2.0863
      synthetic_mev_s: 3.4806
      ratio: 1.668
      fitted: true
      sampling: 0.1 s
    translation-z-low-1200:
      target_mev_s: 0.1084
      synthetic_mev_s: 0.1775
      ratio: 1.638
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    translation-z-medium-1200:
      target_mev_s: 4.6518
      synthetic_mev_s: 5.2245
      ratio: 1.123
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    translation-z-high-1200:
      target_mev_s: 8.5033
      synthetic_mev_s: 7.9853
      ratio: 0.939
      fitted: true
      sampling: 6 x 0.1 s at 0.83, 2.59, 4.35, 6.11, 7.87, 9.63 s
    rotation-low-1200:
      target_mev_s: 0.148
      synthetic_mev_s: 0.21
      ratio: 1.419
      fitted: true
      sampling: 1 s
    rotation-medium-1200:
      target_mev_s: 5.4384
      synthetic_mev_s: 7.2451
      ratio: 1.332
      fitted: true
      sampling: 1 s
    rotation-high-1200:
      target_mev_s: 8.0595
      synthetic_mev_s: 13.1832
      ratio: 1.636
      fitted: true
      sampling: 1 s
    dynamic-low-1200:
      target_mev_s: 0.1741
      synthetic_mev_s: 0.143
      ratio: 0.821
      fitted: true
      sampling: 0.1 s
    dynamic-medium-1200:
      target_mev_s: 2.5466
      synthetic_mev_s: 1.7749
      ratio: 0.697
      fitted: true
      sampling: 0.1 s
    dynamic-high-1200:
      target_mev_s: 4.4253
      synthetic_mev_s: 2.7135
      ratio: 0.613
      fitted: true
      sampling: 0.1 s
