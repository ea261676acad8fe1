"""Closed-loop tests of the controller core (firmware_shim/core) through the cffi bindings, float and double.

The plant is written here, independently of the core: the rigid body of Section 2.2, (7)-(10) with the quaternion
kinematics (3), the drag (29)-(30) when asked for, and for the Crazyflie the firmware's force-torque power
distribution (power_distribution_quadrotor.c: mixing, floor at 0, the cap that lowers all motors together, motors
of 0.12 N) followed by a first-order motor lag. It is integrated with RK4 at 1 kHz; the controller runs as in the
firmware: attitude step on even ticks (500 Hz), position step on ticks 1 mod 10 (100 Hz).

The helpers (`Plant`, `paper_trajectory`, `run`) are imported by other test modules.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from flatquat.codegen import bindings
from flatquat.sim.plant import quat_mul  # Hamilton product of (3), scalar first

PRECISIONS = ("float", "double")

# Crazyflie 2.1 actuation (platform_defaults_cf2.h), for the plant only.
CF_ARM = 0.707106781 * 0.046      # m, roll/pitch lever of the X configuration
CF_THRUST2TORQUE = 0.0069929      # m
CF_THRUST_MAX = 0.12              # N per motor
G = 9.81                          # m/s^2, same as both profiles

# Section 4.1 drag (30): F_D = -1/2 rho C_D A |v| v
PAPER_DRAG = 0.5 * 1.225 * 0.8 * 0.01425   # kg/m


def rot_z(q):
    """Third column of R(q), (2): the thrust direction in the world."""
    q0, q1, q2, q3 = q
    return (2 * (q0 * q2 + q1 * q3), 2 * (q2 * q3 - q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3)


def axis_angle_quat(axis, angle):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    s = math.sin(angle / 2)
    return (math.cos(angle / 2), a[0] * s, a[1] * s, a[2] * s)


class Plant:
    """Rigid-body multicopter (7)-(10), (3); optional drag (29)-(30); optional Crazyflie motors.

    motors=None: thrust and torque act directly (ideal actuators, the paper's Section 4 simulation).
    motors="cf": the firmware's force-torque mixing and cap, 4 x 0.12 N, then a first-order lag tau_m [s].
    """

    def __init__(self, mass, J, drag=0.0, motors=None, tau_m=0.0):
        self.m = mass
        self.J = tuple(J)
        self.drag = drag
        self.motors = motors
        self.tau_m = tau_m
        self.p = [0.0, 0.0, 0.0]
        self.v = [0.0, 0.0, 0.0]
        self.q = (1.0, 0.0, 0.0, 0.0)
        self.w = [0.0, 0.0, 0.0]
        self.f = [mass * G / 4] * 4          # motor forces, N
        self.T_ideal = mass * G
        self.tau_ideal = (0.0, 0.0, 0.0)
        self.f_cmd = list(self.f)
        self.capped = 0                       # ticks on which the firmware's cap acted
        self.max_cmd = 0.0                    # largest uncapped motor command, N

    # -- actuators ----------------------------------------------------------------------------------------------
    def command(self, T, tau):
        if self.motors is None:
            self.T_ideal, self.tau_ideal = T, tuple(tau)
            return
        r = 0.25 / CF_ARM * tau[0]
        pch = 0.25 / CF_ARM * tau[1]
        t = 0.25 * T
        y = 0.25 * tau[2] / CF_THRUST2TORQUE
        raw = [t - r - pch - y, t - r + pch + y, t + r + pch - y, t + r - pch + y]
        pwm = [max(0.0, f) / CF_THRUST_MAX * 65535 for f in raw]
        hi = max(pwm)
        self.max_cmd = max(self.max_cmd, max(raw))
        if hi > 65535:
            self.capped += 1
            pwm = [max(0.0, x - (hi - 65535)) for x in pwm]
        self.f_cmd = [x / 65535 * CF_THRUST_MAX for x in pwm]
        if self.tau_m <= 0.0:
            self.f = list(self.f_cmd)

    def wrench(self, f):
        if self.motors is None:
            return self.T_ideal, self.tau_ideal
        T = f[0] + f[1] + f[2] + f[3]
        tx = CF_ARM * (f[2] + f[3] - f[0] - f[1])
        ty = CF_ARM * (f[1] + f[2] - f[0] - f[3])
        tz = CF_THRUST2TORQUE * (f[1] + f[3] - f[0] - f[2])
        return T, (tx, ty, tz)

    # -- dynamics -----------------------------------------------------------------------------------------------
    def deriv(self, x):
        p, v, q, w, f = x
        T, tau = self.wrench(f)
        zb = rot_z(q)
        sp = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
        kd = self.drag * sp / self.m
        a = [zb[0] * T / self.m - kd * v[0],                                   # (7), (29)-(30)
             zb[1] * T / self.m - kd * v[1],
             zb[2] * T / self.m - G - kd * v[2]]
        Jx, Jy, Jz = self.J
        wd = [((Jy - Jz) * w[1] * w[2] + tau[0]) / Jx,                         # (10)
              ((Jz - Jx) * w[2] * w[0] + tau[1]) / Jy,
              ((Jx - Jy) * w[0] * w[1] + tau[2]) / Jz]
        qd = quat_mul(q, (0.0, w[0], w[1], w[2]))                              # (3)
        qd = tuple(0.5 * c for c in qd)
        if self.motors is not None and self.tau_m > 0.0:
            fd = [(c - fi) / self.tau_m for c, fi in zip(self.f_cmd, f)]
        else:
            fd = [0.0] * 4
        return v, a, qd, wd, fd

    def step(self, dt):
        def add(x, k, h):
            return [[xi + h * ki for xi, ki in zip(xa, ka)] for xa, ka in zip(x, k)]
        x0 = (self.p, self.v, self.q, self.w, self.f)
        k1 = self.deriv(x0)
        k2 = self.deriv(add(x0, k1, dt / 2))
        k3 = self.deriv(add(x0, k2, dt / 2))
        k4 = self.deriv(add(x0, k3, dt))
        out = []
        for xa, a, b, c, d in zip(x0, k1, k2, k3, k4):
            out.append([xi + dt / 6 * (ai + 2 * bi + 2 * ci + di) for xi, ai, bi, ci, di in zip(xa, a, b, c, d)])
        self.p, self.v, q, self.w, f = out
        n = math.sqrt(sum(c * c for c in q))
        self.q = tuple(c / n for c in q)
        self.f = f if (self.motors is not None and self.tau_m > 0.0) else self.f


# ---------------------------------------------------------------------------------------------------------------
# reference trajectories: (pos, vel, acc, jerk, snap, yaw, yaw_rate, yaw_acc) at time t

def _septic(s):
    """Rest-to-rest blend b(s), s in [0, 1], zero 1st-3rd derivatives at both ends; returns b and d^k b/ds^k."""
    s = min(max(s, 0.0), 1.0)
    b = 35 * s**4 - 84 * s**5 + 70 * s**6 - 20 * s**7
    b1 = 140 * s**3 - 420 * s**4 + 420 * s**5 - 140 * s**6
    b2 = 420 * s**2 - 1680 * s**3 + 2100 * s**4 - 840 * s**5
    b3 = 840 * s - 5040 * s**2 + 8400 * s**3 - 4200 * s**4
    b4 = 840 - 10080 * s + 25200 * s**2 - 16800 * s**3
    return b, b1, b2, b3, b4


def _segment(t, t0, t1, a, b):
    T = t1 - t0
    s = (t - t0) / T
    if s <= 0.0 or s >= 1.0:
        d = [0.0] * 4
        bb = 0.0 if s <= 0.0 else 1.0
    else:
        bb, *d = _septic(s)
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    delta = b - a
    out = [a + bb * delta]
    for k in range(4):
        out.append(delta * d[k] / T ** (k + 1))
    return out


def paper_trajectory(t):
    """Section 4.2: from [1.8, 2.27, 0.6] at 0 s, hover at [2.9, 3, 1.2] for 6 <= t <= 14 s, [3.6, 2, 0.6] at 20 s.
    The paper does not print the shape between the way points; here each leg is a rest-to-rest septic."""
    if t < 6.0:
        pos, vel, acc, jerk, snap = _segment(t, 0.0, 6.0, [1.8, 2.27, 0.6], [2.9, 3.0, 1.2])
    else:
        pos, vel, acc, jerk, snap = _segment(t, 14.0, 20.0, [2.9, 3.0, 1.2], [3.6, 2.0, 0.6])
    return pos, vel, acc, jerk, snap, 0.0, 0.0, 0.0


def hover_at(p, yaw=0.0):
    def ref(t):
        z = np.zeros(3)
        return np.asarray(p, float), z, z, z, z, yaw, 0.0, 0.0
    return ref


def yaw_spin(p, turns=2.0, t0=1.0, t1=9.0):
    """Hover at p while the yaw goes smoothly through `turns` full turns (2 turns = 720 deg)."""
    def ref(t):
        z = np.zeros(3)
        y = _segment(t, t0, t1, [0.0], [2 * math.pi * turns])
        return np.asarray(p, float), z, z, z, z, float(y[0][0]), float(y[1][0]), float(y[2][0])
    return ref


def circle(center, radius, period, yaw):
    w = 2 * math.pi / period

    def ref(t):
        c = np.asarray(center, float)
        ph = w * t
        cs, sn = math.cos(ph), math.sin(ph)
        pos = c + radius * np.array([cs, sn, 0.0])
        vel = radius * w * np.array([-sn, cs, 0.0])
        acc = -radius * w**2 * np.array([cs, sn, 0.0])
        jerk = radius * w**3 * np.array([sn, -cs, 0.0])
        snap = radius * w**4 * np.array([cs, sn, 0.0])
        return pos, vel, acc, jerk, snap, yaw, 0.0, 0.0
    return ref


# ---------------------------------------------------------------------------------------------------------------

class Result:
    def __init__(self):
        self.t, self.pos, self.ref, self.q, self.yaw_ref = [], [], [], [], []
        self.thrust, self.torque, self.status = [], [], []
        self.recentred = 0
        self.nonfinite = 0

    def finish(self):
        for k in ("t", "pos", "ref", "q", "yaw_ref", "thrust", "torque", "status"):
            setattr(self, k, np.asarray(getattr(self, k)))
        return self

    def pos_err(self):
        return np.linalg.norm(self.pos - self.ref, axis=1)

    def yaw_err(self):
        yaw = 2 * np.arctan2(self.q[:, 3], self.q[:, 0])
        d = yaw - self.yaw_ref
        return np.abs((d + np.pi) % (2 * np.pi) - np.pi)


def make_controller(precision, profile="crazyflie", **overrides):
    ffi, lib = bindings.load(precision)
    p = ffi.new("fqc_params_t *")
    getattr(lib, f"fqc_params_{profile}")(p)
    for k, v in overrides.items():
        if isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                getattr(p, k)[i] = x
        else:
            setattr(p, k, v)
    s = ffi.new("fqc_state_t *")
    lib.fqc_init(s, p)
    return ffi, lib, s


def run(precision, traj, duration, plant, profile="crazyflie", start=None, stagger=True, single_rate=False,
        **overrides):
    """Fly `traj` for `duration` s. start: dict(pos, q, w, v) of the initial state (default: on the reference).

    single_rate: both laws on every 1 ms tick (the paper profile: its Simulink model evaluates the controller
    at every solver step, i.e. practically in continuous time).
    """
    ffi, lib, s = make_controller(precision, profile, **overrides)
    ref = ffi.new("fqc_reference_t *")
    meas = ffi.new("fqc_measurement_t *")
    out = ffi.new("fqc_output_t *")
    p0 = traj(0.0)
    plant.p = list(p0[0])
    plant.v = list(p0[1])
    if start:
        plant.p = list(np.asarray(start.get("pos", plant.p), float))
        plant.v = list(np.asarray(start.get("v", plant.v), float))
        plant.q = tuple(start.get("q", plant.q))
        plant.w = list(start.get("w", plant.w))
    if stagger:
        s.p.att_phase = 0.001
        assert lib.fqc_set_params(s, ffi.addressof(s.p)) == 0
    res = Result()
    dt = 0.001
    n = int(round(duration / dt))
    for k in range(1, n + 1):
        t = k * dt
        do_pos = (k % 10 == 1) if not single_rate else True
        do_att = (k % 2 == 0) if not single_rate else True
        if do_pos or do_att:
            for i in range(3):
                meas.pos[i] = plant.p[i]
                meas.vel[i] = plant.v[i]
                meas.omega[i] = plant.w[i]
            for i in range(4):
                meas.q[i] = plant.q[i]
        if do_pos:
            pos, vel, acc, jerk, snap, yaw, yr, ya = traj(t)
            for i in range(3):
                ref.pos[i], ref.vel[i], ref.acc[i], ref.jerk[i], ref.snap[i] = pos[i], vel[i], acc[i], jerk[i], snap[i]
            ref.yaw, ref.yaw_rate, ref.yaw_acc = yaw, yr, ya
            # the acceleration feedback's measurement: xi_ddot now (an ideal accelerometer, gravity removed)
            meas.acc = list(plant.deriv((plant.p, plant.v, plant.q, plant.w, plant.f))[1])
            st = lib.fqc_position_step(s, ref, meas)
            if st & lib.FQC_ST_RECENTRED:
                res.recentred += 1
        if do_att:
            lib.fqc_attitude_step(s, meas, out)
            T = out.thrust
            tau = (out.torque[0], out.torque[1], out.torque[2])
            if not all(math.isfinite(x) for x in (T, *tau)):
                res.nonfinite += 1
            plant.command(T, tau)
            res.thrust.append(T)
            res.torque.append(tau)
            res.status.append(out.status)
        plant.step(dt)
        if k % 10 == 0:
            r = traj(t)
            res.t.append(t)
            res.pos.append(list(plant.p))
            res.ref.append(list(r[0]))
            res.q.append(plant.q if plant.q[0] >= 0 else tuple(-c for c in plant.q))
            res.yaw_ref.append(r[5])
    return res.finish()


def attitude_of(acc, yaw):
    """The attitude that produces acc (gravity not included) at heading yaw: swing(n) (x) twist(yaw)."""
    n = np.array([acc[0], acc[1], acc[2] + G])
    n /= np.linalg.norm(n)
    ax = np.cross([0.0, 0.0, 1.0], n)
    s = np.linalg.norm(ax)
    twist = axis_angle_quat([0, 0, 1], yaw)
    if s < 1e-12:
        return twist
    return quat_mul(axis_angle_quat(ax, math.atan2(s, n[2])), twist)


def cf_plant(tau_m):
    return Plant(0.029, (16.571710e-6, 16.655602e-6, 29.261652e-6), motors="cf", tau_m=tau_m)


# ---------------------------------------------------------------------------------------------------------------
# tests

def test_paper_profile_reproduces_the_paper_simulation():
    """Section 4.2: paper parameters and Table 1 gains, drag (30) in the plant only, one 10 ms loop, q3_r = 0,
    numerical differentiation: 'without any noticeable tracking errors'."""
    plant = Plant(0.025, (4.856e-3, 4.856e-3, 8.801e-3), drag=PAPER_DRAG)
    res = run("double", paper_trajectory, 20.0, plant, profile="paper", stagger=False, single_rate=True)
    err = res.pos_err()
    assert res.nonfinite == 0
    assert err.max() < 0.02, f"max position error {err.max():.4f} m"
    assert np.all(res.status & 1 == 0)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("tau_m", [0.0, 0.02, 0.05])
def test_crazyflie_flies_the_paper_trajectory_within_motor_limits(precision, tau_m):
    plant = cf_plant(tau_m)
    res = run(precision, paper_trajectory, 20.0, plant)
    err = res.pos_err()
    assert res.nonfinite == 0
    assert err.max() < 0.01, f"max position error {err.max():.4f} m with motor lag {tau_m} s"
    assert plant.capped == 0, "the firmware's motor cap acted"
    assert plant.max_cmd <= CF_THRUST_MAX
    assert res.yaw_err().max() < math.radians(2)


@pytest.mark.parametrize("tau_m", [0.0, 0.02, 0.05])
def test_crazyflie_recovers_from_a_disturbed_start(tau_m):
    """0.2 m off (and 0.1 m in y, z), 10 deg tilted, spinning (body rates 3, -2, 5 rad/s), hover reference."""
    plant = cf_plant(tau_m)
    q0 = axis_angle_quat([1.0, 1.0, 0.0], math.radians(10))
    start = dict(pos=[1.2, 0.9, 1.1], q=q0, w=[3.0, -2.0, 5.0])
    res = run("float", hover_at([1.0, 1.0, 1.0]), 8.0, plant, start=start)
    err = res.pos_err()
    assert res.nonfinite == 0
    assert err.max() < 0.45
    assert err[-1] < 0.015, f"not converged: {err[-1]:.4f} m after 8 s"
    assert np.all(np.diff(err[-200:]) < 1e-4), "the error must decrease over the last 2 s"
    assert res.yaw_err()[-100:].max() < math.radians(1)
    assert plant.capped < 100, "the motor cap may act only briefly while the spin is stopped"


@pytest.mark.parametrize("precision", PRECISIONS)
def test_yaw_spin_720_degrees_at_hover(precision):
    plant = cf_plant(0.02)
    res = run(precision, yaw_spin([0.0, 0.0, 1.0], turns=2.0, t0=1.0, t1=9.0), 11.0, plant)
    assert res.nonfinite == 0
    assert res.recentred >= 20, "the chart should follow the heading through 720 deg"
    assert res.pos_err().max() < 0.03
    assert res.yaw_err().max() < math.radians(8)
    assert res.yaw_err()[-50:].max() < math.radians(1)


@pytest.mark.parametrize("yaw", [0.0, math.pi, -3.0])
def test_circle_at_any_yaw(yaw):
    """A 0.5 m circle in 4 s flown facing yaw 0 and 180 deg: the same tracking (the chart removes the q0 = 0
    singularity of the paper's coordinates at yaw 180 deg)."""
    plant = cf_plant(0.02)
    traj = circle([0.0, 0.0, 1.0], 0.5, 4.0, yaw)
    res = run("float", traj, 8.0, plant, start=dict(q=attitude_of(traj(0.0)[2], yaw)))
    assert res.nonfinite == 0
    err = res.pos_err()
    assert err.max() < 0.03, f"yaw {yaw}: max error {err.max():.4f} m"
    assert res.yaw_err().max() < math.radians(3)
