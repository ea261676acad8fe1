"""The simulation model of Section 4.1 and its integrator in Python: the independent reference the C plant
(sim/csrc/fqs_plant.c, the simulator's one plant) is held to step by step (tests/test_sim_plant.py), and the plant
of the Python loops of tests/loop_reference.py and tests/flight.py.

  m xi_dd   = m g + R(q) e_z T + F_D + F_ext        (29), R from (2), gravity g = [0, 0, -g]
  F_D       = -1/2 rho C_D A |xi_d| xi_d             (30)
  q_dot     = 1/2 q (x) [0, omega]                   (3)
  omega_dot = J^-1 (tau - omega x J omega)           (10)

Beyond the paper (all optional): per-motor limits through the Crazyflie's force-torque allocation (power
distribution of crazyflie-firmware, see `motors_from_wrench`), a first-order motor lag, external pushes F_ext.

State: z = [p (m), v (m/s), omega (rad/s, body), w_act (applied thrust N, torque N m; the lag state)] (13 floats),
and the unit quaternion q (body to world, scalar first) kept apart.

Integration: fixed-step classical RK4 in the Runge-Kutta-Munthe-Kaas form. The quaternion is never added to: each
stage and the step move it by q <- q (x) exp(u), exp of a rotation vector u (rad) built from the stage body rates
with the inverse derivative of the exponential map truncated after the terms that order 4 needs,
  u_dot = omega + 1/2 u x omega + 1/12 u x (u x omega),
so |q| = 1 holds to rounding at every step without renormalisation, and the step is fourth order (tested).

Pure Python floats on purpose: for 3-vectors they are several times faster than NumPy calls. The quaternion
helpers and the allocation are the package's (flatquat.sim.rotation, flatquat.sim.allocation).
"""
from __future__ import annotations

import math

from flatquat.sim.allocation import saturate_wrench
from flatquat.sim.params import PlantParams, Push
from flatquat.sim.rotation import quat_exp, quat_mul


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dexpinv(u, w):
    """u_dot for q = q_n (x) exp(u) when q_dot = 1/2 q (x) [0, w]: w + 1/2 u x w + 1/12 u x (u x w)."""
    c1 = _cross(u, w)
    c2 = _cross(u, c1)
    return (w[0] + 0.5 * c1[0] + c2[0] / 12.0,
            w[1] + 0.5 * c1[1] + c2[1] / 12.0,
            w[2] + 0.5 * c1[2] + c2[2] / 12.0)


_A21, _A32, _A43 = 0.5, 0.5, 1.0


def rkmk4(f, t: float, z: list, q: tuple, h: float):
    """One step of RK4 (Munthe-Kaas form on the unit quaternions). f(t, z, q) -> (z_dot, omega_body).

    Returns (z_new, q_new)."""
    n = len(z)
    k1, w1 = f(t, z, q)
    u = (0.5 * h * w1[0], 0.5 * h * w1[1], 0.5 * h * w1[2])
    z2 = [z[i] + 0.5 * h * k1[i] for i in range(n)]
    k2, w2 = f(t + 0.5 * h, z2, quat_mul(q, quat_exp(u)))
    d2 = dexpinv(u, w2)
    u = (0.5 * h * d2[0], 0.5 * h * d2[1], 0.5 * h * d2[2])
    z3 = [z[i] + 0.5 * h * k2[i] for i in range(n)]
    k3, w3 = f(t + 0.5 * h, z3, quat_mul(q, quat_exp(u)))
    d3 = dexpinv(u, w3)
    u = (h * d3[0], h * d3[1], h * d3[2])
    z4 = [z[i] + h * k3[i] for i in range(n)]
    k4, w4 = f(t + h, z4, quat_mul(q, quat_exp(u)))
    d4 = dexpinv(u, w4)
    h6 = h / 6.0
    z_new = [z[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(n)]
    u = tuple(h6 * (w1[i] + 2.0 * d2[i] + 2.0 * d3[i] + d4[i]) for i in range(3))
    return z_new, quat_mul(q, quat_exp(u))


class Plant:
    """(29)-(30), (3), (10) with optional motors, lag and pushes. `deriv` is the right-hand side."""

    def __init__(self, params: PlantParams, pushes: list[Push] | None = None):
        self.p = params
        self.pushes = list(pushes or [])
        self.saturated = False    # set by the last evaluation of the motor model

    def initial_state(self, pos, vel=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0)):
        """z, q for the vehicle at `pos` (m) with the actuators already producing the hover wrench."""
        from flatquat.sim.simulation import hover_state
        return hover_state(self.p, pos, vel, q, omega)

    def ext_force(self, t):
        fx = fy = fz = 0.0
        for ps in self.pushes:
            if ps.active(t):
                fx += ps.force[0]
                fy += ps.force[1]
                fz += ps.force[2]
        return fx, fy, fz

    def deriv(self, t, z, q, w_cmd):
        """z_dot (13) and the body rate (rad/s) for the commanded wrench w_cmd = (T N, tau_x, tau_y, tau_z N m)."""
        p = self.p
        w_sat, self.saturated = saturate_wrench(w_cmd, p)
        if p.motor_lag > 0.0:
            T, tx, ty, tz = z[9], z[10], z[11], z[12]
            il = 1.0 / p.motor_lag
            act_dot = [(w_sat[i] - z[9 + i]) * il for i in range(4)]
        else:
            T, tx, ty, tz = w_sat
            act_dot = [0.0, 0.0, 0.0, 0.0]
        q0, q1, q2, q3 = q
        vx, vy, vz = z[3], z[4], z[5]
        im = 1.0 / p.mass
        k = p.drag_k
        if k > 0.0:
            sp = math.sqrt(vx * vx + vy * vy + vz * vz)
            dx, dy, dz = -k * sp * vx, -k * sp * vy, -k * sp * vz          # (30), N
        else:
            dx = dy = dz = 0.0
        fx, fy, fz = self.ext_force(t) if self.pushes else (0.0, 0.0, 0.0)
        Tm = T * im
        ax = Tm * 2.0 * (q0 * q2 + q1 * q3) + (dx + fx) * im                   # (29) with R e_z from (2)/(9)
        ay = Tm * 2.0 * (q2 * q3 - q0 * q1) + (dy + fy) * im
        az = Tm * (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) - p.g + (dz + fz) * im
        wx, wy, wz = z[6], z[7], z[8]
        Jx, Jy, Jz = p.J
        dwx = (Jy - Jz) / Jx * wy * wz + tx / Jx                               # (10)
        dwy = (Jz - Jx) / Jy * wz * wx + ty / Jy
        dwz = (Jx - Jy) / Jz * wx * wy + tz / Jz
        return [vx, vy, vz, ax, ay, az, dwx, dwy, dwz] + act_dot, (wx, wy, wz)

    def applied_wrench(self, z, w_cmd):
        """The wrench acting on the body now (after motor limits and lag)."""
        if self.p.motor_lag > 0.0:
            return tuple(z[9:13])
        return saturate_wrench(w_cmd, self.p)[0]

    def step(self, t, z, q, w_cmd, h):
        """One RK4 step of h seconds with the command held (zero-order hold)."""
        return rkmk4(lambda tt, zz, qq: self.deriv(tt, zz, qq, w_cmd), t, z, q, h)

    def acceleration(self, t, z, q, w_cmd):
        """xi_dd (m/s^2) of (29) at this state."""
        return self.deriv(t, z, q, w_cmd)[0][3:6]
