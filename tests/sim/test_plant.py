"""The scenario-driven plant: disturbances, true lumped uncertainty, long runs."""

from __future__ import annotations

import numpy as np
import pytest

from airship_model.scenario import load_scenario
from airship_sim.environment import Environment, raised_cosine_window
from airship_sim.plant import Plant


def test_raised_cosine_window_rises_holds_and_falls() -> None:
    values = [raised_cosine_window(t, 10.0, 20.0, 2.0)
              for t in (9.0, 10.0, 11.0, 12.0, 15.0, 19.0, 21.0)]
    assert values == pytest.approx([0.0, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0])


def test_wind_makes_the_airship_drift_downwind_with_a_matching_lumped_uncertainty() -> None:
    scenario = load_scenario(
        'paper', duration_s=30.0,
        initial_state={'position_ned_m': [0.0, 0.0, -50.0], 'heading_deg': 0.0, 'speed_m_s': 0.0},
        navigation_noise={},
        disturbances=[{'name': 'gale', 'kind': 'wind', 'start_s': 5.0, 'end_s': 30.0,
                       'ramp_s': 2.0, 'speed_m_s': 2.0, 'from_deg': 315.0}],
    )
    plant = Plant(scenario)
    lumped = []
    while plant.t < 8.0:
        lumped.append(plant.true_lumped_uncertainty())
        plant.step(np.zeros(6))
    lumped = np.array(lumped)
    np.testing.assert_allclose(lumped[: int(5.0 / 0.002)], 0.0, atol=1e-12)  # before the wind
    # Wind from the north-west pushes an airship facing north back (-x) and to the east (+y).
    assert lumped[-1, 0] < -0.1 and lumped[-1, 1] > 0.1
    while plant.t < 30.0:
        plant.step(np.zeros(6))
    north, east = plant.x[0], plant.x[1]
    downwind = np.array([-1.0, 1.0]) / np.sqrt(2.0)                # towards the south-east
    along = north * downwind[0] + east * downwind[1]
    across = north * downwind[1] - east * downwind[0]
    assert north < -2.0 and east > 2.0                            # drifted south-east
    assert along > 10.0 and along > abs(across)                   # mostly with the wind


def test_true_lumped_uncertainty_is_nonzero_only_inside_the_events() -> None:
    scenario = load_scenario('paper', navigation_noise={})
    plant = Plant(scenario)
    command = plant.trim.actuators
    inside: dict[str, float] = {event.name: 0.0 for event in scenario.disturbances}
    outside = 0.0
    for k in range(scenario.steps):
        if k % 10 == 0:
            size = float(np.max(np.abs(plant.true_lumped_uncertainty())))
            active = [e.name for e in scenario.disturbances if e.start_s < plant.t < e.end_s]
            for name in active:
                inside[name] = max(inside[name], size)
            if not active:
                outside = max(outside, size)
        plant.step(command)
    assert outside < 1e-9
    assert all(size > 0.1 for size in inside.values()), inside
    assert np.all(np.isfinite(plant.x))                           # 200 s open loop stays finite


def test_measurement_noise_is_seeded_and_has_the_configured_spread() -> None:
    def measure(seed: int) -> np.ndarray:
        plant = Plant(load_scenario('paper', seed=seed, duration_s=10.0))
        return np.array([plant.measured_odometry().eta - plant.x[:6] for _ in range(2000)])

    first, again, other = measure(3), measure(3), measure(4)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    assert np.std(first[:, 0]) == pytest.approx(0.05, rel=0.1)   # position_m of paper.yaml


def test_turbulence_is_reproducible_and_has_about_the_set_intensity() -> None:
    wind = {'name': 'turbulent', 'kind': 'wind', 'start_s': 0.0, 'end_s': 200.0, 'ramp_s': 2.0,
            'speed_m_s': 0.0, 'turbulence': {'intensity_m_s': 0.5, 'length_scale_m': 20.0}}

    def winds(seed: int) -> np.ndarray:
        plant = Plant(load_scenario('paper', seed=seed, disturbances=[wind]))
        samples = [plant.environment.sample(k * 0.002).params['wind_ned'] for k in range(50_000)]
        return np.array(samples)[5000:]

    first = winds(0)
    np.testing.assert_array_equal(first, winds(0))
    assert np.std(first, axis=0) == pytest.approx([0.5, 0.5, 0.5], rel=0.35)


def test_a_sample_made_step_by_step_equals_a_fresh_one_and_steady_windows_share_theirs() -> None:
    """The environment rebuilds the parameters and the noise only when an event's strength
    changes, and keeps one sample while nothing changes; what it gives must be, bit for bit,
    what an environment that has seen no earlier step gives."""
    window = {'start_s': 1.0, 'end_s': 6.0, 'ramp_s': 1.0}
    scenario = load_scenario('paper', duration_s=11.0, disturbances=[
        {'name': 'aero', 'kind': 'aerodynamic_scaling', **window,
         'scale': {'CX1': 2.0, 'CN1': 1.3}},
        {'name': 'cg', 'kind': 'cg_shift', 'start_s': 3.0, 'end_s': 9.0, 'ramp_s': 1.0,
         'delta_r_G_m': [0.05, 0.0, -0.02]},
        {'name': 'wind', 'kind': 'wind', 'start_s': 2.0, 'end_s': 8.0, 'ramp_s': 2.0,
         'speed_m_s': 2.0, 'from_deg': 90.0,
         'gusts': [{'start_s': 4.0, 'duration_s': 2.0, 'amplitude_m_s': 1.0}]},
        {'name': 'noise', 'kind': 'measurement_noise', 'start_s': 5.0, 'end_s': 10.5,
         'ramp_s': 0.5, 'noise': {'position_m': 0.2}}])
    vehicle = scenario.load_vehicle()
    stepped = Environment(scenario, vehicle)
    previous = None
    shared = 0
    for k in range(scenario.steps):
        t = k * scenario.step_s
        sample = stepped.sample(t)
        shared += sample is previous
        previous = sample
        if k % 37 == 0:
            fresh = Environment(scenario, vehicle).sample(t)
            assert fresh.params.tobytes() == sample.params.tobytes(), t
            np.testing.assert_array_equal(fresh.noise_std, sample.noise_std, err_msg=str(t))
    assert stepped.sample(2.5) is not stepped.sample(2.502)     # the wind ramps up
    assert stepped.sample(9.5) is stepped.sample(9.502)     # the noise alone, steady
    # shared: the quiet steps (0-1 s and 10.5-11 s, 750) and the noise alone at full strength
    # (9-10 s, 500); everywhere else a strength or the wind changes at every step
    assert 1240 <= shared <= 1260
