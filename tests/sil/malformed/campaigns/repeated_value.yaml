# Malformed on purpose: an axis that repeats a value (the same run twice).
# expect: fly the same run
name: twice
scenario: paper
grid:
  seed: [1, 1]
