"""Control allocation: a generalized force tau (body FRD, N and N m) to the six actuators.

tau is linear in the virtual inputs v = [Fx, Fz, de, da, dr, Tt] (main thrust components N,
symmetric and differential elevator rad, rudder rad, tail thrust N):
    X = Fx                       Y = q CY4 dr + Tt          Z = Fz + q CZ4 de
    L = q CL3 da - zt Tt         M = zp Fx - xp Fz + q CM4 de      N = q CN4 dr + xt Tt
with q = 1/2 rho Va^2. The weighted least-squares problem
    min |W_tau (B v - tau)|^2 + |W_v v / v_range|^2,  v_min <= v <= v_max
is solved by redistributed pseudo-inversion (saturated inputs are fixed at their bound and the
rest re-solved). Rudder and tail rotor act at nearly the same point, so a pure side force cannot
be made: give Y a low weight and steer the lateral position through the heading. At low airspeed
the surface columns vanish and the regularisation keeps the surfaces still: T, mu and Tt remain.
Then T = hypot(Fx, Fz), mu = atan2(-Fz, Fx), deL/deR = de +- da.

Axes have priorities (`allocate_prioritized`): the primary ones are allocated first as if the
others were not asked for; the secondary ones (roll and pitch by default, which the pendulum CG
steadies on its own) then get what the inputs have left, the primary ones held at what the first
pass reached. So a roll demand no longer takes the tail rotor that the yaw needs: the tail rotor
makes a roll moment too (-zt Tt), and in a sustained crosswind it used to sit at its limit
serving the roll. Every primary axis is held equally firmly, the side force too: held at its own
low weight, it was traded for roll, the tail rotor pushed against the yaw and the rudder went to
its stop to make up for it (in the nominal model only, when the rudder is weaker than that).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from airship_model.model import Params


@njit(cache=True)
def control_effectiveness(airspeed: float, params: Params) -> np.ndarray:
    """B(Va): d tau / d v for v = [Fx, Fz, de, da, dr, Tt], body FRD."""
    p = params
    qbar = 0.5 * p.rho * airspeed * airspeed
    b = np.zeros((6, 6))
    b[0, 0] = 1.0
    b[1, 4] = qbar * p.CY4
    b[1, 5] = 1.0
    b[2, 1] = 1.0
    b[2, 2] = qbar * p.CZ4
    b[3, 3] = qbar * p.CL3
    b[3, 5] = -p.zt
    b[4, 0] = p.zp
    b[4, 1] = -p.xp
    b[4, 2] = qbar * p.CM4
    b[5, 4] = qbar * p.CN4
    b[5, 5] = p.xt
    return b


@njit(cache=True)
def allocate_virtual(tau: np.ndarray, effectiveness: np.ndarray, tau_weights: np.ndarray,
                     input_weights: np.ndarray, v_min: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """Bounded weighted least squares for v (see the module docstring); v within its bounds."""
    n = 6
    scale = 0.5 * (v_max - v_min)
    w2 = tau_weights * tau_weights
    fixed = np.zeros(n, dtype=np.bool_)
    v = np.zeros(n)
    for _ in range(n):
        residual = tau - effectiveness[:, fixed] @ v[fixed] if np.any(fixed) else tau.copy()
        free = np.flatnonzero(~fixed)
        b_free = effectiveness[:, free]
        normal = b_free.T @ (w2[:, None] * b_free)
        for j in range(len(free)):
            normal[j, j] += (input_weights[free[j]] / scale[free[j]]) ** 2
        v_free = np.linalg.solve(normal, b_free.T @ (w2 * residual))
        violated = False
        for j in range(len(free)):
            index = free[j]
            v[index] = v_free[j]
            if v_free[j] > v_max[index]:
                v[index] = v_max[index]
                fixed[index] = True
                violated = True
            elif v_free[j] < v_min[index]:
                v[index] = v_min[index]
                fixed[index] = True
                violated = True
        if not violated:
            break
    return v


@njit(cache=True)
def actuators_from_virtual(v: np.ndarray, thrust_max: float) -> np.ndarray:
    """u = [T, mu, deL, deR, dr, Tt] from v = [Fx, Fz, de, da, dr, Tt]; T limited to thrust_max
    by shortening (Fx, Fz) along its direction."""
    thrust = math.hypot(v[0], v[1])
    u = np.empty(6)
    u[0] = min(thrust, thrust_max)
    u[1] = math.atan2(-v[1], v[0]) if thrust > 1e-9 else 0.0
    u[2] = v[2] + v[3]
    u[3] = v[2] - v[3]
    u[4] = v[4]
    u[5] = v[5]
    return u


@njit(cache=True)
def produced_wrench(u: np.ndarray, airspeed: float, params: Params) -> np.ndarray:
    """tau = B(Va) v for actuators u: what the allocation actually asks of the plant."""
    v = np.empty(6)
    v[0] = u[0] * math.cos(u[1])
    v[1] = -u[0] * math.sin(u[1])
    v[2] = 0.5 * (u[2] + u[3])
    v[3] = 0.5 * (u[2] - u[3])
    v[4] = u[4]
    v[5] = u[5]
    return control_effectiveness(airspeed, params) @ v


#: How much more than the largest tau weight the second pass of `allocate_prioritized` weighs
#: each primary axis.
PRIMARY_HOLD = 100.0


@njit(cache=True)
def allocate_prioritized(tau: np.ndarray, effectiveness: np.ndarray, tau_weights: np.ndarray,
                         secondary: np.ndarray, input_weights: np.ndarray, v_min: np.ndarray,
                         v_max: np.ndarray) -> np.ndarray:
    """`allocate_virtual` in two passes (module docstring): the axes not `secondary` (bool per
    axis of tau) first, then all, those held at what the first pass reached."""
    primary_weights = np.where(secondary, 0.0, tau_weights)
    v = allocate_virtual(tau, effectiveness, primary_weights, input_weights, v_min, v_max)
    if not np.any(secondary):
        return v
    reached = effectiveness @ v
    target = np.where(secondary, tau, reached)
    weights = np.where(secondary, tau_weights, PRIMARY_HOLD * np.max(tau_weights))
    return allocate_virtual(target, effectiveness, weights, input_weights, v_min, v_max)
