"""The robust profile's targets table (flatquat.studies.targets): its fault and settling figures on constructed
runs, and its commands reproducing its rows through the CLI. The table's numbers are measured, never asserted
here."""
from __future__ import annotations

import json

import numpy as np
import pytest

from flatquat.cli import simulate_main
from flatquat.studies import targets as tg
from flatquat.sim.run import Run
from flatquat.trajectories.trajectory import RefSample


def _run(t, pos, ref_pos) -> Run:
    n = len(t)
    z3 = np.zeros((n, 3))
    ref = RefSample(t=t, pos=ref_pos, vel=z3, acc=z3, jerk=z3, snap=z3, yaw=z3)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return Run(t=t, pos=pos, vel=z3, q=q, omega=z3, ref=ref, q_ref=q, wrench_cmd=np.zeros((n, 4)),
               wrench=np.zeros((n, 4)), saturated=np.zeros(n, bool), flags=np.zeros(n, int))


def _dip(t, t0, depth, side, tau):
    """A hover at 1 m with a dip of `depth` (m) and a sideways push of `side` (m) at t0, decaying with tau (s)."""
    s = np.where(t >= t0, np.exp(-np.clip(t - t0, 0, None) / tau) * np.clip((t - t0) / 0.1, 0, 1), 0.0)
    pos = np.zeros((len(t), 3))
    pos[:, 2] = 1.0 - depth * s
    pos[:, 0] = side * s
    ref = np.zeros((len(t), 3))
    ref[:, 2] = 1.0
    return pos, ref


def test_fault_figures_measure_the_dip_and_the_recovery():
    t = np.arange(0.0, 10.0, 0.001)
    pos, ref = _dip(t, 4.0, 0.2, 0.1, 0.5)
    f = tg.fault_figures(_run(t, pos, ref), 4.0)
    assert f["altitude_loss_m"] == pytest.approx(0.2 * np.exp(-0.1 / 0.5), rel=1e-3)
    assert f["lateral_m"] == pytest.approx(0.1 * np.exp(-0.1 / 0.5), rel=1e-3)
    # |e| = 0.2236 exp(-(t - 4)/0.5) falls below 20 mm at t - 4 = 0.5 ln(0.2236 / 0.02)
    assert f["recover_s"] == pytest.approx(0.5 * np.log(np.hypot(0.2, 0.1) / tg.RECOVER_BAND_M), abs=2e-3)


def test_altitude_loss_is_never_negative_and_a_climb_is_no_loss():
    t = np.arange(0.0, 6.0, 0.01)
    pos, ref = _dip(t, 2.0, -0.1, 0.0, 0.3)          # it climbs instead
    assert tg.fault_figures(_run(t, pos, ref), 2.0)["altitude_loss_m"] == 0.0


def test_time_in_band_never_when_the_error_stays_out():
    t = np.arange(0.0, 5.0, 0.01)
    pos, ref = np.zeros((len(t), 3)), np.zeros((len(t), 3))
    pos[:, 0] = 0.03 + 0.01 * np.sin(t)              # always outside 20 mm
    assert tg.time_in_band(_run(t, pos, ref), 0.0, tg.RECOVER_BAND_M) is None
    pos[:, 0] = 0.001                                 # always inside
    assert tg.time_in_band(_run(t, pos, ref), 0.0, tg.RECOVER_BAND_M) == 0.0
    pos[:, 0] = np.where(t < 1.5, 0.03, 0.001)         # inside from 1.5 s on, a re-entry would count again
    assert tg.time_in_band(_run(t, pos, ref), 0.5, tg.RECOVER_BAND_M) == pytest.approx(1.0, abs=0.011)


def test_every_case_has_a_command_with_its_options():
    for c in tg.cases():
        assert "--scenario" in c.cli, c.name
        for key, opt in (("cg_offset", "--set cg_offset="), ("motor_fault", "--motor-fault"),
                         ("acc_noise", "--set acc_noise="), ("acc_bias", "--set acc_bias=")):
            assert (key in c.kw.get("vehicle_overrides", {})) == (opt in c.cli), (c.name, key)
        assert ("mass_scale" in c.kw) == ("--set mass_scale=" in c.cli), c.name


def test_missed_names_each_limit_a_row_misses():
    case = tg.Case("a", "t", {}, "", limits={"rms_pos_err_norm_m": 0.01, "recover_s": 2.0})
    ratio = tg.Case("b", "t", {}, "", limits={"rms_ratio_of": ("a", 2.0)})
    rows = {"a": {"rms_pos_err_norm_m": 0.009, "recover_s": 1.0}, "b": {"rms_pos_err_norm_m": 0.017}}
    assert tg.missed(case, rows) == [] and tg.missed(ratio, rows) == []
    rows = {"a": {"rms_pos_err_norm_m": 0.011, "recover_s": None}, "b": {"rms_pos_err_norm_m": 0.023}}
    m = tg.missed(case, rows)
    assert len(m) == 2 and m[0].startswith("RMS 0.011 m > 0.01") and m[1].startswith("recovery never")
    assert tg.missed(ratio, rows) == ["RMS 0.023 m > 2 x a's = 0.022 m"]


def test_every_case_bounds_known_figures():
    names = {c.name for c in tg.cases()}
    for c in tg.cases():
        assert c.limits or "estimate off" in c.target, c.name
        for key, lim in c.limits.items():
            if key == "rms_ratio_of":
                assert lim[0] in names, c.name
            else:
                assert key in tg.LIMIT_KEYS, (c.name, key)
                assert key not in ("altitude_loss_m", "lateral_m", "recover_s") or "fault" in c.extra
                assert key != "settle_s" or "settle" in c.extra
                assert key not in ("undershoot_m", "min_z_m", "step_settle_s") or "step" in c.extra
                assert key != "not_worse_than_off" or c.compare_off


def test_tilt_jitter_is_the_rms_tilt():
    t = np.arange(0.0, 10.0, 0.001)
    ang = np.radians(0.4) * np.sin(2 * np.pi * 3 * t)             # a roll of 0.4 deg amplitude
    pos = np.zeros((len(t), 3))
    run = _run(t, pos, pos)
    run.q[:] = np.stack([np.cos(ang / 2), np.sin(ang / 2), 0 * t, 0 * t], axis=1)
    assert tg.tilt_jitter_deg(run, 2.0) == pytest.approx(0.4 / np.sqrt(2), rel=1e-3)


def test_step_figures_measure_undershoot_ground_and_settling():
    t = np.arange(0.0, 9.0, 0.001)
    ref = np.zeros((len(t), 3))
    ref[:, 2] = np.where(t >= 3.0, 0.3, 2.3)
    pos = ref.copy()
    after = t >= 3.0
    pos[after, 2] = 0.3 + 2.0 * np.exp(-(t[after] - 3.0) / 0.3) - 0.1 * np.sin(np.pi * (t[after] - 3.0) / 2.0) \
        * (t[after] < 5.0)
    f = tg.step_figures(_run(t, pos, ref), 3.0)
    assert f["undershoot_m"] == pytest.approx(-(pos[after, 2] - 0.3).min(), rel=1e-9) and f["undershoot_m"] > 0.05
    assert f["min_z_m"] == pytest.approx(pos[:, 2].min())
    err = np.abs(pos[after, 2] - 0.3)
    assert f["step_settle_s"] == pytest.approx(t[after][np.nonzero(err >= 0.02)[0][-1] + 1] - 3.0) and \
        f["step_settle_s"] > 1.0
    r = {"s": {"undershoot_m": 0.06, "min_z_m": -0.01, "step_settle_s": None}}
    case = tg.Case("s", "", {}, "", limits={"undershoot_m": 0.05, "min_z_m": None, "step_settle_s": 3.0}, extra=("step",))
    assert tg.missed(case, r) == ["undershoot 0.06 m > 0.05 m", "ground contact (lowest altitude -0.01 m)",
                                  "settle to 20 mm never (limit 3 s)"]
    off = tg.Case("o", "", {}, "", limits={"not_worse_than_off": True}, compare_off=True)
    assert tg.missed(off, {"o": {"rms_pos_err_norm_m": 0.0102, "rms_off_m": 0.0100}}) == \
        ["RMS 0.0102 m > estimate off 0.01 m"]
    assert tg.missed(off, {"o": {"rms_pos_err_norm_m": 0.01005, "rms_off_m": 0.0100}}) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hover, CG 5 mm + m1 at 85 %", "hover at 1 m, m1 at 50 % for 0.5 s from 4 s"])
def test_a_rows_command_reproduces_it(name, tmp_path, monkeypatch, capsys):
    """The command printed beside a row gives that row's figures when a user runs it."""
    case = next(c for c in tg.cases() if c.name == name)
    monkeypatch.setattr(tg, "cases", lambda: [case])
    row = tg.targets(0)[name]
    out = tmp_path / "m.json"
    argv = row["command"].split()[2:] + ["--json", str(out)]
    assert simulate_main(argv) == 0
    m = json.loads(out.read_text())
    assert m["rms_pos_err_norm_m"] == pytest.approx(row["rms_pos_err_norm_m"], rel=1e-9)
    assert m["rms_att_err_deg"] == pytest.approx(row["rms_att_err_deg"], rel=1e-9)
