# gust.yaml with the reference re-timed (our extension), asking for a margin that the first leg
# at 5 m/s lacks: the trajectory generator slows the path, planning with the observer's estimates.
name: graph_gust_retimed
vehicle: default
duration_s: 6.0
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
    start_s: 0.5
    end_s: 6.0
    ramp_s: 2.0
    speed_m_s: 3.0
    from_deg: 315.0
reference_retiming:
  enabled: true
  margin: 0.9
  lookahead_m: 5.0
