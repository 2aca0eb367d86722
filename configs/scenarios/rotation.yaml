# Rotation (paper Sec. 3.2): the same markers on the floor (scenes/floor_markers, boards around
# (1.0, 0.0, 0)); the recorder stands 2-3 m away and mainly rotates about its camera centre.
scenario: rotation
scene: {name: floor_markers}
