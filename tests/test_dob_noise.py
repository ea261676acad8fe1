"""The position-level disturbance estimate (fq_controller.c, design note 'Disturbance estimate') never makes a
flight worse than with it off (the app's PARAM dobBw = 0), on the firmware path (crazyflie21, 20 ms lag, seed 1),
over the accelerometer noise (0.1-2 m/s^2 after the firmware's 30 Hz filter) and bias (0-0.5 m/s^2), hovering and
on the figure-eight, and when the thrust runs out (mass +25 %). The figures are printed by `flatquat figures`
(studies.dob_noise_sweep); the tests check the ordering only. The slack is 1 % + 0.05 mm (the two flights share the
seed, so their noise is the same)."""
from __future__ import annotations

import pytest

from flatquat.sim.simulation import SimOptions, simulate
from flatquat.studies.targets import OFF_SLACK

BASE = dict(profile="crazyflie", vehicle="crazyflie21", motor_lag=0.02, seed=1)
OFF = (("dobBw", 0.0),)


def _pair(**kw):
    on = simulate(SimOptions(**{**BASE, **kw}))[1]
    off = simulate(SimOptions(**{**BASE, **kw}, app_params=OFF))[1]
    assert on["finite"] and off["finite"]
    return on, off


def _not_worse(on, off):
    return on["rms_pos_err_norm_m"] <= OFF_SLACK[0] * off["rms_pos_err_norm_m"] + OFF_SLACK[1]


@pytest.mark.parametrize("scenario", ["hover", "figure8"])
@pytest.mark.parametrize("noise,bias", [(0.1, 0.0), (0.3, 0.5), (1.0, 0.5), (2.0, 0.0), (2.0, 0.5)])
def test_the_estimate_never_hurts_at_any_accelerometer_noise(scenario, noise, bias):
    on, off = _pair(scenario=scenario, period=4.0, vehicle_overrides={"acc_noise": noise, "acc_bias": bias})
    assert _not_worse(on, off), (on["rms_pos_err_norm_m"], off["rms_pos_err_norm_m"])
    assert on["rms_att_err_deg"] <= 1.02 * off["rms_att_err_deg"] + 0.02


def test_the_estimate_helps_where_it_can():
    """At the vehicle's own accelerometer (0.3 m/s^2) and the white-noise state estimate (crazyflie21-white) the
    figure-eight's error is at most 3/4 of the estimate's off (7.2 of 12.6 mm measured): the estimate is not simply
    off. (With the fitted motion-capture filter's error, crazyflie21's own, the state estimate's error is what is
    left: 56.0 mm on, 55.8 mm off.)"""
    on, off = _pair(scenario="figure8", period=4.0, vehicle="crazyflie21-white")
    assert on["rms_pos_err_norm_m"] <= 0.75 * off["rms_pos_err_norm_m"]


def test_the_estimate_keeps_its_hand_over_while_the_thrust_runs_out():
    """Mass +25 % on the figure-eight saturates the thrust for ~1.6 s: the estimate's slow part is handed to the
    integral term only while that integrates (not while the guard holds the command), else the hand-over
    diverged (0.57 m RMS against 45 mm off); 11.5 mm measured."""
    on, off = _pair(scenario="figure8", period=4.0, mass_scale=1.25)
    assert on["time_saturated_s"] > 0.5
    assert _not_worse(on, off), (on["rms_pos_err_norm_m"], off["rms_pos_err_norm_m"])
