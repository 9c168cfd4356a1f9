# The feasible reference (our extension) on the wind envelope: USMC in a steady wind of 2 m/s
# from each of 8 directions, with the path re-timed and without (16 runs; about 15 minutes on 2
# cores). The other rows are left out: at 1 m/s USMC holds without it; from 3 m/s the downwind
# corners are far past the actuators at any speed of 3-7 m/s. Same runs otherwise as
# wind-envelope.
name: wind-envelope-retimed
description: >-
  USMC on the paper's 180 m rounded square at 5 m/s (120 s) in a steady wind of 2 m/s from each
  of 8 directions, with the reference re-timed to the estimated wind and without.
scenario: sustained-wind
set:
  duration_s: 120.0
  disturbances.wind.end_s: 120.0
controllers: [usmc]
grid:
  reference_retiming.enabled: [false, true]
  disturbances.wind.speed_m_s: [2.0]
  disturbances.wind.from_deg: {start: 0.0, stop: 315.0, num: 8}
success:
  - metric: whole_run.horizontal_error_m.max
    at_most: 3.0
