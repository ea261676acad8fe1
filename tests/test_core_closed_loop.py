"""Closed-loop tests of the controller core (firmware_shim/core) through the cffi bindings, float and double.

The loop, the trajectories and the plant are in tests/flight.py: the plant is the Python transcription the
simulator's C plant is held to (tests/plant_reference.py Plant, tested against the paper's equations in
tests/test_sim_plant.py), the paper vehicle
with the drag (30) and ideal actuators, or the Crazyflie with the firmware's motor allocation and cap and a
first-order motor lag; 1 kHz, the controller at the firmware's rates (attitude 500 Hz, position 100 Hz).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from flight import (CF_THRUST_MAX, PRECISIONS, attitude_of, axis_angle_quat, circle, crazyflie_vehicle, hover_at,
                    paper_trajectory, paper_vehicle, run, yaw_spin)

pytestmark = pytest.mark.slow   # closed-loop flights (make test-fast leaves them out)


def test_paper_profile_reproduces_the_paper_simulation():
    """Section 4.2: paper parameters and Table 1 gains, drag (30) in the plant only, one 10 ms loop, q3_r = 0,
    numerical differentiation: 'without any noticeable tracking errors'."""
    plant = paper_vehicle()
    res = run("double", paper_trajectory, 20.0, plant, profile="paper", stagger=False, single_rate=True)
    err = res.pos_err()
    assert res.nonfinite == 0
    assert err.max() < 0.02, f"max position error {err.max():.4f} m"
    assert np.all(res.status & 1 == 0)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("tau_m", [0.0, 0.02, 0.05])
def test_crazyflie_flies_the_paper_trajectory_within_motor_limits(precision, tau_m):
    plant = crazyflie_vehicle(tau_m)
    res = run(precision, paper_trajectory, 20.0, plant)
    err = res.pos_err()
    assert res.nonfinite == 0
    assert err.max() < 0.01, f"max position error {err.max():.4f} m with motor lag {tau_m} s"
    assert plant.capped == 0, "the firmware's motor cap acted"
    assert plant.max_cmd <= CF_THRUST_MAX
    assert res.yaw_err().max() < math.radians(2)


@pytest.mark.parametrize("tau_m", [0.0, 0.02, 0.05])
def test_crazyflie_recovers_from_a_disturbed_start(tau_m):
    """0.2 m off (and 0.1 m in y, z), 10 deg tilted, spinning (body rates 3, -2, 5 rad/s), hover reference. The
    firmware's motor cap acts while the spin is stopped: up to 100 attitude commands (0.2 s) with 0 and 20 ms of
    motor lag (measured 36 and 78); with 50 ms the profile's attitude layer (2.5 times the former torques for the
    same rates, transients damped 0.31 at that lag) keeps it acting on 328 commands (the former layer: 80, until
    0.35 s), so the bound there is 400. The largest error: 0.245 m (the start) with 0 and 20 ms; 0.60 m with 50 ms,
    as with the disturbance estimate off (0.59 m): a transient from the start is not trusted by the estimate before
    it has measured its noise (fq_controller.c, design note 'Disturbance estimate'; the estimate used whole gave
    0.41 m)."""
    plant = crazyflie_vehicle(tau_m)
    q0 = axis_angle_quat([1.0, 1.0, 0.0], math.radians(10))
    start = dict(pos=[1.2, 0.9, 1.1], q=q0, w=[3.0, -2.0, 5.0])
    res = run("float", hover_at([1.0, 1.0, 1.0]), 8.0, plant, start=start)
    err = res.pos_err()
    assert res.nonfinite == 0
    assert err.max() < (0.25 if tau_m < 0.05 else 0.65)
    assert err[-1] < 0.015, f"not converged: {err[-1]:.4f} m after 8 s"
    assert np.all(np.diff(err[-200:]) < 1e-4), "the error must decrease over the last 2 s"
    assert res.yaw_err()[-100:].max() < math.radians(1)
    assert plant.capped < (100 if tau_m < 0.05 else 400), "the motor cap may act only briefly while the spin is stopped"


@pytest.mark.parametrize("precision", PRECISIONS)
def test_yaw_spin_720_degrees_at_hover(precision):
    plant = crazyflie_vehicle(0.02)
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
    plant = crazyflie_vehicle(0.02)
    traj = circle([0.0, 0.0, 1.0], 0.5, 4.0, yaw)
    res = run("float", traj, 8.0, plant, start=dict(q=attitude_of(traj(0.0)[2], yaw)))
    assert res.nonfinite == 0
    err = res.pos_err()
    assert err.max() < 0.03, f"yaw {yaw}: max error {err.max():.4f} m"
    assert res.yaw_err().max() < math.radians(3)
