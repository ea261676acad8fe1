"""`flatquat montecarlo` as a user runs it: a trajectory file, the JSON with every flight's draws and figures,
`--rerun K` giving flight K's figures exactly, a non-zero exit naming a non-finite flight, help and checked values
on every option, a progress line, and `--scheduler` on a Dask cluster with results identical per seed."""
from __future__ import annotations

import json
import math

import pytest

from flatquat.cli import _montecarlo_parser, main, montecarlo_main
from flatquat.studies import montecarlo
from flatquat.studies.montecarlo import MCConfig, run_montecarlo

from tooling import need_module

FAST = ["--profile", "crazyflie", "--loop", "core", "--workers", "1"]     # the lean C loop, one process


def _json(path):
    return json.loads(path.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", [None, "crazyflie21"])
def test_json_has_every_flight_and_rerun_replays_one(tmp_path, capsys, vehicle):
    """The JSON holds the summary, the configuration and all N flights (draws and figures); --rerun K with the
    same options gives flight K's record exactly, and prints its figures."""
    full, one = tmp_path / "mc.json", tmp_path / "k.json"
    opts = ["-n", "5", "--seed", "3", "--profile", "crazyflie", "--workers", "2"] + (
        ["--vehicle", vehicle] if vehicle else ["--loop", "core"])
    assert montecarlo_main(opts + ["--json", str(full)]) == 0
    res = _json(full)
    assert set(res) == {"summary", "config", "flights"}
    assert [f["i"] for f in res["flights"]] == list(range(5))
    for f in res["flights"]:
        for k in ("mass_scale", "inertia_scale", "init_pos_err", "init_att_err", "noise_seed",
                  "rms_pos_err_norm_m", "max_pos_err_m", "time_saturated_s", "finite"):
            assert k in f, k
        if vehicle:
            assert set(f["draws"]) == {"acc_bias", "gyro_bias", "motor_gain"}
    assert res["config"]["seed"] == 3 and res["config"]["n"] == 5
    lines = full.read_text().splitlines()
    assert sum(line.lstrip().startswith('{"i": ') for line in lines) == 5          # one flight a line
    worst = res["summary"]["worst_flight"]
    capsys.readouterr()
    assert montecarlo_main(opts + ["--rerun", str(worst), "--json", str(one)]) == 0
    again = _json(one)
    assert again["flights"] == [res["flights"][worst]]
    out = capsys.readouterr().out
    assert f"flight {worst}:" in out and f"{1e3 * res['flights'][worst]['rms_pos_err_norm_m']:.3f} mm" in out
    other = (worst + 1) % 5
    assert montecarlo_main(opts + ["--rerun", str(other), "--json", str(one)]) == 0
    assert _json(one)["flights"] == [res["flights"][other]] != [res["flights"][worst]]


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", [None, "crazyflie21"])
def test_replay_is_the_same_flight_with_its_log(vehicle):
    """The logged replay behind `--rerun K --plot` is flight K: its RMS error from 2 s equals the flight's."""
    from flatquat.sim.metrics import metrics
    cfg = MCConfig(n=4, seed=9, profile="crazyflie", vehicle=vehicle)
    f = montecarlo.rerun(cfg, 3)
    run, m = montecarlo.replay(cfg, 3)
    if vehicle is None:
        m = metrics(run, window=(montecarlo.SCORE_FROM_S, run.t[-1]))
    assert m["rms_pos_err_norm_m"] == pytest.approx(f["rms_pos_err_norm_m"], rel=1e-9)
    from flatquat.sim.params import plant_profile
    assert run.t[-1] > 10.0
    assert run.info["plant"].mass == pytest.approx(plant_profile("crazyflie").mass * f["mass_scale"], rel=1e-12)


@pytest.mark.slow
def test_rerun_plot_writes_the_flights_figures(tmp_path, capsys):
    from flatquat.sim.plots import FIGURES
    assert montecarlo_main(["-n", "4", "--rerun", "1", "--plot", str(tmp_path)] + FAST) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(f"montecarlo_paper_crazyflie_flight1_{n}.png" for n in FIGURES)


def test_rerun_outside_the_run_is_refused(capsys):
    assert montecarlo_main(["-n", "4", "--rerun", "4"] + FAST) == 2
    err = capsys.readouterr().err.strip()
    assert err == "flatquat: error: --rerun: flight 4 is not one of the 4 flights (0 to 3; -n 4)"


@pytest.mark.slow
def test_trajectory_file_is_flown(tmp_path, capsys):
    """--trajectory flies the CSV: the paper scenario written as pieces gives the paper scenario's figures (to the
    fit), its stem names the histogram, and a missing file is one error line."""
    csv = tmp_path / "my_paper.csv"
    assert main(["trajectory", "--scenario", "paper", "-o", str(csv)]) == 0
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert montecarlo_main(["-n", "3"] + FAST + ["--json", str(a)]) == 0
    assert montecarlo_main(["-n", "3"] + FAST + ["--trajectory", str(csv), "--json", str(b), "--plot",
                                                 str(tmp_path / "figs")]) == 0
    ra, rb = _json(a), _json(b)
    assert rb["summary"]["scenario"] == "my_paper" and rb["config"]["trajectory"].endswith("my_paper.csv")
    for fa, fb in zip(ra["flights"], rb["flights"]):
        assert fa["mass_scale"] == fb["mass_scale"]                    # same draws
        assert fb["rms_pos_err_norm_m"] == pytest.approx(fa["rms_pos_err_norm_m"], rel=0.1)
        assert fb["rms_pos_err_norm_m"] != fa["rms_pos_err_norm_m"]    # but the file's pieces, not the scenario
    assert (tmp_path / "figs" / "montecarlo_my_paper_crazyflie.png").is_file()
    hover = tmp_path / "hover.csv"
    assert main(["trajectory", "--scenario", "hover", "-o", str(hover)]) == 0
    assert montecarlo_main(["-n", "2"] + FAST + ["--trajectory", str(hover), "--json", str(b)]) == 0
    rh = _json(b)
    assert rh["summary"]["scenario"] == "hover"
    assert rh["flights"][0]["max_pos_err_m"] != pytest.approx(ra["flights"][0]["max_pos_err_m"], rel=0.01)
    capsys.readouterr()
    assert montecarlo_main(["-n", "2", "--trajectory", str(tmp_path / "nope.csv")] + FAST) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("flatquat: error: ") and "nope.csv" in err


def test_a_non_finite_flight_exits_1_and_is_named(tmp_path, capsys, monkeypatch):
    """A flight that comes back non-finite: exit 1, the flight named with the command that replays it, the
    statistics over the finite flights only (and said so)."""
    real = montecarlo.flight

    def flight(cfg, i):
        f = real(cfg, i)
        if i == 2:
            f.update(finite=False, rms_pos_err_norm_m=float("nan"), max_pos_err_m=float("nan"))
        return f

    monkeypatch.setattr(montecarlo, "flight", flight)
    out = tmp_path / "mc.json"
    assert montecarlo_main(["-n", "4"] + FAST + ["--json", str(out)]) == 1
    cap = capsys.readouterr()
    assert "1 of 4 flights not finite (flights 2): replay one alone with --rerun 2" in cap.err
    assert "over the 3 finite flights" in cap.out and "not finite: flights 2" in cap.out
    s = _json(out)["summary"]
    assert s["non_finite_flights"] == [2] and not s["all_finite"] and s["n_finite"] == 3
    assert s["rms_pos_err_norm_m"]["max"] == s["rms_pos_err_norm_m"]["max"]          # not NaN
    assert montecarlo_main(["-n", "4", "--rerun", "2"] + FAST) == 1
    assert "flight 2 is not finite" in capsys.readouterr().err


def test_every_option_has_help():
    ap = _montecarlo_parser()
    missing = [a.option_strings for a in ap._actions if not (a.help or "").strip()]
    assert not missing
    text = ap.format_help()
    for opt in ("--seed", "--period", "--loop", "--vehicle", "--set", "--core", "--workers", "--trajectory",
                "--rerun", "--scheduler", "--progress"):
        assert opt in text


@pytest.mark.parametrize("args, what", [
    (["-n", "0"], "-n: must be an integer >= 1 and <= 100000, got '0'"),
    (["--mass-spread", "1.5"], "--mass-spread: must be a finite number >= 0 and <= 0.8, got '1.5'"),
    (["--inertia-spread", "-0.1"], "--inertia-spread: must be a finite number >= 0 and <= 0.8, got '-0.1'"),
    (["--period", "0"], "--period: must be a finite number >= 0.5 s and <= 600 s, got '0'"),
    (["--period", "nan"], "--period: must be a finite number >= 0.5 s and <= 600 s, got 'nan'"),
    (["--workers", "0"], "--workers: must be an integer >= 1 and <= 64, got '0'"),
    (["--seed", "-1"], "--seed: must be an integer >= 0 and <= 4294967295, got '-1'"),
    (["--rerun", "-1"], "--rerun: must be an integer >= 0 and <= 99999, got '-1'"),
    (["--scenario", "figure8", "--trajectory", "x.csv"], "--trajectory: not allowed with --scenario"),
])
def test_bad_values_are_one_line(capsys, args, what):
    with pytest.raises(SystemExit) as ei:
        montecarlo_main(args)
    assert ei.value.code == 2
    assert capsys.readouterr().err == f"flatquat: error: {what}\n"


@pytest.mark.parametrize("args, what", [
    (["--profile", "paper", "--vehicle", "crazyflie21"], "--vehicle: only on the firmware loop (--loop firmware, "
     "--profile crazyflie)"),
    (["--profile", "paper", "--loop", "firmware"], "--loop: the firmware loop flies the Crazyflie app"),
    (["--core", "noise=off"], "--core noise: the firmware loop (--vehicle crazyflie21) draws its vehicle's own sensor "
     "noise"),
    (["--core", "precision=double"], "--core precision: the firmware loop (--vehicle crazyflie21) flies the app as "
     "built"),
    (["--loop", "core", "--core", "rate_source=numeric"], "--core rate_source: not in the Monte Carlo"),
    (["--set", "motor_lag=-0.02"], "--set motor_lag: must be 0 or a finite number >= 0.005 s and <= 1 s, got "
     "'-0.02'"),
    (["--set", "mass_scale=1.2"], "--set mass_scale: drawn per flight here (--mass-spread)"),
    (["--loop", "core", "--set", "cg_offset=5,0,0"], "--set cg_offset: a setting of the firmware loop's vehicle"),
    (["--set", "cg_offset=5,0"], "--set cg_offset: must be X,Y,Z"),
    (["--period", "4"], "--period: only --scenario figure8 has a period"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--workers", "4"], "--workers: with --scheduler the cluster's"),
])
def test_conflicting_options_are_refused(capsys, args, what):
    """Options the run would otherwise drop without a word."""
    assert montecarlo_main(["-n", "2"] + args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"flatquat: error: {what}") and err.count("\n") == 1


def test_vehicle_and_core_settings_reach_the_configuration():
    """--set on the firmware loop: the vehicle's overrides in SI units (motor_lag the configuration's own); --core
    on the core loop: its noise and the core's build."""
    from flatquat.cli_options import _montecarlo_config
    from flatquat.sim.params import TYPICAL_NOISE, Noise
    cfg = _montecarlo_config(_montecarlo_parser().parse_args(
        ["--set", "cg_offset=5,0,1", "--set", "gyro_noise=0.5", "--set", "motor_lag=0.05"]))
    assert cfg.vehicle == "crazyflie21" and cfg.motor_lag == 0.05
    ov = cfg.vehicle_overrides
    assert set(ov) == {"cg_offset", "gyro_noise"} and ov["gyro_noise"] == pytest.approx(math.radians(0.5))
    assert ov["cg_offset"] == pytest.approx((0.005, 0.0, 0.001))
    cfg = _montecarlo_config(_montecarlo_parser().parse_args(["--loop", "core", "--core", "noise=off", "--core",
                                                              "precision=double"]))
    assert cfg.vehicle is None and cfg.noise == Noise() and cfg.precision == "double"
    cfg = _montecarlo_config(_montecarlo_parser().parse_args(["--profile", "paper"]))
    assert cfg.vehicle is None and cfg.noise == TYPICAL_NOISE and cfg.precision == "float"


def test_progress_lines(capsys):
    assert montecarlo_main(["-n", "3", "--progress", "always"] + FAST) == 0
    err = capsys.readouterr().err
    assert "3/3 flights (100 %)" in err and err.count("\n") == 3
    assert montecarlo_main(["-n", "3", "--progress", "never"] + FAST) == 0
    assert capsys.readouterr().err == ""


def test_without_dask_the_scheduler_option_says_what_to_install(monkeypatch, capsys):
    import sys
    monkeypatch.setitem(sys.modules, "dask.distributed", None)      # as if not installed
    assert montecarlo_main(["-n", "2", "--scheduler", "tcp://127.0.0.1:8786", "--loop", "core"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flatquat: error: --scheduler needs dask.distributed: pip install 'flatquat[distributed]'")
    assert err.count("\n") == 1


def test_no_scheduler_at_the_address():
    need_module("dask.distributed")
    with pytest.raises(montecarlo.SchedulerError, match="no Dask scheduler answers at 'tcp://127.0.0.1:9'"):
        montecarlo.connect("tcp://127.0.0.1:9", timeout_s=1.0)


def test_a_scheduler_without_workers_is_an_error(monkeypatch):
    distributed = need_module("dask.distributed")
    monkeypatch.setattr(montecarlo, "SCHEDULER_TIMEOUT_S", 1.0)
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        with pytest.raises(montecarlo.SchedulerError, match="has no worker"):
            run_montecarlo(MCConfig(n=2, vehicle=None), scheduler=cluster.scheduler_address)


@pytest.mark.slow
def test_dask_cluster_gives_the_local_results(tmp_path, capsys):
    """The same flights on a one-worker LocalCluster (in this process) as in the local pool: every flight's
    draws and figures identical per seed, through the CLI."""
    distributed = need_module("dask.distributed")
    cfg = MCConfig(n=5, seed=7, profile="crazyflie", vehicle=None, workers=2)
    local = run_montecarlo(cfg)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = run_montecarlo(cfg, scheduler=cluster.scheduler_address)
        assert remote["flights"] == local["flights"]
        assert remote["summary"]["scheduler"] == cluster.scheduler_address and remote["summary"]["workers"] == 1
        other = run_montecarlo(MCConfig(n=5, seed=8, profile="crazyflie", vehicle=None),
                               scheduler=cluster.scheduler_address)
        assert other["flights"] != local["flights"]
        out = tmp_path / "d.json"
        assert montecarlo_main(["-n", "4", "--seed", "2", "--profile", "crazyflie", "--scheduler",
                                cluster.scheduler_address, "--json", str(out), "--progress", "always"]) == 0
    assert "4/4 flights (100 %)" in capsys.readouterr().err
    loc = tmp_path / "l.json"
    assert montecarlo_main(["-n", "4", "--seed", "2", "--profile", "crazyflie", "--json", str(loc)]) == 0
    assert _json(out)["flights"] == _json(loc)["flights"]


def test_a_bad_trajectory_file_is_refused_before_any_flight(tmp_path, capsys, monkeypatch):
    def no_flight(*a, **k):
        raise AssertionError("a flight was started")

    monkeypatch.setattr(montecarlo, "flight", no_flight)
    bad = tmp_path / "three.csv"
    bad.write_text("1,2,3\n")
    for path in (bad, tmp_path):
        assert montecarlo_main(["-n", "2", "--trajectory", str(path)] + FAST) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"flatquat: error: {path}") and err.count("\n") == 1
