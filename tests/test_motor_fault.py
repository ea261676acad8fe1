"""One motor at 50 % of its thrust for 0.5 s in a hover at 1 m, on the firmware path (the app itself through the
firmware's motor path, crazyflie21, 20 ms lag): altitude first. The app's yaw yield (fq_app_motors.c fqa_yaw_yield)
gives up the heading so that the firmware's powerDistributionCap does not have to give up thrust: the weak motor's
diagonal pair balances roll and pitch at the weak motor's thrust, the other pair carries the rest, and the
difference turns the vehicle about z until the motor recovers.

Targets (the robust profile's, studies/targets.py): altitude loss <= 0.15 m, lateral excursion <= 0.3 m, back
within 20 mm in <= 2 s of the fault's start. Measured (seed 1, motor 1): 21 mm, 63 mm, 1.25 s; without the yaw
yield 310 mm, 118 mm, 1.74 s. The heading swings by up to ~110 deg during the fault and is back within 5 deg 2 s
after it ends."""
from __future__ import annotations

import numpy as np
import pytest

from flatquat.sim.simulation import SimOptions, simulate
from flatquat.studies.targets import fault_figures

T0, DUR = 4.0, 0.5


def fly(motor, gain=0.5, seed=1):
    return simulate(SimOptions(profile="crazyflie", vehicle="crazyflie21", motor_lag=0.02, seed=seed,
                               scenario="hover", t_end=10.0,
                               vehicle_overrides={"motor_fault": (motor, gain, T0, DUR)}))


@pytest.mark.parametrize("motor", [0, 1, 2, 3])
def test_a_half_motor_for_half_a_second_keeps_the_altitude(motor):
    run, m = fly(motor)
    assert m["finite"]
    f = fault_figures(run, T0)
    assert f["altitude_loss_m"] <= 0.15, f
    assert f["lateral_m"] <= 0.3, f
    assert f["recover_s"] is not None and f["recover_s"] <= 2.0, f
    yaw = np.degrees(2.0 * np.arctan2(run.q[:, 3], run.q[:, 0]))
    during = (run.t >= T0) & (run.t < T0 + DUR)
    assert np.abs(yaw[during]).max() > 20.0, "the heading is what gives way"
    after = run.t >= T0 + DUR + 2.0
    assert np.abs(yaw[after]).max() <= 5.0, "and comes back"


def test_without_a_fault_the_yaw_yield_does_not_act():
    """No fault, the figure-eight, the white-noise estimate (crazyflie21-white): the heading is held as before (the
    yield only acts when a motor would leave [0, THRUST_MAX]; with the fitted motion-capture filter's error,
    crazyflie21's own, the estimate's noise saturates the motors for 0.9 s of the figure-eight and the heading
    swings by 4.6 deg)."""
    run, m = simulate(SimOptions(profile="crazyflie", vehicle="crazyflie21-white", motor_lag=0.02, seed=1,
                                 scenario="figure8", period=4.0))
    yaw = np.degrees(2.0 * np.arctan2(run.q[:, 3], run.q[:, 0]))
    assert np.abs(yaw[run.t >= 1.0]).max() < 3.0


def test_the_fault_budget_of_the_design():
    """flatquat.vehicles.design.motor_fault_budget: at 50 % the hover thrust (0.2845 N) fits in the pairs' 0.36 N with the
    weak pair at 2 x 0.06 N and the other at 2 x 0.0822 N (a 0.62 mN m yaw torque, 21 rad/s^2 of heading); at 10 %
    it does not (the other pair would need 0.130 N per motor)."""
    from flatquat.vehicles import design
    b = design.motor_fault_budget(0.5)
    assert b["thrust_kept"] and b["f_weak_pair"] == pytest.approx(0.06)
    assert b["f_other_pair"] == pytest.approx(design.CF_MASS * design.G / 2 - 0.06)
    assert b["yaw_torque_nm"] == pytest.approx(4 * design.THRUST2TORQUE * (b["f_other_pair"] - 0.06))
    assert not design.motor_fault_budget(0.1)["thrust_kept"]


def test_a_vehicle_short_of_thrust_for_good_does_not_spin_up_and_flip():
    """Monte Carlo draw 153 of the hover with the CG 5 mm off and one motor at 85 % (targets table, seed 1): mass
    +16 %, the weak motor on the loaded side: the motors lack the thrust for the whole flight. The yaw yield stops
    at FQA_YAW_YIELD_RATE (12 rad/s), so the heading does not spin up without bound (it reached 36 rad/s and the
    vehicle flipped, 91 deg of tilt, before that bound); the vehicle keeps level and sinks (the altitude is what
    there is no thrust for)."""
    from flatquat.studies import montecarlo as mc
    from flatquat.studies import targets as tg
    case = next(c for c in tg.cases() if c.name.startswith("hover, CG"))
    cfg = mc.MCConfig(n=200, seed=tg.SEED, vehicle="crazyflie21", scenario="hover", motor_lag=0.02,
                      vehicle_overrides=case.kw["vehicle_overrides"])
    run, m = mc.replay(cfg, 153)
    assert mc.draw(cfg, 153)["mass_scale"] > 1.15
    assert m["finite"] and m["time_saturated_s"] > 5.0
    assert np.abs(run.omega[:, 2]).max() < 20.0
    assert m["max_tilt_deg"] < 30.0, m["max_tilt_deg"]
