"""The crazyflie profile's gains, integrator limits and disturbance estimate are the ones
flatquat/design.py derives, and the claims made there hold: margins and damping of the linearised
cascade with a first-order motor lag, with and without the estimate, the linear prediction of the benchmark, and
the instability of Table 1's attitude gains with a lag of a few milliseconds."""
from __future__ import annotations

import numpy as np
import pytest

from flatquat import design
from flatquat.codegen import bindings


def gain_design():
    return design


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
    """Criteria (i) and (ii) of flatquat/design.py, at the nominal and the worst lag, with some slack for the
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
    # the quoted numbers (fq_controller.c): 0.67 / 44 deg / 32 ms at 20 ms, 0.35 / 21 deg / 19 ms at 50 ms, by
    # gains alone and with the estimate (which leaves the horizontal loop as it is)
    for d in (gd.gains_alone(), gd.design()):
        h20, h50 = gd.horizontal_margins(0.02, d), gd.horizontal_margins(0.05, d)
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


# ---- the disturbance estimate (acceleration feedback, fq_controller.c 10.) --------------------------------------

# The numbers of the structure without the estimate, as gain_design.py gave them before the estimate was modelled
# (dob_bw = 0 must keep reproducing them): (lag, horizontal modulus, phase [deg], delay [s], min damping,
# vertical modulus, phase, delay, figure-eight RMS without / with the drag feed-forward [m]).
GAINS_ALONE = [
    (0.02, 0.6710270800966558, 44.14361601315849, 0.032137738896842426, 0.5272184227577885,
     0.71704751136939, 42.16171382260114, 0.09025620537531115, 0.06727220686306518, 0.0009045626630058307),
    (0.05, 0.35110562795668937, 20.67783509166395, 0.01891627753483124, 0.25823191985972144,
     0.4928364166260304, 28.63003290643752, 0.06417767735769309, 0.06801000891250124, 0.0022529491305551203),
]


def test_profile_estimate_parameters():
    gd = gain_design()
    d = gd.design()
    assert d["dob_bw"] == 20.0 and d["dob_max"] == pytest.approx(0.5 * 9.81)
    assert gd.gains_alone()["dob_bw"] == 0.0 and gd.DOB_EDD == "model"


def test_without_the_estimate_the_numbers_are_unchanged():
    gd = gain_design()
    pos, att = gd.axis_gains()
    d0 = gd.gains_alone()
    for tau, hm, hp, hd, z, vm, vp, vd, off, on in GAINS_ALONE:
        for h in (gd.horizontal_margins(tau, d0), gd.margins(gd.loop_gain(pos, att, tau, dob_bw=0.0))):
            assert (h["modulus"], h["phase_deg"], h["delay_s"]) == pytest.approx((hm, hp, hd), rel=1e-12)
        v = gd.vertical_margins(tau, d0)
        assert (v["modulus"], v["phase_deg"], v["delay_s"]) == pytest.approx((vm, vp, vd), rel=1e-12)
        assert gd.min_damping(pos, att, tau, dob_bw=0.0)[0] == pytest.approx(z, rel=1e-12)
        assert gd.figure8_drag_rms(pos, att, tau, dob_bw=0.0) == pytest.approx(off, rel=1e-12)
        assert gd.figure8_drag_rms(pos, att, tau, feedforward_drag=True, dob_bw=0.0) == pytest.approx(on, rel=1e-12)
        assert gd.cascade_matrix(pos, att, tau, dob_bw=0.0).shape == (7, 7)
        assert gd.vertical_matrix(pos, tau, 0.0).shape == (4, 4)
    assert gd.dc_realisation(pos, att, 0.0) == pytest.approx(0.19111111111111, rel=1e-12)


def test_margins_with_the_estimate_meet_criteria_i_and_ii():
    """The thresholds of the docstring: (i) modulus >= 0.5, damping >= 0.45 at 20 ms; (ii) 0.35, 0.25 at 50 ms;
    on both axes, with the profile's estimate (20 rad/s, the model's e'')."""
    gd = gain_design()
    d = gd.design()
    pos, att = gd.axis_gains(d)
    zpos = (d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2])
    bw = d["dob_bw"]
    for tau, mmin, zmin in [(0.002, 0.5, 0.45), (gd.TAU_NOMINAL, 0.5, 0.45), (gd.TAU_WORST, 0.35, 0.25)]:
        for m in (gd.horizontal_margins(tau, d), gd.vertical_margins(tau, d)):
            assert m["modulus"] >= mmin, (tau, m)
            assert m["phase_deg"] >= np.degrees(2 * np.arcsin(mmin / 2)) - 1e-9
            assert m["delay_s"] > 0.01
        for z, re in (gd.min_damping(pos, att, tau, dob_bw=bw), gd.vertical_min_damping(zpos, tau, bw)):
            assert z >= zmin and re < 0, (tau, z, re)
    # the docstring's numbers: vertical 0.70 / 48 deg / 35 ms / 0.52 at 20 ms, 0.42 / 25 deg / 23 ms / 0.31 at 50 ms
    v20, v50 = gd.vertical_margins(0.02, d), gd.vertical_margins(0.05, d)
    assert (v20["phase_deg"], 1e3 * v20["delay_s"]) == pytest.approx((48, 35), abs=1)
    assert (v50["phase_deg"], 1e3 * v50["delay_s"]) == pytest.approx((25, 23), abs=1)
    assert v20["modulus"] == pytest.approx(0.70, abs=0.01) and v50["modulus"] == pytest.approx(0.42, abs=0.01)
    assert gd.vertical_min_damping(zpos, 0.02, bw)[0] == pytest.approx(0.52, abs=0.01)
    assert gd.vertical_min_damping(zpos, 0.05, bw)[0] == pytest.approx(0.31, abs=0.01)
    # the estimate costs vertical margin at 50 ms (it closes a loop around the motor lag) ...
    assert v50["modulus"] < gd.vertical_margins(0.05, gd.gains_alone())["modulus"]
    # ... and bounds the bandwidth from above: (ii)'s damping holds at 30 rad/s, not at 40
    assert gd.vertical_min_damping(zpos, 0.05, 30.0)[0] >= 0.25 > gd.vertical_min_damping(zpos, 0.05, 40.0)[0]


def test_vertical_estimate_loop_against_the_hand_derivation():
    """The state model of the vertical axis (_vertical) against the polynomials derived by hand: closed-loop
    poles = roots of s^3 (tau s^2 + s + bw) + (s + bw)(K_d s^2 + K_p s + K_i), the inner (a_act, d) block =
    roots of tau s^2 + s + bw, its transfer (s + bw) / (tau s^2 + s + bw), and the loop gain's closed form; the
    characteristic polynomial is also numerator + denominator of that closed form."""
    gd = gain_design()
    pos = gd.axis_gains()[0]
    kp, kd, ki = pos
    w = np.logspace(-1, 3, 400)
    for tau in (0.01, 0.02, 0.05):
        for bw in (0.0, 10.0, 20.0, 40.0):
            A = gd.vertical_matrix(pos, tau, bw)
            poly = gd.vertical_char_poly(pos, tau, bw)
            np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(np.roots(poly)),
                                       rtol=1e-8, atol=1e-8)
            # 1 + L = 0 with L = N / D: N + D is the characteristic polynomial (times s without the estimate)
            num = np.polyadd(np.polymul([1.0, bw], [kd, kp, ki]), [bw, 0.0, 0.0, 0.0])
            den = np.polymul([1.0, 0.0, 0.0, 0.0, 0.0], [tau, 1.0])
            want = np.polyadd(num, den)
            want = want[:-1] if bw == 0 else want
            np.testing.assert_allclose(poly, want, rtol=1e-12)
            L, Lss = gd.z_loop_gain(pos, tau, w, bw), gd.z_loop_gain_ss(pos, tau, w, bw)
            np.testing.assert_allclose(Lss, L, rtol=1e-8)
            if bw > 0:
                inner = A[3:, 3:]              # a_act, d with the outer input v held
                np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(inner)),
                                           np.sort_complex(np.roots(gd.dob_inner_poly(tau, bw))), rtol=1e-10)
                s = 1j * w
                B = np.array([1.0 / tau, -bw])    # d(a_act, d)/dt per unit v (v enters a_c and raw = ... - a_c)
                H = np.array([np.linalg.solve(si * np.eye(2) - inner, B)[0] for si in s])
                np.testing.assert_allclose(H, (s + bw) / (tau * s * s + s + bw), rtol=1e-9)
                z = 1.0 / (2.0 * np.sqrt(bw * tau))
                pole = np.roots(gd.dob_inner_poly(tau, bw))[0]
                if z < 1:
                    assert -pole.real / abs(pole) == pytest.approx(z, rel=1e-9)
    # without the estimate the closed form is the old PID loop
    np.testing.assert_allclose(gd.z_loop_gain(pos, 0.02, w),
                               (kd * 1j * w + kp + ki / (1j * w)) / ((1j * w) ** 2 * (0.02 * 1j * w + 1)), rtol=1e-12)


def test_horizontal_estimate_is_a_feedforward():
    """raw = w exactly on the horizontal axis: with the model's (or the "command") e'' the loop at the motor input
    is the one without the estimate, and the poles are those plus -dob_bw."""
    gd = gain_design()
    pos, att = gd.axis_gains()
    w = gd.W
    for tau in (0.02, 0.05):
        L0 = gd.loop_gain(pos, att, tau)
        ev0 = np.linalg.eigvals(gd.cascade_matrix(pos, att, tau))
        for bw in (10.0, 20.0, 40.0):
            for edd in ("model", "command"):
                L = gd.loop_gain(pos, att, tau, w, dob_bw=bw, edd=edd)
                assert np.max(np.abs(L - L0) / np.abs(L0)) < 1e-9
                ev = np.linalg.eigvals(gd.cascade_matrix(pos, att, tau, dob_bw=bw, edd=edd))
                np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(np.append(ev0, -bw)), atol=1e-7)


def test_measured_edd_feeds_the_tilt_back():
    """The rejected source e'' = a_r - xi_ddot_meas: exactly the loop of the model's e'' with K_p,q raised to
    K_p,q + K_d,q K_d,xi + K_p,xi - K_d,xi^2 (407), which meets (i) at 20 ms barely and violates (ii) at 50 ms
    (a 3 Hz mode with almost no damping), unstable beyond ~54 ms: why the core keeps the model's e''."""
    gd = gain_design()
    pos, att = gd.axis_gains()
    c = gd.measured_edd_stiffness(pos, att)
    assert c == pytest.approx(att[0] * (2 - gd.dc_realisation(pos, att))) and c == pytest.approx(407.0)
    for tau in (0.02, 0.05):
        L = gd.loop_gain(pos, att, tau, dob_bw=20.0, edd="measured")
        L2 = gd.loop_gain(pos, (c, att[1], att[2]), tau, dob_bw=20.0, edd="model")
        assert np.max(np.abs(L - L2) / np.abs(L2)) < 1e-9
    m20 = gd.margins(gd.loop_gain(pos, att, 0.02, dob_bw=20.0, edd="measured"))
    assert 0.5 <= m20["modulus"] < 0.52
    assert gd.min_damping(pos, att, 0.02, dob_bw=20.0, edd="measured")[0] >= 0.45
    m50 = gd.margins(gd.loop_gain(pos, att, 0.05, dob_bw=20.0, edd="measured"))
    z50, re50 = gd.min_damping(pos, att, 0.05, dob_bw=20.0, edd="measured")
    assert m50["modulus"] < 0.1 and z50 < 0.05 and re50 < 0
    ev = np.linalg.eigvals(gd.cascade_matrix(pos, att, 0.05, dob_bw=20.0, edd="measured"))
    worst = ev[np.argmin(-ev.real / np.abs(ev))]
    assert abs(worst.imag) / (2 * np.pi) == pytest.approx(3.2, abs=0.2)       # the 3 Hz mode
    assert gd.min_damping(pos, att, 0.055, dob_bw=20.0, edd="measured")[1] > 0
    # ... while it would be the better one on the benchmark
    assert gd.figure8_drag_rms(pos, att, 0.02, dob_bw=20.0, edd="measured") < \
        gd.figure8_drag_rms(pos, att, 0.02, dob_bw=20.0, edd="command") < \
        gd.figure8_drag_rms(pos, att, 0.02, dob_bw=20.0, edd="model")


def test_steady_realisation_with_the_estimate():
    """Criterion (iv) with the estimate, from the quasi-steady state of the linear model (attitude integrator
    off): r = 1 while the estimate holds the disturbance; the old r_0 for what the integrator holds (the excess
    over the clamp, an acceleration-measurement bias) with the model's e''; the closed forms of the bias offset."""
    gd = gain_design()
    pos, att = gd.axis_gains()
    r0 = gd.dc_realisation(pos, att)
    q, qr = gd.quasi_steady_tilt(pos, att, 0.02, 0.0)        # without the estimate: the old closed form
    assert q / qr == pytest.approx(r0, rel=1e-9)
    for edd in gd.EDD_SOURCES:
        for tau in (0.02, 0.05):
            q, qr = gd.quasi_steady_tilt(pos, att, tau, 20.0, edd, w=1.0)
            assert q == pytest.approx(-1.0 / (2 * gd.G), rel=1e-9)     # the vehicle tilts to cancel w
            assert q / qr == pytest.approx(gd.dc_realisation(pos, att, 20.0), rel=1e-9)
            assert gd.dc_realisation(pos, att, 20.0) == 1.0
            q, qr = gd.quasi_steady_tilt(pos, att, tau, 20.0, edd, w=0.0, b=1.0)
            assert q == pytest.approx(0.0, abs=1e-12)
            assert qr - q == pytest.approx(gd.bias_tilt_offset(pos, att, edd), rel=1e-9)
    # a disturbance beyond the clamp (6 m/s^2, estimate held at 0.5 g): the integrator holds the excess and the
    # model's e'' realises it with r_0, as without the estimate
    dmax = gd.design()["dob_max"]
    q, qr = gd.quasi_steady_tilt(pos, att, 0.02, 20.0, "model", w=6.0, d_clamp=dmax)
    assert q == pytest.approx(-6.0 / (2 * gd.G), rel=1e-9)
    assert (q + dmax / (2 * gd.G)) / (qr + dmax / (2 * gd.G)) == pytest.approx(r0, rel=1e-9)
    assert gd.bias_tilt_offset(pos, att, "model") == pytest.approx((1 - r0) / (2 * gd.G * r0))
    assert gd.bias_tilt_offset(pos, att, "measured") == pytest.approx((1 - r0) / (2 * gd.G))
    assert r0 >= 0.15


def test_benchmark_prediction_with_the_estimate():
    """The figure-eight T = 4 s with the paper's drag and no drag coefficient: below the 10 mm of issue 4 with the
    profile's estimate, far below the gains alone, better with the bandwidth; 10 rad/s is not enough."""
    gd = gain_design()
    d = gd.design()
    pos, att = gd.axis_gains(d)
    for tau in (gd.TAU_NOMINAL, gd.TAU_WORST):
        off = gd.figure8_drag_rms(pos, att, tau)
        on = gd.figure8_drag_rms(pos, att, tau, dob_bw=d["dob_bw"])
        assert on < 0.010, on
        assert on < 0.2 * off
        rms = [gd.figure8_drag_rms(pos, att, tau, dob_bw=bw) for bw in gd.DOB_BWS]
        assert all(np.diff(rms) < 0)
        assert rms[1] > 0.010                         # dob_bw = 10 rad/s misses the benchmark
    assert gd.figure8_drag_rms(pos, att, 0.02, dob_bw=20.0) == pytest.approx(0.0087, abs=3e-4)
    # with the drag fed forward exactly the estimate has nothing left to take
    assert gd.figure8_drag_rms(pos, att, 0.02, feedforward_drag=True, dob_bw=20.0) == \
        pytest.approx(gd.figure8_drag_rms(pos, att, 0.02, feedforward_drag=True), rel=1e-9)


def test_acceleration_noise_paths():
    """The closed forms of the unfiltered noise path into the commanded qv'' (d' in acc_dot, and K_d e'' when e''
    is measured), proportional to dob_bw; the position noise hardly depends on dob_bw, the torque noise does."""
    gd = gain_design()
    pos, att = gd.axis_gains()
    kp, kd, _ = pos
    kdq = att[1]
    for bw in (10.0, 20.0, 40.0):
        assert gd.acc_noise_feedthrough(pos, att, bw, "model") == pytest.approx(-kdq * bw / (2 * gd.G))
        for edd in ("measured", "command"):
            assert gd.acc_noise_feedthrough(pos, att, bw, edd) == \
                pytest.approx(-(kdq * (kd + bw) + kp - kd * kd) / (2 * gd.G))
    assert gd.acc_noise_feedthrough(pos, att, 0.0) == 0.0
    n10, n20, n40 = (gd.acc_noise_rms(pos, att, 0.02, bw) for bw in (10.0, 20.0, 40.0))
    assert n20["u"] > 1.7 * n10["u"] and n40["u"] > 1.7 * n20["u"]
    assert n40["x"] < 1.1 * n10["x"] and n20["x"] < 2e-3 and n20["z"] < 1e-3
    assert gd.acc_noise_rms(pos, att, 0.02, 0.0) == {"x": 0.0, "tilt": 0.0, "u": 0.0, "z": 0.0, "a_c": 0.0}
