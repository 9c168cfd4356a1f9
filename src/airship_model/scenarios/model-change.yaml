# One lap of the paper's 180 m rounded square at 5 m/s in still air, with the vehicle changed
# from t = 5 s to the end: its aerodynamics scaled and its CG shifted, both ramped in over 2 s.
# The base of the model-change campaign, whose samples set the scalings and the shift.
name: model-change
description: >-
  One lap (140 s) of the paper's 180 m rounded square at 5 m/s and 50 m altitude in still air,
  with the paper's aerodynamic change (more hull drag and Munk moment, weaker fins and surfaces)
  and its CG shift held from t = 5 s to the end.
vehicle: default
duration_s: 140.0
step_s: 0.002
seed: 0

initial_state:
  position_ned_m: [0.0, 0.0, -50.0]
  heading_deg: 0.0
  speed_m_s: 5.0

trajectory:
  kind: rounded_square
  side_m: 180.0
  corner_radius_m: 25.0
  altitude_m: 50.0
  speed_m_s: 5.0
  start_corner_ned_m: [0.0, 0.0]
  first_leg_heading_deg: 0.0
  turn: right

navigation_noise:
  position_m: 0.05
  attitude_deg: 0.2
  velocity_m_s: 0.02
  angular_rate_deg_s: 0.2

disturbances:
  - name: aerodynamic_change
    kind: aerodynamic_scaling
    start_s: 5.0
    end_s: 140.0
    ramp_s: 2.0
    scale: {CX1: 2.5, CX2: 1.3, CY1: 1.3, CZ1: 1.3, CM1: 1.3, CN1: 1.3,
            CY2: 0.7, CZ2: 0.7, CM2: 0.7, CN2: 0.7, CL2: 0.7,
            CY3: 1.5, CZ3: 1.5, CM3: 1.5, CN3: 1.5,
            CY4: 0.7, CZ4: 0.7, CM4: 0.7, CN4: 0.7, CL3: 0.7}
  - name: cg_shift
    kind: cg_shift
    start_s: 5.0
    end_s: 140.0
    ramp_s: 2.0
    delta_r_G_m: [0.10, 0.02, -0.03]
