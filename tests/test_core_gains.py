"""The crazyflie profile's gains, integrator limits, disturbance estimate and attitude layer are the ones
vehicles/design.py derives, and the claims made there hold: margins and damping of the linearised
cascade with a first-order motor lag, with and without the estimate, the attitude layer (integrator authority
against the worst steady torque, the lead, the rejected rate-based torque estimate), the linear prediction of the
benchmark, and the instability of Table 1's attitude gains with a lag of a few milliseconds."""
from __future__ import annotations

import numpy as np
import pytest

from flatquat.vehicles import design, loops
from flatquat.codegen import bindings


@pytest.mark.parametrize("precision", ["float", "double"])
def test_crazyflie_profile_holds_the_designed_gains(precision):
    ffi, lib = bindings.load(precision)
    p = ffi.new("fqc_params_t *")
    lib.fqc_params_crazyflie(p)
    rtol = 1e-6 if precision == "float" else 1e-12
    for name, values in design.design().items():
        got = getattr(p, name)
        got = list(got) if isinstance(values, list) else float(got)
        assert np.allclose(got, values, rtol=rtol), name
    assert p.k_drag == 0.0, "drag feed-forward is off by default (no identified coefficient)"


def test_pole_placement():
    d = design.design()
    w, zeta, p = design.POS_POLES
    for i in range(3):
        poles = np.sort_complex(np.roots([1.0, d["kd_xi"][i], d["kp_xi"][i], d["ki_xi"][i]]))
        want = np.sort_complex(np.array([-p, -zeta * w + 1j * w * np.sqrt(1 - zeta**2),
                                         -zeta * w - 1j * w * np.sqrt(1 - zeta**2)]))
        np.testing.assert_allclose(poles, want, atol=1e-9)
    # criterion (iii): the position integrator pole at >= 1 rad/s
    assert p >= 1.0
    # the integrator's correction is clamped to 0.5 g; it can absorb a 20 % mass error (0.2 g)
    ki = np.asarray(d["ki_xi"])
    np.testing.assert_allclose(ki * np.asarray(d["int_xi_max"]), 0.5 * design.G)
    assert ki[2] * d["int_xi_band"] >= 0.15 * design.G     # >= 0.15 g of correction per second: a few seconds


def test_cascade_margins_with_motor_lag():
    """Criteria (i) and (ii) of vehicles/design.py, at the nominal and the worst lag, with some slack for the
    numbers quoted in the profile's comment."""
    pos, att = design.axis_gains()
    ld = design.lead_of()
    for tau, mmin, zmin in [(0.002, 0.5, 0.45), (design.TAU_NOMINAL, 0.5, 0.45), (design.TAU_WORST, 0.35, 0.25)]:
        z, re = loops.min_damping(pos, att, tau, lead=ld)
        assert z >= zmin, f"damping {z:.3f} at motor lag {tau} s"
        assert re < 0
        h = loops.horizontal_margins(tau)
        assert h["modulus"] >= mmin, f"modulus margin {h['modulus']:.3f} at {tau} s"
        assert h["phase_deg"] >= np.degrees(2 * np.arcsin(mmin / 2)) - 1e-9
        assert h["delay_s"] > 0.01                 # more than the 2-6 ms of sampling and computation delay
        v = loops.vertical_margins(tau)
        assert v["modulus"] >= mmin and v["phase_deg"] > 20
    # the quoted numbers (fq_controller.c): 0.76 / 54 deg / 15 ms at 20 ms, 0.46 / 26 deg / 12 ms at 50 ms, by
    # gains alone and with the estimate (which leaves the horizontal loop as it is)
    for d in (design.gains_alone(), design.design()):
        h20, h50 = loops.horizontal_margins(0.02, d), loops.horizontal_margins(0.05, d)
        assert h20["modulus"] == pytest.approx(0.76, abs=0.01) and h20["phase_deg"] == pytest.approx(54, abs=1)
        assert h50["modulus"] == pytest.approx(0.46, abs=0.01) and h50["phase_deg"] == pytest.approx(26, abs=1)
        assert 1e3 * h20["delay_s"] == pytest.approx(15, abs=1) and 1e3 * h50["delay_s"] == pytest.approx(12, abs=1)
        assert loops.horizontal_damping(0.02, d)[0] == pytest.approx(0.48, abs=0.01)
        assert loops.horizontal_damping(0.05, d)[0] == pytest.approx(0.31, abs=0.01)
    # beyond the required range the margin keeps shrinking: the design is not stable for any lag (~106 ms)
    assert loops.min_damping(pos, att, 0.09, lead=ld)[1] < 0 < loops.min_damping(pos, att, 0.12, lead=ld)[1]


def test_steady_realisation_of_the_analytic_rates():
    """Criterion (iv): the closed form of r is the quasi-steady state of the linear cascade under a constant
    disturbance with the attitude integrator off (q / q_r), and the profile keeps r >= 0.15."""
    for pos, att in [(design.axis_gains()[0], design.axis_gains()[1][:2]), ((7.6, 4.8, 1.875), (81.0, 16.2)),
                     ((42.0, 7.0, 36.0), (225.0, 30.0))]:
        A = loops.cascade_matrix(pos, (att[0], att[1], 0.0), 0.02)
        keep = [0, 1, 2, 3, 4, 6]                  # without the (now free) attitude-integrator state
        d = np.zeros(7)
        d[1] = 1.0                                 # 1 m/s^2 of constant disturbance
        z = np.zeros(7)
        z[keep] = np.linalg.solve(A[np.ix_(keep, keep)], -d[keep])
        q = z[3]
        qr = A[5] @ z + q                          # row 5 of the cascade is q_r - q
        assert q == pytest.approx(-1.0 / (2 * design.G), rel=1e-9)     # the vehicle tilts to cancel d
        assert q / qr == pytest.approx(loops.dc_realisation(pos, att), rel=1e-9)
    assert loops.dc_realisation(*design.axis_gains()) >= 0.15
    assert loops.dc_realisation((42.0, 7.0, 36.0), (225.0, 30.0)) < 0.15      # the rejected K_d,q = 30


def test_margins_of_a_known_loop():
    """margins() on L = K / (s (s + 1)) e^0: phase margin from the closed form, no gain crossing -180 deg."""
    w = np.logspace(-2, 2, 40000)
    K = 4.0
    L = K / (1j * w * (1j * w + 1.0))
    m = loops.margins(L, w)
    wc = np.sqrt((-1 + np.sqrt(1 + 4 * K * K)) / 2)      # |L(j wc)| = 1
    pm = 180.0 - 90.0 - np.degrees(np.arctan(wc))
    assert m["phase_deg"] == pytest.approx(pm, abs=0.05)
    assert m["crossover_rad_s"] == pytest.approx(wc, rel=1e-3)
    assert m["delay_s"] == pytest.approx(np.radians(pm) / wc, rel=2e-3)
    assert m["gain_up"] == np.inf
    # with a delay the loop gets an upper gain margin, and it is the textbook one at the -180 deg crossing
    L2 = L * np.exp(-1j * w * 0.1)
    m2 = loops.margins(L2, w)
    i = np.argmin(np.abs(np.angle(L2[w > 0.5]) + np.pi)) + np.count_nonzero(w <= 0.5)
    assert m2["gain_up"] == pytest.approx(1 / abs(L2[i]), rel=1e-2)


def test_benchmark_prediction_and_what_gains_cannot_do():
    """The linear prediction of the figure-eight T = 4 s with the paper's drag: the drag dominates without the
    feed-forward and the inner loop's lag error remains with it; the old profile's gains were much worse. With the
    profile's attitude layer the gains alone predict 19 mm (67 mm with the earlier PD layer: its attitude loop
    realises the command better), the lag error left with the drag fed forward is 4.2 mm (0.9 mm before: the lead
    is on the feedback only, the reference part lags by the motors') and does not grow at 50 ms (2.3 mm there
    before)."""
    pos, att = design.axis_gains()
    ld = design.lead_of()
    off = loops.figure8_drag_rms(pos, att, design.TAU_NOMINAL, lead=ld)
    on = loops.figure8_drag_rms(pos, att, design.TAU_NOMINAL, feedforward_drag=True, lead=ld)
    assert 0.012 < off < 0.025, off          # above the benchmark's 10 mm target: gains alone do not get there
    assert on == pytest.approx(0.0042, abs=2e-4), on
    assert loops.figure8_drag_rms(pos, att, design.TAU_WORST, feedforward_drag=True, lead=ld) < 1.1 * on
    old = loops.figure8_drag_rms((7.6, 4.8, 1.875), (81.0, 16.2, 1.0), design.TAU_NOMINAL)
    assert old > 2.5 * off
    # the earlier PD attitude layer, old_attitude (the numbers the drag studies were made with)
    pos0, att0 = design.axis_gains(design.old_attitude())
    assert loops.figure8_drag_rms(pos0, att0, design.TAU_NOMINAL) == pytest.approx(0.067, abs=0.001)
    assert loops.figure8_drag_rms(pos0, att0, design.TAU_NOMINAL, feedforward_drag=True) < 0.001
    # no drag, no feed-forward difference
    assert loops.figure8_drag_rms(pos, att, 0.02, k_drag=0.0, lead=ld) == pytest.approx(on, rel=1e-9)


def test_table_1_attitude_gains_diverge_with_a_few_ms_of_motor_lag():
    stable = [np.max(loops.attitude_loop_poles(2000.0, 10.0, tau).real) < 0 for tau in (0.0, 0.002, 0.006, 0.01)]
    assert stable == [True, True, False, False]
    z = 10.0 / (2 * np.sqrt(2000.0))
    assert abs(z - 0.11) < 0.005


# ---- the disturbance estimate (acceleration feedback, fq_controller.c, design note 'Disturbance estimate') ------

# The numbers of the structure without the estimate, as gain_design.py gave them before the estimate was modelled
# (dob_bw = 0 with the attitude layer of that time, old_attitude, must keep reproducing them): (lag, horizontal
# modulus, phase [deg], delay [s], min damping, vertical modulus, phase, delay, figure-eight RMS without / with the
# drag feed-forward [m]).
GAINS_ALONE = [
    (0.02, 0.6710270800966558, 44.14361601315849, 0.032137738896842426, 0.5272184227577885,
     0.71704751136939, 42.16171382260114, 0.09025620537531115, 0.06727220686306518, 0.0009045626630058307),
    (0.05, 0.35110562795668937, 20.67783509166395, 0.01891627753483124, 0.25823191985972144,
     0.4928364166260304, 28.63003290643752, 0.06417767735769309, 0.06801000891250124, 0.0022529491305551203),
]


def test_profile_estimate_parameters():
    d = design.design()
    assert d["dob_bw"] == 20.0 and d["dob_max"] == pytest.approx(0.5 * 9.81)
    assert design.gains_alone()["dob_bw"] == 0.0 and design.DOB_EDD == "model"


def test_without_the_estimate_the_numbers_are_unchanged():
    d0 = {**design.old_attitude(), "dob_bw": 0.0}
    pos, att = design.axis_gains(d0)
    assert design.lead_of(d0) is None
    for tau, hm, hp, hd, z, vm, vp, vd, off, on in GAINS_ALONE:
        for h in (loops.horizontal_margins(tau, d0), loops.margins(loops.loop_gain(pos, att, tau, dob_bw=0.0))):
            assert (h["modulus"], h["phase_deg"], h["delay_s"]) == pytest.approx((hm, hp, hd), rel=1e-12)
        v = loops.vertical_margins(tau, d0)
        assert (v["modulus"], v["phase_deg"], v["delay_s"]) == pytest.approx((vm, vp, vd), rel=1e-12)
        assert loops.min_damping(pos, att, tau, dob_bw=0.0)[0] == pytest.approx(z, rel=1e-12)
        assert loops.figure8_drag_rms(pos, att, tau, dob_bw=0.0) == pytest.approx(off, rel=1e-12)
        assert loops.figure8_drag_rms(pos, att, tau, feedforward_drag=True, dob_bw=0.0) == pytest.approx(on, rel=1e-12)
        assert loops.cascade_matrix(pos, att, tau, dob_bw=0.0).shape == (7, 7)
        assert loops.vertical_matrix(pos, tau, 0.0).shape == (4, 4)
    assert loops.dc_realisation(pos, att, 0.0) == pytest.approx(0.19111111111111, rel=1e-12)


def test_margins_with_the_estimate_meet_criteria_i_and_ii():
    """The thresholds of the docstring: (i) modulus >= 0.5, damping >= 0.45 at 20 ms; (ii) 0.35, 0.25 at 50 ms;
    on both axes, with the profile's estimate (20 rad/s, the model's e'')."""
    d = design.design()
    pos, att = design.axis_gains(d)
    zpos = (d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2])
    bw = d["dob_bw"]
    for tau, mmin, zmin in [(0.002, 0.5, 0.45), (design.TAU_NOMINAL, 0.5, 0.45), (design.TAU_WORST, 0.35, 0.25)]:
        for m in (loops.horizontal_margins(tau, d), loops.vertical_margins(tau, d)):
            assert m["modulus"] >= mmin, (tau, m)
            assert m["phase_deg"] >= np.degrees(2 * np.arcsin(mmin / 2)) - 1e-9
            assert m["delay_s"] > 0.01
        for z, re in (loops.min_damping(pos, att, tau, dob_bw=bw, lead=design.lead_of(d)),
                      loops.vertical_min_damping(zpos, tau, bw)):
            assert z >= zmin and re < 0, (tau, z, re)
    # the docstring's numbers: vertical 0.70 / 48 deg / 35 ms / 0.52 at 20 ms, 0.42 / 25 deg / 23 ms / 0.31 at 50 ms
    v20, v50 = loops.vertical_margins(0.02, d), loops.vertical_margins(0.05, d)
    assert (v20["phase_deg"], 1e3 * v20["delay_s"]) == pytest.approx((48, 35), abs=1)
    assert (v50["phase_deg"], 1e3 * v50["delay_s"]) == pytest.approx((25, 23), abs=1)
    assert v20["modulus"] == pytest.approx(0.70, abs=0.01) and v50["modulus"] == pytest.approx(0.42, abs=0.01)
    assert loops.vertical_min_damping(zpos, 0.02, bw)[0] == pytest.approx(0.52, abs=0.01)
    assert loops.vertical_min_damping(zpos, 0.05, bw)[0] == pytest.approx(0.31, abs=0.01)
    # the estimate costs vertical margin at 50 ms (it closes a loop around the motor lag) ...
    assert v50["modulus"] < loops.vertical_margins(0.05, design.gains_alone())["modulus"]
    # ... and bounds the bandwidth from above: (ii)'s damping holds at 30 rad/s, not at 40
    assert loops.vertical_min_damping(zpos, 0.05, 30.0)[0] >= 0.25 > loops.vertical_min_damping(zpos, 0.05, 40.0)[0]


def test_vertical_estimate_loop_against_the_hand_derivation():
    """The state model of the vertical axis (_vertical) against the polynomials derived by hand: closed-loop
    poles = roots of s^3 (tau s^2 + s + bw) + (s + bw)(K_d s^2 + K_p s + K_i), the inner (a_act, d) block =
    roots of tau s^2 + s + bw, its transfer (s + bw) / (tau s^2 + s + bw), and the loop gain's closed form; the
    characteristic polynomial is also numerator + denominator of that closed form."""
    pos = design.axis_gains()[0]
    kp, kd, ki = pos
    w = np.logspace(-1, 3, 400)
    for tau in (0.01, 0.02, 0.05):
        for bw in (0.0, 10.0, 20.0, 40.0):
            A = loops.vertical_matrix(pos, tau, bw)
            poly = loops.vertical_char_poly(pos, tau, bw)
            np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(np.roots(poly)),
                                       rtol=1e-8, atol=1e-8)
            # 1 + L = 0 with L = N / D: N + D is the characteristic polynomial (times s without the estimate)
            num = np.polyadd(np.polymul([1.0, bw], [kd, kp, ki]), [bw, 0.0, 0.0, 0.0])
            den = np.polymul([1.0, 0.0, 0.0, 0.0, 0.0], [tau, 1.0])
            want = np.polyadd(num, den)
            want = want[:-1] if bw == 0 else want
            np.testing.assert_allclose(poly, want, rtol=1e-12)
            L, Lss = loops.z_loop_gain(pos, tau, w, bw), loops.z_loop_gain_ss(pos, tau, w, bw)
            np.testing.assert_allclose(Lss, L, rtol=1e-8)
            if bw > 0:
                inner = A[3:, 3:]              # a_act, d with the outer input v held
                np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(inner)),
                                           np.sort_complex(np.roots(loops.dob_inner_poly(tau, bw))), rtol=1e-10)
                s = 1j * w
                B = np.array([1.0 / tau, -bw])    # d(a_act, d)/dt per unit v (v enters a_c and raw = ... - a_c)
                H = np.array([np.linalg.solve(si * np.eye(2) - inner, B)[0] for si in s])
                np.testing.assert_allclose(H, (s + bw) / (tau * s * s + s + bw), rtol=1e-9)
                z = 1.0 / (2.0 * np.sqrt(bw * tau))
                pole = np.roots(loops.dob_inner_poly(tau, bw))[0]
                if z < 1:
                    assert -pole.real / abs(pole) == pytest.approx(z, rel=1e-9)
    # without the estimate the closed form is the old PID loop
    np.testing.assert_allclose(loops.z_loop_gain(pos, 0.02, w),
                               (kd * 1j * w + kp + ki / (1j * w)) / ((1j * w) ** 2 * (0.02 * 1j * w + 1)), rtol=1e-12)


def test_horizontal_estimate_is_a_feedforward():
    """raw = w exactly on the horizontal axis: with the model's (or the "command") e'' the loop at the motor input
    is the one without the estimate, and the poles are those plus -dob_bw (with and without the lead)."""
    pos, att = design.axis_gains()
    w = loops.W
    for ld in (None, design.lead_of()):
        for tau in (0.02, 0.05):
            L0 = loops.loop_gain(pos, att, tau, lead=ld)
            ev0 = np.linalg.eigvals(loops.cascade_matrix(pos, att, tau, lead=ld))
            for bw in (10.0, 20.0, 40.0):
                for edd in ("model", "command"):
                    L = loops.loop_gain(pos, att, tau, w, dob_bw=bw, edd=edd, lead=ld)
                    # (with the lead |L| reaches 1e17 below 0.05 rad/s, where the inverse loses digits)
                    ok = np.abs(L0) < 1e9
                    assert np.max(np.abs(L - L0)[ok] / np.abs(L0)[ok]) < (1e-9 if ld is None else 1e-7)
                    ev = np.linalg.eigvals(loops.cascade_matrix(pos, att, tau, dob_bw=bw, edd=edd, lead=ld))
                    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(np.append(ev0, -bw)),
                                               rtol=1e-9, atol=1e-6)


def test_measured_edd_feeds_the_tilt_back():
    """The rejected source e'' = a_r - xi_ddot_meas: without the lead exactly the loop of the model's e'' with K_p,q
    raised to K_p,q + K_d,q K_d,xi + K_p,xi - K_d,xi^2. With the earlier PD attitude layer (407 for 225) it met
    (i) at 20 ms barely and violated (ii) at 50 ms (a 3 Hz mode with almost no damping), unstable beyond ~54 ms:
    why the core keeps the model's e''. With the profile's (1581 for 1140) it still violates (ii) at 50 ms (a 5.4 Hz
    mode, damping 0.18) where the model's meets it, and is unstable beyond ~78 ms (the model's ~106 ms)."""
    pos0, att0 = design.axis_gains(design.old_attitude())
    pos, att = design.axis_gains()
    ld = design.lead_of()
    for p_, a_ in ((pos0, att0), (pos, att)):
        c = loops.measured_edd_stiffness(p_, a_)
        assert c == pytest.approx(a_[0] * (2 - loops.dc_realisation(p_, a_)))
        for tau in (0.02, 0.05):
            L = loops.loop_gain(p_, a_, tau, dob_bw=20.0, edd="measured")
            L2 = loops.loop_gain(p_, (c, a_[1], a_[2]), tau, dob_bw=20.0, edd="model")
            assert np.max(np.abs(L - L2) / np.abs(L2)) < 1e-9
    assert loops.measured_edd_stiffness(pos0, att0) == pytest.approx(407.0)
    assert loops.measured_edd_stiffness(pos, att) == pytest.approx(1581.0)
    # the earlier PD layer
    m20 = loops.margins(loops.loop_gain(pos0, att0, 0.02, dob_bw=20.0, edd="measured"))
    assert 0.5 <= m20["modulus"] < 0.52
    assert loops.min_damping(pos0, att0, 0.02, dob_bw=20.0, edd="measured")[0] >= 0.45
    m50 = loops.margins(loops.loop_gain(pos0, att0, 0.05, dob_bw=20.0, edd="measured"))
    z50, re50 = loops.min_damping(pos0, att0, 0.05, dob_bw=20.0, edd="measured")
    assert m50["modulus"] < 0.1 and z50 < 0.05 and re50 < 0
    ev = np.linalg.eigvals(loops.cascade_matrix(pos0, att0, 0.05, dob_bw=20.0, edd="measured"))
    worst = ev[np.argmin(-ev.real / np.abs(ev))]
    assert abs(worst.imag) / (2 * np.pi) == pytest.approx(3.2, abs=0.2)       # the 3 Hz mode
    assert loops.min_damping(pos0, att0, 0.055, dob_bw=20.0, edd="measured")[1] > 0
    # the profile's attitude layer
    m50 = loops.margins(loops.loop_gain(pos, att, 0.05, dob_bw=20.0, edd="measured", lead=ld))
    z50, re50 = loops.min_damping(pos, att, 0.05, dob_bw=20.0, edd="measured", lead=ld)
    assert m50["modulus"] < 0.35 and z50 < 0.2 and re50 < 0
    assert loops.horizontal_margins(0.05)["modulus"] >= 0.35 and loops.horizontal_damping(0.05)[0] >= 0.25
    ev = np.linalg.eigvals(loops.cascade_matrix(pos, att, 0.05, dob_bw=20.0, edd="measured", lead=ld))
    worst = ev[np.argmin(-ev.real / np.abs(ev))]
    assert abs(worst.imag) / (2 * np.pi) == pytest.approx(5.4, abs=0.3)
    assert loops.min_damping(pos, att, 0.07, dob_bw=20.0, edd="measured", lead=ld)[1] < 0 < \
        loops.min_damping(pos, att, 0.08, dob_bw=20.0, edd="measured", lead=ld)[1]
    # ... while it would be the better one on the benchmark
    for p_, a_, l_ in ((pos0, att0, None), (pos, att, ld)):
        assert loops.figure8_drag_rms(p_, a_, 0.02, dob_bw=20.0, edd="measured", lead=l_) < \
            loops.figure8_drag_rms(p_, a_, 0.02, dob_bw=20.0, edd="command", lead=l_) < \
            loops.figure8_drag_rms(p_, a_, 0.02, dob_bw=20.0, edd="model", lead=l_)


def test_steady_realisation_with_the_estimate():
    """Criterion (iv) with the estimate, from the quasi-steady state of the linear model (attitude integrator
    off): r = 1 while the estimate holds the disturbance; the old r_0 for what the integrator holds (the excess
    over the clamp, an acceleration-measurement bias) with the model's e''; the closed forms of the bias offset."""
    pos, att = design.axis_gains()
    r0 = loops.dc_realisation(pos, att)
    q, qr = loops.quasi_steady_tilt(pos, att, 0.02, 0.0)        # without the estimate: the old closed form
    assert q / qr == pytest.approx(r0, rel=1e-9)
    for edd in design.EDD_SOURCES:
        for tau in (0.02, 0.05):
            q, qr = loops.quasi_steady_tilt(pos, att, tau, 20.0, edd, w=1.0)
            assert q == pytest.approx(-1.0 / (2 * design.G), rel=1e-9)     # the vehicle tilts to cancel w
            assert q / qr == pytest.approx(loops.dc_realisation(pos, att, 20.0), rel=1e-9)
            assert loops.dc_realisation(pos, att, 20.0) == 1.0
            q, qr = loops.quasi_steady_tilt(pos, att, tau, 20.0, edd, w=0.0, b=1.0)
            assert q == pytest.approx(0.0, abs=1e-12)
            assert qr - q == pytest.approx(loops.bias_tilt_offset(pos, att, edd), rel=1e-9)
    # a disturbance beyond the clamp (6 m/s^2, estimate held at 0.5 g): the integrator holds the excess and the
    # model's e'' realises it with r_0, as without the estimate
    dmax = design.design()["dob_max"]
    q, qr = loops.quasi_steady_tilt(pos, att, 0.02, 20.0, "model", w=6.0, d_clamp=dmax)
    assert q == pytest.approx(-6.0 / (2 * design.G), rel=1e-9)
    assert (q + dmax / (2 * design.G)) / (qr + dmax / (2 * design.G)) == pytest.approx(r0, rel=1e-9)
    assert loops.bias_tilt_offset(pos, att, "model") == pytest.approx((1 - r0) / (2 * design.G * r0))
    assert loops.bias_tilt_offset(pos, att, "measured") == pytest.approx((1 - r0) / (2 * design.G))
    assert r0 >= 0.15


def test_benchmark_prediction_with_the_estimate():
    """The figure-eight T = 4 s with the paper's drag and no drag coefficient: below the benchmark's 10 mm target
    with the profile's estimate, far below the gains alone. With the attitude layer the estimate's bandwidth was
    chosen with (the earlier PD layer): better with the bandwidth, 10 rad/s not enough, 8.7 mm at 20 rad/s; with
    the profile's: 3.5 mm at 20 rad/s, 10 rad/s enough as well, no gain beyond 20 rad/s."""
    d = design.design()
    pos, att = design.axis_gains(d)
    ld = design.lead_of(d)
    pos0, att0 = design.axis_gains(design.old_attitude())
    for tau in (design.TAU_NOMINAL, design.TAU_WORST):
        off = loops.figure8_drag_rms(pos, att, tau, lead=ld)
        on = loops.figure8_drag_rms(pos, att, tau, dob_bw=d["dob_bw"], lead=ld)
        assert on < 0.004, on
        assert on < 0.2 * off
        rms = [loops.figure8_drag_rms(pos, att, tau, dob_bw=bw, lead=ld) for bw in design.DOB_BWS]
        assert rms[1] < 0.005 and max(rms[2:]) < 0.004 and max(rms[2:]) < 1.1 * min(rms[2:])
        rms0 = [loops.figure8_drag_rms(pos0, att0, tau, dob_bw=bw) for bw in design.DOB_BWS]
        assert all(np.diff(rms0) < 0)
        assert rms0[1] > 0.010                        # dob_bw = 10 rad/s missed the benchmark then
    assert loops.figure8_drag_rms(pos0, att0, 0.02, dob_bw=20.0) == pytest.approx(0.0087, abs=3e-4)
    assert loops.figure8_drag_rms(pos, att, 0.02, dob_bw=20.0, lead=ld) == pytest.approx(0.0035, abs=2e-4)
    # with the drag fed forward exactly the estimate has nothing left to take
    assert loops.figure8_drag_rms(pos, att, 0.02, feedforward_drag=True, dob_bw=20.0, lead=ld) == \
        pytest.approx(loops.figure8_drag_rms(pos, att, 0.02, feedforward_drag=True, lead=ld), rel=1e-9)


def test_acceleration_noise_paths():
    """The closed forms of the unfiltered noise path into the commanded qv'' (d' in acc_dot, and K_d e'' when e''
    is measured), proportional to dob_bw; the position noise hardly depends on dob_bw, the torque noise does."""
    pos, att = design.axis_gains()
    kp, kd, _ = pos
    kdq = att[1]
    for bw in (10.0, 20.0, 40.0):
        assert loops.acc_noise_feedthrough(pos, att, bw, "model") == pytest.approx(-kdq * bw / (2 * design.G))
        for edd in ("measured", "command"):
            assert loops.acc_noise_feedthrough(pos, att, bw, edd) == \
                pytest.approx(-(kdq * (kd + bw) + kp - kd * kd) / (2 * design.G))
    assert loops.acc_noise_feedthrough(pos, att, 0.0) == 0.0
    ld = design.lead_of()
    n10, n20, n40 = (loops.acc_noise_rms(pos, att, 0.02, bw, lead=ld) for bw in (10.0, 20.0, 40.0))
    assert n20["u"] > 1.7 * n10["u"] and n40["u"] > 1.7 * n20["u"]
    assert n40["x"] < 1.2 * n10["x"] and n20["x"] < 2e-3 and n20["z"] < 1e-3
    # the profile's stiffer attitude layer carries more of it into the torque (K_d,q 64 instead of 27)
    assert loops.acc_noise_feedthrough(pos, att, 20.0, lead=ld) == pytest.approx(-65.2, abs=0.1)
    pos0, att0 = design.axis_gains(design.old_attitude())
    assert loops.acc_noise_feedthrough(pos0, att0, 20.0) == pytest.approx(-27.5, abs=0.1)
    assert loops.acc_noise_rms(pos, att, 0.02, 0.0) == {"x": 0.0, "tilt": 0.0, "u": 0.0, "z": 0.0, "a_c": 0.0}


# ---- the attitude layer (fq_controller.c, design note 'Attitude layer') -----------------------------------------

def test_worst_steady_torque_and_the_integrator_authority():
    """worst_torque's closed form (5 mm CG offset at hover thrust 1.42 mN m, one motor at 85 % 0.41, +-5 % spread
    0.46 on one axis; yaw 0.19 mN m), the integrator's authority 2 J K_i,q int_q_max (what the C profile holds) with
    its margins over it, within the torque limits; the earlier PD layer held only 0.17 mN m, below even the
    crazyflie21 vehicle's 2.24 mm offset, and the position integrator would have to hold 29 m/s^2 (clamp 4.9)."""
    d = design.design()
    T = design.CF_MASS * design.G
    rp, _, yaw = design.worst_torque()
    f = T / 4
    assert rp == pytest.approx(0.005 * T + (0.15 / 0.85 * f + 0.2 * f) * 0.046 / np.sqrt(2), rel=1e-6)
    assert 1e3 * rp == pytest.approx(2.29, abs=0.01) and 1e3 * yaw == pytest.approx(0.187, abs=0.001)
    assert 1e3 * 0.005 * T == pytest.approx(1.42, abs=0.01)
    auth = 2.0 * np.asarray(design.CF_J) * np.asarray(d["ki_q"]) * np.asarray(d["int_q_max"])
    np.testing.assert_allclose(auth, design.INT_Q_TORQUE, rtol=1e-12)
    worst = np.array(design.worst_torque())
    assert np.all(auth >= 1.3 * worst)                                     # with margin at hover
    assert np.all(auth >= 1.1 * np.array(design.worst_torque(0.33)))           # the figure-eight's 0.33 N of thrust
    assert np.all(auth <= 0.8 * np.asarray(design.TORQUE_MAX))                  # the feedback keeps a fifth or more
    # the C profile's limits are the design's
    ffi, lib = bindings.load("double")
    p = ffi.new("fqc_params_t *")
    lib.fqc_params_crazyflie(p)
    np.testing.assert_allclose(list(p.torque_max), design.TORQUE_MAX, rtol=1e-12)
    assert int(p.int_q_frame) == lib.FQC_INT_Q_BODY and float(p.lead_tau) == design.LEAD_TAU
    # the earlier PD layer
    old = design.old_attitude()
    old_auth = 2.0 * design.CF_J[0] * old["ki_q"][0] * old["int_q_max"][0]
    assert 1e3 * old_auth == pytest.approx(0.166, abs=0.001)
    assert old_auth < 0.00224 * T                                            # crazyflie21's CG offset
    pos0, att0 = design.axis_gains(old)
    need = 2 * design.G * (rp - old_auth) / (2 * design.CF_J[0] * att0[0] * loops.dc_realisation(pos0, att0))
    assert need == pytest.approx(29.3, abs=0.2) and need > 5 * design.A_INT_MAX


def test_attitude_pole_placement():
    """K_p,q, K_d,q, K_i,q place s^3 + K_d s^2 + K_p s + K_i at (s^2 + 2 zeta w s + w^2)(s + p) (roll and pitch
    30 rad/s, 1, 4 rad/s; yaw 10 rad/s, 1, 3 rad/s)."""
    d = design.design()
    for axis, (w, zeta, p) in ((0, design.ATT_POLES), (1, design.ATT_POLES), (2, design.YAW_POLES)):
        poles = np.sort_complex(np.roots([1.0, d["kd_q"][axis], d["kp_q"][axis], d["ki_q"][axis]]))
        want = np.sort_complex(np.roots(np.polymul([1.0, 2 * zeta * w, w * w], [1.0, p])))
        np.testing.assert_allclose(poles, want, atol=1e-6)
    assert (d["kp_q"], d["kd_q"], d["ki_q"]) == ([1140.0, 1140.0, 160.0], [64.0, 64.0, 23.0], [3600.0, 3600.0, 300.0])


def test_attitude_axis_alone_against_its_closed_forms():
    """attitude_char_poly is 1 + attitude_loop_gain's numerator over its denominator, and with the lead matched to
    the motor lag (tau_l = tau_m) the motor pole cancels: the polynomial is (tau s + 1) times the loop through a lag
    of alpha tau."""
    kp, kd, ki = 1260.0, 66.0, 5400.0
    w = np.logspace(-1, 3, 300)
    for lead in (None, (0.02, 0.3)):
        for tau in (0.01, 0.02, 0.05):
            poly = loops.attitude_char_poly(kp, kd, ki, tau, lead)
            s = 1j * w
            L = loops.attitude_loop_gain(kp, kd, ki, tau, lead, w)
            tl, al = lead if lead else (0.0, 1.0)
            den = s**3 * (tau * s + 1) * (al * tl * s + 1)
            np.testing.assert_allclose((1 + L) * den, np.polyval(poly, s), rtol=1e-9)
    matched = loops.attitude_char_poly(kp, kd, ki, 0.02, (0.02, 0.3))
    np.testing.assert_allclose(matched, np.polymul([0.02, 1.0], loops.attitude_char_poly(kp, kd, ki, 0.3 * 0.02)),
                               rtol=1e-12)


def test_attitude_layer_margins():
    """Criterion (vi): the cascade with the profile's attitude layer meets (i) and (ii) and keeps more than 10 ms
    of delay margin at 20 and 50 ms; each attitude axis alone (roll, yaw) meets them too; without the lead the same
    gains do not (unstable at 50 ms: why the lead), nor does any attitude integrator of use on the earlier PD
    layer (K_i,q = 225, p = 1 rad/s: 0.32 / 0.24)."""
    d = design.design()
    pos, att = design.axis_gains(d)
    for tau, mmin, zmin in ((design.TAU_NOMINAL, 0.5, 0.45), (design.TAU_WORST, 0.35, 0.25)):
        h = loops.horizontal_margins(tau, d)
        z, re = loops.horizontal_damping(tau, d)
        assert h["modulus"] >= mmin and z >= zmin and re < 0 and h["delay_s"] > 0.010, (tau, h, z)
        for axis in (0, 2):
            m = loops.attitude_margins(axis, tau, d)
            z, re = loops.attitude_damping(axis, tau, d)
            assert m["modulus"] >= mmin and z >= zmin and re < 0 and m["delay_s"] > 0.010, (axis, tau, m, z)
    m50 = loops.margins(loops.loop_gain(pos, att, design.TAU_WORST, dob_bw=20.0))
    z50 = loops.min_damping(pos, att, design.TAU_WORST, dob_bw=20.0)[0]
    assert m50["modulus"] < 0.1 and z50 < 0.1
    pos0, att0 = design.axis_gains(design.old_attitude())
    pid = design.pid_from_poles(15.0, 0.9, 1.0)
    assert loops.margins(loops.loop_gain(pos0, pid, design.TAU_WORST, dob_bw=20.0))["modulus"] < 0.35
    assert loops.min_damping(pos0, pid, design.TAU_WORST, dob_bw=20.0)[0] < 0.25
    # the lead also keeps the loop inside (i) when the motors are much faster than it assumes (2 ms)
    assert loops.horizontal_margins(0.002, d)["modulus"] >= 0.5 and loops.horizontal_damping(0.002, d)[0] >= 0.45


def test_worst_torque_step_is_removed_in_about_a_second():
    """The worst steady torque switched on with the integrators at 0 (a take-off): the profile's layer peaks below
    14 deg of attitude error (9.0 / 12.6 deg at 20 / 50 ms) and 30 mm of position error and is back within 3 mm
    in 1.45 s (20 ms) / 1.40 s (50 ms), with no attitude error left; the earlier PD layer does not come back (in the linear model the
    position integrator runs away; on the vehicle it hits its clamp: the limit cycle)."""
    d = design.design()
    pos, att = design.axis_gains(d)
    tw = design.worst_torque()[0]
    for tau, settle in ((design.TAU_NOMINAL, 1.45), (design.TAU_WORST, 1.40)):
        r = loops.torque_step(pos, att, tau, tw, lead=design.lead_of(d))
        assert r["peak_att_rad"] < np.radians(14) and r["peak_pos_m"] < 0.030, r
        assert r["settle_s"] == pytest.approx(settle, abs=0.03) and r["final_att_rad"] < 1e-4, r
    pos0, att0 = design.axis_gains(design.old_attitude())
    r0 = loops.torque_step(pos0, att0, design.TAU_NOMINAL, tw)
    assert r0["settle_s"] == pytest.approx(6.0) and r0["peak_pos_m"] > 0.3


def test_a_rate_based_torque_estimate_is_not_worth_it():
    """The angular analogue of the acceleration feedback (tdob_bw of the design's cascade): added to the profile's
    layer it rejects the worst-torque step faster, but at 5, 10, 20 rad/s it leaves the 50 ms margins below (ii);
    instead of the integrator (a PD loop of the same bandwidth with the lead) it misses (i)'s damping at 20 ms at
    every bandwidth and at 5 rad/s is slower than the integrator."""
    rows = {r["layer"]: r for r in loops.attitude_table()}
    prof = rows["profile"]
    for bw in (5, 10, 20):
        r = rows[f"profile + torque estimate {bw} rad/s"]
        m50, (z50, _) = r[design.TAU_WORST]
        assert (m50["modulus"] < 0.35 or z50 < 0.25) and m50["modulus"] < prof[design.TAU_WORST][0]["modulus"]
        assert z50 < prof[design.TAU_WORST][1][0]
        assert r["step"]["peak_att_rad"] < prof["step"]["peak_att_rad"]
        pd = rows[f"PD + lead + torque estimate {bw} rad/s"]
        assert pd[design.TAU_NOMINAL][1][0] < 0.45
    assert rows["PD + lead + torque estimate 5 rad/s"]["step"]["settle_s"] > prof["step"]["settle_s"]
