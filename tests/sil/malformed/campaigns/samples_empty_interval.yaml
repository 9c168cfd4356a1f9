# Malformed on purpose: a sampled range whose low is above its high.
# expect: is not an interval
name: sampled
scenario: paper
samples:
  count: 10
  seed: 1
  ranges:
    disturbances.cg_shift.delta_r_G_m.0: [0.1, -0.1]
