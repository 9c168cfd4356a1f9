"""Control allocation: reachable wrenches are produced, unreachable ones saturate in bounds; a
saturated rudder hands the yaw to the tail rotor; roll and pitch get what the yaw leaves."""

from __future__ import annotations

import numpy as np

from airship_controller.allocation import (
    actuators_from_virtual,
    allocate_prioritized,
    allocate_virtual,
    control_effectiveness,
    produced_wrench,
)
from airship_controller.smc import SlidingModeController, load_controller_config
from airship_model.vehicle import Vehicle


def allocator(vehicle: Vehicle) -> SlidingModeController:
    return SlidingModeController(vehicle, load_controller_config())


def test_a_reachable_wrench_is_reproduced(vehicle: Vehicle) -> None:
    controller = allocator(vehicle)
    rng = np.random.default_rng(2)
    effectiveness = control_effectiveness(5.0, controller.params)
    for _ in range(50):
        # Build the request from admissible inputs; drop the side force, which cannot be made alone.
        v = rng.uniform(0.3 * controller._v_min, 0.3 * controller._v_max)
        tau = effectiveness @ v
        weights = np.array(controller.config.tau_weights)
        solved = allocate_virtual(tau, effectiveness, weights, np.full(6, 1e-4),
                                  controller._v_min, controller._v_max)
        u = actuators_from_virtual(solved, vehicle.u_max[0])
        np.testing.assert_allclose(produced_wrench(u, 5.0, controller.params)[[0, 2, 3, 4, 5]],
                                   tau[[0, 2, 3, 4, 5]], atol=1e-3)


def test_an_unreachable_wrench_saturates_within_the_limits(vehicle: Vehicle) -> None:
    controller = allocator(vehicle)
    effectiveness = control_effectiveness(5.0, controller.params)
    tau = np.array([80.0, 0.0, -60.0, 40.0, 90.0, -70.0])
    solved = allocate_virtual(tau, effectiveness, np.array(controller.config.tau_weights),
                              np.array(controller.config.input_weights),
                              controller._v_min, controller._v_max)
    assert np.all(solved >= controller._v_min - 1e-12)
    assert np.all(solved <= controller._v_max + 1e-12)
    u = actuators_from_virtual(solved, vehicle.u_max[0])
    assert np.all(u >= vehicle.u_min - 1e-12) and np.all(u <= vehicle.u_max + 1e-12)
    assert u[0] == vehicle.u_max[0]                              # full thrust for 80 N forward
    produced = produced_wrench(u, 5.0, controller.params)
    assert np.all(np.sign(produced[[0, 2, 3, 4, 5]]) == np.sign(tau[[0, 2, 3, 4, 5]]))


def test_near_hover_the_surfaces_stay_still(vehicle: Vehicle) -> None:
    controller = allocator(vehicle)
    effectiveness = control_effectiveness(0.0, controller.params)
    tau = np.array([1.0, 0.5, -1.0, 0.2, 0.8, -0.6])
    solved = allocate_virtual(tau, effectiveness, np.array(controller.config.tau_weights),
                              np.array(controller.config.input_weights),
                              controller._v_min, controller._v_max)
    np.testing.assert_allclose(solved[2:5], 0.0, atol=1e-12)      # no authority: no deflection
    assert solved[0] > 0.5 and solved[5] != 0.0                   # thrust and tail rotor act


def produced_by(controller: SlidingModeController, tau: np.ndarray, airspeed: float,
                secondary: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, wrench): the command and the wrench (body FRD) that the prioritized allocation of tau
    makes at this airspeed."""
    solved = allocate_prioritized(tau, control_effectiveness(airspeed, controller.params),
                                  np.array(controller.config.tau_weights), secondary,
                                  np.array(controller.config.input_weights),
                                  controller._v_min, controller._v_max)
    command = actuators_from_virtual(solved, controller.params['u_max'][0])
    return command, produced_wrench(command, airspeed, controller.params)


def test_a_yaw_moment_past_the_rudder_is_made_with_the_tail_rotor(vehicle: Vehicle) -> None:
    controller = allocator(vehicle)
    qbar = 0.5 * vehicle.rho * 5.0**2
    rudder_only = abs(qbar * vehicle.CN4 * vehicle.u_max[4])       # 25.8 N m at 5 m/s
    tau = np.array([3.8, 0.0, 0.0, 0.0, 0.0, rudder_only + 4.0])
    command, produced = produced_by(controller, tau, 5.0, controller._secondary_axes)
    assert command[4] == vehicle.u_min[4]                          # rudder hard over
    assert command[5] < -1.5                                       # the tail rotor makes the rest
    assert abs(produced[5] - tau[5]) < 1e-2                       # (the regularisation: 3 mN m)


def test_roll_gets_only_what_the_yaw_leaves(vehicle: Vehicle) -> None:
    # At 3 m/s a 12 N m yaw moment needs the rudder and most of the tail rotor, while a -5 N m
    # roll moment would have the tail rotor push the other way.
    controller = allocator(vehicle)
    tau = np.array([2.0, 0.0, 0.0, -5.0, 0.0, 12.0])
    _, prioritized = produced_by(controller, tau, 3.0, controller._secondary_axes)
    _, flat = produced_by(controller, tau, 3.0, np.zeros(6, dtype=np.bool_))
    assert abs(prioritized[5] - 12.0) < 1e-2                       # the yaw is made
    assert flat[5] < 6.0                                           # without priorities it is not
    assert -5.0 < prioritized[3] < 0.0                             # roll: what is left, same sign


def test_roll_cannot_take_the_tail_rotor_by_giving_up_the_side_force(vehicle: Vehicle) -> None:
    # A corner at 5 m/s (model-change case 3, t = 21 s): 15 N m of yaw, which the rudder and
    # tail rotor make together, and -8 N m of roll past the ailerons. The side force has a low
    # weight in the first pass; held at that weight in the second, the roll bought it back: the
    # tail rotor went hard over the other way (+2.35 N, against the yaw) and a rudder at its
    # stop made up the yaw in the nominal model only.
    controller = allocator(vehicle)
    tau = np.array([5.25, -1.0, -3.1, -8.0, -13.4, 15.1])
    command, produced = produced_by(controller, tau, 5.0, controller._secondary_axes)
    effectiveness = control_effectiveness(5.0, controller.params)
    first_pass = allocate_virtual(tau, effectiveness, np.where(controller._secondary_axes, 0.0,
                                                              controller.config.tau_weights),
                                  np.array(controller.config.input_weights),
                                  controller._v_min, controller._v_max)
    np.testing.assert_allclose(produced[[1, 5]], (effectiveness @ first_pass)[[1, 5]], atol=0.05)
    assert command[5] < 0.0                                         # the tail rotor helps the yaw
    assert vehicle.u_min[4] < command[4] < vehicle.u_max[4]         # the rudder off its stops
    assert produced[3] < 0.0                                        # the ailerons give the roll
