# Static scenario (paper Sec. 3.2): 4 LEDs at the corners of a 0.5 m board on a wall, tripod 2-14 m away.
scenario: static
static:
  board_size_m: 0.5
  distance_m: 3.0
  azimuth_deg: 0.0
  elevation_deg: 0.0
