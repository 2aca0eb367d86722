# Static scenario (paper Sec. 3.2): the AprilGrid-like board with 4 corner LEDs (0.71 m apart) and the A1
# ArUco board on the east wall of the room (scenes/wall_markers); the recorder on a tripod 2-14 m away.
scenario: static
scene: {name: wall_markers, backend: mujoco}
static:
  target_site: aprilgrid_center
  distance_m: 3.0
  azimuth_deg: 0.0
  elevation_deg: 0.0
