# Camera speed: the hand-held translation-xyz trajectory at 3 m with its peak speed (m/s).
name: speed
base: {duration_s: 0.3, scene: {backend: analytic}, static: {distance_m: 3}}
scoring: {warmup_us: 30000}
motion:
  kind: translation-xyz
  trajectory: {amplitude_m: [0.6, 0.3, 0.8]}
axes:
  - {key: motion.speed_m_s, label: peak camera speed (m/s), scale: log, values: [0.25, 0.5, 1, 2, 4, 8]}
