"""A payload estimated in flight, on the firmware path (the app itself on the realistic crazyflie21 with the
white-noise state estimate, crazyflie21-white: a 5 mm band is below the fitted motion-capture filter's own error
of crazyflie21, 3.6 mm RMS in hover; 20 ms lag, seed 1 unless stated): the core's mass estimate (fq_controller.c, design note 'Mass estimate') against the hover
with the vehicle 35 % heavier or lighter than the app's model.

Measured (`flatquat simulate --profile crazyflie --vehicle crazyflie21-white --scenario hover --set motor_lag=0.02
--set mass_scale=1.35`, and
0.65; settle: the time after which the position error stays within 5 mm, studies/targets.py time_in_band): seed 1
0.54 s (x1.35) and 0.47 s (x0.65); over seeds 0-9 0.54-1.83 s and 0.45-1.19 s (the nominal mass itself settles in
0.46-1.13 s over those seeds: the start's transient of the CG offset and the motors' spread); with the estimate
off (PARAM massTau = 0) 3.6 s and 3.4 s. The bounds below are those numbers with a margin, not the targets."""
from __future__ import annotations

import pytest

from flatquat.sim.simulation import SimOptions, simulate
from flatquat.studies.targets import time_in_band

SETTLE_BAND_M = 0.005


def hover(scale, seed=1, app_params=(), t_end=None, **vo):
    return simulate(SimOptions(profile="crazyflie", vehicle="crazyflie21-white", motor_lag=0.02, seed=seed,
                               scenario="hover", mass_scale=scale, app_params=app_params, vehicle_overrides=vo,
                               t_end=t_end))


@pytest.mark.slow
@pytest.mark.parametrize("scale, bound", [(1.35, 0.8), (0.65, 0.7)])
def test_a_35_percent_payload_settles_within_5_mm(scale, bound):
    """Seed 1: measured 0.54 s and 0.47 s; the bound is that plus ~50 %. The estimate off: over 3 s."""
    run, m = hover(scale)
    assert m["finite"]
    st = time_in_band(run, 0.0, SETTLE_BAND_M)
    assert st is not None and st <= bound, st
    off = time_in_band(hover(scale, app_params=(("massTau", 0.0),))[0], 0.0, SETTLE_BAND_M)
    assert off is None or off > 3.0, off


@pytest.mark.slow
@pytest.mark.parametrize("scale, bound", [(1.35, 2.3), (0.65, 1.5)])
def test_a_35_percent_payload_settles_over_the_draws(scale, bound):
    """Seeds 0-9 (each its motors' spread, biases, the CG offset's direction): measured at most 1.83 s and 1.19 s
    (x1.35 needs 94 % of the app's thrust limit to hover: it climbs back at the limit); bound +25 %."""
    worst = 0.0
    for seed in range(10):
        st = time_in_band(hover(scale, seed=seed)[0], 0.0, SETTLE_BAND_M)
        assert st is not None, seed
        worst = max(worst, st)
    assert worst <= bound, worst


@pytest.mark.slow
def test_the_estimate_does_not_hurt_a_noisy_accelerometer_hover():
    """2 m/s^2 of accelerometer noise and 0.5 m/s^2 of bias, a minute of hover at the nominal mass: the RMS error
    within 5 % + 0.05 mm of the estimate off (it does not read the accelerometer; measured equal to 1 %)."""
    on = hover(1.0, t_end=60.0, acc_noise=2.0, acc_bias=0.5)[1]
    off = hover(1.0, app_params=(("massTau", 0.0),), t_end=60.0, acc_noise=2.0, acc_bias=0.5)[1]
    assert on["finite"] and on["rms_pos_err_norm_m"] <= 1.05 * off["rms_pos_err_norm_m"] + 5e-5, (on, off)
