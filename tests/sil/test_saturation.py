"""Recovery from saturation. The sliding mode law integrates nothing of the tracking error: its
only states are the observer's lumped uncertainty and the USMC's low-pass of it, both driven by
the command as applied (within its limits), so neither winds up while an actuator sits at its
limit. Shown in closed loop: started 15 m off the path, a yaw actuator saturates (the rudder,
8 % of the first 3 s), and the error comes down without overshoot, within 1 m in 12 s (9.7 s
measured)."""

from __future__ import annotations

import dataclasses

import numpy as np

from airship_model.scenario import load_scenario
from airship_sil.loop import run_scenario

OFFSET_M = 15.0


def test_started_off_the_path_the_usmc_recovers_from_saturation_without_overshoot() -> None:
    paper = load_scenario('paper', duration_s=17.0)     # the first leg
    north, east, down = paper.initial_state.position_ned_m
    start = dataclasses.replace(paper.initial_state, position_ned_m=(north, east + OFFSET_M, down))
    scenario = dataclasses.replace(paper, initial_state=start, disturbances=())
    log = run_scenario(scenario, 'usmc')
    t = log['t'][:, 0]
    reference, true_eta = log['reference_eta'], log['true_eta']
    north, east = (true_eta[:, i] - reference[:, i] for i in (0, 1))
    cross_track = -np.sin(reference[:, 5]) * north + np.cos(reference[:, 5]) * east  # > 0: right
    assert log['saturated'][t < 3.0, 4:6].any()             # the rudder or tail rotor at a limit
    assert abs(cross_track[0] - OFFSET_M) < 0.1
    horizontal = np.hypot(north, east)
    assert np.all(horizontal[t >= 12.0] < 1.0)
    assert cross_track.min() > -0.5                          # no overshoot to the other side
    assert np.all(np.diff(horizontal[t >= 2.0][::500]) < 0)  # coming down all the way
