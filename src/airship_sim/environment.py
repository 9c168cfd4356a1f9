"""What the scenario's disturbances do to the true plant at each step.

`Environment.sample(t)` is called once per plant step, with t increasing (the turbulence filters
are stepped by it). It returns the true plant's parameter record at t (scaled aerodynamics,
shifted CG, wind) and the odometry noise in force; everything is held over the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from airship_model import model
from airship_model.model import Params
from airship_model.scenario import (
    AerodynamicScaling,
    CgShift,
    MeasurementNoise,
    NavigationNoise,
    Scenario,
    Turbulence,
    Wind,
)
from airship_model.vehicle import Vehicle


def raised_cosine_window(t: float, start_s: float, end_s: float, ramp_s: float) -> float:
    """Strength in [0, 1] of a window: 0 outside [start, end], raised-cosine ramps of `ramp_s`
    at both ends inside it, 1 in between."""
    if t <= start_s or t >= end_s:
        return 0.0
    if ramp_s <= 0.0:
        return 1.0
    edge = min(t - start_s, end_s - t)
    if edge >= ramp_s:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * edge / ramp_s))


def one_minus_cosine_gust(t: float, start_s: float, duration_s: float, amplitude: float) -> float:
    """1-cosine gust: A/2 (1 - cos(2 pi (t - start) / duration)) inside its duration, else 0."""
    if not start_s < t < start_s + duration_s:
        return 0.0
    return 0.5 * amplitude * (1.0 - math.cos(2.0 * math.pi * (t - start_s) / duration_s))


def navigation_noise_std(noise: NavigationNoise) -> np.ndarray:
    """Per-axis standard deviation of [eta, nu] (m, rad, m/s, rad/s) for a noise section."""
    attitude = math.radians(noise.attitude_deg)
    rate = math.radians(noise.angular_rate_deg_s)
    return np.array([noise.position_m] * 3 + [attitude] * 3
                    + [noise.velocity_m_s] * 3 + [rate] * 3)


class DrydenTurbulence:
    """Dryden turbulence on the three NED axes, driven by seeded white noise at step h.

    Longitudinal (north) form H_u = sigma sqrt(2 L / (pi V)) / (1 + (L/V) s); lateral and
    vertical (east, down) H = sigma sqrt(L / (pi V)) (1 + sqrt(3) (L/V) s) / (1 + (L/V) s)^2,
    with V the reference airspeed. Discretised by zero-order hold; output in m/s.
    """

    def __init__(self, config: Turbulence, step_s: float, rng: np.random.Generator) -> None:
        sigma, length, speed = config.intensity_m_s, config.length_scale_m, config.airspeed_m_s
        tau = length / speed
        longitudinal = ([sigma * math.sqrt(2 * length / (math.pi * speed))], [tau, 1.0])
        gain = sigma * math.sqrt(length / (math.pi * speed))
        lateral = ([gain * math.sqrt(3) * tau, gain], [tau * tau, 2 * tau, 1.0])
        self._filters = [self._discrete(tf, step_s) for tf in (longitudinal, lateral, lateral)]
        self._states = [np.zeros(f[0].shape[0]) for f in self._filters]
        # The forms above are one-sided spectra in rad/s: white noise of two-sided PSD pi, sampled.
        self._white_std = math.sqrt(math.pi / step_s)
        self._rng = rng

    @staticmethod
    def _discrete(tf: tuple[list[float], list[float]], step_s: float) -> tuple[np.ndarray, ...]:
        from scipy.signal import cont2discrete, tf2ss  # 2 s to import; only turbulence needs it

        a, b, c, d = tf2ss(*tf)
        ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), step_s, method='zoh')
        return ad, bd[:, 0], cd[0], dd[0]

    def step(self) -> np.ndarray:
        """Advance one step; the turbulence velocity in NED, m/s."""
        out = np.empty(3)
        white = self._rng.standard_normal(3) * self._white_std
        for axis, ((ad, bd, cd, dd), state) in enumerate(zip(self._filters, self._states)):
            out[axis] = cd @ state + dd[0] * white[axis]
            self._states[axis] = ad @ state + bd * white[axis]
        return out


@dataclass(frozen=True)
class EnvironmentSample:
    """The true plant at one step: its parameters (wind inside; packed, `model.packed`) and the
    odometry noise std."""

    packed_params: np.ndarray
    noise_std: np.ndarray

    @property
    def params(self) -> Params:
        """The parameter record (a view into `packed_params`)."""
        return self.packed_params[0]


class Environment:
    """The disturbance schedule of a scenario applied to a vehicle (true plant only)."""

    def __init__(self, scenario: Scenario, vehicle: Vehicle) -> None:
        self._vehicle = vehicle
        self._events = scenario.disturbances
        seeds = np.random.SeedSequence(scenario.seed).spawn(1 + len(self._events))
        self.noise_rng = np.random.default_rng(seeds[0])
        self._turbulence = {
            event.name: DrydenTurbulence(event.turbulence, scenario.step_s,
                                         np.random.default_rng(seed))
            for event, seed in zip(self._events, seeds[1:])
            if isinstance(event, Wind) and event.turbulence is not None
        }
        self._baseline_noise = navigation_noise_std(scenario.navigation_noise)
        self._params = model.plant_params(vehicle)
        self._quiet = EnvironmentSample(model.packed(self._params), self._baseline_noise)
        # The events by what they change (indices into the schedule).
        self._params_events = tuple(i for i, e in enumerate(self._events)
                                    if isinstance(e, (AerodynamicScaling, CgShift)))
        self._noise_events = tuple(i for i, e in enumerate(self._events)
                                   if isinstance(e, MeasurementNoise))
        self._wind_events = tuple(i for i, e in enumerate(self._events) if isinstance(e, Wind))
        # What the last disturbed sample was made of: the strengths of the events that change
        # the parameters, of those that add noise, and the wind; each rebuilt only on a change.
        self._params_strengths: tuple[float, ...] | None = None
        self._noise_strengths: tuple[float, ...] | None = None
        self._noise_std = self._baseline_noise
        self._last: tuple[tuple[object, ...], EnvironmentSample] | None = None

    @property
    def turbulent(self) -> bool:
        """Whether a wind event has turbulence, whose filters `sample` steps: then it must be
        called at every step; else at any times in increasing order."""
        return bool(self._turbulence)

    def sample(self, t: float) -> EnvironmentSample:
        """The true plant at sim time t (s); call once per step with t increasing. The returned
        sample is shared between steps that are alike (quiet, or in the steady part of a
        window): read it, do not modify it."""
        if not self._turbulence and not any(e.start_s < t < e.end_s for e in self._events):
            return self._quiet
        strengths = [raised_cosine_window(t, e.start_s, e.end_s, e.ramp_s) for e in self._events]
        wind_ned = np.zeros(3)
        for i in self._wind_events:
            wind_ned += self._wind(self._events[i], t, strengths[i])
        params_strengths = tuple(strengths[i] for i in self._params_events)
        noise_strengths = tuple(strengths[i] for i in self._noise_events)
        key = (params_strengths, noise_strengths, *wind_ned)
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        if params_strengths != self._params_strengths:
            self._params = self._disturbed_params(params_strengths)
            self._params_strengths = params_strengths
        if noise_strengths != self._noise_strengths:
            self._noise_std = self._disturbed_noise_std(noise_strengths)
            self._noise_strengths = noise_strengths
        packed_params = model.packed(self._params)
        packed_params[0]['wind_ned'] = wind_ned
        sample = EnvironmentSample(packed_params, self._noise_std)
        self._last = (key, sample)
        return sample

    def _disturbed_params(self, strengths: tuple[float, ...]) -> Params:
        """The parameter record (no wind) with the aerodynamic-scaling and CG-shift events
        (`_params_events`) at the given strengths."""
        aero_scale: dict[str, float] = {}
        r_G = np.array(self._vehicle.r_G, dtype=float)
        for index, strength in zip(self._params_events, strengths):
            event = self._events[index]
            if strength == 0.0:
                continue
            if isinstance(event, AerodynamicScaling):
                for name, factor in event.scale.items():
                    aero_scale[name] = aero_scale.get(name, 1.0) * (1.0 + strength * (factor - 1.0))
            else:
                r_G += strength * np.asarray(event.delta_r_G_m)
        return model.plant_params(self._vehicle, r_G=r_G, aero_scale=aero_scale)

    def _disturbed_noise_std(self, strengths: tuple[float, ...]) -> np.ndarray:
        """Per-axis odometry noise std with the measurement-noise events (`_noise_events`) at the
        given strengths."""
        noise_var = self._baseline_noise**2
        for index, strength in zip(self._noise_events, strengths):
            if strength != 0.0:
                added = navigation_noise_std(self._events[index].noise)
                noise_var = noise_var + (strength * added)**2
        return np.sqrt(noise_var)

    def _wind(self, event: Wind, t: float, strength: float) -> np.ndarray:
        """Wind velocity (NED, m/s) of one wind event at t: steady part ramped, gusts along it."""
        blowing_to = math.radians(event.from_deg) + math.pi
        direction = np.array([math.cos(blowing_to), math.sin(blowing_to), 0.0])
        speed = strength * event.speed_m_s + sum(
            one_minus_cosine_gust(t, g.start_s, g.duration_s, g.amplitude_m_s) for g in event.gusts)
        wind = speed * direction
        turbulence = self._turbulence.get(event.name)
        if turbulence is not None:
            wind = wind + strength * turbulence.step()
        return wind
