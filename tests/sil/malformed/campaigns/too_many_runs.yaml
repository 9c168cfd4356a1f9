# Malformed on purpose: two million runs.
# expect: at most 100000
name: huge
scenario: paper
grid:
  disturbances.wind.from_deg: {start: 0.0, stop: 359.0, num: 1000}
  disturbances.wind.speed_m_s: {start: 0.0, stop: 4.0, num: 1000}
