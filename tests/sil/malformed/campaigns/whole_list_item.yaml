# Malformed on purpose: a path to a whole disturbance, not one of its fields.
# expect: names a whole list item
name: whole
scenario: paper
grid:
  disturbances.wind: [1.0, 2.0]
