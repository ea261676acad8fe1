"""The simulation model: its Python transcription (tests/plant_reference.py) against the paper's equations, the
integrator's order and norm, (29)-(30), (10), the Crazyflie allocation and its limits (sim/allocation.py); then
the simulator's C plant (sim/csrc/fqs_plant.c) against that transcription step by step."""
import math

import numpy as np
import pytest

from flatquat.sim.allocation import clip_motors, motors_from_wrench, saturate_wrench, wrench_from_motors
from flatquat.sim.params import PlantParams, Push, crazyflie_plant, paper_plant, paper_pushes
from flatquat.sim.rotation import quat_exp, quat_mul
from plant_reference import Plant


def _free_spin(h, T=2.0):
    p = PlantParams(mass=1.0, J=(1.0, 2.0, 3.5), drag=False)
    pl = Plant(p)
    z, q = pl.initial_state((0, 0, 0), omega=(1.0, 2.0, -3.0))
    z[9] = 0.0
    n = int(round(T / h))
    norm_dev = 0.0
    for i in range(n):
        z, q = pl.step(i * h, z, q, (0, 0, 0, 0), h)
        norm_dev = max(norm_dev, abs(math.sqrt(sum(x * x for x in q)) - 1.0))
    return np.array(z), np.array(q), norm_dev, p


def test_rk4_on_the_sphere_is_fourth_order_and_norm_preserving():
    _, q_ref, _, _ = _free_spin(1e-4)
    errs = []
    for h in (0.04, 0.02, 0.01):
        _, q, dev, _ = _free_spin(h)
        errs.append(np.abs(q - q_ref).max())
        assert dev < 1e-13                      # |q| = 1 to rounding, no renormalisation
    ratios = [errs[i] / errs[i + 1] for i in range(2)]
    assert all(r > 12 for r in ratios), ratios    # 2^4 = 16 for a fourth-order method


def test_torque_free_rotation_conserves_energy_and_momentum():
    z, q, _, p = _free_spin(0.005)
    w0 = np.array([1.0, 2.0, -3.0])
    J = np.array(p.J)
    w = z[6:9]
    assert 0.5 * w @ (J * w) == pytest.approx(0.5 * w0 @ (J * w0), rel=1e-9)
    R = _rot(q)
    np.testing.assert_allclose(R @ (J * w), J * w0, atol=1e-8)   # world-frame angular momentum


def _rot(q):
    q0, q1, q2, q3 = q
    return np.array([[1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q0 * q2 + q1 * q3)],
                     [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
                     [2 * (q1 * q3 - q0 * q2), 2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1**2 + q2**2)]])


def test_translational_model_with_drag_matches_29_30():
    p = paper_plant()
    pl = Plant(p)
    q = quat_exp((0.1, -0.2, 0.3))
    z = [0, 0, 0, 1.0, -2.0, 0.5, 0.1, 0.2, 0.3, 0, 0, 0, 0]
    T, tau = 0.3, (1e-3, -2e-3, 5e-4)
    zd, _ = pl.deriv(0.0, z, q, (T, *tau))
    v = np.array(z[3:6])
    F_D = -0.5 * p.rho * p.CD * p.A * np.linalg.norm(v) * v                      # (30)
    acc = np.array([0, 0, -p.g]) + (_rot(q)[:, 2] * T + F_D) / p.mass           # (29)
    np.testing.assert_allclose(zd[3:6], acc, rtol=1e-13)
    J = np.array(p.J)
    w = np.array(z[6:9])
    np.testing.assert_allclose(zd[6:9], (np.array(tau) - np.cross(w, J * w)) / J, rtol=1e-13)   # (10)/(8)


def test_allocation_inverse_and_limits():
    p = crazyflie_plant()
    w = (0.3, 2e-4, -1e-4, 3e-5)
    m = motors_from_wrench(*w, p)
    np.testing.assert_allclose(wrench_from_motors(m, p), w, rtol=1e-12, atol=1e-15)
    # the firmware's motor order: roll torque raises m3, m4
    assert m[2] > m[0] and m[3] > m[1]
    # saturation: one motor over the limit lowers all together (attitude over altitude), none negative
    m2, sat = clip_motors((0.15, 0.10, 0.05, -0.01), p)
    assert sat and max(m2) == pytest.approx(p.thrust_max) and min(m2) >= 0.0
    assert m2[1] == pytest.approx(0.10 - 0.03)
    w_big, sat = saturate_wrench((1.0, 0, 0, 0), p)
    assert sat and w_big[0] == pytest.approx(4 * p.thrust_max)
    w_ok, sat = saturate_wrench(w, p)
    assert not sat and np.allclose(w_ok, w)


def test_motor_lag_is_first_order():
    p = crazyflie_plant(motor_lag=0.02, drag=False)
    pl = Plant(p)
    z, q = pl.initial_state((0, 0, 1))
    step = (z[9] + 0.05, 0, 0, 0)
    for i in range(20):                               # 20 ms = one time constant
        z, q = pl.step(i * 1e-3, z, q, step, 1e-3)
    frac = (z[9] - p.mass * p.g) / 0.05
    assert frac == pytest.approx(1 - math.exp(-1), rel=1e-6)


def test_push_gives_the_stated_impulse():
    p = paper_plant(drag=False)
    push = paper_pushes(p.mass)[1]
    pl = Plant(p, [push])
    z, q = pl.initial_state((0, 0, 1))
    h = 0.01
    for k in range(int(round(9.0 / h))):
        t = k * h
        z, q = pl.step(t, z, q, (p.mass * p.g, 0, 0, 0), h)
    dv = np.array(z[3:6])
    np.testing.assert_allclose(dv, np.array(push.force) * push.duration / p.mass, atol=1e-12)


def test_quaternion_exp_and_product():
    u = np.array([0.3, -0.4, 1.2])
    e = np.array(quat_exp(u))
    th = np.linalg.norm(u)
    np.testing.assert_allclose(e, np.r_[math.cos(th / 2), math.sin(th / 2) * u / th], rtol=1e-14)
    tiny = np.array(quat_exp((1e-8, 0, 0)))
    np.testing.assert_allclose(tiny, [1, 5e-9, 0, 0], rtol=1e-12)
    ab = quat_mul(quat_exp((0, 0, 0.5)), quat_exp((0, 0, 0.25)))
    np.testing.assert_allclose(ab, quat_exp((0, 0, 0.75)), atol=1e-15)


def test_c_plant_equals_python_plant():
    from flatquat.sim import cloop as cl
    ffi, lib = cl.load("double")
    rng = np.random.default_rng(0)
    for pp in (paper_plant(), crazyflie_plant(motor_lag=0.02), crazyflie_plant()):
        pushes = paper_pushes(pp.mass) + [Push(7.5, (0.0, 0.0, 0.3), 0.2)]
        P = Plant(pp, pushes)
        cs = cl.plant_struct(ffi, pp, pushes)
        z, q = P.initial_state((1, 2, 3), vel=(0.5, -0.3, 0.2), omega=(0.3, -0.2, 1.0))
        st = ffi.new("fqs_state_t *")
        st.z, st.q = z, list(q)
        err = 0.0
        for k in range(1500):
            w = (pp.mass * pp.g * (1 + 0.5 * rng.standard_normal()), *(2e-4 * rng.standard_normal(3)))
            t = 7.4 + k * 1e-3
            z, q = P.step(t, z, q, w, 1e-3)
            lib.fqs_plant_step(cs, t, st, w, 1e-3)
            err = max(err, np.abs(np.array(z) - list(st.z)).max(), np.abs(np.array(q) - list(st.q)).max())
        assert err <= 1e-12, f"{pp.name}: C plant differs from Python plant by {err}"
