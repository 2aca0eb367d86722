# MCU clock drift (ppm, 1 sigma over the MCUs; gt/transmitters.json has each one's draw), 3 repeats per value.
name: drift
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 5}}
scoring: {warmup_us: 30000}
repeats: 3
axes:
  - {key: transmitters.drift_ppm_sigma, label: clock drift sigma (ppm), scale: log, values: [20, 1000, 5000, 10000, 20000, 40000, 80000]}
