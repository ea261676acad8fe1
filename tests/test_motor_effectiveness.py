"""Each motor's effectiveness, estimated by the app in flight (fq_app_motors.c, design note 'Motor
effectiveness'; generated: fq_motor_gain_step from symbolic/steps.py motor_gain_update): the step against an
independent transcription of what it is (the firmware's mixing inverted), and the estimate in closed loop on the
firmware path (the app on crazyflie21-white, 20 ms lag) against the vehicle's drawn motor gains and, with a CG
offset, against the pattern the torque balance about the offset centre of gravity predicts.

Measured (`flatquat simulate --profile crazyflie --vehicle crazyflie21-white --set motor_lag=0.02 --scenario hover
--set cg_offset=0,0,0 --motor-fault 2 0.7 0 1e9 --seed 0`, and seed 1; the line "the app's estimates at the end"):
with M2 at 70 % the estimate is within 0.004 of the drawn gains (normalised to mean 1) on seeds 0 and 1; without a
fault within 0.004; with the CG 5 mm forward M1 and M4 read 0.79-0.87 and M2 and M3 1.13-1.18 (seeds 0, 1)."""
from __future__ import annotations

import numpy as np
import pytest

from flatquat.codegen import bindings
from flatquat.sim.simulation import SimOptions, simulate
from flatquat.vehicles import crazyflie21

# The firmware's mixing (power_distribution_quadrotor.c, powerDistributionForceTorque), written here from its
# source: motor i's thrust = T/4 + SX[i] tau_x / (4 a) + SY[i] tau_y / (4 a) + SZ[i] tau_z / (4 c),
# a = ARM_LENGTH / sqrt(2), c = THRUST2TORQUE; M1 front right, M2 back right, M3 back left, M4 front left.
SX = np.array([-1.0, -1.0, 1.0, 1.0])
SY = np.array([-1.0, 1.0, 1.0, -1.0])
SZ = np.array([-1.0, 1.0, -1.0, 1.0])
V = crazyflie21.VEHICLE
ARM, T2T = V.arm_xy * np.sqrt(2.0), V.thrust2torque   # m: platform_defaults_cf2.h ARM_LENGTH, THRUST2TORQUE


def transcription(J, ki, int_q, thrust, eta, arm, t2t, tau, dt):
    """One step, from the principle: the motors' thrusts eta_i f_i balance (no torque) only when they are equal,
    with f the commands the held torque 2 J K_i,q int_q adds through the mixing; eta_i then is proportional to
    1 / f_i (the share clamped to +-1/2 of the hover's), normalised to mean 1, then low-passed."""
    a = arm / np.sqrt(2.0)
    held = 2.0 * np.asarray(J) * np.asarray(ki) * np.asarray(int_q)
    f = thrust / 4.0 + (SX * held[0] / a + SY * held[1] / a + SZ * held[2] / t2t) / 4.0
    share = np.clip((f - thrust / 4.0) / (thrust / 4.0), -0.5, 0.5)
    target = 1.0 / (1.0 + share)
    target /= target.mean()
    return np.clip(eta + dt / (dt + tau) * (target - eta), 0.5, 1.5)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_step_is_the_mixing_inverted(precision):
    ffi, lib = bindings.load(precision)
    p = ffi.new("fqc_params_t *")
    lib.fqc_params_crazyflie(p)
    rng = np.random.default_rng(7)
    tol = 1e-12 if precision == "double" else 3e-6
    for _ in range(200):
        int_q = rng.normal(0.0, 0.01, 3)
        thrust = rng.uniform(0.1, 0.45)
        eta = rng.uniform(0.6, 1.4, 4)
        tau = rng.uniform(0.2, 5.0)
        out = ffi.new("fq_real[4]")
        lib.fq_motor_gain_step(p, list(int_q), thrust, list(eta), 1.0, ARM, T2T, tau, out)
        want = transcription(list(p.J), list(p.ki_q), int_q, thrust, eta, ARM, T2T, tau, p.dt_pos)
        assert np.allclose(list(out), want, rtol=0, atol=tol), (list(out), want)
        lib.fq_motor_gain_step(p, list(int_q), thrust, list(eta), 0.0, ARM, T2T, tau, out)   # off: held
        assert list(out) == pytest.approx(list(eta), abs=tol)


def hover(seed, t_end=20.0, app_params=(), **vo):
    return simulate(SimOptions(profile="crazyflie", vehicle="crazyflie21-white", motor_lag=0.02, seed=seed,
                               scenario="hover", t_end=t_end, vehicle_overrides=vo, app_params=app_params))[1]


def relative(g):
    g = np.asarray(g, dtype=float)
    return g / g.mean()


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_a_worn_motor_is_found(seed):
    """M2 at 70 % from take-off, the CG centred: the estimate is the motors' drawn gains with M2's loss, to 0.015
    (measured 0.004); the mass estimate carries the common part (the thrust lost)."""
    m = hover(seed, cg_offset=(0.0, 0.0, 0.0), motor_fault=(1, 0.7, 0.0, 1e9))
    est = np.array(m["app_estimates"]["motor_effectiveness"])
    truth = relative(np.array(m["draws"]["motor_gain"]) * [1.0, 0.7, 1.0, 1.0])
    assert np.max(np.abs(est - truth)) <= 0.015, (est, truth)
    assert np.argmin(est) == 1


@pytest.mark.slow
def test_a_cg_offset_shows_as_the_pattern_of_its_torque():
    """The CG 5 mm forward, no fault: the estimate is what the torque balance about the offset centre of gravity
    predicts (the motors' thrusts F with sum W, no roll, pitch or yaw torque about the CG; the commands F_i / g_i;
    the estimate proportional to g_i / F_i), to 0.02: the two front motors low, no single motor."""
    cx = 0.005
    m = hover(1, cg_offset=(cx, 0.0, 0.0))
    est = np.array(m["app_estimates"]["motor_effectiveness"])
    g = np.array(m["draws"]["motor_gain"])
    a = V.arm_xy
    x, y = a * np.array([1.0, -1.0, -1.0, 1.0]), a * np.array([-1.0, -1.0, 1.0, 1.0])   # M1..M4 (body, m)
    A = np.array([np.ones(4), y, -(x - cx), SZ])   # sum F; tau_x, tau_y about the CG; yaw (per c)
    F = np.linalg.solve(A, [1.0, 0.0, 0.0, 0.0])
    want = relative(g / F)
    assert np.max(np.abs(est - want)) <= 0.02, (est, want)
    assert est[0] < 0.9 and est[3] < 0.9 and est[1] > 1.1 and est[2] > 1.1


@pytest.mark.slow
def test_noise_does_not_move_it_and_etaTau_0_holds_it():
    """A minute of hover with 2 m/s^2 of accelerometer noise and 0.5 m/s^2 of bias, no fault, the CG centred: the
    estimate stays within 0.01 of the drawn gains; PARAM etaTau = 0 holds it at its initial 1."""
    m = hover(1, t_end=60.0, cg_offset=(0.0, 0.0, 0.0), acc_noise=2.0, acc_bias=0.5)
    est = np.array(m["app_estimates"]["motor_effectiveness"])
    assert np.max(np.abs(est - relative(m["draws"]["motor_gain"]))) <= 0.01, est
    held = hover(1, t_end=5.0, app_params=(("etaTau", 0.0),), motor_fault=(1, 0.7, 0.0, 1e9))
    assert held["app_estimates"]["motor_effectiveness"] == [1.0] * 4
