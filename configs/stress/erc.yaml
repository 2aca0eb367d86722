# The Event Rate Controller's target rate (Mev/s) at 3 m (about 1.3 Mev/s offered).
name: erc
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 3}, readout: {erc_enabled: true}}
scoring: {warmup_us: 30000}
axes:
  - {key: readout.erc_target_mev_s, label: ERC target (Mev/s), scale: log, values: [2.0, 1.0, 0.7, 0.4, 0.2, 0.1, 0.05]}
