"""The paper's claim on the default scenario: with the same gains the UKF-fed USMC tracks the
square through the aerodynamic change, CG shift and wind where the plain SMC degrades."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import pytest

from airship_model.scenario import load_scenario
from airship_sil.loop import run_scenario
from airship_sil.metrics import metrics_document
from airship_sil.runlog import RunLog

CONTROLLERS = ('smc', 'usmc')


def _fly_paper(kind: str) -> RunLog:
    return run_scenario(load_scenario('paper'), kind)


@pytest.fixture(scope='module')
def paper() -> dict[str, Any]:
    """Both controllers over the whole paper scenario in process, one a core (each run is
    deterministic and alone in its process, so the figures are those of a serial run)."""
    spawn = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(len(CONTROLLERS), mp_context=spawn) as pool:
        runs = dict(zip(CONTROLLERS, pool.map(_fly_paper, CONTROLLERS)))
    scenario = load_scenario('paper')
    return metrics_document(scenario, runs, scenario.load_vehicle())


def window(metrics: dict[str, Any], controller: str, name: str) -> dict[str, Any]:
    return next(w for w in metrics['controllers'][controller]['windows'] if w['name'] == name)


def rms(metrics: dict[str, Any], controller: str, name: str) -> float:
    return window(metrics, controller, name)['horizontal_error_m']['rms']


def test_before_the_disturbances_smc_and_usmc_agree_within_10_percent(paper: dict[str, Any]
                                                                     ) -> None:
    smc, usmc = rms(paper, 'smc', 'initial'), rms(paper, 'usmc', 'initial')
    assert abs(usmc - smc) <= 0.10 * smc


def test_usmc_stays_within_3_m_in_every_window_and_1_5_m_rms_overall(paper: dict[str, Any]) -> None:
    run = paper['controllers']['usmc']
    for w in run['windows']:
        assert w['horizontal_error_m']['max'] <= 3.0, w['name']
    assert run['whole_run']['horizontal_error_m']['rms'] <= 1.5
    assert run['whole_run']['vertical_error_m']['max'] < 1.0          # no divergence
    assert run['observer_covariance_resets'] == 0


@pytest.mark.parametrize('name', ['aerodynamic_change', 'wind'])
def test_smc_error_is_at_least_twice_the_usmc_error(paper: dict[str, Any], name: str) -> None:
    assert rms(paper, 'smc', name) >= 2.0 * rms(paper, 'usmc', name)


def test_the_lumped_uncertainty_estimate_follows_the_truth(paper: dict[str, Any]) -> None:
    for w in paper['controllers']['usmc']['windows'][1:]:
        peak = np.array(w['lumped_uncertainty_peak'])
        error = np.array(w['lumped_uncertainty_rmse'])
        significant = peak >= 0.1 * peak.max()
        assert significant.any(), w['name']
        assert np.all(error[significant] <= 0.25 * peak[significant]), (w['name'], error / peak)


def test_usmc_chatters_no_more_than_smc(paper: dict[str, Any]) -> None:
    assert paper['controllers']['usmc']['chattering'] <= paper['controllers']['smc']['chattering']


def test_metrics_name_the_windows_of_the_scenario(paper: dict[str, Any]) -> None:
    assert paper['scenario'] == 'paper' and paper['seed'] == 0
    for run in paper['controllers'].values():
        assert ([window['name'] for window in run['windows']]
                == ['initial', 'aerodynamic_change', 'cg_shift', 'wind'])
        assert run['steps'] == 100_000
        assert set(run['observation_points']) == {'start', 'turn_1', 'turn_2', 'turn_3'}
