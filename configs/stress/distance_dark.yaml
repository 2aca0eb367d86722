# Distance at 1 lux (analytic wall, tripod, medium sensitivity): with distance.yaml (1200 lux), the detection
# range against scene brightness. evlc-sim stress distance_dark --out stress_distance_dark
name: distance_dark
seed: 0
base:
  lux: 1
  duration_s: 0.2
  scene: {backend: analytic}
scoring: {warmup_us: 30000}
axes:
  - key: static.distance_m
    label: distance (m) at 1 lux
    scale: log
    values: [2, 5, 10, 20, 50, 100, 150, 200, 250, 300, 400]
