"""`airship-sil run --in-process` writes a complete run directory."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml


def test_run_in_process_writes_metrics_parameters_and_logs(tmp_path: Path) -> None:
    out = tmp_path / 'run'
    result = subprocess.run(
        [sys.executable, '-m', 'airship_sil.cli', 'run', '--in-process', '--duration', '32',
         '--seed', '3', '--out', str(out), '--quiet'],
        capture_output=True, text=True, timeout=600, check=False)
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['scenario'] == 'paper' and metrics['seed'] == 3
    assert set(metrics['controllers']) == {'smc', 'usmc'}
    for run in metrics['controllers'].values():
        assert run['steps'] == 16_000
        assert run['real_time_factor'] > 0 and run['wall_time_s'] > 0
        names = [w['name'] for w in run['windows']]
        assert names == ['initial', 'aerodynamic_change']          # the others start after 32 s
        assert run['windows'][1]['end_s'] == 32.0
        for window in [run['whole_run'], *run['windows']]:
            assert set(window['horizontal_error_m']) == {'rms', 'max'}
            assert len(window['lumped_uncertainty_rmse']) == 6
            assert len(window['lumped_uncertainty_peak']) == 6
    scenario = yaml.safe_load((out / 'scenario.yaml').read_text())
    assert scenario['seed'] == 3 and scenario['duration_s'] == 32.0
    parameters = yaml.safe_load((out / 'parameters.yaml').read_text())
    assert parameters['controller_usmc']['ros__parameters']['kind'] == 'usmc'
    assert parameters['observer']['ros__parameters']['alpha'] == 1.0
    record = json.loads((out / 'run.json').read_text())
    assert record['seed'] == 3 and record['revision'] != ''
    assert (out / 'smc.npz').is_file() and (out / 'usmc.npz').is_file()
    assert 'cg_shift' not in result.stdout and 'aerodynamic_change' in result.stdout


def test_run_without_in_process_says_what_to_do(tmp_path: Path) -> None:
    result = subprocess.run([sys.executable, '-m', 'airship_sil.cli', 'run', '--out', str(tmp_path)],
                            capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 2
    assert '--in-process' in result.stderr and 'Traceback' not in result.stderr
