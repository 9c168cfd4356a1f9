# Malformed on purpose: seeds sampled as real numbers (a seed is an integer).
# expect: seed
name: seeds
scenario: paper
samples:
  count: 4
  seed: 0
  ranges:
    seed: [0.0, 10.0]
