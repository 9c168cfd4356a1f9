# The wind envelope of SMC and USMC: the paper's square in a steady wind from 8 directions at
# 1-4 m/s (32 cases, 64 runs; about 15 minutes on 2 cores). The runs fly 120 s of the lap: all
# four legs and three of its four corners. A run holds when its horizontal error stays within
# 3 m all the way.
name: wind-envelope
description: >-
  The paper's 180 m rounded square at 5 m/s (120 s: four legs, three corners), in a steady
  wind of 1-4 m/s from each of 8 directions, for SMC and USMC.
scenario: sustained-wind
set:
  duration_s: 120.0
  disturbances.wind.end_s: 120.0
controllers: [smc, usmc]
grid:
  disturbances.wind.speed_m_s: [1.0, 2.0, 3.0, 4.0]
  disturbances.wind.from_deg: {start: 0.0, stop: 315.0, num: 8}
success:
  - metric: whole_run.horizontal_error_m.max
    at_most: 3.0
envelope:
  along: disturbances.wind.speed_m_s
  per: disturbances.wind.from_deg
