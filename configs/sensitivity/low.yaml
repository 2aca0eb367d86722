# "Low" sensitivity of the paper's sensitivity table: tuned for LEDs, rarely fires on scene edges.
sensitivity: low
sensor:
  biases: {bias_diff_off: 180, bias_diff_on: 60, bias_hpf: 120}
