# Malformed on purpose: a field both set and varied.
# expect: more than one of set, grid and samples
name: both
scenario: paper
set:
  seed: 3
grid:
  seed: [0, 1]
