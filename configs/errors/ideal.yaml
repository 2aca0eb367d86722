# The files are the truth: calibration, LED map and motion capture exactly as the world that made the events.
errors:
  profile: ideal
  body_offset_m: 0.0
  body_rotation_deg: 0.0
  focal_frac: 0.0
  principal_point_px: 0.0
  distortion_abs: 0.0
  led_map_m: 0.0
  mocap_clock_offset_us: 0.0
  mocap_jitter_us: 0.0
  mocap_rotation_noise_deg: 0.0
