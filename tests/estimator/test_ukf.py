"""The lumped-uncertainty UKF: equal to stock filterpy, recovers d, keeps P positive definite."""

from __future__ import annotations

import numpy as np
import pytest

from airship_estimator.ukf import (
    MAX_CONSECUTIVE_RESETS,
    STATE_SIZE,
    LumpedUncertaintyObserver,
    ObserverDivergedError,
    load_observer_config,
    observer_transition,
)
from airship_model import model
from airship_model.scenario import load_scenario
from airship_model.vehicle import Vehicle
from airship_sim.plant import Plant
from airship_sim.trim import level_flight_trim

STEP = 0.002


def flight_data(steps: int, seed: int = 0
                ) -> tuple[Plant, list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]]:
    """Noisy odometry of the paper scenario flown open loop on a wavering command."""
    plant = Plant(load_scenario('paper', seed=seed, duration_s=steps * STEP))
    rng = np.random.default_rng(seed)
    samples = []
    command = plant.trim.actuators.copy()
    for k in range(steps):
        odometry = plant.measured_odometry()
        if k % 250 == 0:
            command = plant.trim.actuators + rng.normal(0, [0.3, 0.05, 0.03, 0.03, 0.05, 0.2])
        samples.append((odometry.t, odometry.eta, odometry.nu, command.copy()))
        plant.step(command)
    return plant, samples


@pytest.mark.parametrize('alpha', [0.3, 1.0])
def test_subclass_equals_stock_filterpy_over_1000_steps(vehicle: Vehicle, alpha: float) -> None:
    config = load_observer_config(alpha=alpha)
    fast = LumpedUncertaintyObserver(vehicle, config)
    stock = LumpedUncertaintyObserver(vehicle, config, stock=True)
    _, samples = flight_data(1000)
    largest = 0.0
    for t, eta, nu, command in samples:
        a = fast.observe(round(t * 1e9), eta, nu)
        b = stock.observe(round(t * 1e9), eta, nu)
        fast.command(command)
        stock.command(command)
        largest = max(largest, float(np.max(np.abs(a.lumped_uncertainty - b.lumped_uncertainty))),
                      float(np.max(np.abs(fast.filter.P - stock.filter.P))),
                      float(np.max(np.abs(a.eta - b.eta))), float(np.max(np.abs(a.nu - b.nu))))
    assert largest < 1e-8
    assert np.max(np.abs(fast.filter.P)) > 1e-6                  # a real, non-trivial filter ran


def test_recovers_a_constant_lumped_uncertainty_step(vehicle: Vehicle) -> None:
    observer = LumpedUncertaintyObserver(vehicle, load_observer_config())
    params = observer.params
    trim = level_flight_trim(params, 5.0)
    x = np.concatenate([trim.state(np.array([0.0, 0.0, -50.0]), 0.0)[:12], np.zeros(6)])
    step = np.array([3.0, -1.5, 2.0, 0.4, -0.8, 1.2])              # N and N m, from t = 1 s
    rng = np.random.default_rng(5)
    noise = np.repeat([0.05, 0.0035, 0.02, 0.0035], 3)
    estimates = []
    for k in range(int(6.0 / STEP)):
        t = k * STEP
        measured = x[:12] + rng.normal(0.0, noise)
        estimate = observer.observe(round(t * 1e9), measured[:6], measured[6:], noise)
        estimates.append(estimate.lumped_uncertainty)
        observer.command(trim.actuators)
        x[12:] = step if t >= 1.0 else 0.0
        for _ in range(4):                                       # finer truth than the observer
            x = observer_transition(x, STEP / 4, trim.actuators, params)
    estimates = np.array(estimates)
    quiet = estimates[int(0.3 / STEP):int(0.95 / STEP)]          # after the P0 transient
    assert np.max(np.abs(quiet)) < 1.0
    followed = estimates[int(1.5 / STEP):]                        # half a second after the step
    np.testing.assert_allclose(followed.mean(axis=0), step, atol=0.15 * np.abs(step).max())
    assert np.all(np.std(followed, axis=0) < 0.4)


def test_covariance_stays_positive_definite_over_100k_steps(vehicle: Vehicle) -> None:
    observer = LumpedUncertaintyObserver(vehicle, load_observer_config())
    _, samples = flight_data(100_000, seed=1)
    smallest = np.inf
    for k, (t, eta, nu, command) in enumerate(samples):
        observer.observe(round(t * 1e9), eta, nu)
        observer.command(command)
        if k % 1000 == 0:
            smallest = min(smallest, float(np.linalg.eigvalsh(observer.filter.P)[0]))
    assert smallest > 0.0
    assert observer.covariance_resets == 0
    np.testing.assert_allclose(observer.filter.P, observer.filter.P.T, atol=0)


def test_a_failed_cholesky_resets_the_covariance_and_is_counted(vehicle: Vehicle) -> None:
    config = load_observer_config()
    observer = LumpedUncertaintyObserver(vehicle, config)
    observer.command(np.array([3.7, 0.0, 0.1, 0.1, 0.0, 0.0]))
    eta = np.array([0.0, 0.0, -50.0, 0.0, 0.0, 0.0])
    nu = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    observer.observe(0, eta, nu)
    observer.filter.P[0, 0] = -1.0                                # not positive definite
    estimate = observer.observe(round(STEP * 1e9), eta + np.array([0.01, 0, 0, 0, 0, 0]), nu)
    assert estimate.covariance_resets == 1
    assert np.linalg.eigvalsh(observer.filter.P)[0] > 0
    np.testing.assert_allclose(estimate.eta[0], 0.01, atol=0.01)  # the mean was kept and updated


def test_inconsistent_odometry_never_raises(vehicle: Vehicle) -> None:
    observer = LumpedUncertaintyObserver(vehicle, load_observer_config(alpha=0.1))
    observer.command(np.array([3.7, 0.0, 0.1, 0.1, 0.0, 0.0]))
    eta = np.array([0.0, 0.0, -50.0, 0.0, 0.0, 0.0])              # frozen position ...
    nu = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])                 # ... while flying at 5 m/s
    for k in range(3000):
        estimate = observer.observe(round(k * STEP * 1e9), eta, nu, np.full(12, 1e-3))
    assert np.all(np.isfinite(estimate.lumped_uncertainty))
    assert np.linalg.eigvalsh(observer.filter.P)[0] > 0


def test_resets_on_every_sample_end_the_run_loudly(vehicle: Vehicle) -> None:
    observer = LumpedUncertaintyObserver(vehicle, load_observer_config())
    observer.command(np.array([3.7, 0.0, 0.1, 0.1, 0.0, 0.0]))
    eta = np.array([0.0, 0.0, -50.0, 0.0, 0.0, 0.0])
    nu = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    observer.observe(0, eta, nu)
    for k in range(1, MAX_CONSECUTIVE_RESETS):       # one reset short of the limit: counted
        observer.filter.P[0, 0] = -1.0
        observer.observe(round(k * STEP * 1e9), eta, nu)
    assert observer.covariance_resets == MAX_CONSECUTIVE_RESETS - 1
    observer.observe(round(MAX_CONSECUTIVE_RESETS * STEP * 1e9), eta, nu)   # a good one: reset
    for k in range(MAX_CONSECUTIVE_RESETS + 1, 2 * MAX_CONSECUTIVE_RESETS):
        observer.filter.P[0, 0] = -1.0
        observer.observe(round(k * STEP * 1e9), eta, nu)
    observer.filter.P[0, 0] = -1.0
    with pytest.raises(ObserverDivergedError,
                       match=f'{MAX_CONSECUTIVE_RESETS} odometry samples in a row'):
        observer.observe(round(2 * MAX_CONSECUTIVE_RESETS * STEP * 1e9), eta, nu)


def _estimates(observer: LumpedUncertaintyObserver, samples: list, stamps: list[int],
               ahead: bool) -> list[tuple[np.ndarray, ...]]:
    """Every estimate of `samples` at `stamps` (ns), the command recorded after each odometry;
    with `ahead`, the prediction made ahead between the two, as the node does."""
    out = []
    for stamp, (_, eta, nu, command) in zip(stamps, samples):
        estimate = observer.observe(stamp, eta, nu)
        observer.command(command)
        if ahead:
            observer.predict_ahead()
        out.append((estimate.eta, estimate.nu, estimate.lumped_uncertainty,
                    estimate.state_covariance, estimate.lumped_uncertainty_covariance,
                    np.array([estimate.innovation_nis, estimate.covariance_resets])))
    return out


def test_the_prediction_made_ahead_changes_no_estimate_by_a_bit(vehicle: Vehicle) -> None:
    _, samples = flight_data(600, seed=3)
    rng = np.random.default_rng(3)
    # Mostly the nominal step, so the stamp expected ahead is right; now and then not.
    steps = rng.choice([2_000_000, 2_000_000, 2_000_000, 1_000_000, 3_000_000], size=len(samples))
    stamps = list(np.cumsum(steps) - steps[0])
    made = [_estimates(LumpedUncertaintyObserver(vehicle, load_observer_config()), samples, stamps,
                       ahead) for ahead in (False, True)]
    for k, (direct, ahead) in enumerate(zip(*made)):
        for a, b in zip(direct, ahead):
            assert np.array_equal(a, b), k


def test_a_prediction_made_ahead_is_used_when_its_stamp_comes_and_only_then(
        vehicle: Vehicle) -> None:
    _, samples = flight_data(3)

    def predicted_ahead() -> LumpedUncertaintyObserver:
        observer = LumpedUncertaintyObserver(vehicle, load_observer_config())
        for stamp, (_, eta, nu, command) in zip((0, 2_000_000), samples):
            observer.observe(stamp, eta, nu)
            observer.command(command)
        observer.predict_ahead()

        def no_prediction(*_: object) -> None:
            raise AssertionError('predicted again')
        observer.filter.prediction = no_prediction
        return observer

    predicted_ahead().observe(4_000_000, *samples[2][1:3])       # the stamp expected: used
    with pytest.raises(AssertionError, match='predicted again'):
        predicted_ahead().observe(5_000_000, *samples[2][1:3])   # another: predicted anew


def test_a_prediction_made_ahead_that_is_not_finite_is_reset_as_without_it(
        vehicle: Vehicle) -> None:
    """The usual step takes the prediction made ahead in one call; when that prior is not
    finite, the guarded step resets the filter exactly as it does without the prediction."""
    _, samples = flight_data(3)
    estimates = []
    for ahead in (False, True):
        observer = LumpedUncertaintyObserver(vehicle, load_observer_config())
        for stamp, (_, eta, nu, command) in zip((0, 2_000_000), samples):
            observer.observe(stamp, eta, nu)
            observer.command(command)
        observer.filter.x[12] = np.inf                   # the lumped uncertainty blows up
        if ahead:
            observer.predict_ahead()
        estimates.append(observer.observe(4_000_000, *samples[2][1:3]))
    assert estimates[0].covariance_resets == estimates[1].covariance_resets == 1
    for without, with_ahead in zip(estimates[0][1:6], estimates[1][1:6]):
        assert np.all(np.isfinite(with_ahead)) and np.array_equal(without, with_ahead)


def test_the_transition_into_shared_buffers_is_the_euler_step_bit_for_bit(params: np.void) -> None:
    """The 37 sigma points share one scratch and write into the sigma array: each is still
    x + dt [J nu, nu_dot] of the allocating kinematics and dynamics, whatever the scratch held."""
    rng = np.random.default_rng(5)
    scratch = rng.normal(0, 1e6, (8, 6))                  # left dirty from call to call
    out = np.empty(STATE_SIZE)
    for _ in range(100):
        x = np.concatenate([rng.normal(0, [50, 50, 20, 0.3, 0.3, 3]),
                            rng.normal(0, [3, 1, 1, 0.2, 0.2, 0.3]), rng.normal(0, 20, 6)])
        applied, dt = rng.normal(0, 1, 6), rng.uniform(1e-4, 0.05)
        euler = x.copy()
        euler[:6] += dt * model.kinematics(x[:6], x[6:12])
        euler[6:12] += dt * model.dynamics(x[:6], x[6:12], applied, params, x[12:])
        observer_transition(x, dt, applied, params, out, scratch)
        np.testing.assert_array_equal(out, euler)
        np.testing.assert_array_equal(observer_transition(x, dt, applied, params), euler)
