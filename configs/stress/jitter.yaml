# Per-edge transmitter jitter (us, 1 sigma) against the decoder's 20 us tolerance.
name: jitter
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 5}}
scoring: {warmup_us: 30000}
axes:
  - {key: transmitters.jitter_us, label: edge jitter (us), values: [0, 2, 5, 8, 12, 16, 20, 30, 40]}
