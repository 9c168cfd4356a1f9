"""Reference trajectories: the paper's rounded square, a circle, a figure-eight and waypoints.

Every path is a chain of straight segments and smooth turns flown at constant speed V. A turn of
heading change dpsi and minimum radius R has the curvature kappa(sigma) = (1/R) (1 - cos(2 pi
sigma / Lc)) / 2 over its length Lc = 2 |dpsi| R: zero at both ends, so heading, yaw rate and the
reference acceleration V^2 kappa are continuous (the reference is C2). Positions are earth NED
(m), headings rad clockwise from north; altitude is up (z_ned = -altitude).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from airship_model.scenario import Circle, FigureEight, RoundedSquare, Trajectory, Waypoints

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(24)


@dataclass(frozen=True)
class Reference:
    """The desired motion at time t (s): eta_d and its first two time derivatives, NED / ZYX Euler
    (desired roll and pitch are zero; yaw is the path tangent)."""

    t: float
    eta: np.ndarray
    eta_dot: np.ndarray
    eta_ddot: np.ndarray


#: The kinds of segment the jitted reference knows: a straight, a smooth turn (the curvature
#: of the module docstring), an arc of constant curvature (a circle).
STRAIGHT, SMOOTH_TURN, CONSTANT_TURN = 0, 1, 2


@njit(cache=True)
def segment_heading(kind: int, length_m: float, turn: float, sigma: float) -> float:
    """Heading change (rad) since the start of a segment of this kind, length (m) and turn
    (rad) at arc length sigma (m)."""
    if kind == SMOOTH_TURN:
        omega = 2.0 * math.pi / length_m
        return 0.5 * (2.0 * turn / length_m) * (sigma - math.sin(omega * sigma) / omega)
    if kind == CONSTANT_TURN:
        return turn / length_m * sigma
    return 0.0


@njit(cache=True)
def segment_curvature(kind: int, length_m: float, turn: float, sigma: float
                      ) -> tuple[float, float]:
    """Curvature (1/m) and its derivative along the path (1/m^2) at sigma (m)."""
    if kind == SMOOTH_TURN:
        omega = 2.0 * math.pi / length_m
        peak = 2.0 * turn / length_m                   # 1/R at the apex, signed like the turn
        return (0.5 * peak * (1.0 - math.cos(omega * sigma)),
                0.5 * peak * omega * math.sin(omega * sigma))
    if kind == CONSTANT_TURN:
        return turn / length_m, 0.0
    return 0.0, 0.0


@njit(cache=True)
def segment_displacement(kind: int, length_m: float, turn: float, sigma: float
                         ) -> tuple[float, float]:
    """(forward, right) displacement (m) after arc length sigma (m), in the segment's entry
    frame: the heading's cosine and sine integrated by 24-point Gauss-Legendre."""
    if kind == STRAIGHT:
        return sigma, 0.0
    forward = right = 0.0
    for node, weight in zip(_GAUSS_NODES, _GAUSS_WEIGHTS):
        heading = segment_heading(kind, length_m, turn, 0.5 * sigma * (node + 1.0))
        forward += weight * math.cos(heading)
        right += weight * math.sin(heading)
    return 0.5 * sigma * forward, 0.5 * sigma * right


@njit(cache=True)
def altitude_at(knots_s: np.ndarray, altitudes_m: np.ndarray, s: float
                ) -> tuple[float, float, float]:
    """Altitude (m), its slope dh/ds and dh^2/ds^2 (1/m) at arc length s (m) of a profile
    through `altitudes_m` at `knots_s` (`AltitudeProfile`)."""
    if knots_s.size == 1 or s <= knots_s[0]:
        return altitudes_m[0], 0.0, 0.0
    if s >= knots_s[-1]:
        return altitudes_m[-1], 0.0, 0.0
    i = np.searchsorted(knots_s, s, side='right') - 1
    span = knots_s[i + 1] - knots_s[i]
    rise = altitudes_m[i + 1] - altitudes_m[i]
    x = (s - knots_s[i]) / span
    step = x**3 * (10 - 15 * x + 6 * x * x)
    slope = 30 * x * x * (1 - x) ** 2
    curve = 60 * x * (1 - x) * (1 - 2 * x)
    return altitudes_m[i] + rise * step, rise * slope / span, rise * curve / span**2


@njit(cache=True)
def reference_rows(distance_m: float, speed_m_s: float, speed_rate_m_s2: float, closed: bool,
                   starts_s: np.ndarray, kinds: np.ndarray, lengths_m: np.ndarray,
                   turns: np.ndarray, positions_ned_m: np.ndarray, headings: np.ndarray,
                   knots_s: np.ndarray, altitudes_m: np.ndarray) -> np.ndarray:
    """`Path2D.at` in one call, on the path's arrays (`Path2D.__init__`): the rows eta_d,
    eta_dot_d and eta_ddot_d (NED, ZYX Euler) of a (3, 6) array."""
    length_m = starts_s[-1]
    s = distance_m % length_m if closed else min(distance_m, length_m)
    index = min(np.searchsorted(starts_s, s, side='right') - 1, kinds.size - 1)
    kind, segment_m, turn = kinds[index], lengths_m[index], turns[index]
    sigma = s - starts_s[index]
    psi0 = headings[index]
    c0, s0 = math.cos(psi0), math.sin(psi0)
    forward, right = segment_displacement(kind, segment_m, turn, sigma)
    north = positions_ned_m[index, 0] + forward * c0 - right * s0
    east = positions_ned_m[index, 1] + forward * s0 + right * c0
    psi = psi0 + segment_heading(kind, segment_m, turn, sigma)
    kappa, dkappa = segment_curvature(kind, segment_m, turn, sigma)
    moving = distance_m < length_m or closed
    speed, rate = (speed_m_s, speed_rate_m_s2) if moving else (0.0, 0.0)
    c, s_ = math.cos(psi), math.sin(psi)
    height, climb, climb_rate = altitude_at(knots_s, altitudes_m, s)
    v2 = speed * speed
    rows = np.zeros((3, 6))
    rows[0, 0], rows[0, 1], rows[0, 2], rows[0, 5] = north, east, -height, psi
    rows[1, 0], rows[1, 1], rows[1, 2], rows[1, 5] = (speed * c, speed * s_, -climb * speed,
                                                      speed * kappa)
    rows[2, 0], rows[2, 1] = rate * c - v2 * kappa * s_, rate * s_ + v2 * kappa * c
    rows[2, 2], rows[2, 5] = -climb_rate * v2 - climb * rate, v2 * dkappa + rate * kappa
    return rows


@dataclass(frozen=True)
class Segment:
    """A straight (`turn` 0) or a smooth turn of heading change `turn` rad (> 0 to the right)."""

    length_m: float
    turn: float = 0.0

    @property
    def kind(self) -> int:
        """STRAIGHT or SMOOTH_TURN."""
        return SMOOTH_TURN if self.turn else STRAIGHT

    def heading(self, sigma: float) -> float:
        """Heading change since the segment start at arc length sigma (m), rad."""
        return segment_heading(self.kind, self.length_m, self.turn, sigma)

    def displacement(self, sigma: float) -> tuple[float, float]:
        """(forward, right) displacement after arc length sigma, in the segment's entry frame, m."""
        return segment_displacement(self.kind, self.length_m, self.turn, sigma)


def smooth_turn(turn: float, min_radius_m: float) -> Segment:
    """A smooth turn of `turn` rad (> 0 right) whose apex radius is `min_radius_m`."""
    return Segment(2.0 * abs(turn) * min_radius_m, turn)


class Path2D:
    """A horizontal path made of segments, from `start_ned` (m) along `start_heading` (rad),
    flown at `speed_m_s` and repeated when `closed`, at altitude `altitude(s)` (m, up)."""

    def __init__(self, segments: list[Segment], start_ned: np.ndarray, start_heading: float,
                 speed_m_s: float, *, closed: bool, altitude: AltitudeProfile) -> None:
        self.segments = [s for s in segments if s.length_m > 0.0]
        self.speed_m_s = speed_m_s
        self.closed = closed
        self.altitude = altitude
        self.starts_s = np.concatenate([[0.0], np.cumsum([s.length_m for s in self.segments])])
        self.length_m = float(self.starts_s[-1])
        positions = [np.asarray(start_ned, dtype=float)]
        headings = [start_heading]
        for segment in self.segments:
            forward, right = segment.displacement(segment.length_m)
            psi = headings[-1]
            positions.append(positions[-1] + forward * np.array([math.cos(psi), math.sin(psi)])
                             + right * np.array([-math.sin(psi), math.cos(psi)]))
            headings.append(psi + float(segment.heading(segment.length_m)))
        self._positions = [(float(p[0]), float(p[1])) for p in positions]
        #: What `reference_rows` takes: per segment its kind, length, turn, and the position
        #: (NED, m) and heading (rad) where it starts.
        self._arrays = (np.array([seg.kind for seg in self.segments], dtype=np.int64),
                        np.array([seg.length_m for seg in self.segments]),
                        np.array([seg.turn for seg in self.segments]),
                        np.array(self._positions), np.array(headings))

    def closure_error_m(self) -> float:
        """Distance between the end and the start of a closed path, m (0 for a proper loop)."""
        return math.dist(self._positions[-1], self._positions[0])

    def arc_length_of_turn_apexes(self) -> list[float]:
        """Arc length (m) of the apex of every turn in the first lap."""
        return [float(self.starts_s[i] + s.length_m / 2)
                for i, s in enumerate(self.segments) if s.turn]

    def reference(self, t: float) -> Reference:
        """Pose, velocity and acceleration of the reference at time t (s), at the path's speed."""
        eta, eta_dot, eta_ddot = self.reference_rows(t)
        return Reference(t, eta, eta_dot, eta_ddot)

    def reference_rows(self, t: float) -> np.ndarray:
        """`reference` as the node's 500 Hz step takes it: the rows eta_d, eta_dot_d, eta_ddot_d
        of one array."""
        return self.rows(self.speed_m_s * t, self.speed_m_s, 0.0)

    def at(self, distance_m: float, speed_m_s: float, speed_rate_m_s2: float, t: float
           ) -> Reference:
        """The reference `distance_m` along the path (laps counted) flown at this speed (m/s) and
        tangential acceleration (m/s^2), stamped t (s); at rest past the end of an open path."""
        eta, eta_dot, eta_ddot = self.rows(distance_m, speed_m_s, speed_rate_m_s2)
        return Reference(t, eta, eta_dot, eta_ddot)

    def rows(self, distance_m: float, speed_m_s: float, speed_rate_m_s2: float) -> np.ndarray:
        """`at`'s eta_d, eta_dot_d and eta_ddot_d as the rows of a (3, 6) array, in one jitted
        call."""
        return reference_rows(distance_m, speed_m_s, speed_rate_m_s2, self.closed, self.starts_s,
                              *self._arrays, self.altitude.knots_s, self.altitude.altitudes_m)


class AltitudeProfile:
    """Altitude (m, up) along the arc length: constant, or quintic smoothsteps between the
    altitudes at given arc lengths (zero slope and curvature at both ends: C2)."""

    def __init__(self, knots_s: list[float], altitudes_m: list[float]) -> None:
        self.knots_s = np.asarray(knots_s, dtype=float)
        self.altitudes_m = np.asarray(altitudes_m, dtype=float)

    @classmethod
    def constant(cls, altitude_m: float) -> AltitudeProfile:
        return cls([0.0], [altitude_m])

    def __call__(self, s: float) -> tuple[float, float, float]:
        """Altitude (m), its slope dh/ds and dh^2/ds^2 (1/m) at arc length s (m)."""
        return altitude_at(self.knots_s, self.altitudes_m, s)


def corner_setback_m(turn: float, min_radius_m: float) -> float:
    """Distance from a corner's vertex to where its smooth turn begins (and ends), m."""
    forward, right = smooth_turn(turn, min_radius_m).displacement(2.0 * abs(turn) * min_radius_m)
    return float(forward - abs(right) / math.tan(abs(turn)))


@dataclass(frozen=True)
class TrajectoryGenerator:
    """A path and its named observation points (times in s of the first lap)."""

    path: Path2D
    observation_points: dict[str, float]

    def reference(self, t: float) -> Reference:
        """The reference at time t (s)."""
        return self.path.reference(t)


def _polygon(vertices: np.ndarray, min_radius_m: float, speed_m_s: float,
             altitudes: list[float]) -> Path2D:
    """A closed path through `vertices` (N x 2, NED m) with smooth corners, starting where the
    turn at vertex 0 ends, on the leg towards vertex 1."""
    count = len(vertices)
    legs = [vertices[(i + 1) % count] - vertices[i] for i in range(count)]
    headings = [math.atan2(leg[1], leg[0]) for leg in legs]
    turns = [float((headings[i] - headings[i - 1] + math.pi) % (2 * math.pi) - math.pi)
             for i in range(count)]                      # turn at vertex i, onto leg i
    setbacks = [corner_setback_m(turn, min_radius_m) if abs(turn) > 1e-9 else 0.0 for turn in turns]
    segments: list[Segment] = []
    knots, heights, s = [], [], 0.0
    for i in range(count):
        straight = float(np.linalg.norm(legs[i])) - setbacks[i] - setbacks[(i + 1) % count]
        if straight < 0:
            raise ValueError(f'the corners at vertices {i} and {(i + 1) % count} overlap: the leg '
                             f'is {np.linalg.norm(legs[i]):.1f} m, the turns need '
                             f'{setbacks[i] + setbacks[(i + 1) % count]:.1f} m; lower the radius')
        knots.append(s)
        heights.append(altitudes[i])
        segments.append(Segment(straight))
        s += straight
        turn = turns[(i + 1) % count]
        if abs(turn) > 1e-9:
            segments.append(smooth_turn(turn, min_radius_m))
            s += segments[-1].length_m
    knots.append(s)
    heights.append(altitudes[0])
    start = vertices[0] + setbacks[0] * legs[0] / np.linalg.norm(legs[0])
    profile = (AltitudeProfile.constant(altitudes[0]) if len(set(altitudes)) == 1
               else AltitudeProfile(knots, heights))
    return Path2D(segments, start, headings[0], speed_m_s, closed=True, altitude=profile)


def _observation_points(path: Path2D) -> dict[str, float]:
    """`start` and the apexes of the first three turns (`turn_1` ..), as times in s."""
    points = {'start': 0.0}
    for number, s in enumerate(path.arc_length_of_turn_apexes()[:3], start=1):
        points[f'turn_{number}'] = s / path.speed_m_s
    return points


def rounded_square(config: RoundedSquare) -> TrajectoryGenerator:
    """The paper's square: the path starts at `start_corner_ned_m`, where the first leg begins
    (the start corner's turn has just ended), heading `first_leg_heading_deg`."""
    psi = math.radians(config.first_leg_heading_deg)
    sign = 1.0 if config.turn == 'right' else -1.0
    setback = corner_setback_m(sign * math.pi / 2, config.corner_radius_m)
    forward = np.array([math.cos(psi), math.sin(psi)])
    side = sign * np.array([-math.sin(psi), math.cos(psi)])
    corner = np.asarray(config.start_corner_ned_m, dtype=float) - setback * forward
    vertices = np.array([corner, corner + config.side_m * forward,
                         corner + config.side_m * (forward + side), corner + config.side_m * side])
    path = _polygon(vertices, config.corner_radius_m, config.speed_m_s, [config.altitude_m] * 4)
    return TrajectoryGenerator(path, _observation_points(path))


def circle(config: Circle) -> TrajectoryGenerator:
    """A circle started north of its centre (heading east for a right turn, west for a left)."""
    sign = 1.0 if config.turn == 'right' else -1.0
    circumference = 2 * math.pi * config.radius_m
    # A constant-curvature segment: a "turn" whose curvature is flat at 1/R.
    path = Path2D([_ConstantTurn(circumference, sign * 2 * math.pi)],
                  np.asarray(config.center_ned_m) + np.array([config.radius_m, 0.0]),
                  sign * math.pi / 2, config.speed_m_s, closed=True,
                  altitude=AltitudeProfile.constant(config.altitude_m))
    quarter = circumference / 4 / config.speed_m_s
    return TrajectoryGenerator(path, {'start': 0.0, 'turn_1': quarter, 'turn_2': 2 * quarter,
                                      'turn_3': 3 * quarter})


class _ConstantTurn(Segment):
    """An arc of constant curvature `turn / length_m` (a circle)."""

    @property
    def kind(self) -> int:
        return CONSTANT_TURN


def figure_eight(config: FigureEight) -> TrajectoryGenerator:
    """Two straight legs crossing at the centre at right angles, joined by a right and a left
    smooth 270-degree turn of minimum radius `radius_m`; starts at the centre."""
    turn = smooth_turn(1.5 * math.pi, config.radius_m)
    forward, _ = turn.displacement(turn.length_m)
    half_leg = -float(forward)                           # the turn ends on the crossing leg
    segments = [Segment(half_leg), turn, Segment(2 * half_leg),
                smooth_turn(-1.5 * math.pi, config.radius_m), Segment(half_leg)]
    psi = math.radians(config.heading_deg) + math.pi / 4
    path = Path2D(segments, np.asarray(config.center_ned_m, dtype=float), psi, config.speed_m_s,
                  closed=True, altitude=AltitudeProfile.constant(config.altitude_m))
    return TrajectoryGenerator(path, _observation_points(path))


def read_waypoints(path: Path) -> np.ndarray:
    """Rows of `north_m,east_m,altitude_m` (a header line is allowed), shape (N, 3)."""
    rows = []
    with path.open(newline='', encoding='utf-8') as handle:
        for line_number, row in enumerate(csv.reader(handle), start=1):
            if not row or row[0].strip().startswith('#'):
                continue
            try:
                rows.append([float(value) for value in row[:3]])
            except ValueError:
                if line_number == 1:
                    continue                                 # header
                raise ValueError(f'{path}:{line_number}: expected three numbers '
                                 f'north_m,east_m,altitude_m, got {row}') from None
    if len(rows) < 3:
        raise ValueError(f'{path}: at least 3 waypoints are needed for a loop, got {len(rows)}')
    return np.array(rows)


def waypoints(config: Waypoints) -> TrajectoryGenerator:
    """A closed loop through the file's waypoints (back to the first), corners rounded."""
    points = read_waypoints(Path(config.file))
    path = _polygon(points[:, :2], config.corner_radius_m, config.speed_m_s, list(points[:, 2]))
    return TrajectoryGenerator(path, _observation_points(path))


def make_trajectory(config: Trajectory) -> TrajectoryGenerator:
    """The generator for a scenario's trajectory section."""
    builders = {RoundedSquare: rounded_square, Circle: circle, FigureEight: figure_eight,
                Waypoints: waypoints}
    return builders[type(config)](config)
