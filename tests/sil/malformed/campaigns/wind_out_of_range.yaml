# Malformed on purpose: a grid value the scenario schema refuses (50 m/s of wind).
# expect: speed_m_s
name: strong
scenario: paper
grid:
  disturbances.wind.speed_m_s: [1.0, 50.0]
