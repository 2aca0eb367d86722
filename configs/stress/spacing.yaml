# LED spacing: the side of the board carrying the 4 LEDs at 10 m, down to LEDs merging in the image.
name: spacing
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 10}}
scoring: {warmup_us: 30000}
axes:
  - {key: static.board_size_m, label: LED spacing (m), scale: log, values: [0.5, 0.3, 0.15, 0.08, 0.04, 0.02, 0.01]}
