# "High" sensitivity of the paper's sensitivity table: fires on scene edges and LEDs.
sensitivity: high
sensor:
  biases: {bias_diff_off: 45, bias_diff_on: 45, bias_hpf: 30}
