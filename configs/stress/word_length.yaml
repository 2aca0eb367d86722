# Word length 8-32 bits (the LED IDs come from the fixed table for each length).
name: word_length
base: {duration_s: 0.25, scene: {backend: analytic}, static: {distance_m: 5}}
scoring: {warmup_us: 45000}
axes:
  - {key: protocol.num_bits, label: word length (bits), values: [8, 12, 16, 20, 24, 28, 32]}
