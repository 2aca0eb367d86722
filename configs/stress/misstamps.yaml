# Mis-stamped spans after overload bursts (EVT3 time-high errors) with a 0.7 Mev/s readout at 3 m.
name: misstamps
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 3}, readout: {bandwidth_mev_s: 0.7}}
scoring: {warmup_us: 30000}
axes:
  - {key: readout.misstamp_prob, label: mis-stamp probability per burst, values: [0.0, 0.1, 0.3, 0.6, 1.0]}
