# Distance on the analytic wall (4 LEDs on a 0.5 m board, tripod, medium sensitivity, 1200 lux): the paper's
# 1-30 m and on until the built-in decoder fails. evlc-sim stress distance --out stress_distance
name: distance
seed: 0
base:
  duration_s: 0.2
  scene: {backend: analytic}
scoring: {warmup_us: 30000}
axes:
  - key: static.distance_m
    label: distance (m)
    scale: log
    values: [1, 2, 3, 5, 8, 12, 16, 20, 25, 30, 50, 100, 150, 200, 250, 300, 400]
