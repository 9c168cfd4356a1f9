# The feasible reference (our extension) on the wind envelope: USMC in a steady wind of 1-4 m/s
# from each of 8 directions, with the path re-timed and without (64 runs; about 20 minutes on 2
# cores). The runs without it are the wind-envelope campaign's USMC runs.
name: wind-envelope-retimed
description: >-
  USMC on the paper's 180 m rounded square at 5 m/s (120 s) in a steady wind of 1-4 m/s from
  each of 8 directions, with the reference re-timed to the estimated wind and without.
scenario: sustained-wind
set:
  duration_s: 120.0
  disturbances.wind.end_s: 120.0
controllers: [usmc]
grid:
  reference_retiming.enabled: [false, true]
  disturbances.wind.speed_m_s: [1.0, 2.0, 3.0, 4.0]
  disturbances.wind.from_deg: {start: 0.0, stop: 315.0, num: 8}
success:
  - metric: whole_run.horizontal_error_m.max
    at_most: 3.0
