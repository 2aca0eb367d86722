# Distance 1-30 m on the analytic wall (4 LEDs on a 0.5 m board, tripod, medium sensitivity, 1200 lux).
# evlc-sim stress distance --decoder timemap --decoder timemap-prophesee --out stress_distance
name: distance
seed: 0
base:
  duration_s: 0.2
  scene: {backend: analytic}
axes:
  - key: static.distance_m
    label: distance (m)
    values: [1, 2, 3, 5, 8, 12, 16, 20, 25, 30]
