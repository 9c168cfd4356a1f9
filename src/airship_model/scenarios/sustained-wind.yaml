# One lap of the paper's 180 m rounded square at 5 m/s in a wind that blows all the way round:
# every leg and corner meets it from another side. The base of the wind-envelope campaign,
# whose axes set the wind's speed and direction.
name: sustained-wind
description: >-
  One lap (140 s) of the paper's 180 m rounded square at 5 m/s and 50 m altitude, in a steady
  wind of 3 m/s from the north-west that rises over 5 s from t = 5 s and holds to the end.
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
  - name: wind
    kind: wind
    start_s: 5.0
    end_s: 140.0
    ramp_s: 5.0
    speed_m_s: 3.0
    from_deg: 315.0
