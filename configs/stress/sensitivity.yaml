# The paper's sensitivity presets at 10 m, 1200 lux (analytic wall). evlc-sim stress sensitivity --out DIR
name: sensitivity
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 10}}
scoring: {warmup_us: 30000}
axes:
  - {key: sensitivity, values: [low, medium, high]}
