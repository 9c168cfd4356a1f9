"""Every malformed vehicle or scenario file fails at load with one message naming the problem."""

from __future__ import annotations

import copy
import re
import subprocess
import sys
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
import yaml

from airship_model.config import ConfigError
from airship_model.scenario import load_scenario
from airship_model.vehicle import load_vehicle


def packaged(folder: str, name: str) -> dict[str, Any]:
    text = resources.files('airship_model').joinpath(folder, f'{name}.yaml').read_text()
    return yaml.safe_load(text)


Edit = Callable[[dict[str, Any]], None]


def put(path: str, value: Any) -> Edit:
    """An edit that sets a dotted path (`disturbances.0.end_s`) to `value`."""
    def edit(data: dict[str, Any]) -> None:
        *parents, last = path.split('.')
        node: Any = data
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return edit


def drop(key: str) -> Edit:
    return lambda data: data.pop(key)


VEHICLE_CASES = {
    'unknown key': (put('mass_kg', 7.0), [
        'mass_kg', 'not a known field', 'allowed fields: name, rho']),
    'missing key': (drop('m'), ['m is missing', 'required']),
    'wrong type': (put('m', 'heavy'), ["m = 'heavy'", 'valid number']),
    'bool is no number': (put('Jx', True), ['Jx = True', 'valid number']),
    'negative mass': (put('m', -7.3), ['m = -7.3', 'greater than 0']),
    'negative inertia': (put('Jy', -1.0), ['Jy = -1.0', 'greater than 0']),
    'density in g/m3': (put('rho', 1225.0), ['rho = 1225.0', 'less than or equal to 2']),
    'mass matrix not positive definite': (put('Jxz', 9.0), [
        'mass matrix M is not positive definite', 'smallest eigenvalue -2.168']),
    'u_min above u_max': (put('actuators.rudder_deg.min', 40.0), [
        'actuators.rudder_deg', 'min 40.0 is above max 30.0']),
    'zero time constant': (put('actuators.thrust_N.time_constant_s', 0.0), [
        'time_constant_s = 0.0', 'greater than 0']),
    'short vector': (put('r_G', [0.0, 0.5]), ['r_G = [0.0, 0.5]', 'too few items']),
    'CG outside the hull': (put('r_G', [3.0, 0.0, 0.5]), ['r_G', 'outside the hull']),
}

SCENARIO_CASES = {
    'event ends before it starts': (put('disturbances.0.end_s', 20.0), [
        'disturbances[0]', 'end_s 20.0 is not after start_s 31.0']),
    'unknown event kind': (put('disturbances.1.kind', 'earthquake'), [
        'disturbances[1]', "'earthquake'",
        "'aerodynamic_scaling', 'cg_shift', 'wind', 'measurement_noise'"]),
    'unknown top-level key': (put('speed', 5.0), ['speed is not a known field', 'allowed fields:']),
    'missing trajectory': (drop('trajectory'), ['trajectory is missing']),
    'step too large': (put('step_s', 0.5), ['step_s = 0.5', 'less than or equal to 0.02']),
    'seed as text': (put('seed', 'zero'), ["seed = 'zero'", 'valid integer']),
    'wind onset too short': (put('disturbances.2.ramp_s', 0.5), [
        'disturbances[2]', 'ramp_s 0.5 is below 2.0 s']),
    'unknown aerodynamic coefficient': (put('disturbances.0.scale', {'CQ9': 2.0}), [
        "['CQ9']", 'allowed are the aerodynamic coefficients']),
    'unknown trajectory kind': (put('trajectory.kind', 'spiral'), [
        'trajectory', "'spiral'", "'rounded_square'"]),
    'corner radius too large': (put('trajectory.corner_radius_m', 60.0), [
        'corner_radius_m 60.0 is above side_m / 4']),
    'ramp longer than half the window': (put('disturbances.1.ramp_s', 9.0), [
        'ramp_s 9.0 is more than half the window']),
    'duplicate event names': (put('disturbances.1.name', 'wind'), ["'wind' is used twice"]),
    'gust outside its wind window': (put('disturbances.2.gusts.0.start_s', 128.0), [
        'gust [128.0, 132.0] s leaves the window']),
    'missing vehicle file': (put('vehicle', 'nowhere.yaml'), ['vehicle', 'no such file']),
}


def write(tmp_path: Path, data: Any, name: str = 'case.yaml') -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize('case', sorted(VEHICLE_CASES))
def test_malformed_vehicle_file_is_named(tmp_path: Path, case: str) -> None:
    edit, fragments = VEHICLE_CASES[case]
    data = copy.deepcopy(packaged('vehicles', 'default'))
    edit(data)
    with pytest.raises(ConfigError) as error:
        load_vehicle(write(tmp_path, data))
    message = str(error.value)
    assert 'case.yaml' in message
    for fragment in fragments:
        assert fragment in message


@pytest.mark.parametrize('case', sorted(SCENARIO_CASES))
def test_malformed_scenario_file_is_named(tmp_path: Path, case: str) -> None:
    edit, fragments = SCENARIO_CASES[case]
    data = copy.deepcopy(packaged('scenarios', 'paper'))
    edit(data)
    with pytest.raises(ConfigError) as error:
        load_scenario(write(tmp_path, data))
    for fragment in fragments:
        assert fragment in str(error.value)


def test_bad_vehicle_inside_a_scenario_is_named(tmp_path: Path) -> None:
    vehicle = packaged('vehicles', 'default')
    vehicle['m'] = 0.0
    write(tmp_path, vehicle, 'light.yaml')
    scenario = packaged('scenarios', 'paper')
    scenario['vehicle'] = 'light.yaml'                             # relative to the scenario file
    with pytest.raises(ConfigError, match=r'vehicle: .*light.yaml: m = 0.0 is not allowed'):
        load_scenario(write(tmp_path, scenario))


def test_invalid_yaml_and_unknown_names_are_named(tmp_path: Path) -> None:
    broken = tmp_path / 'broken.yaml'
    broken.write_text('name: [unclosed\n')
    with pytest.raises(ConfigError, match=r'broken\.yaml: not valid YAML'):
        load_scenario(broken)
    with pytest.raises(ConfigError, match=re.escape("'no_such' is neither a file nor a packaged "
                                                    'scenario; packaged: model-change, paper')):
        load_scenario('no_such')
    with pytest.raises(ConfigError, match='must hold a mapping'):
        load_scenario(write(tmp_path, [1, 2, 3]))


def test_the_cli_reports_a_bad_file_in_one_line_without_traceback(tmp_path: Path) -> None:
    data = packaged('scenarios', 'paper')
    data['duration_s'] = -1.0
    result = subprocess.run(
        [sys.executable, '-m', 'airship_sil.cli', 'demo', '--scenario', str(write(tmp_path, data))],
        capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 2
    assert 'Traceback' not in result.stderr
    assert 'duration_s = -1.0 is not allowed (allowed: greater than 0)' in result.stderr
