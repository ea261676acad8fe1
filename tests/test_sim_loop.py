"""Closed-loop flights (sim/): the C loops against their Python transcription (tests/loop_reference.py), the C
controller core's float build against its double build, tracking to numerical
precision without drag, the drag's cost, pushes, model mismatch, the Monte Carlo, the CLI. (The core itself is
checked against the generated steps, SymPy and the paper's NumPy transcription: test_steps, test_generated_*.)

Tolerances (and why):
  C float vs C double               2e-6 m   float resolves a 3 m position to 2.4e-7 m (1 ulp); the loop adds a
                                              few ulp (measured ~2e-7 m against the double core).
  drag-free, continuous             1e-6 m   tracking to numerical precision (measured 1.1e-9 m double, 1.1e-7 m
                                              float).
  with drag (paper scenario)        RMS <= 1 mm per axis, max <= 2 mm  (measured RMS 0.39/0.36/0.24 mm,
                                              max 1.33 mm: the drag is not in the paper's controller).
  pushes                            back within 5 mm of the reference <= 1.0 s after each push (measured
                                              0.35, 0.76, 0.75 s), peak error <= 30 mm (measured 24 mm).
  +-20 % mass and inertia           finite, max error <= 60 mm (measured 40-43 mm, in z); in hover the altitude
                                              offset is the linear prediction g (m_plant/m_model - 1) / K_p within 5 %.
"""
import json

import numpy as np
import pytest

from flatquat.sim.params import Noise, paper_pushes
from flatquat.sim.simulation import SimOptions, simulate

pytestmark = pytest.mark.slow          # closed-loop flights and Monte Carlo campaigns (~80 s)


@pytest.fixture(scope="module")
def double_runs():
    """The C core in double on the paper scenario (drag and pushes on), both loop modes: the float build's yardstick
    (the core itself is checked against the generated steps, SymPy and the paper's NumPy transcription)."""
    return {mode: simulate(SimOptions(precision="double", mode=mode))[0] for mode in ("continuous", "firmware")}


def _worst(a, b):
    d = np.abs(a.pos - b.pos)
    i, j = np.unravel_index(np.argmax(d), d.shape)
    return d[i, j], f"t = {a.t[i]:.3f} s, axis {'xyz'[j]}"


@pytest.mark.parametrize("mode", ["continuous", "firmware"])
def test_c_core_float_close_to_double(double_runs, mode):
    run, _ = simulate(SimOptions(controller="c", precision="float", mode=mode))
    ref = double_runs[mode]
    assert run.t.shape == ref.t.shape
    err, where = _worst(run, ref)
    assert err <= 2e-6, f"C float differs from C double by {err:.3g} m at {where}"
    assert err > 0.0       # it is the float build (a zero difference would mean double ran)


def test_there_is_no_second_controller():
    """The C core is the one controller of the continuous and core loops: no Python copy of it to choose."""
    with pytest.raises(ValueError, match="the C core"):
        simulate(SimOptions(controller="python"))


@pytest.mark.parametrize("precision", ["double", "float"])
def test_drag_free_tracks_to_numerical_precision(precision):
    run, m = simulate(SimOptions(precision=precision, drag=False, pushes=False))
    assert m["mode"] == "continuous" and run.t[-1] == pytest.approx(20.0)
    assert max(m["max_pos_err_m"]) <= 1e-6, m["max_pos_err_m"]
    # the vehicle really flew the scenario (not a trivially zero trajectory)
    assert np.ptp(run.pos[:, 0]) > 1.7 and np.ptp(run.pos[:, 2]) > 0.5


def test_drag_error_bounded():
    _, m = simulate(SimOptions(pushes=False))
    assert max(m["rms_pos_err_m"]) <= 1e-3, m["rms_pos_err_m"]
    assert max(m["max_pos_err_m"]) <= 2e-3, m["max_pos_err_m"]
    assert max(m["max_pos_err_m"]) > 1e-5          # the drag is felt: the controller does not model it
    _, mff = simulate(SimOptions(pushes=False, drag_feedforward=True))
    assert max(mff["rms_pos_err_m"]) < 0.2 * max(m["rms_pos_err_m"])    # the feed-forward removes most of it


@pytest.mark.parametrize("mode", ["continuous", "firmware"])
def test_pushes_are_recovered(mode):
    run, m = simulate(SimOptions(mode=mode))
    pushes = paper_pushes(0.025)
    assert m["push_times_s"] == [p.t0 for p in pushes]
    rec = m["recovery_s"]
    assert all(r is not None and r <= 1.0 for r in rec), rec
    assert max(m["max_pos_err_m"]) <= 0.03
    # each push is visible: the error leaves the 5 mm band after the two heavier pushes
    err = np.linalg.norm(run.pos_err, axis=1)
    for t0 in (8.57, 14.19):
        win = (run.t >= t0) & (run.t < t0 + 0.4)
        assert err[win].max() > 5e-3


@pytest.mark.parametrize("mass_scale,inertia_scale", [(0.8, 0.8), (0.8, 1.2), (1.2, 0.8), (1.2, 1.2)])
def test_model_mismatch_stays_bounded(mass_scale, inertia_scale):
    run, m = simulate(SimOptions(mass_scale=mass_scale, inertia_scale=inertia_scale, pushes=False))
    assert m["finite"]
    assert max(m["max_pos_err_m"]) <= 0.06, m["max_pos_err_m"]
    # Hover: the thrust is m_model |a*|, so a*_z = g (m_plant / m_model - 1) = K_p e_z. Table 1's K_i = 0.1 s^-3
    # integrates with a 600 s time constant, so this offset stays through the 8 s hover (within 5 %).
    hover_end = (run.t > 13.5) & (run.t < 14.0)
    expected = 9.81 * (mass_scale - 1.0) / 60.0
    np.testing.assert_allclose(run.pos_err[hover_end, 2], expected, rtol=0.05)


LOGGED = ("pos", "vel", "q", "omega", "q_ref", "wrench_cmd", "wrench")


def _assert_same_run(c, py, rtol=1e-9):
    """The C loop's log against the Python reference's: every logged column within rtol of the column's largest
    magnitude (a relative error with a floor at zero crossings), the saturation and the status exactly; the worst
    element named."""
    assert c.t.shape == py.t.shape and np.array_equal(c.t, py.t)
    for name in LOGGED:
        a, b = getattr(c, name), getattr(py, name)
        scale = np.maximum(np.abs(b).max(axis=0), 1e-300)
        rel = np.abs(a - b) / scale
        i, j = np.unravel_index(np.argmax(rel), rel.shape)
        assert rel[i, j] <= rtol, (f"{name}[{j}] at t = {c.t[i]:.3f} s: C {a[i, j]!r}, Python {b[i, j]!r} "
                                   f"(relative {rel[i, j]:.2e} of {scale[j]:.3g})")
    assert np.array_equal(c.saturated, py.saturated) and np.array_equal(c.flags, py.flags)


LOOP_CASES = {
    # the paper's set-up: drag, the three pushes, the float core
    "continuous, paper": dict(),
    # the acceleration input (dob_bw > 0), motor limits and lag, initial errors, numerical rates, double
    "continuous, crazyflie, lag": dict(profile="crazyflie", mode="continuous", motor_lag=0.02, t_end=6.0,
                                       init_pos_err=(0.05, -0.03, 0.02), rate_source="numeric",
                                       precision="double"),
    # the core loop at the firmware's rates with the core-level noise, lag, initial errors
    "core, crazyflie, lag and noise": dict(profile="crazyflie", precision="double", mode="firmware",
                                           motor_lag=0.02, t_end=3.0, seed=7, init_pos_err=(0.05, -0.03, 0.02),
                                           noise=Noise(pos=1e-3, vel=5e-3, att=2e-3, gyro=5e-3, acc=0.1)),
    "core, paper, float": dict(mode="firmware", t_end=10.0),
}


@pytest.mark.parametrize("case", list(LOOP_CASES))
def test_c_loop_equals_python_reference(case):
    """The C loops (sim/csrc/fqs_loop.c) fly what their Python transcription in tests/loop_reference.py flies
    around the same core on the Python plant (tests/plant_reference.py): to 1e-9 relative (measured: equal bit
    for bit)."""
    import loop_reference
    o = SimOptions(**LOOP_CASES[case])
    c, _ = simulate(o)
    assert c.info["mode"] == o.resolved_mode() and c.info["finite"]
    _assert_same_run(c, loop_reference.simulate(o))


def test_crazyflie_figure_eight_with_drag_feedforward():
    """The Crazyflie benchmark flight (motor limits, 20 ms lag, drag) with the drag feed-forward: <= 5 mm RMS
    (2.2 mm measured)."""
    run, m = simulate(SimOptions(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02,
                                 drag_feedforward=True))
    assert m["window_s"] == [4.0, 16.0]
    assert m["rms_pos_err_norm_m"] <= 0.005, m["rms_pos_err_m"]
    assert m["time_saturated_s"] == 0.0


# the crazyflie profile's gains before the retune of vehicles/design.py, for comparison
FORMER_CF_GAINS = {"kp_xi": (7.6,) * 3, "kd_xi": (4.8,) * 3, "ki_xi": (1.875,) * 3, "kp_q": (81.0, 81.0, 25.0),
                   "kd_q": (16.2, 16.2, 9.0), "int_xi_max": (2.0,) * 3, "tilt_max": 0.7, "pos_err_max": 1.0}


def test_crazyflie_figure_eight_gains_alone():
    """With the paper's laws alone (acceleration feedback off, no drag feed-forward) the benchmark is the PID's
    drag rejection: the retuned gains (64 mm measured with the former attitude layer, 18 mm with the profile's)
    more than halve the former profile's error (149 mm) and stay within the motor limits, with 20 and 50 ms of lag;
    the benchmark's target, <= 10 mm, is out of their reach."""
    kw = dict(scenario="figure8", period=4.0, profile="crazyflie")
    alone = {"dob_bw": 0.0}
    _, m20 = simulate(SimOptions(motor_lag=0.02, params=alone, **kw))
    _, m50 = simulate(SimOptions(motor_lag=0.05, params=alone, **kw))
    _, old = simulate(SimOptions(motor_lag=0.02, params={**FORMER_CF_GAINS, **alone}, **kw))
    for m in (m20, m50):
        assert 0.010 < m["rms_pos_err_norm_m"] <= 0.08, m["rms_pos_err_m"]
        assert m["time_saturated_s"] == 0.0 and m["flagged_steps"] == 0
    assert m20["rms_pos_err_norm_m"] < 0.5 * old["rms_pos_err_norm_m"]


def test_crazyflie_benchmark_with_the_acceleration_feedback():
    """The Crazyflie benchmark: figure-eight T = 4 s, crazyflie profile (acceleration feedback on), motor limits,
    the paper's drag, no drag coefficient known to the controller: RMS position error (norm over x, y, z, the
    full-speed laps) <= 10 mm with 20 and 50 ms of motor lag (3.9 / 4.4 mm measured), nothing saturated or flagged,
    the error below 15 mm from 6 s on (6.0 / 6.4 mm, as over the whole flight: the estimate's noise is a running
    mean from the first sample); the estimate takes the RMS error to below 40 % of the PID's alone (3.9 of 19
    mm)."""
    kw = dict(scenario="figure8", period=4.0, profile="crazyflie")
    out = {}
    for lag in (0.02, 0.05):
        run, m = simulate(SimOptions(motor_lag=lag, **kw))
        e = np.linalg.norm(run.pos_err, axis=1)
        assert m["rms_pos_err_norm_m"] <= 0.010, m["rms_pos_err_m"]
        assert e[run.t >= 6.0].max() <= 0.015, e[run.t >= 6.0].max()
        assert m["time_saturated_s"] == 0.0 and m["flagged_steps"] == 0
        out[lag] = m
    _, alone = simulate(SimOptions(motor_lag=0.02, params={"dob_bw": 0.0}, **kw))
    assert out[0.02]["rms_pos_err_norm_m"] < 0.4 * alone["rms_pos_err_norm_m"]


@pytest.mark.parametrize("mass_scale", [0.8, 1.2])
def test_crazyflie_absorbs_a_mass_error_within_seconds(mass_scale):
    """Paper scenario, crazyflie profile, 20 ms lag, plant mass +-20 % off the controller's from t = 0: the
    altitude error stays below 8 cm and is back within 5 mm after 4 s (49 / 52 mm, 2.5 / 2.6 s measured), with the
    acceleration feedback as with the PID alone: a disturbance constant from the start is the estimate's slow part,
    which is the integral term's (fq_controller.c, design note 'Disturbance estimate'; an estimate that takes it
    gives 10 mm, 0.4 s); the former gains took the whole flight."""
    kw = dict(profile="crazyflie", motor_lag=0.02, mass_scale=mass_scale, pushes=False)
    peaks = []
    for params, bound in (({}, 4.0), ({"dob_bw": 0.0}, 4.0), ({**FORMER_CF_GAINS, "dob_bw": 0.0}, None)):
        run, m = simulate(SimOptions(params=params, **kw))
        ez = np.abs(run.pos_err[:, 2])
        peaks.append(ez.max())
        if bound is None:
            assert ez[run.t >= 4.0].max() > 0.05, "the former gains are slow: the comparison must show it"
        else:
            assert ez.max() < 0.08, ez.max()
            assert ez[run.t >= bound].max() < 0.005
            assert ez.max() > 0.005       # the mismatch is felt (not a trivially matched run)
    assert peaks[0] <= peaks[1] * (1 + 1e-6)       # never worse than the estimate off


def test_crazyflie_montecarlo_summary():
    """A short seeded Monte Carlo of the crazyflie profile (mass, inertia +-20 %, initial errors, noise): every
    flight finite, mean RMS error from 2 s below 8 mm (3.4 mm measured over 200 flights), none above 20 mm."""
    from flatquat.studies.montecarlo import MCConfig, run_montecarlo
    r = run_montecarlo(MCConfig(n=24, seed=1, profile="crazyflie", workers=1))
    s = r["summary"]
    assert s["all_finite"]
    assert s["rms_pos_err_norm_m"]["mean"] < 0.008, s
    assert s["rms_pos_err_norm_m"]["max"] < 0.020, s
    assert s["rms_pos_err_norm_m"]["mean"] > 5e-4     # noise and mismatch are there


def test_csv_trajectory_flies_like_the_original(tmp_path):
    from flatquat.cli import simulate_main
    csv = tmp_path / "paper.csv"
    out = tmp_path / "m.json"
    assert simulate_main(["--write-trajectory", str(csv), "--pushes", "off", "--json", str(tmp_path / "a.json")]) == 0
    assert simulate_main(["--trajectory", str(csv), "--json", str(out)]) == 0
    a = json.loads((tmp_path / "a.json").read_text())
    b = json.loads(out.read_text())
    for key in ("rms_pos_err_m", "max_pos_err_m"):
        assert isinstance(b[key], list) and len(b[key]) == 3
        np.testing.assert_allclose(b[key], a[key], rtol=0.2, atol=1e-4)
    assert b["max_thrust_N"] == pytest.approx(a["max_thrust_N"], rel=1e-3)


def test_cli_json_keys(tmp_path):
    from flatquat.cli import simulate_main
    out = tmp_path / "m.json"
    assert simulate_main(["--scenario", "paper", "--set", "drag=off", "--pushes", "off", "--json", str(out),
                          "--plot", str(tmp_path / "figs")]) == 0
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert pngs == sorted(f"paper_paper_{n}.png" for n in ("3d", "attitude", "commands", "error", "position",
                                                            "quaternion"))
    assert all((tmp_path / "figs" / n).stat().st_size < 150_000 for n in pngs)    # 1600 x 1000, 256 colours
    m = json.loads(out.read_text())
    assert len(m["rms_pos_err_m"]) == 3 and len(m["max_pos_err_m"]) == 3
    assert max(m["max_pos_err_m"]) <= 1e-6
    assert m["max_thrust_N"] == pytest.approx(0.025 * 9.81, rel=0.05)


def test_montecarlo_is_deterministic_per_seed():
    from flatquat.studies.montecarlo import MCConfig, run_montecarlo
    cfg = dict(n=4, scenario="paper", profile="crazyflie")
    a = run_montecarlo(MCConfig(seed=5, workers=1, **cfg))
    b = run_montecarlo(MCConfig(seed=5, workers=2, **cfg))
    c = run_montecarlo(MCConfig(seed=6, workers=1, **cfg))
    key = lambda r: [(f["i"], f["rms_pos_err_norm_m"], f["mass_scale"]) for f in r["flights"]]   # noqa: E731
    assert key(a) == key(b)
    assert key(a) != key(c)
    assert a["summary"]["all_finite"]


@pytest.mark.parametrize("profile", ["paper", "crazyflie"])
def test_plant_profile_matches_the_core_profile(profile):
    """The simulated vehicle and the controller's nominal model agree (mismatch only where a study asks)."""
    from flatquat.sim import c_core as core
    from flatquat.sim.params import plant_profile
    ffi, lib = core.load("double")
    d = core.params_dict(core.make_params(ffi, lib, profile))
    p = plant_profile(profile)
    assert d["mass"] == pytest.approx(p.mass, rel=1e-12)
    assert d["g"] == pytest.approx(p.g, rel=1e-12)
    np.testing.assert_allclose(d["J"], p.J, rtol=1e-12)


def test_montecarlo_cli(tmp_path, capsys):
    from flatquat.cli import montecarlo_main
    out = tmp_path / "mc.json"
    assert montecarlo_main(["-n", "6", "--seed", "2", "--plot", str(tmp_path), "--json", str(out)]) == 0
    s = json.loads(out.read_text())["summary"]
    assert s["n"] == 6 and s["all_finite"] and s["rms_pos_err_norm_m"]["max"] >= s["rms_pos_err_norm_m"]["mean"]
    assert (tmp_path / "montecarlo_paper_crazyflie.png").exists()
    assert "Monte Carlo: 6 flights" in capsys.readouterr().out


def test_a_large_attitude_error_is_explained(capsys):
    """An attitude error past 90 deg (here 200 ticks of a quaternion of norm 2 in the estimate) comes with the line
    that says what the angle is and what 180 deg means; a plain hover does not print it."""
    from flatquat import cli
    base = ["simulate", "--profile", "crazyflie", "--scenario", "hover", "--duration", "3"]
    cli.main(base + ["--bad-quat", "1", "200", "1"])
    assert "attitude error: the angle of the rotation from the reference attitude" in capsys.readouterr().out
    assert cli.main(base) == 0
    assert "attitude error: the angle" not in capsys.readouterr().out
