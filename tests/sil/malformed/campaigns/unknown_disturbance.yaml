# Malformed on purpose: a path to a disturbance the scenario does not have.
# expect: 'wnd' is not an item of the list
name: path
scenario: paper
grid:
  disturbances.wnd.speed_m_s: [1.0, 2.0]
