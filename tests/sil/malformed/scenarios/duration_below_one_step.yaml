# Malformed on purpose: a run shorter than one of its steps.
# expect: shorter than one step
# The paper's scenario: one and a half laps of the 180 m rounded square at 5 m/s, with the three
# disturbance windows of the paper applied to the true plant only (magnitudes of model.md).
name: paper
description: >-
  180 m rounded square at 5 m/s and 50 m altitude; aerodynamic change 31-40 s, CG shift 60-75 s,
  wind of 3 m/s from the north-west with a 1 m/s gust 120-130 s.
vehicle: default
duration_s: 0.001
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
  first_leg_heading_deg: 0.0     # first leg northwards
  turn: right                    # clockwise seen from above

# An off-the-shelf navigation filter's errors (1 sigma).
navigation_noise:
  position_m: 0.05
  attitude_deg: 0.2
  velocity_m_s: 0.02
  angular_rate_deg_s: 0.2

disturbances:
  - name: aerodynamic_change
    kind: aerodynamic_scaling
    start_s: 31.0
    end_s: 40.0
    ramp_s: 1.0
    scale: {CX1: 2.5, CX2: 1.3, CY1: 1.3, CZ1: 1.3, CM1: 1.3, CN1: 1.3,
            CY2: 0.7, CZ2: 0.7, CM2: 0.7, CN2: 0.7, CL2: 0.7,
            CY3: 1.5, CZ3: 1.5, CM3: 1.5, CN3: 1.5,
            CY4: 0.7, CZ4: 0.7, CM4: 0.7, CN4: 0.7, CL3: 0.7}
  - name: cg_shift
    kind: cg_shift
    start_s: 60.0
    end_s: 75.0
    ramp_s: 1.0
    delta_r_G_m: [0.10, 0.02, -0.03]
  - name: wind
    kind: wind
    start_s: 120.0
    end_s: 130.0
    ramp_s: 2.0
    speed_m_s: 3.0
    from_deg: 315.0
    gusts:
      - {start_s: 123.0, duration_s: 4.0, amplitude_m_s: 1.0}
