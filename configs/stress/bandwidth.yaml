# Readout saturation: the readout bandwidth (Mev/s) at 3 m, where the 4 LEDs make about 1.3 Mev/s.
name: bandwidth
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 3}}
scoring: {warmup_us: 30000}
axes:
  - {key: readout.bandwidth_mev_s, label: readout bandwidth (Mev/s), scale: log, values: [3.0, 1.5, 1.0, 0.7, 0.4, 0.2, 0.1, 0.05]}
