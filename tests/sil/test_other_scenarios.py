"""The one set of gains also holds up on other trajectories and winds (winds up to about 30 % of
the airspeed: beyond that, flying downwind leaves the surfaces too little authority)."""

from __future__ import annotations

import numpy as np
import pytest

from airship_model.scenario import load_scenario
from airship_sil.loop import run_scenario
from airship_sil.metrics import tracking_errors

CASES = {
    'figure eight in turbulent wind from the east': {
        'trajectory': {'kind': 'figure_eight', 'center_ned_m': [0.0, 0.0], 'radius_m': 30.0,
                       'altitude_m': 40.0, 'speed_m_s': 4.0, 'heading_deg': 0.0},
        'initial_state': {'position_ned_m': [0.0, 0.0, -40.0], 'heading_deg': 45.0,
                          'speed_m_s': 4.0},
        'disturbances': [{'name': 'easterly', 'kind': 'wind', 'start_s': 10.0, 'end_s': 60.0,
                          'ramp_s': 4.0, 'speed_m_s': 1.2, 'from_deg': 90.0,
                          'turbulence': {'intensity_m_s': 0.2, 'length_scale_m': 30.0}}],
    },
    'circle with heavier drag and a southerly gust': {
        'trajectory': {'kind': 'circle', 'center_ned_m': [-40.0, 0.0], 'radius_m': 40.0,
                       'altitude_m': 30.0, 'speed_m_s': 5.0, 'turn': 'left'},
        'initial_state': {'position_ned_m': [0.0, 0.0, -30.0], 'heading_deg': -90.0,
                          'speed_m_s': 5.0},
        'disturbances': [
            {'name': 'drag', 'kind': 'aerodynamic_scaling', 'start_s': 5.0, 'end_s': 60.0,
             'ramp_s': 2.0, 'scale': {'CX1': 2.0, 'CN2': 0.8}},
            {'name': 'southerly', 'kind': 'wind', 'start_s': 20.0, 'end_s': 50.0, 'ramp_s': 3.0,
             'speed_m_s': 1.5, 'from_deg': 180.0,
             'gusts': [{'start_s': 30.0, 'duration_s': 5.0, 'amplitude_m_s': 0.5}]}],
    },
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_usmc_tracks_unseen_scenarios(case: str) -> None:
    scenario = load_scenario('paper', duration_s=60.0, seed=7, **CASES[case])
    log = run_scenario(scenario, 'usmc')
    errors = tracking_errors(log)
    assert np.max(errors['horizontal']) < 4.0
    assert np.sqrt(np.mean(errors['horizontal'] ** 2)) < 2.0
    assert np.max(np.abs(errors['vertical'])) < 1.0
