# "Medium" sensitivity of the paper's sensitivity table.
sensitivity: medium
sensor:
  biases: {bias_diff_off: 70, bias_diff_on: 60, bias_hpf: 60}
