# Rotation (paper Sec. 3.2): the markers lie on the floor (scenes/floor_markers: AprilGrid at
# (1.0, -0.5, 0.012), ArUco board at (1.0, 0.5, 0.008)); the recorder stands 2.5 m from them, looking down
# at them steeply (70 deg elevation, so the upward-facing LEDs stay inside their 15 deg beams and all four
# corner LEDs stay in view), and mainly rotates about its camera centre.
scenario: rotation
scene: {name: floor_markers}
trajectory:
  kind: rotation
  target_m: [1.0, 0.0, 0.0]
  distance_m: 2.5
  azimuth_deg: -90.0
  elevation_deg: 70.0
  # A slow drift of the aim (3/2/4 deg at 0.2-0.3 Hz) plus the hand-held scan: band-limited random rotation at
  # 40/25/25 deg/s RMS (yaw/pitch/roll) in 0.8-3 Hz, inside natural head-motion statistics (Carriot et al. 2014,
  # Grossman et al. 1988; docs/model.md, "Hand-held motion statistics"): |omega| median about 47 deg/s, which
  # blurs the 40 fps frames as the paper's Table 4 says ("due to motion blur in the frames").
  rotation_amplitude_deg: [3.0, 2.0, 4.0]
  rotation_rate_hz: [0.25, 0.2, 0.3]
  scan: {speed_rms_deg_s: [40.0, 25.0, 25.0], band_hz: [0.8, 3.0], axes: camera}
