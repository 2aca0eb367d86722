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
  rotation_amplitude_deg: [6.0, 4.0, 6.0]
  rotation_rate_hz: [0.25, 0.2, 0.3]
