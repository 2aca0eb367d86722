# Base period p of the protocol (us); the decoders read it from the sequence.
name: base_period
base: {duration_s: 0.25, scene: {backend: analytic}, static: {distance_m: 5}}
scoring: {warmup_us: 45000}
axes:
  - {key: protocol.base_period_us, label: base period (us), scale: log, values: [400, 200, 150, 100, 75, 50, 35, 20]}
