# Scene illuminance 1 lx to 100 klx at 10 m (analytic wall, tripod, medium sensitivity): events keep decoding
# in the dark (the paper's effective-distance finding). evlc-sim stress lux --out stress_lux
name: lux
seed: 0
base:
  duration_s: 0.2
  scene: {backend: analytic}
  static: {distance_m: 10}
scoring: {warmup_us: 30000}
axes:
  - key: lux
    label: scene illuminance (lux)
    scale: log
    values: [100000, 30000, 10000, 3000, 1000, 300, 100, 30, 10, 3, 1]
