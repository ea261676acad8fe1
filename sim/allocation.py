"""The Crazyflie's force-torque allocation (power distribution of crazyflie-firmware) on the simulator's side: per
motor thrusts of a wrench, their limits and the wrench they give, for the analysis of logs (sim.metrics, sim.plots)
and the Python references of the tests. The loops' own allocation is sim/csrc/fqs_plant.c `fqs_saturate`.
"""
from __future__ import annotations

from flatquat.sim.params import PlantParams

SQRT1_2 = 0.707106781   # the firmware's constant in the arm of the allocation


def motors_from_wrench(T, tx, ty, tz, p: PlantParams):
    """Crazyflie force-torque allocation (power_distribution_quadrotor.c): per-motor thrusts in N (unclipped).
    arm = 0.707106781 * ARM_LENGTH; r = 0.25/arm tau_x, p = 0.25/arm tau_y, y = 0.25 tau_z / THRUST2TORQUE."""
    arm = SQRT1_2 * p.arm_length
    t4 = 0.25 * T
    r = 0.25 / arm * tx
    pp = 0.25 / arm * ty
    y = 0.25 * tz / p.thrust2torque
    return (t4 - r - pp - y, t4 - r + pp + y, t4 + r + pp - y, t4 + r - pp + y)


def wrench_from_motors(m, p: PlantParams):
    """Inverse of the allocation: (T N, tau_x, tau_y, tau_z N m) from the four motor thrusts (N)."""
    arm = SQRT1_2 * p.arm_length
    m1, m2, m3, m4 = m
    return (m1 + m2 + m3 + m4,
            arm * (-m1 - m2 + m3 + m4),
            arm * (-m1 + m2 + m3 - m4),
            p.thrust2torque * (-m1 + m2 - m3 + m4))


def motors_saturated(raw, p: PlantParams) -> bool:
    """The one saturation measure: a motor thrust (N, before clipping) outside [0, THRUST_MAX]. The flight's
    "sat (s)" counts it on the commanded motors (saturate_wrench; sim/csrc and the firmware path do the same test),
    metrics.feasibility on the reference's exact demand."""
    return max(raw) > p.thrust_max or min(raw) < 0.0


def clip_motors(m, p: PlantParams):
    """Each motor floored at 0; then, when one exceeds THRUST_MAX, all are lowered together by the excess
    (the firmware's cap: attitude over altitude); floored at 0 again. Returns (motors, saturated?)."""
    m = [mi if mi > 0.0 else 0.0 for mi in m]
    top = max(m)
    sat = top > p.thrust_max
    if sat:
        red = top - p.thrust_max
        m = [mi - red if mi > red else 0.0 for mi in m]
    return tuple(m), sat


def saturate_wrench(w, p: PlantParams):
    """The wrench the motors actually produce for the command w = (T, tau) (identity when p.motors is off).
    Returns (wrench, saturated?) where saturated means a motor left [0, THRUST_MAX] before clipping."""
    if not p.motors:
        return tuple(w), False
    raw = motors_from_wrench(w[0], w[1], w[2], w[3], p)
    m, _ = clip_motors(raw, p)
    return wrench_from_motors(m, p), motors_saturated(raw, p)
