# Rotation (paper Sec. 3.2): the markers lie on the floor (scenes/floor_markers: AprilGrid at
# (1.0, -0.5, 0.012), ArUco board at (1.0, 0.5, 0.008)); the recorder stands 2.5 m from them, looking down
# at them, and mainly rotates about its camera centre.
scenario: rotation
scene: {name: floor_markers}
trajectory:
  kind: rotation
  target_m: [1.0, 0.0, 0.0]
  distance_m: 2.5
  azimuth_deg: -90.0
  elevation_deg: 40.0
  rotation_amplitude_deg: [20.0, 12.0, 15.0]
  rotation_rate_hz: [0.25, 0.2, 0.3]
