"""The attitude layer rejects steady torques (fq_controller.c, design note 'Attitude layer'; vehicles/design.py):
on the firmware path (the app itself, its PARAM defaults) with the centre of gravity 5 mm off centre and
one motor at 85 % of its thrust (the worst steady torque the design takes), the hover has no limit cycle, recovers
from the take-off transient (the disturbance acts from t = 0, the integrators start at 0), the figure-eight stays
tracked where the weak motor has the thrust for it, and nothing is ever non-finite.

The former attitude layer (PD poles 15 rad/s / 0.9) fails every bound here: in these hovers it limit-cycled at ~1.3
Hz with 30-35 deg of attitude error RMS and 0.17-7 m of position error RMS on crazyflie21 (35 deg, 1.3 m on the
ideal vehicle), and lost the figure-eight (2-25 m).

Bounds: on the ideal vehicle (no sensor noise, bias, delay, spread or sag: what the attitude layer does by itself)
the robust profile's targets (studies/targets.py), attitude error RMS <= 1 deg and hover <= 3 mm (measured 0.04
deg, 0.7-0.8 mm), and no oscillation left after 6 s. On crazyflie21 the attitude error RMS in hover is 0.7 deg and
the position error 1.1 mm (the position loop's disturbance estimate keeps the accelerometer noise out of the
reference: passing it in gave 1.5 deg and 4 mm); most of what is left is the state estimate's noise through (20)
into the reference. The bound there is "no limit cycle": attitude error RMS below 2.5 deg, no tilt beyond 8 deg,
position error RMS below 6 mm. The figure-eight's bound is the robust profile's target, 20 mm (measured 6.8-8.7
mm).
"""
from __future__ import annotations

import numpy as np
import pytest

from flatquat.sim.firmware import Draws
from flatquat.sim.metrics import attitude_error_deg
from flatquat.sim.params import vehicle
from flatquat.sim.simulation import SimOptions, simulate

pytestmark = pytest.mark.slow

S2 = 0.005 / np.sqrt(2.0)
# (CG offset [m, body frame], weak motor): the offset along each body axis and the diagonals, each motor once
CASES = [((0.005, 0.0, 0.0), 0), ((0.0, -0.005, 0.0), 1), ((-S2, S2, 0.0), 2), ((S2, S2, 0.0), 3)]
IDS = ["cg+x_m1", "cg-y_m2", "cg-x+y_m3", "cg+x+y_m4"]


def fly(scenario, vehicle, cg, motor, lag=0.02, seed=1):
    return simulate(SimOptions(profile="crazyflie", scenario=scenario, period=4.0, vehicle=vehicle, seed=seed,
                               motor_lag=lag, vehicle_overrides={"cg_offset": cg,
                                                                 "motor_fault": (motor, 0.85, 0.0, 1e9)}))


def error_norm(run):
    return np.linalg.norm(run.pos - run.ref.pos, axis=1)


def within_after(run, bound):
    """The time after which the position error stays within `bound` [s] (0 if always)."""
    out = np.nonzero(error_norm(run) > bound)[0]
    return float(run.t[out[-1]]) if len(out) else 0.0


@pytest.mark.parametrize("cg, motor", CASES, ids=IDS)
def test_hover_on_the_ideal_vehicle_meets_the_targets(cg, motor):
    """Ideal vehicle, CG 5 mm + one motor at 85 %: attitude error RMS <= 1 deg, hover <= 3 mm RMS (scored from
    2 s), back within 3 mm of the setpoint 2.5 s after the take-off transient (1.96-2.04 s measured: the weak motor's
    thrust deficit, constant from the start, is the integral term's, as the disturbance estimate leaves its slow
    part to it; with the position-level estimate subtracting it whole, 1.2-1.4 s), no oscillation after 6 s."""
    run, m = fly("hover", "ideal", cg, motor)
    assert m["finite"] and np.all(np.isfinite(run.wrench_cmd))
    assert m["rms_att_err_deg"] <= 1.0, m["rms_att_err_deg"]
    assert m["rms_pos_err_norm_m"] <= 0.003, m["rms_pos_err_norm_m"]
    assert within_after(run, 0.003) < 2.5
    late = run.t >= 6.0
    att = attitude_error_deg(run.q[late], run.q_ref[late])
    assert np.ptp(att) < 0.1 and np.ptp(error_norm(run)[late]) < 1e-3      # settled: no limit cycle


@pytest.mark.parametrize("cg, motor", CASES, ids=IDS)
def test_hover_on_crazyflie21_has_no_limit_cycle(cg, motor):
    """crazyflie21 (its noise, biases, delay, spread, sag), CG 5 mm + one motor at 85 %: attitude error RMS below
    2.5 deg, tilt below 8 deg, position error RMS below 6 mm; the take-off transient peaks below 35 mm and is
    within 10 mm after 1 s (measured 24-27 mm, 0.6 s), after 2 s the noise keeps the error below 15 mm (10 mm)."""
    run, m = fly("hover", "crazyflie21", cg, motor)
    assert m["finite"] and np.all(np.isfinite(run.wrench_cmd))
    assert m["rms_att_err_deg"] < 2.5, m["rms_att_err_deg"]
    assert m["max_tilt_deg"] < 8.0, m["max_tilt_deg"]
    assert m["rms_pos_err_norm_m"] < 0.006, m["rms_pos_err_norm_m"]
    e = error_norm(run)
    assert e.max() < 0.035
    assert np.any((e < 0.010) & (run.t > 0.3) & (run.t < 1.0))
    assert e[run.t >= 2.0].max() < 0.015


@pytest.mark.parametrize("cg, motor", CASES[:2], ids=IDS[:2])
def test_hover_with_50_ms_of_motor_lag(cg, motor):
    """The same on crazyflie21 with the motors lagging by 50 ms (the design's worst case): still no limit cycle."""
    run, m = fly("hover", "crazyflie21", cg, motor, lag=0.05)
    assert m["finite"]
    assert m["rms_att_err_deg"] < 3.0 and m["max_tilt_deg"] < 10.0, m
    assert m["rms_pos_err_norm_m"] < 0.006, m["rms_pos_err_norm_m"]


def weak_motor_load(cg, motor, seed=1, thrust=0.324, weak=0.85):
    """The largest motor command over THRUST_MAX when the vehicle produces `thrust` [N] (the figure-eight T = 4 s
    peaks at 0.324 N, feasibility report) and the torque that cancels the CG offset's -c x (T e_z), with the
    seed's motor spread and `motor` at `weak` of its thrust (the firmware's allocation: m1 = T - R - P - Y,
    m2 = T - R + P + Y, m3 = T + R + P - Y, m4 = T + R - P + Y, roll/pitch arm 0.707 ARM_LENGTH)."""
    v = vehicle("crazyflie21")
    gain = np.array(Draws.of(v, seed).motor_gain)
    gain[motor] *= weak
    arm = 0.707106781 * v.arm_length
    tx, ty = cg[1] * thrust, -cg[0] * thrust
    f = thrust / 4 + np.array([-1, -1, 1, 1]) * tx / (4 * arm) + np.array([-1, 1, 1, -1]) * ty / (4 * arm)
    return float(np.max(f / gain) / v.thrust_max)


ALL_CASES = [(cg, motor) for cg in ((0.005, 0.0, 0.0), (-0.005, 0.0, 0.0), (0.0, 0.005, 0.0), (0.0, -0.005, 0.0),
                                    (S2, S2, 0.0), (-S2, S2, 0.0), (S2, -S2, 0.0), (-S2, -S2, 0.0))
             for motor in range(4)]


def test_figure_eight_with_a_cg_offset_and_a_weak_motor():
    """Figure-eight T = 4 s, CG 5 mm along each body axis and diagonal, each motor at 85 % in turn (32 flights):
    crazyflie21-white (the realistic vehicle with the white-noise estimate the target was set on: with the fitted
    motion-capture filter's error, crazyflie21's own, the figure-eight is at 56 mm whatever the faults, the
    estimate's) within the robust profile's target of 20 mm RMS (scored over the full-speed laps) and attitude
    error below 3 deg, the ideal vehicle below 6 mm (measured 6.8-8.7 mm, 1.6-2.9 deg; 4.0-5.0 mm), also where the
    weak motor has less than 5 % of its thrust left at the reference's peak thrust with the CG offset's torque
    cancelled (CG towards the weak motor: 97 % and 98.5 % of its thrust before any manoeuvring torque: 8.7 and 8.0
    mm). A disturbance estimate that passes the accelerometer noise into the reference loses those two on
    crazyflie21 (0.3-0.4 m): the noise, through K_d,q into the torque, saturates that motor."""
    loads = [weak_motor_load(cg, motor) for cg, motor in ALL_CASES]
    assert sum(x > 0.95 for x in loads) == 2 and max(loads) < 0.99
    for cg, motor in ALL_CASES:
        _, m = fly("figure8", "crazyflie21-white", cg, motor)
        assert m["finite"], (cg, motor)
        assert m["rms_pos_err_norm_m"] <= 0.020, (cg, motor, m["rms_pos_err_norm_m"])
        assert m["rms_att_err_deg"] < 3.0, (cg, motor, m["rms_att_err_deg"])
        _, m = fly("figure8", "ideal", cg, motor)
        assert m["finite"], (cg, motor)
        assert m["rms_pos_err_norm_m"] < 0.006, (cg, motor, m["rms_pos_err_norm_m"])