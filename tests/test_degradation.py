"""Degradation at the motors in the stated order, on the firmware path (the app itself, crazyflie21, 20 ms lag): the
combination of a CG 5 mm off along x, motor 1 at 85 % from the start, the vehicle 25 % heavier than the app's model
and accelerometer noise 1 m/s^2 (`flatquat simulate --profile crazyflie --scenario hover --set motor_lag=0.02 --set
cg_offset=5,0,0 --motor-fault 1 0.85 0 1e9 --set mass_scale=1.25 --set acc_noise=1 --seed N`).

The app's stages (fq_app_motors.c fqa_yaw_yield; LOG ctrlFq.stage, status bits FQC_ST_YAW_YIELD, FQC_ST_DESCENT):
the yaw torque gives way first, then, past the yaw-rate bound of 12 rad/s, the thrust (a level descent); roll and
pitch never. Whether the hover fits the motors is decided by the four motor thrusts the hover needs (thrust, roll,
pitch and yaw torque fix all four: `need`, the largest over the motors' THRUST_MAX after the seed's drawn gains and
the fault, below): over seeds 0-19 it fits in 1, 3, 8, 9, 14 (96.2-99.7 %), the others need 101.8-105.7 %.
Measured over those seeds: the five hold within 1.0-1.5 mm RMS (yaw rate <= 8 rad/s); the others spin up to the
bound and descend with the yaw rate at 12.1-12.3 rad/s and the tilt <= 8.6 deg after the first 0.5 s, at the
thrust's shortfall (sink 0.77-1.80 m/s after 10 s: at most 3 % above the speed at which the drag carries the
weight the motors cannot, with no yaw torque, which is the fastest any controller can make the descent slow). Before: a spin-up to 13.5-13.8 rad/s, tilts of 15-35 deg and a
fall at 1.7-2.5 m/s in 16 of the 20 seeds (seed 3 included)."""
from __future__ import annotations

import numpy as np
import pytest

from flatquat.sim.simulation import SimOptions, simulate
from flatquat.vehicles import crazyflie21

V = crazyflie21.VEHICLE
YAW_RATE_MAX = 12.0       # rad/s: the app's FQA_YAW_RATE_MAX
COMBINATION = {"cg_offset": (0.005, 0.0, 0.0), "motor_fault": (0, 0.85, 0.0, 1e9), "acc_noise": 1.0}
MASS_SCALE = 1.25


def fly(seed, scenario="hover", vehicle="crazyflie21"):
    return simulate(SimOptions(profile="crazyflie", vehicle=vehicle, motor_lag=0.02, seed=seed,
                               scenario=scenario, mass_scale=MASS_SCALE, vehicle_overrides=COMBINATION))


def need(draws) -> float:
    """The largest share of THRUST_MAX a motor's command needs in the steady hover: the allocation of
    power_distribution (thrust and three torques fix the four motors) for the weight, the CG's torque (either sign)
    and no yaw, each motor's thrust over its drawn gain (motor 1 also at 85 %)."""
    g = np.array(draws["motor_gain"]) * np.array([0.85, 1.0, 1.0, 1.0])
    w, a, k, cx = V.mass * MASS_SCALE * 9.81, V.arm_xy, V.thrust2torque, COMBINATION["cg_offset"][0]
    mix = np.array([[1, 1, 1, 1], [-a, -a, a, a], [-a, a, a, -a], [-k, k, -k, k]])
    return max(float(np.max(np.linalg.solve(mix, [w, 0.0, s * cx * w, 0.0]) / g)) / V.thrust_max for s in (1, -1))


def tilt_deg(q):
    return np.degrees(np.arccos(np.clip(1 - 2 * (q[:, 1] ** 2 + q[:, 2] ** 2) / np.sum(q * q, axis=1), -1, 1)))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 2, 6])
def test_past_the_motors_the_yaw_gives_way_first_then_the_thrust_level(seed):
    """Hover beyond the weak motor (seeds 0, 2, 6 need 105.7, 104.8, 101.8 %): the stage goes yaw before descent,
    the yaw rate stays at its bound (measured <= 12.3 rad/s; bound 12 rad/s + 5 %), the vehicle stays level
    (tilt after 0.5 s measured <= 8.5 deg; bound 12 deg) and descends (it cannot carry its weight with the yaw
    held)."""
    run, m = fly(seed)
    assert m["finite"] and need(m["draws"]) > 1.0
    st = run.flags.astype(np.int64)
    yaw = np.nonzero(st & 512)[0]          # FQC_ST_YAW_YIELD
    desc = np.nonzero(st & 1024)[0]        # FQC_ST_DESCENT
    assert yaw.size and desc.size and yaw[0] < desc[0], "the yaw gives way before the thrust"
    assert np.abs(run.omega[:, 2]).max() <= 1.05 * YAW_RATE_MAX
    assert tilt_deg(run.q)[run.t >= 0.5].max() <= 12.0
    assert run.pos[-1, 2] < 0.9, "a descent"


def level_thrust_max(draws, t_s: float = 10.0) -> float:
    """N: the most level thrust of the seed's motors with no yaw torque (trajectories.checks.level_thrust_max: a
    steady descent needs none, the plant having no yaw drag to balance one), each motor at most THRUST_MAX after
    the battery's sag at t_s, motor 1 at 85 %, the CG offset's torque held."""
    from flatquat.sim.simulation import build_plant
    from flatquat.trajectories.checks import level_thrust_max as level
    r = crazyflie21.VEHICLE.realism
    pp = build_plant(SimOptions(profile="crazyflie", vehicle="crazyflie21", mass_scale=MASS_SCALE))
    pp = pp.replace(thrust_max=V.thrust_max * (1.0 - r.sag_frac * t_s / r.sag_time))
    gain = np.array(draws["motor_gain"]) * np.array([0.85, 1.0, 1.0, 1.0])
    return level(pp, COMBINATION["cg_offset"], gain)


def test_the_level_thrust_is_the_linear_programme_solved():
    """trajectories.checks.level_thrust_max solves its linear programme in closed form (the torque equations' null
    vector); scipy's solver on the same programme (maximise sum u over 0 <= u_i <= g_i THRUST_MAX with no roll, pitch
    or yaw torque about the CG) agrees to 1e-9 N on drawn CG offsets (to 8 mm) and motor gains (0 to 1.1, a dead
    motor among them)."""
    from scipy.optimize import linprog

    from flatquat.sim.simulation import build_plant
    from flatquat.trajectories.checks import level_thrust_max as level
    pp = build_plant(SimOptions(profile="crazyflie", vehicle="crazyflie21"))
    a, k = 0.707106781 * pp.arm_length, pp.thrust2torque
    rng = np.random.default_rng(3)
    for i in range(200):
        c = rng.uniform(-0.008, 0.008, 2)
        g = rng.uniform(0.5, 1.1, 4)
        if i % 10 == 0:
            g[rng.integers(4)] = 0.0
        M = np.array([[-a - c[1], -a - c[1], a - c[1], a - c[1]], [-a + c[0], a + c[0], a + c[0], -a + c[0]],
                      [-k, k, -k, k]])
        r = linprog(-np.ones(4), A_eq=M, b_eq=np.zeros(3), bounds=[(0.0, gi * pp.thrust_max) for gi in g],
                    method="highs")
        assert r.success
        assert level(pp, (c[0], c[1], 0.0), g) == pytest.approx(-r.fun, abs=1e-9), (c, g)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 2, 11])
def test_past_the_motors_the_descent_is_as_slow_as_the_motors_allow(seed):
    """Where the motors cannot carry the weight with no yaw torque, no controller can sink slower than the speed at
    which the drag (30) carries the shortfall, sqrt((m g - T_max) / k_drag): the app's sink over 8-10 s is within
    5 % of it (measured 0.62-1.03 times it over the 15 seeds of 0-19 that are short, the weight 0.356 N against
    0.335-0.348 N of level thrust, below it where the yaw has not yet reached its bound; seed 3, 0.3 mN short with
    10 s of battery sag, still hovers). The target of 0.3 m/s would need a shortfall under 0.63 mN."""
    from flatquat.sim.simulation import build_plant
    run, m = fly(seed)
    pp = build_plant(SimOptions(profile="crazyflie", vehicle="crazyflie21", mass_scale=MASS_SCALE))
    shortfall = pp.mass * pp.g - level_thrust_max(m["draws"])
    assert shortfall > 0.0
    limit = np.sqrt(shortfall / pp.drag_k)
    k = (run.t > 8.0) & (run.t <= 10.0)
    sink = -float(np.mean(run.vel[k, 2]))
    assert 0.0 < sink <= 1.05 * limit, (sink, limit)


def test_the_check_before_the_flight_says_the_descent_and_its_speed():
    """trajectories.checks (simulate, montecarlo, fly): seed 0's motors cannot carry the weight level with no yaw
    torque, and the check says so before the flight with the descent's speed, which the flight then has (within
    10 %); seed 1's can, and it says nothing of it."""
    import re
    from flatquat.trajectories.checks import check_flight
    warned = {}
    for seed in (0, 1):
        o = SimOptions(profile="crazyflie", vehicle="crazyflie21", motor_lag=0.02, seed=seed, scenario="hover",
                       mass_scale=MASS_SCALE, vehicle_overrides=COMBINATION)
        warned[seed] = [x for x in check_flight(o).warnings if "with roll and pitch held and no yaw torque" in x]
    assert len(warned[0]) == 1 and not warned[1], warned
    speed = float(re.search(r"descends level, at about ([0-9.]+) m/s", warned[0][0]).group(1))
    run, _ = fly(0)
    k = (run.t > 8.0) & (run.t <= 10.0)
    assert -float(np.mean(run.vel[k, 2])) == pytest.approx(speed, rel=0.1)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3, 8])
def test_within_the_motors_the_hover_holds(seed):
    """Seeds whose hover fits the motors (96.2, 99.7, 97.7 %): held within 3 mm RMS on crazyflie21-white (measured
    1.1-1.4 mm; on crazyflie21 with its fitted motion-capture estimate 3.5-4.6 mm, the estimate's own error; the
    target is 20 mm), the yaw rate within its bound, no descent stage for longer than transients (< 5 % of the
    ticks; measured <= 2.3 %)."""
    run, m = fly(seed, vehicle="crazyflie21-white")
    assert need(m["draws"]) <= 1.0
    assert m["finite"] and m["rms_pos_err_norm_m"] <= 0.003, m["rms_pos_err_norm_m"]
    assert np.abs(run.omega[:, 2]).max() <= YAW_RATE_MAX
    assert m["status_share"].get("FQC_ST_DESCENT", 0.0) < 0.05


@pytest.mark.slow
def test_a_nominal_hover_reports_no_stage():
    run, m = simulate(SimOptions(profile="crazyflie", vehicle="crazyflie21", motor_lag=0.02, seed=1,
                                 scenario="hover"))
    st = run.flags.astype(np.int64)
    assert not np.any(st & (512 | 1024))
