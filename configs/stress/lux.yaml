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
    values: [1, 3, 10, 30, 100, 300, 1000, 3000, 10000, 30000, 100000]
