# A recording's error budget (evlc_sim/synth/budget.py), 1 sigma each:
# - body_offset_m / body_rotation_deg: the motion-capture markers against the camera centre. The E-VLC paper
#   (Sec. 5) puts its ~0.2 m rotation errors, the same for events and ArUco frames, down to "small offsets
#   between the cameras and the motion-capture markers, inevitable by design"; a constant offset of ~7 cm
#   per axis gives a mean L1 location error of about 2.4 x 7 cm ~ 0.17 m, whatever the method.
# - focal_frac, principal_point_px, distortion_abs: a checkerboard calibration's typical residual errors
#   (0.5 % focal length, 2 px principal point, 0.01 in k1 / k2).
# - led_map_m: a tape-and-laser survey of LED centres, 5 mm per axis.
# - mocap: a 100 Hz system with a 2 ms clock offset against the camera triggers and 0.5 ms jitter,
#   0.5 mm / 0.05 deg noise.
errors:
  profile: realistic
  body_offset_m: 0.07
  body_rotation_deg: 0.5
  focal_frac: 0.005
  principal_point_px: 2.0
  distortion_abs: 0.01
  led_map_m: 0.005
  mocap_clock_offset_us: 2000.0
  mocap_jitter_us: 500.0
  mocap_rotation_noise_deg: 0.05
pose_noise_m: 0.0005
