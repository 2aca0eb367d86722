# Random design over lux (1 lx - 100 klx) and distance (2-300 m): the detection range against illuminance.
name: lux_distance
seed: 7
design: random
samples: 60
base: {duration_s: 0.15, scene: {backend: analytic}}
scoring: {warmup_us: 30000}
axes:
  - {key: lux, scale: log, range: [1, 100000], label: scene illuminance (lux)}
  - {key: static.distance_m, scale: log, range: [2, 300], label: distance (m)}
