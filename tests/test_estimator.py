"""The firmware's own state estimator in the firmware path's loop (sim/csrc/fqs_estimator.[ch], sim/positioning.py,
crazyflie.compare.FirmwareEstimator) and `--positioning` of simulate and compare.

Without a crazyflie-firmware tree: the positioning system's measurements (rate, latency, noise, what the filter is
told) through the loop's own C, and the refusals of the options. With FLATQUAT_CRAZYFLIE_BASE (and
FLATQUAT_SIL_FIRMWARE for a prebuilt build/sil-firmware): flights with the firmware's filter (its functions run,
the state is finite and is the filter's, a still hover's estimate is close, the figure-eight is flown stably),
through `flatquat simulate` and `compare.run_flights` too.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from flatquat import cli
from flatquat.crazyflie import compare
from flatquat.sim import firmware, positioning
from flatquat.sim.simulation import SimOptions


# ---------------------------------------------------------------------------------------------------------------
# the positioning system's measurements (no firmware needed: fqs_positioning_measure of the loop's module)

def _measurements(system, n_ticks: int, seed: int = 0, truth=None):
    """[(tick, fqs_measurement_t copy)] over n_ticks of `system`'s fqs_positioning_measure, with the true state
    truth(k) -> (p[3], q[4]) or (p[3], q[4], v[3], omega[3]) recorded into the history as the loop records it."""
    ffi, lib = firmware.load()
    e = ffi.new("fqs_estimator_t *")
    system.fill(lib, e.pos, 1e-3)
    rng = np.random.default_rng(seed)
    out = ffi.new("fqs_measurement_t[]", lib.FQS_EST_MAX_MEAS)
    got = []
    nh = lib.FQS_EST_MAX_LATENCY + 1
    for k in range(n_ticks):
        st = truth(k)
        row = e.hist[k % nh]
        row[0:3] = list(st[0])
        row[3:7] = list(st[1])
        if len(st) > 2:
            row[7:10] = list(st[2])
            row[10:13] = list(st[3])
        nz = np.ascontiguousarray(rng.standard_normal(lib.FQS_EST_NOISE_COLS))
        n = lib.fqs_positioning_measure(e, k, ffi.cast("const double *", ffi.from_buffer(nz)), out)
        for i in range(n):
            c = ffi.new("fqs_measurement_t *")
            c[0] = out[i]
            got.append((k, c))
    return got


def _measure(system, n_ticks: int, seed: int = 0, truth=None):
    """(ticks with a pose, their poseMeasurement_t as rows [x, y, z, qw, qx, qy, qz, sdp, sdq]) over n_ticks."""
    ticks, rows = [], []
    for k, m in _measurements(system, n_ticks, seed, truth):
        pose = m.m.pose
        ticks.append(k)
        rows.append([pose.x, pose.y, pose.z, pose.quat.w, pose.quat.x, pose.quat.y, pose.quat.z,
                     pose.stdDevPos, pose.stdDevQuat])
    return np.array(ticks), np.array(rows)


def test_mocap_measures_at_its_rate_with_its_latency_and_noise():
    mocap = positioning.get("mocap")
    assert (mocap.rate_hz, mocap.latency_s) == (100.0, 0.011)
    assert all(k in mocap.sources for k in ("rate_hz", "latency_s", "pos_sd_m", "att_sd_rad", "filter_pos_sd_m"))
    # the truth moves 1 m per tick along x: a measurement's x tells which tick it saw
    ticks, rows = _measure(dataclasses.replace(mocap, pos_sd_m=0.0, att_sd_rad=0.0), 1000,
                           truth=lambda k: ((float(k), 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)))
    assert len(ticks) == 100 and np.all(np.diff(ticks) == 10)          # 100 Hz on the 1 kHz ticks
    late = ticks >= 11
    assert np.array_equal(rows[late, 0], ticks[late] - 11)             # 11 ms old
    assert np.all(rows[~late, 0] == 0.0)                               # before the flight: its first pose
    assert np.allclose(rows[:, 7], 0.01) and np.allclose(rows[:, 8], 4.5e-3)   # extPosStdDev, extQuatStdDev
    # the noise: white, of the stated standard deviation, around the truth
    ticks, rows = _measure(mocap, 50000, seed=1, truth=lambda k: ((0.5, -0.2, 1.0), (1.0, 0.0, 0.0, 0.0)))
    err = rows[:, :3] - np.array([0.5, -0.2, 1.0])
    assert np.allclose(err.std(axis=0), mocap.pos_sd_m, rtol=0.05), err.std(axis=0)
    assert np.all(np.abs(err.mean(axis=0)) < 1e-4)
    assert abs(np.corrcoef(err[:-1, 0], err[1:, 0])[0, 1]) < 0.05            # white from one to the next
    ang = 2.0 * rows[:, 4:7] / rows[:, 3:4]                                   # small-angle rotation vector
    assert np.allclose(ang.std(axis=0), mocap.att_sd_rad, rtol=0.05), ang.std(axis=0)


def test_an_unknown_positioning_system_is_refused():
    with pytest.raises(ValueError, match="one of mocap, lighthouse, lps-twr, lps-tdoa, flow"):
        positioning.get("gps")
    with pytest.raises(ValueError, match="latency"):
        dataclasses.replace(positioning.get("mocap"), latency_s=1.0).check(1e-3, 64)


# ---------------------------------------------------------------------------------------------------------------
# the options: one line, exit 2

@pytest.mark.parametrize("argv, says", [
    (["--positioning", "mocap"], "--positioning: needs the firmware's filter: give its bindings with --bindings"),
    (["--bindings", "build/sil-firmware"], "--bindings: the firmware bindings of the filter"),
    (["--positioning", "gps", "--bindings", "x"], "unknown positioning system 'gps'"),
    (["--positioning", "mocap", "--bindings", "x", "--loop", "core"], "on the firmware loop"),
])
def test_simulate_positioning_refusals_are_one_line(argv, says, capsys):
    rc = cli.main(["simulate", "--scenario", "hover", "--profile", "crazyflie", *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and says in err, err


@pytest.mark.parametrize("argv, says", [
    (["--positioning", "lps-twr"], "--positioning: needs the firmware's filter"),
    (["--positioning", "lps-twr"], "or fly its fitted error with --set estimate=lps-twr"),
    (["--bindings", "build/sil-firmware"], "--bindings: the firmware bindings of the filter"),
    (["--positioning", "mocap", "--bindings", "x", "--loop", "core", "--profile", "paper"], "on the firmware loop"),
])
def test_montecarlo_positioning_refusals_are_one_line(argv, says, capsys):
    rc = cli.main(["montecarlo", "-n", "2", *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and says in err, err


def test_montecarlo_with_a_folder_without_bindings_is_one_line_naming_it(tmp_path, capsys):
    rc = cli.main(["montecarlo", "-n", "2", "--positioning", "mocap", "--bindings", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and err.startswith("flatquat: error: --bindings:"), err


@pytest.mark.firmware
@pytest.mark.slow
def test_montecarlo_with_positioning_flies_the_filter_in_every_flight(bindings, tmp_path, capsys):
    """Each flight (in the worker processes) loads the bindings and flies the filter: the summary says so, every
    flight has the estimate's own error, and --rerun K gives flight K's figures again."""
    out = tmp_path / "mc.json"
    argv = ["montecarlo", "-n", "3", "--scenario", "figure8", "--period", "4", "--positioning", "mocap",
            "--bindings", str(bindings)]
    assert cli.main([*argv, "--json", str(out)]) == 0
    assert "estimate: the firmware's filter with mocap" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert all(f["finite"] and f["estimate_rms_pos_err_norm_m"] > 0.0 for f in doc["flights"])
    assert cli.main([*argv, "--rerun", "1", "--json", str(tmp_path / "one.json")]) == 0
    one = json.loads((tmp_path / "one.json").read_text())["flights"][0]
    assert one["rms_pos_err_norm_m"] == doc["flights"][1]["rms_pos_err_norm_m"]


@pytest.mark.slow
def test_simulate_positioning_with_a_folder_without_bindings_is_one_line(tmp_path, capsys):
    rc = cli.main(["simulate", "--scenario", "hover", "--profile", "crazyflie", "--positioning", "mocap",
                   "--bindings", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "make sil-firmware" in err, err


# ---------------------------------------------------------------------------------------------------------------
# flights with the firmware's filter

def _setup(scenario: str, vehicle: str = "crazyflie21", **kw):
    o = SimOptions(scenario=scenario, period=4.0, profile="crazyflie", vehicle=vehicle,
                   vehicle_overrides={"motor_lag": 0.02}, **kw)
    return compare.flight_setup(o)


def _fly(bindings, scenario, vehicle="crazyflie21", t_end=None, log_every=None, system="mocap", seed=0,
         app_params=()):
    traj, pp, v, pushes, z0, q0, score = _setup(scenario, vehicle)
    est = compare.FirmwareEstimator(compare.load_bindings(bindings), system) if bindings else None
    r = firmware.fly(traj, pp, v, seed=seed, z0=z0, q0=q0, t_end=t_end, score_from_s=0.0 if t_end else score,
                     log_every=log_every, pushes=pushes, estimator=est, diverged_m=1.0, flipped_deg=90.0,
                     app_params=app_params)
    return r, est


@pytest.mark.firmware
@pytest.mark.slow
def test_the_filter_runs_the_firmwares_functions_and_its_state_is_what_the_app_reads(bindings):
    r, est = _fly(bindings, "hover", t_end=2.0, log_every=1)
    e = r.estimate
    assert r.finite and e["finite"] and not r.diverged
    assert e["predictions"] == 200 and e["measurements"] == 200 and e["resets"] == 0   # 100 Hz each, 2 s
    assert np.all(np.isfinite(r.estimate_log))
    # the filter's own data moved: its state vector holds the position the app read last
    ffi = firmware.load()[0]
    S = ffi.cast("float *", int(est._core.this))          # kalmanCoreData_t.S, its first member
    assert S[2] == pytest.approx(r.estimate_log[-1, 2], abs=0.01) and S[2] != est._params.initialZ
    assert est._params.initialZ == pytest.approx(1.0)
    # the state the app read is the filter's, not the model's truth-plus-noise: its error against the truth is
    # coloured (slow), where the model's white noise changes from tick to tick
    err = r.estimate_log[:, 2] - r.log[:, 3]
    assert np.std(err) > 0 and abs(np.corrcoef(err[:-1], err[1:])[0, 1]) > 0.9
    # quaternions of unit norm, scalar first
    assert np.allclose(np.linalg.norm(r.estimate_log[:, 6:10], axis=1), 1.0, atol=1e-5)
    # the filter keeps nothing between flights (its statics are scratch): the same flight again, bit for bit
    r2, _ = _fly(bindings, "hover", t_end=2.0, log_every=1)
    assert np.array_equal(r2.estimate_log, r.estimate_log) and np.array_equal(r2.log, r.log)


@pytest.mark.firmware
@pytest.mark.slow
def test_a_still_hover_with_mocap_is_estimated_to_the_millimetre(bindings):
    """Without IMU bias or noise the filter's position is sub-millimetre; the realistic vehicle's accelerometer
    bias (0.1 m/s^2, which the filter has no state for) leaves a few millimetres on z."""
    r, _ = _fly(bindings, "hover", vehicle="ideal")
    assert r.finite and r.estimate["rms_pos_err_norm_m"] < 1e-3, r.estimate
    r, _ = _fly(bindings, "hover")
    e = r.estimate
    assert r.finite and e["rms_pos_err_norm_m"] < 6e-3 and max(e["rms_pos_err_m"][:2]) < 1e-3, e
    assert e["rms_att_err_deg"] < 0.5, e
    assert np.linalg.norm(r.rms_pos_err_m) < 0.01


@pytest.mark.firmware
@pytest.mark.slow
def test_the_app_flies_the_figure_eight_on_the_filter(bindings):
    r, _ = _fly(bindings, "figure8")
    assert r.finite and not r.diverged and r.nonfinite_control_ticks == 0
    assert r.estimate["finite"] and r.estimate["resets"] == 0
    assert r.max_pos_err_norm_m < 0.3 and r.max_tilt_deg < 45.0
    assert np.linalg.norm(r.rms_pos_err_m) < 0.15


@pytest.mark.firmware
@pytest.mark.slow
def test_the_app_reads_a_velocity_that_lives_with_the_filters_error(bindings):
    """The app's design note 'Velocity from the position': on the figure-eight the filter's velocity errs by what its
    model leaves out (drag, the lateral acceleration) and its position moves at a rate that velocity does not
    explain; the app reading the velocity that rate corrects tracks the truth at least a fifth better than reading
    the filter's velocity as it is (PARAM velSrc = 0), and its hover is no worse (10 %)."""
    off = (("velSrc", 0),)
    f8, f8_off = _fly(bindings, "figure8")[0], _fly(bindings, "figure8", app_params=off)[0]
    assert f8.finite and not f8.diverged and f8_off.finite
    assert np.linalg.norm(f8.rms_pos_err_m) < 0.8 * np.linalg.norm(f8_off.rms_pos_err_m)
    hov, hov_off = _fly(bindings, "hover")[0], _fly(bindings, "hover", app_params=off)[0]
    assert np.linalg.norm(hov.rms_pos_err_m) < 1.1 * np.linalg.norm(hov_off.rms_pos_err_m)


@pytest.mark.slow
def test_an_estimate_that_agrees_with_itself_leaves_the_velocity_as_it_is():
    """The truth plus white noise (no filter: 1 mm and 10 mm/s per tick, crazyflie21-white) and the truth itself
    (the ideal vehicle): the velocity correction stays within its noise, and the figure-eight flies
    within 2 % of what it flies with the correction off (PARAM velSrc = 0). (Held against the velocity of this step,
    not the one half a step back, the position's 10 ms difference lagged by half a step: the ideal vehicle's error
    doubled.)"""
    for vehicle in ("crazyflie21-white", "ideal"):
        on = _fly(None, "figure8", vehicle=vehicle)[0]
        off = _fly(None, "figure8", vehicle=vehicle, app_params=(("velSrc", 0),))[0]
        a, b = np.linalg.norm(on.rms_pos_err_m), np.linalg.norm(off.rms_pos_err_m)
        assert on.finite and a == pytest.approx(b, rel=0.02), (vehicle, a, b)


@pytest.mark.firmware
@pytest.mark.slow
def test_simulate_and_compare_with_positioning(bindings, tmp_path, capsys):
    out = tmp_path / "m.json"
    rc = cli.main(["simulate", "--scenario", "hover", "--profile", "crazyflie", "--duration", "2",
                   "--positioning", "mocap", "--bindings", str(bindings), "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "estimate (the firmware's filter, mocap): RMS position error" in text, text
    m = json.loads(out.read_text())
    assert m["estimate"]["measurements"] == 200 and m["estimate"]["finite"]
    res = compare.run_flights([compare.Job("mellinger", scenario="hover", t_end=2.0, positioning="mocap"),
                               compare.Job("mellinger", scenario="hover", t_end=2.0)], bindings, workers=2)
    assert res[0].stable and res[0].estimate["predictions"] == 200 and res[1].estimate is None
    table = compare.format_table(res)
    assert "est. pos mm" in table and "est. vel mm/s" in table and "err vs est. mm" in table
    assert 0.0 < res[0].estimate["rms_err_vs_estimate_m"] < 1.0


# ---------------------------------------------------------------------------------------------------------------
# the coloured model of the estimate's error (sim/estimate_model.py, vehicles/estimates/)

SYSTEMS = ("mocap", "lighthouse", "lps-twr", "lps-tdoa", "flow")


def test_gauss_markov_fit_recovers_a_first_order_process():
    from flatquat.sim.estimate_model import gauss_markov_fit
    dt, tau, sd = 1e-3, 0.25, 0.004
    rng = np.random.default_rng(3)
    a = np.exp(-dt / tau)
    w = rng.standard_normal(400000) * sd * np.sqrt(1.0 - a * a)
    x = np.empty_like(w)
    x[0] = 0.0
    for i in range(1, len(w)):      # an AR(1) at dt: the sampled first-order Gauss-Markov process
        x[i] = a * x[i - 1] + w[i]
    f = gauss_markov_fit(x + 0.01, dt)
    assert f["mean"] == pytest.approx(0.01, abs=1e-3)
    assert f["sd"] == pytest.approx(sd, rel=0.1) and f["tau_s"] == pytest.approx(tau, rel=0.15), f
    assert f["rms"] == pytest.approx(np.hypot(f["mean"], f["sd"]), rel=1e-9)


def test_attitude_error_is_the_rotation_vector_between():
    from flatquat.sim.estimate_model import attitude_error
    from flatquat.sim.rotation import quat_exp, quat_mul
    q = np.array([quat_exp((0.3, -0.2, 1.0))])
    u = (0.01, -0.02, 0.005)
    qe = np.array([quat_mul(q[0], quat_exp(u))])
    assert np.allclose(attitude_error(qe, q), [u], atol=1e-9)
    assert np.allclose(attitude_error(-qe, q), [u], atol=1e-9)        # q and -q: one rotation


def test_the_models_second_order_process_is_its_recursion_and_has_its_variance_and_lag():
    """sim/csrc/fqs_fw.c fqs_ar2 against the recursion written here, and the process EstimateError draws: the stationary
    sd it is scaled to and its autocorrelation's 1/e lag at the correlation time asked for."""
    from flatquat.sim.estimate_model import gauss_markov_fit
    ffi, lib = firmware.load()
    rng = np.random.default_rng(5)
    w = np.ascontiguousarray(rng.standard_normal((50, 3)))
    y = np.zeros_like(w)
    last = ffi.new("double[2]", [0.3, -0.1])
    lib.fqs_ar2(ffi.cast("const double *", ffi.from_buffer(w)), ffi.cast("double *", ffi.from_buffer(y)), 50, 3, 1,
                0.9, 0.2, last)
    ref, y1, y2 = [], 0.3, -0.1
    for k in range(50):
        y1, y2 = 2 * 0.9 * y1 - 0.81 * y2 + 0.2 * w[k, 1], y1
        ref.append(y1)
    assert np.allclose(y[:, 1], ref, rtol=0, atol=1e-15) and np.all(y[:, [0, 2]] == 0.0)
    assert (last[0], last[1]) == (ref[-1], ref[-2])
    from flatquat.sim.estimate_model import EstimateError
    model = type("M", (), {})()
    model.bias = model.rate = np.zeros(9)
    model.sd, model.tau = np.full(9, 0.004), np.full(9, 0.2)
    model.motion_tau, model.gain = np.full(9, 0.2), np.zeros(9)
    e = EstimateError(model, 1, 1e-3).chunk(np.zeros(400000), np.zeros(400000))
    f = gauss_markov_fit(e[:, 0], 1e-3, max_lag_s=2.0)
    assert f["sd"] == pytest.approx(0.004, rel=0.1) and f["tau_s"] == pytest.approx(0.2, rel=0.15), f


def test_the_model_systems_are_the_positioning_systems():
    from flatquat.cli_settings import _POSITIONING
    from flatquat.sim.positioning import NAMES
    assert tuple(_POSITIONING) == tuple(NAMES) == SYSTEMS


@pytest.mark.parametrize("vehicle", ["crazyflie21", "cf21bl"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_every_vehicle_has_a_fitted_model_of_every_system_that_says_how_it_was_fitted(vehicle, system):
    from flatquat.sim.estimate_model import model_file
    m = json.loads(model_file(vehicle, system).read_text())
    assert m["command"].startswith("python -m flatquat.crazyflie.compare --bindings")
    assert f"--vehicle {vehicle} --positioning {system} --out vehicles/estimates/{vehicle}-{system}.json" \
        in m["command"] and m["positioning"] == system and m["vehicle"] == vehicle
    for case in ("hover", "figure8_T4"):
        for q in ("pos", "vel", "att"):
            assert len(m["cases"][case][q]) == 3 and all(a["rms"] > 0 and not a["tau_s"] <= 0
                                                         for a in m["cases"][case][q])
    assert m["cases"]["hover"]["ref_acc_ms"] < 1e-12 < m["cases"]["figure8_T4"]["ref_acc_ms"]


def _model_fit(vehicle: str, system: str, seeds, dt: float = 1e-3) -> dict:
    """The model's own error drawn on the fitted cases' windows (the reference acceleration of each) and fitted as
    crazyflie.compare.fit_estimate_model fits the filter's: {case: {quantity: [per axis]}}."""
    from flatquat.crazyflie.compare import FIT_CASES, _combine, fit_case
    from flatquat.sim.estimate_model import EstimateModel, gauss_markov_fit
    model = EstimateModel(vehicle, system)
    out = {}
    for scenario, period in FIT_CASES:
        traj, _, _, _, _, _, score = fit_case(scenario, period, vehicle)
        t = np.arange(int(round(traj.duration / dt))) * dt
        acc = np.linalg.norm(traj.sample(t).acc, axis=1)
        keep = t >= score - 1e-9
        fits = []
        for seed in seeds:
            e = model.process(seed, dt).chunk(t, acc)[keep]
            fits.append([gauss_markov_fit(e[:, j], dt) for j in range(9)])
        out[traj.name] = {q: [_combine([f[3 * i + j] for f in fits]) for j in range(3)]
                          for i, q in enumerate(("pos", "vel", "att"))}
    return out


@pytest.mark.parametrize("system", SYSTEMS)
def test_the_model_draws_the_error_it_was_fitted_to(system):
    """Drawn on the fitted flights' windows, the model has the committed RMS of every axis in hover and in the
    figure-eight (the motion part's gain makes the figure-eight's) to 25 %, and the hover's correlation time to
    50 % (6 seeds)."""
    from flatquat.sim.estimate_model import EstimateModel, model_file
    committed = json.loads(model_file("crazyflie21", system).read_text())["cases"]
    drawn = _model_fit("crazyflie21", system, seeds=range(6))
    drift = EstimateModel("crazyflie21", system).drift.reshape(3, 3)
    for case in drawn:
        for i, q in enumerate(("pos", "vel", "att")):
            for j, (now, was) in enumerate(zip(drawn[case][q], committed[case][q])):
                if case == "figure8_T4" and drift[i, j]:     # the drift's rate is the hover's: it errs high here
                    assert now["rms"] > 0.7 * was["rms"], (case, q, j, now, was)
                    continue
                assert now["rms"] == pytest.approx(was["rms"], rel=0.25), (case, q, j, now, was)
                if case == "hover" and not drift[i, j]:      # a drift has no correlation time
                    assert now["tau_s"] == pytest.approx(was["tau_s"], rel=0.5), (case, q, j, now, was)


def test_the_model_estimate_is_what_the_controller_reads():
    """The vehicle's model error reaches the state the app reads: a hover flown with the truth (white, no noise)
    and with the vehicle's own model (motion capture) and the Lighthouse one part by their position errors, and a
    model's draw is the same for the same seed."""
    from flatquat.sim.params import vehicle
    traj, pp, v, pushes, z0, q0, score = compare.flight_setup(_hover_options())
    white = firmware.fly(traj, pp, v.replace(estimate="white"), seed=1, z0=z0, q0=q0, score_from_s=score,
                         log_every=None)
    lh = [firmware.fly(traj, pp, v.replace(estimate="lighthouse"), seed=1, z0=z0, q0=q0, score_from_s=score,
                       log_every=None) for _ in range(2)]
    mocap = firmware.fly(traj, pp, v, seed=1, z0=z0, q0=q0, score_from_s=score, log_every=None)
    assert v.estimate == vehicle("crazyflie21").estimate == "mocap"
    assert lh[0].rms_pos_err_m == lh[1].rms_pos_err_m
    assert np.linalg.norm(lh[0].rms_pos_err_m) > 3 * np.linalg.norm(white.rms_pos_err_m)
    assert np.linalg.norm(mocap.rms_pos_err_m) > 2 * np.linalg.norm(white.rms_pos_err_m)


def _hover_options():
    from flatquat.sim.simulation import SimOptions
    return SimOptions(scenario="hover", profile="crazyflie", vehicle="crazyflie21")


@pytest.mark.firmware
@pytest.mark.slow
@pytest.mark.parametrize("system", SYSTEMS)
def test_the_committed_estimate_model_still_matches_the_filter(bindings, system):
    """The filter flown again on the fitted cases, and the model drawn on the same windows: every axis's RMS
    within 30 % and the hover's correlation time within 50 % of the filter's (the figure-eight's error follows the
    motion, which no Gauss-Markov process does: its correlation time is a description only)."""
    from flatquat.sim.estimate_model import EstimateModel
    fit = compare.fit_estimate_model(bindings, system, vehicle="crazyflie21")
    drawn = _model_fit("crazyflie21", system, seeds=range(6))
    drift = EstimateModel("crazyflie21", system).drift.reshape(3, 3)
    for case in drawn:
        for i, q in enumerate(("pos", "vel", "att")):
            for j, (model, ekf) in enumerate(zip(drawn[case][q], fit["cases"][case][q])):
                if case == "figure8_T4" and drift[i, j]:     # the drift's rate is the hover's: never optimistic
                    assert model["rms"] > 0.7 * ekf["rms"], (case, q, j, model, ekf)
                    continue
                assert model["rms"] == pytest.approx(ekf["rms"], rel=0.3), (case, q, j, model, ekf)
                if case == "hover" and not drift[i, j]:      # a drift has no correlation time
                    assert model["tau_s"] == pytest.approx(ekf["tau_s"], rel=0.5), (case, q, j, model, ekf)
