# ON-threshold bias offsets from the medium preset (bias_diff_on 60) at 10 m. evlc-sim stress bias_offsets --out DIR
name: bias_offsets
base: {duration_s: 0.2, scene: {backend: analytic}, static: {distance_m: 10}}
scoring: {warmup_us: 30000}
axes:
  - {key: sensor.biases.bias_diff_on, mode: add, label: bias_diff_on offset, values: [-100, -50, -25, 0, 25, 50, 100, 140]}
