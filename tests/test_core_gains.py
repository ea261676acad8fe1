"""The crazyflie profile's gains and integrator limits are the ones firmware_shim/core/gain_design.py derives, and
the claims made there hold: margins and damping of the linearised cascade with a first-order motor lag, the
linear prediction of the benchmark, and the instability of Table 1's attitude gains with a lag of a few
milliseconds."""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from codegen import bindings
from tooling import ROOT


def gain_design():
    spec = importlib.util.spec_from_file_location("gain_design", ROOT / "firmware_shim" / "core" / "gain_design.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("precision", ["float", "double"])
def test_crazyflie_profile_holds_the_designed_gains(precision):
    ffi, lib = bindings.load(precision)
    p = ffi.new("fqc_params_t *")
    lib.fqc_params_crazyflie(p)
    rtol = 1e-6 if precision == "float" else 1e-12
    for name, values in gain_design().design().items():
        got = getattr(p, name)
        got = list(got) if isinstance(values, list) else float(got)
        assert np.allclose(got, values, rtol=rtol), name
    assert p.k_drag == 0.0, "drag feed-forward is off by default (no identified coefficient)"


def test_pole_placement():
    gd = gain_design()
    d = gd.design()
    w, zeta, p = gd.POS_POLES
    for i in range(3):
        poles = np.sort_complex(np.roots([1.0, d["kd_xi"][i], d["kp_xi"][i], d["ki_xi"][i]]))
        want = np.sort_complex(np.array([-p, -zeta * w + 1j * w * np.sqrt(1 - zeta**2),
                                         -zeta * w - 1j * w * np.sqrt(1 - zeta**2)]))
        np.testing.assert_allclose(poles, want, atol=1e-9)
    # criterion (iii): the position integrator pole at >= 1 rad/s
    assert p >= 1.0
    # the integrator's correction is clamped to 0.5 g; it can absorb a 20 % mass error (0.2 g)
    ki = np.asarray(d["ki_xi"])
    np.testing.assert_allclose(ki * np.asarray(d["int_xi_max"]), 0.5 * gd.G)
    assert ki[2] * d["int_xi_band"] >= 0.15 * gd.G     # >= 0.15 g of correction per second: a few seconds


def test_cascade_margins_with_motor_lag():
    """Criteria (i) and (ii) of gain_design.py, at the nominal and the worst lag, with some slack for the
    numbers quoted in the profile's comment."""
    gd = gain_design()
    pos, att = gd.axis_gains()
    for tau, mmin, zmin in [(0.002, 0.5, 0.45), (gd.TAU_NOMINAL, 0.5, 0.45), (gd.TAU_WORST, 0.35, 0.25)]:
        z, re = gd.min_damping(pos, att, tau)
        assert z >= zmin, f"damping {z:.3f} at motor lag {tau} s"
        assert re < 0
        h = gd.horizontal_margins(tau)
        assert h["modulus"] >= mmin, f"modulus margin {h['modulus']:.3f} at {tau} s"
        assert h["phase_deg"] >= np.degrees(2 * np.arcsin(mmin / 2)) - 1e-9
        assert h["delay_s"] > 0.01                 # more than the 2-6 ms of sampling and computation delay
        v = gd.vertical_margins(tau)
        assert v["modulus"] >= mmin and v["phase_deg"] > 20
    # the quoted numbers (fq_controller.c): 0.67 / 44 deg / 32 ms at 20 ms, 0.35 / 21 deg / 19 ms at 50 ms
    h20, h50 = gd.horizontal_margins(0.02), gd.horizontal_margins(0.05)
    assert h20["modulus"] == pytest.approx(0.67, abs=0.01) and h20["phase_deg"] == pytest.approx(44, abs=1)
    assert h50["modulus"] == pytest.approx(0.35, abs=0.01) and h50["phase_deg"] == pytest.approx(21, abs=1)
    assert 1e3 * h20["delay_s"] == pytest.approx(32, abs=1) and 1e3 * h50["delay_s"] == pytest.approx(19, abs=1)
    # beyond the required range the margin keeps shrinking: the design is not stable for any lag
    assert gd.min_damping(pos, att, 0.12)[1] > 0
    yaw = (d := gd.design())["kp_q"][2], d["kd_q"][2]
    for tau in (0.0, 0.02, 0.05):
        assert np.max(gd.attitude_loop_poles(*yaw, tau).real) < 0
    # the PD attitude loop alone: K_p < K_d / tau_m at the worst lag, with a factor 2 to spare
    assert att[0] < 0.5 * att[1] / gd.TAU_WORST


def test_steady_realisation_of_the_analytic_rates():
    """Criterion (iv): the closed form of r is the quasi-steady state of the linear cascade under a constant
    disturbance with the attitude integrator off (q / q_r), and the profile keeps r >= 0.15."""
    gd = gain_design()
    for pos, att in [(gd.axis_gains()[0], gd.axis_gains()[1][:2]), ((7.6, 4.8, 1.875), (81.0, 16.2)),
                     ((42.0, 7.0, 36.0), (225.0, 30.0))]:
        A = gd.cascade_matrix(pos, (att[0], att[1], 0.0), 0.02)
        keep = [0, 1, 2, 3, 4, 6]                  # without the (now free) attitude-integrator state
        d = np.zeros(7)
        d[1] = 1.0                                 # 1 m/s^2 of constant disturbance
        z = np.zeros(7)
        z[keep] = np.linalg.solve(A[np.ix_(keep, keep)], -d[keep])
        q = z[3]
        qr = A[5] @ z + q                          # row 5 of the cascade is q_r - q
        assert q == pytest.approx(-1.0 / (2 * gd.G), rel=1e-9)     # the vehicle tilts to cancel d
        assert q / qr == pytest.approx(gd.dc_realisation(pos, att), rel=1e-9)
    assert gd.dc_realisation(*gd.axis_gains()) >= 0.15
    assert gd.dc_realisation((42.0, 7.0, 36.0), (225.0, 30.0)) < 0.15      # the rejected K_d,q = 30


def test_margins_of_a_known_loop():
    """margins() on L = K / (s (s + 1)) e^0: phase margin from the closed form, no gain crossing -180 deg."""
    gd = gain_design()
    w = np.logspace(-2, 2, 40000)
    K = 4.0
    L = K / (1j * w * (1j * w + 1.0))
    m = gd.margins(L, w)
    wc = np.sqrt((-1 + np.sqrt(1 + 4 * K * K)) / 2)      # |L(j wc)| = 1
    pm = 180.0 - 90.0 - np.degrees(np.arctan(wc))
    assert m["phase_deg"] == pytest.approx(pm, abs=0.05)
    assert m["crossover_rad_s"] == pytest.approx(wc, rel=1e-3)
    assert m["delay_s"] == pytest.approx(np.radians(pm) / wc, rel=2e-3)
    assert m["gain_up"] == np.inf
    # with a delay the loop gets an upper gain margin, and it is the textbook one at the -180 deg crossing
    L2 = L * np.exp(-1j * w * 0.1)
    m2 = gd.margins(L2, w)
    i = np.argmin(np.abs(np.angle(L2[w > 0.5]) + np.pi)) + np.count_nonzero(w <= 0.5)
    assert m2["gain_up"] == pytest.approx(1 / abs(L2[i]), rel=1e-2)


def test_benchmark_prediction_and_what_gains_cannot_do():
    """The linear prediction of the figure-eight T = 4 s with the paper's drag: the drag dominates without the
    feed-forward and the inner loop's lag error remains with it; the old profile's gains were much worse."""
    gd = gain_design()
    pos, att = gd.axis_gains()
    off = gd.figure8_drag_rms(pos, att, gd.TAU_NOMINAL)
    on = gd.figure8_drag_rms(pos, att, gd.TAU_NOMINAL, feedforward_drag=True)
    assert 0.03 < off < 0.10, off            # above the 10 mm of issue 4: gains alone do not get there
    assert on < 0.003, on
    assert gd.figure8_drag_rms(pos, att, gd.TAU_WORST, feedforward_drag=True) > 2 * on   # lag error grows
    old = gd.figure8_drag_rms((7.6, 4.8, 1.875), (81.0, 16.2, 1.0), gd.TAU_NOMINAL)
    assert old > 2.5 * off
    # no drag, no feed-forward difference
    assert gd.figure8_drag_rms(pos, att, 0.02, k_drag=0.0) == pytest.approx(on, rel=1e-9)


def test_table_1_attitude_gains_diverge_with_a_few_ms_of_motor_lag():
    gd = gain_design()
    stable = [np.max(gd.attitude_loop_poles(2000.0, 10.0, tau).real) < 0 for tau in (0.0, 0.002, 0.006, 0.01)]
    assert stable == [True, True, False, False]
    z = 10.0 / (2 * np.sqrt(2000.0))
    assert abs(z - 0.11) < 0.005
