# Camera rotation rate: the hand-held rotation trajectory at 3 m, its oscillation rates (0.5, 0.4, 0.6 Hz)
# scaled by the axis value (peak angular speed grows with it).
name: rotation
base: {duration_s: 0.3, scene: {backend: analytic}, static: {distance_m: 3}}
scoring: {warmup_us: 30000}
motion:
  kind: rotation
  trajectory: {rotation_amplitude_deg: [8.0, 5.0, 10.0], rotation_rate_hz: [0.5, 0.4, 0.6]}
axes:
  - {key: motion.rotation_rate_hz, mode: scale, label: rotation rate factor, scale: log, values: [0.5, 1, 2, 4, 8, 16]}
