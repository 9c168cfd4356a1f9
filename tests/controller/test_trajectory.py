"""Reference trajectories: derivatives, geometry and continuity."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from airship_controller.trajectory import TrajectoryGenerator, make_trajectory
from airship_model.scenario import Circle, FigureEight, RoundedSquare, Waypoints

SQUARE = RoundedSquare(kind='rounded_square', side_m=180.0, corner_radius_m=25.0, altitude_m=50.0,
                       speed_m_s=5.0)


def generators(tmp_path: Path) -> dict[str, TrajectoryGenerator]:
    csv = tmp_path / 'loop.csv'
    csv.write_text('north_m,east_m,altitude_m\n0,0,40\n200,0,50\n200,150,60\n50,250,50\n')
    return {
        'square': make_trajectory(SQUARE),
        'left square': make_trajectory(RoundedSquare(
            kind='rounded_square', side_m=120.0, corner_radius_m=15.0, altitude_m=30.0,
            speed_m_s=3.0, start_corner_ned_m=(10.0, -20.0), first_leg_heading_deg=60.0,
            turn='left')),
        'circle': make_trajectory(Circle(kind='circle', center_ned_m=(0.0, 0.0), radius_m=40.0,
                                         altitude_m=20.0, speed_m_s=4.0)),
        'figure eight': make_trajectory(FigureEight(kind='figure_eight', center_ned_m=(5.0, 5.0),
                                                    radius_m=30.0, altitude_m=25.0, speed_m_s=5.0)),
        'waypoints': make_trajectory(Waypoints(kind='waypoints', file=str(csv),
                                               corner_radius_m=20.0, speed_m_s=5.0)),
    }


@pytest.fixture
def all_generators(tmp_path: Path) -> dict[str, TrajectoryGenerator]:
    return generators(tmp_path)


def test_derivatives_match_finite_differences(all_generators: dict[str, TrajectoryGenerator]
                                              ) -> None:
    h = 1e-4
    for name, generator in all_generators.items():
        period = generator.path.length_m / generator.path.speed_m_s
        for t in np.linspace(0.3, period - 0.3, 157):
            before, now, after = (generator.reference(t + dt) for dt in (-h, 0.0, h))
            eta_step = after.eta - before.eta
            eta_step[5] = (eta_step[5] + math.pi) % (2 * math.pi) - math.pi
            np.testing.assert_allclose(eta_step / (2 * h), now.eta_dot, atol=2e-5, err_msg=name)
            np.testing.assert_allclose((after.eta_dot - before.eta_dot) / (2 * h), now.eta_ddot,
                                       atol=2e-5, err_msg=name)


def test_reference_acceleration_has_no_jumps(all_generators: dict[str, TrajectoryGenerator]
                                             ) -> None:
    for name, generator in all_generators.items():
        period = generator.path.length_m / generator.path.speed_m_s
        times = np.arange(0.0, period + 2.0, 0.002)            # every join, the lap's end too
        acceleration = np.array([generator.reference(t).eta_ddot for t in times])
        largest_step = np.max(np.abs(np.diff(acceleration, axis=0)))
        assert largest_step < 5e-3, name  # continuous: steps of 2 ms change it by < 5 mm/s^2


def test_square_geometry_speed_and_observation_points() -> None:
    generator = make_trajectory(SQUARE)
    path = generator.path
    assert path.closure_error_m() < 1e-9
    period = path.length_m / SQUARE.speed_m_s
    positions = np.array([generator.reference(t).eta for t in np.linspace(0, period, 20_000)])
    # The legs lie on the square's sides: 180 m apart both ways, the first leg from the start.
    assert np.ptp(positions[:, 0]) == pytest.approx(180.0, abs=1e-6)
    assert np.ptp(positions[:, 1]) == pytest.approx(180.0, abs=1e-6)
    assert np.min(positions[:, 1]) == pytest.approx(0.0, abs=1e-9)  # start corner: the west leg
    np.testing.assert_allclose(positions[:, 2], -50.0)
    speeds = [np.linalg.norm(generator.reference(t).eta_dot[:2])
              for t in np.linspace(0, period, 500)]
    np.testing.assert_allclose(speeds, 5.0, rtol=1e-9)
    curvatures = [generator.reference(t).eta_dot[5] / 5.0 for t in np.linspace(0, period, 20_000)]
    assert 1 / max(np.abs(curvatures)) == pytest.approx(25.0, rel=1e-3)   # apex radius as set
    assert list(generator.observation_points) == ['start', 'turn_1', 'turn_2', 'turn_3']
    turn_1 = generator.reference(generator.observation_points['turn_1'])
    assert math.degrees(turn_1.eta[5]) == pytest.approx(45.0, abs=1e-6)   # apex: half the turn
    assert 130.0 < period < 160.0


def test_circle_has_the_set_radius_and_centre() -> None:
    generator = make_trajectory(Circle(kind='circle', center_ned_m=(10.0, -5.0), radius_m=40.0,
                                       altitude_m=20.0, speed_m_s=4.0, turn='left'))
    for t in np.linspace(0, 100, 37):
        eta = generator.reference(t).eta
        assert math.hypot(eta[0] - 10.0, eta[1] + 5.0) == pytest.approx(40.0, abs=1e-9)


def test_bad_waypoint_files_are_named(tmp_path: Path) -> None:
    short = tmp_path / 'short.csv'
    short.write_text('0,0,10\n10,0,10\n')
    with pytest.raises(ValueError, match='at least 3 waypoints'):
        make_trajectory(Waypoints(kind='waypoints', file=str(short), corner_radius_m=5.0,
                                  speed_m_s=3.0))
    tight = tmp_path / 'tight.csv'
    tight.write_text('0,0,10\n20,0,10\n20,20,10\n')
    with pytest.raises(ValueError, match='overlap'):
        make_trajectory(Waypoints(kind='waypoints', file=str(tight), corner_radius_m=30.0,
                                  speed_m_s=3.0))
