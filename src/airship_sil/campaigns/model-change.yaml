# SMC and USMC against model changes they were not tuned on: 16 Latin-hypercube samples of the
# hull drag, the Munk yawing moment, the fins' and the rudder's effectiveness and the CG
# position (forward and down), each held from t = 5 s (32 runs; about 20 minutes on 2 cores).
# The runs fly 120 s of the lap: four legs, three corners. A run holds when its horizontal
# error stays within 3 m all the way.
name: model-change
description: >-
  The paper's 180 m rounded square at 5 m/s in still air (120 s), with the hull drag, Munk
  moment, fin and rudder effectiveness scaled and the CG shifted: 16 samples, SMC and USMC.
scenario: model-change
set:
  duration_s: 120.0
  disturbances.aerodynamic_change.end_s: 120.0
  disturbances.cg_shift.end_s: 120.0
controllers: [smc, usmc]
samples:
  count: 16
  seed: 12
  ranges:
    disturbances.aerodynamic_change.scale.CX1: [1.0, 3.0]
    disturbances.aerodynamic_change.scale.CN1: [0.8, 1.6]
    disturbances.aerodynamic_change.scale.CN2: [0.5, 1.2]
    disturbances.aerodynamic_change.scale.CN4: [0.4, 1.2]
    disturbances.cg_shift.delta_r_G_m.0: [-0.2, 0.2]
    disturbances.cg_shift.delta_r_G_m.2: [-0.15, 0.1]
success:
  - metric: whole_run.horizontal_error_m.max
    at_most: 3.0
