"""The 6-DOF airship model of `shared/design/model.md`, one function per equation.

Frames: earth NED, body FRD with its origin at the centre of volume (CV). States:
eta = [x, y, z, phi, theta, psi] (m, rad; ZYX Euler angles), nu = [u, v, w, p, q, r] (m/s, rad/s,
body frame). Actuators u = [T, mu, deL, deR, dr, Tt] (N, rad, rad, rad, rad, N).

The equations are compiled with numba (`cache=True`) so that one implementation serves the plant's
RK4 (one point per call), the UKF (37 sigma points per step) and the controller's nominal model.
Parameters travel as one numpy structured scalar (`PARAMS_DTYPE`, built by `plant_params`):
fields are the vehicle's symbols plus the mass matrix, its inverse and the wind, so that jitted
code reads `params.CX1` as the spec does (Python code reads `params['CX1']`). A plant with other
parameters (a disturbed one, the nominal one) is another record. Pass `np.void` records, not
`np.record`: numba dispatches the latter about 15x slower. The jitted functions that Python calls
at every step (`rk4_step`, `true_lumped_uncertainty`, `actuator_lag_exact`, the observer's
prediction, the control step) take the record packed in a one-element array (`packed`): numba
fingerprints a bare record's 52 fields at every call, 4-5 us, and an array's dtype once.
The terms of the state derivative take an optional `out` (and R(eta), and a scratch) so that the
observer's 37 transitions a step and the plant's four RK4 stages write into buffers made once a
call: a small array costs numba about 70 ns to allocate, and a transition made some fifteen.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit

from airship_model.vehicle import Vehicle

#: Plant state x = [eta (6), nu (6), applied actuators (6)].
STATE_SIZE = 18

_SCALARS = (
    'rho', 'g', 'm', 'W', 'B', 'Jx', 'Jy', 'Jz', 'Jxz',
    'a11', 'a22', 'a33', 'a44', 'a55', 'a66',
    'CX1', 'CX2', 'CY1', 'CY2', 'CY3', 'CY4', 'CZ1', 'CZ2', 'CZ3', 'CZ4',
    'CL2', 'CL3', 'CM1', 'CM2', 'CM3', 'CM4', 'CN1', 'CN2', 'CN3', 'CN4',
    'Zq_lin', 'Mq_lin', 'Lp_lin', 'Kqq', 'Kpp', 'xp', 'yp', 'zp', 'xt', 'zt',
)
#: Aerodynamic coefficients that a disturbance may scale.
AERO_COEFFICIENTS = tuple(name for name in _SCALARS if name.startswith('C'))

#: A vehicle's parameters: one `np.void` of PARAMS_DTYPE. Typed Any, since the jitted functions
#: read its fields as attributes (numba's record access), which a type checker cannot see.
Params = Any
PARAMS_DTYPE = np.dtype(
    [(name, np.float64) for name in _SCALARS]
    + [
        ('r_G', np.float64, (3,)),       # CG from the CV, body FRD, m
        ('M', np.float64, (6, 6)),       # mass matrix with added mass
        ('M_inv', np.float64, (6, 6)),
        ('u_min', np.float64, (6,)),
        ('u_max', np.float64, (6,)),
        ('u_tau', np.float64, (6,)),     # actuator lag time constants, s
        ('wind_ned', np.float64, (3,)),  # wind velocity in NED, m/s (zero in the nominal model)
    ],
    align=True,
)


def skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrix S(a), S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def mass_matrix(vehicle: Vehicle, r_G: np.ndarray | None = None) -> np.ndarray:
    """M = [[m I, -m S(r_G)], [m S(r_G), J_cv]] + diag(a11..a66) + fin coupling, body FRD.

    J_cv = [[Jx, 0, -Jxz], [0, Jy, 0], [-Jxz, 0, Jz]] about the CV (kg m^2); the fin added-mass
    coupling is M[1,5] = M[5,1] -= a_fin l_fin_am and M[2,4] = M[4,2] += a_fin l_fin_am.
    `r_G` overrides the vehicle's CG (a CG shift keeps J_cv: the moved mass is small).
    """
    v = vehicle
    rg = np.asarray(v.r_G if r_G is None else r_G, dtype=float)
    mass = np.zeros((6, 6))
    mass[:3, :3] = v.m * np.eye(3)
    mass[:3, 3:] = -v.m * skew(rg)
    mass[3:, :3] = v.m * skew(rg)
    mass[3:, 3:] = [[v.Jx, 0.0, -v.Jxz], [0.0, v.Jy, 0.0], [-v.Jxz, 0.0, v.Jz]]
    mass += np.diag([v.a11, v.a22, v.a33, v.a44, v.a55, v.a66])
    coupling = v.a_fin * v.l_fin_am
    mass[1, 5] -= coupling
    mass[5, 1] -= coupling
    mass[2, 4] += coupling
    mass[4, 2] += coupling
    return mass


def packed(params: Params) -> np.ndarray:
    """`params` in a one-element array, as the per-step jitted functions take it (a copy)."""
    return np.array([params])


def plant_params(
    vehicle: Vehicle,
    *,
    r_G: np.ndarray | None = None,
    aero_scale: Mapping[str, float] | None = None,
    wind_ned: np.ndarray | None = None,
) -> Params:
    """Build the parameter record of a plant: the vehicle, optionally with a shifted CG (m, body
    FRD), scaled aerodynamic coefficients (name -> factor) and a wind (m/s, NED)."""
    record = np.zeros(1, dtype=PARAMS_DTYPE)[0]
    for name in _SCALARS:
        record[name] = vehicle.W if name == 'W' else getattr(vehicle, name)
    for name, factor in (aero_scale or {}).items():
        if name not in AERO_COEFFICIENTS:
            raise KeyError(f'{name!r} is not an aerodynamic coefficient; '
                           f'known: {AERO_COEFFICIENTS}')
        record[name] = getattr(vehicle, name) * factor
    rg = np.asarray(vehicle.r_G if r_G is None else r_G, dtype=float)
    mass = mass_matrix(vehicle, rg)
    record['r_G'] = rg
    record['M'] = mass
    record['M_inv'] = np.linalg.inv(mass)
    record['u_min'] = vehicle.u_min
    record['u_max'] = vehicle.u_max
    record['u_tau'] = vehicle.u_tau
    record['wind_ned'] = np.zeros(3) if wind_ned is None else wind_ned
    return record


@njit(cache=True)
def mat_vec(a: np.ndarray, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """a @ x for small matrices as a plain loop (numba sends `@` to BLAS: about 1 us a call),
    into `out` if given (it must not be `x`)."""
    if out is None:
        out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        total = 0.0
        for j in range(a.shape[1]):
            total += a[i, j] * x[j]
        out[i] = total
    return out


@njit(cache=True)
def all_finite(values: np.ndarray) -> bool:
    """Whether every value of a vector is finite (a third of numpy's reduction here)."""
    for value in values:  # noqa: SIM110 (a loop that numba compiles, not a generator)
        if not math.isfinite(value):
            return False
    return True


@njit(cache=True)
def wrap_euler_angles(eta: np.ndarray) -> None:
    """Wrap the Euler angles eta[3:6] of a pose (or a state that starts with one) to
    [-pi, pi), rad, in place."""
    for i in range(3, 6):
        eta[i] = (eta[i] + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def rotation_body_to_ned(phi: float, theta: float, psi: float,
                         out: np.ndarray | None = None) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi): body FRD -> earth NED (into the 3x3 `out` if given)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    rot = np.empty((3, 3)) if out is None else out
    rot[0, 0] = cp * ct
    rot[0, 1] = cp * st * sf - sp * cf
    rot[0, 2] = cp * st * cf + sp * sf
    rot[1, 0] = sp * ct
    rot[1, 1] = sp * st * sf + cp * cf
    rot[1, 2] = sp * st * cf - cp * sf
    rot[2, 0] = -st
    rot[2, 1] = ct * sf
    rot[2, 2] = ct * cf
    return rot


@njit(cache=True)
def kinematics_matrix(eta: np.ndarray) -> np.ndarray:
    """J(eta) = blockdiag(R, T), eta_dot = J nu, with
    T = [[1, s_phi t_theta, c_phi t_theta], [0, c_phi, -s_phi], [0, s_phi/c_theta, c_phi/c_theta]].
    Singular at theta = +-90 deg (the plant stops before it)."""
    phi, theta = eta[3], eta[4]
    jac = np.zeros((6, 6))
    jac[:3, :3] = rotation_body_to_ned(phi, theta, eta[5])
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    jac[3, 3] = 1.0
    jac[3, 4] = sf * tt
    jac[3, 5] = cf * tt
    jac[4, 4] = cf
    jac[4, 5] = -sf
    jac[5, 4] = sf / ct
    jac[5, 5] = cf / ct
    return jac


@njit(cache=True)
def kinematics_matrix_rate(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """J_dot(eta, nu) = dJ/dt along the motion: blockdiag(R S(w), dT/dphi phi_dot + dT/dtheta
    theta_dot), with w the body rates and the Euler rates from T(eta) w."""
    phi, theta = eta[3], eta[4]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st, tt = math.cos(theta), math.sin(theta), math.tan(theta)
    w = nu[3:]
    phi_dot = w[0] + sf * tt * w[1] + cf * tt * w[2]
    theta_dot = cf * w[1] - sf * w[2]
    rate = np.zeros((6, 6))
    rate[:3, :3] = rotation_body_to_ned(phi, theta, eta[5]) @ np.array(
        [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    sec2 = 1.0 / (ct * ct)
    rate[3, 4] = cf * tt * phi_dot + sf * sec2 * theta_dot
    rate[3, 5] = -sf * tt * phi_dot + cf * sec2 * theta_dot
    rate[4, 4] = -sf * phi_dot
    rate[4, 5] = -cf * phi_dot
    rate[5, 4] = cf / ct * phi_dot + sf * st * sec2 * theta_dot
    rate[5, 5] = -sf / ct * phi_dot + cf * st * sec2 * theta_dot
    return rate


@njit(cache=True)
def kinematics(eta: np.ndarray, nu: np.ndarray, out: np.ndarray | None = None,
               rot: np.ndarray | None = None) -> np.ndarray:
    """eta_dot = J(eta) nu: NED position rate (m/s) and Euler angle rates (rad/s); the product
    of `kinematics_matrix` written out, since it runs 37 times a step in the observer. Into
    `out` if given; `rot`: R(eta) if already made (`rotation_body_to_ned`)."""
    if rot is None:
        rot = rotation_body_to_ned(eta[3], eta[4], eta[5])
    cf, sf = math.cos(eta[3]), math.sin(eta[3])
    ct, tt = math.cos(eta[4]), math.tan(eta[4])
    p, q, r = nu[3], nu[4], nu[5]
    if out is None:
        out = np.empty(6)
    for i in range(3):
        out[i] = rot[i, 0] * nu[0] + rot[i, 1] * nu[1] + rot[i, 2] * nu[2]
    out[3] = p + sf * tt * q + cf * tt * r
    out[4] = cf * q - sf * r
    out[5] = (sf * q + cf * r) / ct
    return out


@njit(cache=True)
def coriolis_centrifugal(nu: np.ndarray, params: Params,
                         out: np.ndarray | None = None) -> np.ndarray:
    """F_d(nu): Coriolis and centrifugal generalized force, body FRD (N, N m).

    With m_t = (m + a11, m + a22, m + a33) and J_t = J_cv + diag(a44, a55, a66):
    F = -w x (m_t o v) - m w x (w x r_G);  T = -w x (J_t w) - m r_G x (w x v).
    The hull's Munk moment is not here: it is in the aerodynamics (C*1 terms). Into `out` if
    given.
    """
    p = params
    u, v, w, wp, wq, wr = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    gx, gy, gz = p.r_G[0], p.r_G[1], p.r_G[2]
    # m_t o v and J_t w
    mu, mv, mw = (p.m + p.a11) * u, (p.m + p.a22) * v, (p.m + p.a33) * w
    jp = (p.Jx + p.a44) * wp - p.Jxz * wr
    jq = (p.Jy + p.a55) * wq
    jr = (p.Jz + p.a66) * wr - p.Jxz * wp
    # w x r_G, then w x (w x r_G); w x v, then r_G x (w x v)
    ax, ay, az = wq * gz - wr * gy, wr * gx - wp * gz, wp * gy - wq * gx
    bx, by, bz = wq * w - wr * v, wr * u - wp * w, wp * v - wq * u
    if out is None:
        out = np.empty(6)
    out[0] = -(wq * mw - wr * mv) - p.m * (wq * az - wr * ay)
    out[1] = -(wr * mu - wp * mw) - p.m * (wr * ax - wp * az)
    out[2] = -(wp * mv - wq * mu) - p.m * (wp * ay - wq * ax)
    out[3] = -(wq * jr - wr * jq) - p.m * (gy * bz - gz * by)
    out[4] = -(wr * jp - wp * jr) - p.m * (gz * bx - gx * bz)
    out[5] = -(wp * jq - wq * jp) - p.m * (gx * by - gy * bx)
    return out


@njit(cache=True)
def aerostatics(eta: np.ndarray, params: Params, out: np.ndarray | None = None) -> np.ndarray:
    """G(eta) = [(W - B) g_b, W r_G x g_b], body FRD (N, N m): weight at the CG, buoyancy at the CV,
    with g_b = (-sin theta, sin phi cos theta, cos phi cos theta) the down direction in body axes.
    Into `out` if given."""
    p = params
    phi, theta = eta[3], eta[4]
    gx, gy, gz = -math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)
    rx, ry, rz = p.r_G[0], p.r_G[1], p.r_G[2]
    if out is None:
        out = np.empty(6)
    net = p.W - p.B
    out[0], out[1], out[2] = net * gx, net * gy, net * gz
    out[3] = p.W * (ry * gz - rz * gy)
    out[4] = p.W * (rz * gx - rx * gz)
    out[5] = p.W * (rx * gy - ry * gx)
    return out


@njit(cache=True)
def air_relative_velocity(eta: np.ndarray, nu: np.ndarray, wind_ned: np.ndarray,
                          out: np.ndarray | None = None, rot: np.ndarray | None = None
                          ) -> np.ndarray:
    """nu_r = nu - [R^T v_wind; 0]: body velocity relative to the air (m/s, rad/s, body FRD).
    Into `out` if given; `rot`: R(eta) if already made."""
    if rot is None:
        rot = rotation_body_to_ned(eta[3], eta[4], eta[5])
    if out is None:
        out = np.empty(6)
    nu_r = out
    nu_r[:] = nu
    for i in range(3):
        nu_r[i] -= rot[0, i] * wind_ned[0] + rot[1, i] * wind_ned[1] + rot[2, i] * wind_ned[2]
    return nu_r


@njit(cache=True)
def aerodynamics(nu_r: np.ndarray, u: np.ndarray, params: Params,
                 out: np.ndarray | None = None) -> np.ndarray:
    """A(nu_r, delta): aerodynamic force and moment, body FRD (N, N m).

    q = 1/2 rho Va^2, alpha = atan2(w_r, u_r), beta = asin(v_r / Va); surfaces from the applied
    actuators: de = (deL + deR) / 2, da = (deL - deR) / 2, dr (rad). Zero force at Va = 0.
    X = q[CX1 cos(a)|cos(a)| cos^2(b) + CX2 (sin2a sin(a/2) + sin2b sin(b/2))]
    Y = q[CY1 cos(b/2) sin2b + CY2 sin2b + CY3 sin(b)|sin(b)| + CY4 dr] + Zq_lin Va r
    Z = q[CZ1 cos(a/2) sin2a + CZ2 sin2a + CZ3 sin(a)|sin(a)| + CZ4 de] - Zq_lin Va q
    L = q[CL2 sin(b)|sin(b)| + CL3 da] - Lp_lin Va p - Kpp |p| p
    M = q[CM1 cos(a/2) sin2a + CM2 sin2a + CM3 sin(a)|sin(a)| + CM4 de] - Mq_lin Va q - Kqq |q| q
    N = q[CN1 cos(b/2) sin2b + CN2 sin2b + CN3 sin(b)|sin(b)| + CN4 dr] - Mq_lin Va r - Kqq |r| r
    Into `out` if given.
    """
    c = params
    u_r, v_r, w_r = nu_r[0], nu_r[1], nu_r[2]
    p, q, r = nu_r[3], nu_r[4], nu_r[5]
    airspeed = math.sqrt(u_r * u_r + v_r * v_r + w_r * w_r)
    if airspeed > 1e-9:
        alpha = math.atan2(w_r, u_r)
        beta = math.asin(min(1.0, max(-1.0, v_r / airspeed)))
    else:
        alpha = 0.0
        beta = 0.0
    qbar = 0.5 * c.rho * airspeed * airspeed
    de = 0.5 * (u[2] + u[3])
    da = 0.5 * (u[2] - u[3])
    dr = u[4]
    ca, sa = math.cos(alpha), math.sin(alpha)
    sb = math.sin(beta)
    cb = math.cos(beta)
    s2a, s2b = math.sin(2.0 * alpha), math.sin(2.0 * beta)
    ca2, cb2 = math.cos(0.5 * alpha), math.cos(0.5 * beta)
    if out is None:
        out = np.empty(6)
    out[0] = qbar * (c.CX1 * ca * abs(ca) * cb * cb
                     + c.CX2 * (s2a * math.sin(0.5 * alpha) + s2b * math.sin(0.5 * beta)))
    out[1] = qbar * (c.CY1 * cb2 * s2b + c.CY2 * s2b + c.CY3 * sb * abs(sb) + c.CY4 * dr)
    out[2] = qbar * (c.CZ1 * ca2 * s2a + c.CZ2 * s2a + c.CZ3 * sa * abs(sa) + c.CZ4 * de)
    out[3] = qbar * (c.CL2 * sb * abs(sb) + c.CL3 * da)
    out[4] = qbar * (c.CM1 * ca2 * s2a + c.CM2 * s2a + c.CM3 * sa * abs(sa) + c.CM4 * de)
    out[5] = qbar * (c.CN1 * cb2 * s2b + c.CN2 * s2b + c.CN3 * sb * abs(sb) + c.CN4 * dr)
    out[1] += c.Zq_lin * airspeed * r
    out[2] -= c.Zq_lin * airspeed * q
    out[3] -= c.Lp_lin * airspeed * p + c.Kpp * abs(p) * p
    out[4] -= c.Mq_lin * airspeed * q + c.Kqq * abs(q) * q
    out[5] -= c.Mq_lin * airspeed * r + c.Kqq * abs(r) * r
    return out


@njit(cache=True)
def propulsion(u: np.ndarray, params: Params, out: np.ndarray | None = None) -> np.ndarray:
    """P(u) = [T cos mu, Tt, -T sin mu, -zt Tt, T (zp cos mu + xp sin mu), xt Tt], body FRD
    (N, N m): main thrust T tilted by mu about body y at (xp, +-yp, zp), tail rotor Tt along +y at
    (xt, 0, zt). The surface deflections act through `aerodynamics`. Into `out` if given."""
    p = params
    thrust, tilt, tail = u[0], u[1], u[5]
    ct, st = math.cos(tilt), math.sin(tilt)
    if out is None:
        out = np.empty(6)
    out[0] = thrust * ct
    out[1] = tail
    out[2] = -thrust * st
    out[3] = -p.zt * tail
    out[4] = thrust * (p.zp * ct + p.xp * st)
    out[5] = p.xt * tail
    return out


@njit(cache=True)
def shifted(x: np.ndarray, step: float, direction: np.ndarray, out: np.ndarray) -> np.ndarray:
    """x + step * direction into `out` (not `x`), without numba's temporaries: an RK4 stage's
    point, a sigma point (step -1 is exactly x - direction)."""
    for i in range(x.shape[0]):
        out[i] = x[i] + step * direction[i]
    return out


@njit(cache=True)
def _add(total: np.ndarray, term: np.ndarray) -> None:
    """total += term, in place, without numba's temporary."""
    for i in range(total.shape[0]):
        total[i] += term[i]


@njit(cache=True)
def generalized_force(eta: np.ndarray, nu: np.ndarray, u: np.ndarray, params: Params,
                      out: np.ndarray | None = None, rot: np.ndarray | None = None,
                      scratch: np.ndarray | None = None) -> np.ndarray:
    """F_d(nu) + A(nu_r, delta) + G(eta) + P(u): the right-hand side of M nu_dot, body FRD.
    Into `out` if given; `rot`: R(eta) if already made; `scratch`: two rows of 6 it may use."""
    if scratch is None:
        scratch = np.empty((2, 6))
    nu_r, term = scratch[0], scratch[1]
    air_relative_velocity(eta, nu, params.wind_ned, nu_r, rot)
    out = coriolis_centrifugal(nu, params, out)
    aerodynamics(nu_r, u, params, term)
    _add(out, term)
    aerostatics(eta, params, term)
    _add(out, term)
    propulsion(u, params, term)
    _add(out, term)
    return out


@njit(cache=True)
def dynamics(eta: np.ndarray, nu: np.ndarray, u: np.ndarray, params: Params,
             lumped_uncertainty: np.ndarray, out: np.ndarray | None = None,
             rot: np.ndarray | None = None, scratch: np.ndarray | None = None) -> np.ndarray:
    """nu_dot = M^-1 (F_d + A + G + P(u) + d), body FRD (m/s^2, rad/s^2); d is the lumped
    uncertainty (N, N m), zero for the true plant, estimated by the observer. Into `out` if
    given; `rot`: R(eta) if already made; `scratch`: three rows of 6 it may use."""
    if scratch is None:
        scratch = np.empty((3, 6))
    force = generalized_force(eta, nu, u, params, scratch[2], rot, scratch[:2])
    _add(force, lumped_uncertainty)
    return mat_vec(params.M_inv, force, out)


@njit(cache=True)
def actuator_rate(u_applied: np.ndarray, u_command: np.ndarray, params: Params) -> np.ndarray:
    """First-order lag towards the command clipped to [u_min, u_max]: (sat(u_c) - u) / tau."""
    target = np.minimum(np.maximum(u_command, params.u_min), params.u_max)
    return (target - u_applied) / params.u_tau


@njit(cache=True)
def actuator_lag_exact(u_applied: np.ndarray, u_command: np.ndarray, dt: float,
                       packed_params: np.ndarray) -> np.ndarray:
    """Exact solution of the actuator lag over dt seconds with the command held: stable for any
    dt, as needed by an observer fed at telemetry rates. `packed_params`: see `packed`."""
    params = packed_params[0]
    target = np.minimum(np.maximum(u_command, params.u_min), params.u_max)
    return target + (u_applied - target) * np.exp(-dt / params.u_tau)


@njit(cache=True)
def plant_rhs(t: float, x: np.ndarray, u: np.ndarray, params: Params,
              out: np.ndarray | None = None, scratch: np.ndarray | None = None) -> np.ndarray:
    """x_dot = f(t, x, u, params) for x = [eta, nu, applied actuators] and command u
    (python-control convention; the model is time-invariant, the time comes in via params).
    Into `out` if given (not `x`); `scratch`: a (7, 6) array it may use."""
    if out is None:
        out = np.empty(STATE_SIZE)
    if scratch is None:
        scratch = np.empty((7, 6))
    eta = x[:6]
    nu = x[6:12]
    applied = x[12:]
    rot = scratch[4:, :3]
    rotation_body_to_ned(eta[3], eta[4], eta[5], rot)
    kinematics(eta, nu, out[:6], rot)
    no_uncertainty = scratch[3]
    no_uncertainty[:] = 0.0
    dynamics(eta, nu, applied, params, no_uncertainty, out[6:12], rot, scratch[:3])
    out[12:] = actuator_rate(applied, u, params)
    return out


@njit(cache=True)
def rk4_step(t: float, x: np.ndarray, u: np.ndarray, h: float, packed_params: np.ndarray
             ) -> np.ndarray:
    """One classical Runge-Kutta step of `plant_rhs` over h seconds, command and params held
    (`packed_params`: see `packed`)."""
    params = packed_params[0]
    n = x.shape[0]
    rates = np.empty((4, n))                       # k1 .. k4
    point = np.empty(n)
    scratch = np.empty((7, 6))
    k1 = plant_rhs(t, x, u, params, rates[0], scratch)
    k2 = plant_rhs(t + 0.5 * h, shifted(x, 0.5 * h, k1, point), u, params, rates[1], scratch)
    k3 = plant_rhs(t + 0.5 * h, shifted(x, 0.5 * h, k2, point), u, params, rates[2], scratch)
    k4 = plant_rhs(t + h, shifted(x, h, k3, point), u, params, rates[3], scratch)
    out = np.empty(n)
    for i in range(n):
        out[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return out


@njit(cache=True)
def true_lumped_uncertainty(x: np.ndarray, packed_true_params: np.ndarray,
                            packed_nominal_params: np.ndarray) -> np.ndarray:
    """d = M_nom nu_dot_true - (F_d + A + G + P)_nom at the true state and applied actuators:
    the generalized force (N, N m, body FRD) that the nominal model misses, wind included
    (the parameters packed: see `packed`)."""
    true_params, nominal_params = packed_true_params[0], packed_nominal_params[0]
    eta = x[:6]
    nu = x[6:12]
    applied = x[12:]
    nu_dot_true = dynamics(eta, nu, applied, true_params, np.zeros(6))
    return (mat_vec(nominal_params.M, nu_dot_true)
            - generalized_force(eta, nu, applied, nominal_params))
