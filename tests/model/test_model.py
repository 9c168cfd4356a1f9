"""The plant equations against the identities and figures of model.md."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from airship_model import model
from airship_model.vehicle import Vehicle
from airship_sim.trim import level_flight_trim


def simulate(params: np.void, x0: np.ndarray, command: np.ndarray, duration_s: float,
             step_s: float = 0.002) -> np.ndarray:
    """Open-loop RK4 run; the states at every step, shape (steps + 1, 18)."""
    steps = round(duration_s / step_s)
    out = np.empty((steps + 1, model.STATE_SIZE))
    out[0] = x0
    packed_params = model.packed(params)
    for k in range(steps):
        out[k + 1] = model.rk4_step(k * step_s, out[k], command, step_s, packed_params)
    return out


def test_mass_matrix_is_symmetric_positive_definite(vehicle: Vehicle) -> None:
    mass = model.mass_matrix(vehicle)
    np.testing.assert_array_equal(mass, mass.T)
    eigenvalues = np.linalg.eigvalsh(mass)
    assert 3.3 < eigenvalues[0] < 3.5
    assert 17.0 < eigenvalues[-1] < 17.4


def test_coriolis_energy_identity_and_kirchhoff_munk_moment(params: np.void) -> None:
    rng = np.random.default_rng(1)
    m = params['m']
    m_x, m_y, m_z = m + params['a11'], m + params['a22'], m + params['a33']
    for _ in range(20):
        nu = rng.normal(size=6)
        u, v, w, p, q, r = nu
        power = nu @ model.coriolis_centrifugal(nu, params)
        expected = (m_x - m_z) * u * w * q + (m_y - m_x) * u * v * r + (m_z - m_y) * v * w * p
        assert power == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert abs(power) > 1e-3
        munk = np.zeros(6)
        munk[3:] = -np.cross(nu[:3], np.array([m_x, m_y, m_z]) * nu[:3])
        assert nu @ (model.coriolis_centrifugal(nu, params) + munk) == pytest.approx(0, abs=1e-12)


def test_aerodynamic_force_vanishes_without_airspeed(params: np.void) -> None:
    nu_r = np.array([0.0, 0.0, 0.0, 0.1, -0.2, 0.3])
    force = model.aerodynamics(nu_r, np.radians([0, 0, 10, -5, 20, 0]), params)
    np.testing.assert_array_equal(force[:3], 0.0)


def test_control_surface_and_tail_rotor_signs(params: np.void) -> None:
    nu_r = np.array([5.0, 0, 0, 0, 0, 0])
    zero = model.aerodynamics(nu_r, np.zeros(6), params)
    elevator = model.aerodynamics(nu_r, np.radians([0, 0, 10, 10, 0, 0]), params) - zero
    aileron = model.aerodynamics(nu_r, np.radians([0, 0, 10, -10, 0, 0]), params) - zero
    rudder = model.aerodynamics(nu_r, np.radians([0, 0, 0, 0, 10, 0]), params) - zero
    tail = model.propulsion(np.array([0, 0, 0, 0, 0, 1.0]), params)
    assert elevator[4] < 0      # de > 0 pitches nose down
    assert aileron[3] > 0       # da > 0 rolls right
    assert rudder[5] < 0 and tail[5] < 0  # dr > 0 and Tt > 0 yaw nose left


def test_neutral_buoyancy_at_rest_stays_put(params: np.void) -> None:
    x0 = np.zeros(model.STATE_SIZE)
    states = simulate(params, x0, np.zeros(6), 20.0)
    assert np.max(np.abs(states[:, :12])) < 1e-3


def oscillation_period(signal: np.ndarray, step_s: float) -> float:
    """Mean period from the upward zero crossings of a decaying oscillation, s."""
    crossings = np.flatnonzero((signal[:-1] < 0) & (signal[1:] >= 0))
    assert len(crossings) >= 3, 'the signal does not oscillate'
    return float(np.mean(np.diff(crossings)) * step_s)


@pytest.mark.parametrize(('axis', 'expected_s'), [(3, 2.0), (4, 3.9)])
def test_hover_pendulum_periods(params: np.void, axis: int, expected_s: float) -> None:
    x0 = np.zeros(model.STATE_SIZE)
    x0[axis] = math.radians(5.0)
    states = simulate(params, x0, np.zeros(6), 20.0)
    assert oscillation_period(states[:, axis], 0.002) == pytest.approx(expected_s, rel=0.10)


def test_trim_at_5_m_s_holds_level_flight(params: np.void) -> None:
    trim = level_flight_trim(params, 5.0)
    assert 3.0 <= trim.thrust_N <= 4.5
    assert math.degrees(trim.elevator) == pytest.approx(6.1, abs=0.3)  # model.md's check figure
    states = simulate(params, trim.state(np.zeros(3), 0.0), trim.actuators, 20.0)
    assert abs(states[-1, 2]) < 0.05                          # altitude kept
    np.testing.assert_allclose(states[-1, 6:12], states[0, 6:12], atol=1e-4)


def test_rudder_step_turns_nose_left_with_radius_25_to_40_m(params: np.void) -> None:
    trim = level_flight_trim(params, 5.0)
    command = trim.actuators.copy()
    command[4] = math.radians(10.0)
    states = simulate(params, trim.state(np.zeros(3), 0.0), command, 60.0)
    assert states[500, 11] < 0                                # yaw rate: nose left
    steady = states[-5000:]                                   # last 10 s
    ground_speed = np.hypot(np.gradient(steady[:, 0], 0.002), np.gradient(steady[:, 1], 0.002))
    radius = np.mean(ground_speed / np.abs(np.gradient(np.unwrap(steady[:, 5]), 0.002)))
    assert 25.0 <= radius <= 40.0


def dynamic_modes(params: np.void, speed_m_s: float) -> np.ndarray:
    """Eigenvalues of the attitude and velocity dynamics [phi, theta, nu] linearised at trim."""
    trim = level_flight_trim(params, speed_m_s)
    x0 = trim.state(np.zeros(3), 0.0)
    indices = [3, 4, 6, 7, 8, 9, 10, 11]

    def rhs(reduced: np.ndarray) -> np.ndarray:
        x = x0.copy()
        x[indices] = reduced
        return model.plant_rhs(0.0, x, trim.actuators, params)[indices]

    jacobian = np.empty((8, 8))
    for j in range(8):
        delta = np.zeros(8)
        delta[j] = 1e-6
        jacobian[:, j] = (rhs(x0[indices] + delta) - rhs(x0[indices] - delta)) / 2e-6
    return np.linalg.eigvals(jacobian)


def test_all_modes_stable_with_fins_and_munk_unstable_without(vehicle: Vehicle) -> None:
    assert np.max(dynamic_modes(model.plant_params(vehicle), 5.0).real) < 0
    finless = dataclasses.replace(vehicle, CY2=0.0, CZ2=0.0, CM2=0.0, CN2=0.0,
                                  Zq_lin=0.0, Mq_lin=0.0)
    assert np.max(dynamic_modes(model.plant_params(finless), 5.0).real) > 0.01


def test_rk4_error_falls_16_times_when_the_step_is_halved(params: np.void) -> None:
    x0 = np.zeros(model.STATE_SIZE)
    x0[[3, 4, 6, 7, 8, 9, 10, 11]] = [0.1, -0.05, 4.0, 0.5, 0.3, 0.2, -0.1, 0.3]
    command = np.array([10.0, 0.3, 0.2, -0.1, 0.25, 1.0])
    reference = simulate(params, x0, command, 2.0, step_s=0.02 / 16)[-1]
    coarse = simulate(params, x0, command, 2.0, step_s=0.02)[-1]
    fine = simulate(params, x0, command, 2.0, step_s=0.01)[-1]
    ratio = np.linalg.norm(coarse - reference) / np.linalg.norm(fine - reference)
    assert 12.0 < ratio < 20.0


def random_state(rng: np.random.Generator) -> np.ndarray:
    """A state of the flight envelope: pose, body velocities and applied actuators."""
    return np.concatenate([rng.normal(0, [50, 50, 20, 0.3, 0.3, 3]),
                           rng.normal(0, [3, 1, 1, 0.2, 0.2, 0.3]), rng.normal(0, 1, 6)])


def test_rk4_and_plant_rhs_into_buffers_are_the_textbook_step_bit_for_bit(params: np.void) -> None:
    """rk4_step writes its stages into buffers it reuses (no allocation per term); its result
    is the classical formula over the allocating plant_rhs, to the last bit, wind included; and
    plant_rhs into buffers is the allocating one whatever its scratch held."""
    rng = np.random.default_rng(4)
    scratch, rate = rng.normal(0, 1e6, (7, 6)), np.empty(model.STATE_SIZE)
    windy = params.copy()
    windy['wind_ned'] = [2.0, -1.0, 0.3]
    for record in (params, windy):
        packed_params = model.packed(record)
        for _ in range(50):
            x, command, h = random_state(rng), rng.normal(0, 1, 6), 0.002
            k1 = model.plant_rhs(0.0, x, command, record)
            k2 = model.plant_rhs(h / 2, x + 0.5 * h * k1, command, record)
            k3 = model.plant_rhs(h / 2, x + 0.5 * h * k2, command, record)
            k4 = model.plant_rhs(h, x + h * k3, command, record)
            textbook = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            np.testing.assert_array_equal(model.rk4_step(0.0, x, command, h, packed_params),
                                          textbook)
            model.plant_rhs(0.0, x, command, record, rate, scratch)
            np.testing.assert_array_equal(rate, k1)
