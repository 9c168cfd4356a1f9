# Malformed on purpose: an evenly spaced axis of no values.
# expect: num
name: spaced
scenario: paper
grid:
  disturbances.wind.from_deg: {start: 0.0, stop: 315.0, num: 0}
