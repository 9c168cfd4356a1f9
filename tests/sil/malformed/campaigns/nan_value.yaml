# Malformed on purpose: a grid value that is not a number.
# expect: finite
name: nan
scenario: paper
grid:
  disturbances.wind.speed_m_s: [1.0, .nan]
