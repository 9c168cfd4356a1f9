# Malformed on purpose: an envelope along a field no axis varies.
# expect: envelope.along
name: edge
scenario: paper
grid:
  seed: [0, 1]
envelope: {along: disturbances.wind.speed_m_s}
