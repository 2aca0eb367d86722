# Translation parallel to the markers and up/down (paper Sec. 3.2), facing the wall markers
# (scenes/wall_markers) from 2-6 m.
scenario: translation-xyz
scene: {name: wall_markers}
