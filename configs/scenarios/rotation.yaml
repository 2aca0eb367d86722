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
  # A slow drift of the aim (6/4/6 deg at 0.2-0.3 Hz, about 10 deg/s). The hand-held scan of docs/model.md
  # ("Hand-held motion statistics") is opt-in: with it the printed boards fire 80-300 Mev/s (the paper: 0.15-8),
  # 40x the recordings' rates and sizes, while ArUco still finds the board in more frames than the events.
  # Turn it on with (the measured setting):
  #   --set 'trajectory.scan.speed_rms_deg_s=[40,25,25]' --set 'trajectory.scan.band_hz=[0.8,3]'
  #   --set trajectory.scan.axes=camera --set 'trajectory.rotation_amplitude_deg=[3,2,4]'
  rotation_amplitude_deg: [6.0, 4.0, 6.0]
  rotation_rate_hz: [0.25, 0.2, 0.3]
