"""Campaign files without flying: field paths, Latin-hypercube samples, the cases and their keys."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from airship_model.config import ConfigError
from airship_sil.campaign.spec import Samples, load_campaign, set_field


def scenario_data() -> dict:
    return {'duration_s': 10.0, 'disturbances': [
        {'name': 'cg', 'kind': 'cg_shift', 'delta_r_G_m': [0.0, 0.0, 0.0]},
        {'name': 'wind', 'kind': 'wind', 'speed_m_s': 1.0, 'turbulence': None,
         'gusts': [{'start_s': 1.0, 'amplitude_m_s': 0.5}]}]}


def test_field_paths_name_disturbances_by_name_and_list_items_by_index() -> None:
    data = scenario_data()
    set_field(data, 'disturbances.wind.speed_m_s', 3.0)
    set_field(data, 'disturbances.cg.delta_r_G_m.2', -0.05)
    set_field(data, 'disturbances.wind.gusts.0.amplitude_m_s', 2.0)
    set_field(data, 'disturbances.wind.turbulence.intensity_m_s', 0.4)     # null: a new mapping
    set_field(data, 'navigation_noise.position_m', 0.1)                   # absent: a new mapping
    wind = data['disturbances'][1]
    assert wind['speed_m_s'] == 3.0 and wind['gusts'][0]['amplitude_m_s'] == 2.0
    assert wind['turbulence'] == {'intensity_m_s': 0.4}
    assert data['disturbances'][0]['delta_r_G_m'] == [0.0, 0.0, -0.05]
    assert data['navigation_noise'] == {'position_m': 0.1}


@pytest.mark.parametrize(('path', 'message'), [
    ('disturbances.gust.speed_m_s', "'gust' is not an item of the list (there are: cg, wind)"),
    ('disturbances.cg.delta_r_G_m.3', "'3' is not an item of the list"),
    ('duration_s.minutes', 'is a value, not a mapping or list'),
    ('disturbances.wind', 'names a whole list item'),
])
def test_a_bad_field_path_says_what_there_is(path: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace('(', r'\(').replace(')', r'\)')):
        set_field(scenario_data(), path, 1.0)


def test_latin_hypercube_samples_are_seeded_stratified_and_in_range() -> None:
    samples = Samples(count=10, seed=3, ranges={'a': (-1.0, 1.0), 'b': (0.0, 5.0)})
    points = samples.points()
    assert points == Samples(count=10, seed=3, ranges={'a': (-1.0, 1.0), 'b': (0.0, 5.0)}).points()
    assert points != Samples(count=10, seed=4, ranges={'a': (-1.0, 1.0), 'b': (0.0, 5.0)}).points()
    for name, (low, high) in samples.ranges.items():
        values = np.array([point[name] for point in points])
        assert np.all((values >= low) & (values <= high))
        strata = np.floor((values - low) / (high - low) * 10).astype(int)
        assert sorted(strata) == list(range(10)), name          # one sample in each tenth


def test_cases_are_the_grid_times_the_samples_flown_by_every_controller(tmp_path: Path) -> None:
    path = tmp_path / 'c.yaml'
    path.write_text('name: c\nscenario: paper\ngrid:\n  seed: [1, 2]\n'
                    'samples:\n  count: 3\n  seed: 0\n  ranges:\n'
                    '    disturbances.cg_shift.delta_r_G_m.0: [-0.1, 0.1]\n')
    campaign = load_campaign(path)
    assert len(campaign.cases) == 2 * 3 * 2
    assert [(case.index, case.controller) for case in campaign.cases[:4]] == [
        (0, 'smc'), (0, 'usmc'), (1, 'smc'), (1, 'usmc')]
    assert len({case.key for case in campaign.cases}) == 12
    first = campaign.cases[0]
    assert first.scenario['seed'] == 1
    shift = first.scenario['disturbances'][1]['delta_r_G_m'][0]
    assert shift == first.values['disturbances.cg_shift.delta_r_G_m.0']
    again = load_campaign(path)                                  # keys are stable
    assert [case.key for case in again.cases] == [case.key for case in campaign.cases]
