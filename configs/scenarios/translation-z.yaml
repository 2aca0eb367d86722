# Translation along the optic axis (paper Sec. 3.2): walking towards the wall markers (scenes/wall_markers,
# AprilGrid board with 4 corner LEDs and the A1 ArUco board on the east wall at x = 7.5 m), 15 m -> 2 m.
scenario: translation-z
scene: {name: wall_markers}
