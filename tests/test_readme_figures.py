"""The README's figures block is generated (studies/readme.py) from the committed results files, and those hold
only figures that are the same on every run: no date, no commit, no host wall time, no host description."""
from __future__ import annotations

import copy
import json
import re
import shutil
from pathlib import Path

import pytest

from flatquat.studies import readme

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
RESULTS_JSON = [ROOT / readme.FIGURES_JSON, ROOT / readme.BENCH_JSON]
RESULTS_MD = [ROOT / "docs/figures/results.md", ROOT / "bench/RESULTS.md"]


def _stale_message(readme_path: Path) -> str | None:
    """None when the block is what the results files render, else the message the test fails with."""
    have, want = readme.current(readme_path), readme.expected(readme_path)
    if have == want:
        return None
    import difflib
    diff = "".join(difflib.unified_diff(have.splitlines(True), want.splitlines(True), "README.md (block)",
                                        "rendered from the results files"))
    return f"README.md's figures block is stale: {readme.UPDATE_HINT}\n{diff}"


def test_readme_block_matches_the_results_files():
    msg = _stale_message(README)
    assert msg is None, msg


def _checkout_copy(tmp_path: Path) -> Path:
    for rel in ("README.md", readme.FIGURES_JSON, readme.BENCH_JSON):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    return tmp_path / "README.md"


def test_a_planted_stale_number_is_detected_and_update_fixes_it(tmp_path):
    path = _checkout_copy(tmp_path)
    assert _stale_message(path) is None
    # a number typed into the block by hand
    text = path.read_text()
    n = json.loads((tmp_path / readme.BENCH_JSON).read_text())["attitude_math_instr"]
    planted = f"attitude law {n} instructions"
    assert planted in text
    path.write_text(text.replace(planted, f"attitude law {n + 1} instructions"))
    msg = _stale_message(path)
    assert msg is not None and "flatquat figures" in msg and "flatquat bench" in msg
    assert f"attitude law {n + 1} instructions" in msg
    assert readme.update(path) is True
    assert path.read_text() == text and readme.update(path) is False
    # a results file that moved on without the README
    res = json.loads((tmp_path / readme.FIGURES_JSON).read_text())
    res[readme.CORE][readme.BENCH_ROW.format("PID alone")]["rms_pos_err_norm_m"] = 0.123
    (tmp_path / readme.FIGURES_JSON).write_text(json.dumps(res))
    msg = _stale_message(path)
    assert msg is not None and "+" in msg and "/ 123 mm /" in msg
    readme.update(path)
    assert _stale_message(path) is None and "123 mm" in readme.current(path)
    # the Crazyflie headline moved on: the firmware path's crazyflie21 figure-eight
    res[readme.FW][readme.HEADLINE]["rms_pos_err_norm_m"] = 0.0777
    (tmp_path / readme.FIGURES_JSON).write_text(json.dumps(res))
    msg = _stale_message(path)
    assert msg is not None and "**RMS 78 mm**" in msg
    readme.update(path)
    assert _stale_message(path) is None and "**RMS 78 mm**" in readme.current(path)
    # only the block changes: the text around it stays as it was
    before, after = text.split(readme.BEGIN)[0], text.split(readme.END)[1]
    new = path.read_text()
    assert new.startswith(before + readme.BEGIN) and new.endswith(readme.END + after)


def test_the_crazyflie_headline_is_the_firmware_path_on_the_realistic_vehicle():
    """The honest-figures rule: the README's Crazyflie headline is measured with the app in the loop on crazyflie21
    with its fitted filter estimate (the white-noise estimate and the ideal vehicle of the same path beside it,
    labelled comparison), the core-level loop's figure is the labelled previous one, and the Monte Carlo it quotes
    flies the firmware path too."""
    from flatquat.sim.params import vehicle
    assert vehicle("crazyflie21").estimate != "white"
    res = json.loads((ROOT / readme.FIGURES_JSON).read_text())
    fw = res[readme.FW]
    head, ideal, prev = fw[readme.HEADLINE], fw[readme.HEADLINE_IDEAL], fw[readme.PREVIOUS]
    white = fw[readme.HEADLINE_WHITE]
    for m, veh in ((head, "crazyflie21"), (ideal, "ideal"), (white, "crazyflie21-white")):
        assert m["vehicle"] == veh and m["controller"] == "app" and m["mode"] == "firmware", m.get("vehicle")
        assert m["scenario"] == "figure8_T4" and m["motor_lag_s"] == 0.02 and m["drag"]
        assert f"--vehicle {veh}" in m["command"] and f"--seed {m['seed']}" in m["command"]
    assert "vehicle" not in prev and prev["controller"] == "c" and "--loop core" in prev["command"]
    assert res["montecarlo"]["vehicle"] == "crazyflie21" and res["montecarlo"]["scenario"] == "figure8"
    assert res["montecarlo_core_level"]["vehicle"] == "core-level loop"
    rows = [r for r in readme.current(README).splitlines() if r.startswith("| ")]
    i_head = next(i for i, r in enumerate(rows) if f"**RMS {readme._len(head['rms_pos_err_norm_m'])}**" in r)
    assert "**Crazyflie 2.1, figure-eight T = 4 s** (realistic vehicle" in rows[i_head]
    i_ideal = next(i for i, r in enumerate(rows) if r.startswith("| the same with the estimate as the truth"))
    assert (f"RMS {readme._len(white['rms_pos_err_norm_m'])} / {readme._len(ideal['rms_pos_err_norm_m'])}"
            in rows[i_ideal]) and "(comparison" in rows[i_ideal]
    i_prev = next(i for i, r in enumerate(rows) if "comparison only, not a Crazyflie figure" in r)
    assert readme._len(prev["rms_pos_err_norm_m"]) in rows[i_prev]
    assert i_head < i_ideal < i_prev
    md = (ROOT / "docs/figures/results.md").read_text()
    for title in ("## The Crazyflie benchmark on the core-level loop", "The estimate's bandwidth",
                  "How far gains alone go", "The earlier Monte Carlo"):
        line = next(x for x in md.splitlines() if x.startswith(title))
        assert "comparison only, not a Crazyflie figure" in line, line


def test_markers_must_be_one_pair(tmp_path):
    path = _checkout_copy(tmp_path)
    path.write_text(path.read_text().replace(readme.END, ""))
    with pytest.raises(ValueError, match="figures:begin"):
        readme.update(path)


def test_render_copes_with_partial_runs():
    """`flatquat figures --mc 0` (no Monte Carlo) and `flatquat bench --no-core` still render."""
    fig = json.loads((ROOT / readme.FIGURES_JSON).read_text())
    bench = json.loads((ROOT / readme.BENCH_JSON).read_text())
    fig.pop("montecarlo", None)
    fig.pop("montecarlo_core_level", None)
    for k in ("worst_tick_instr", "instr_per_ms", "static_ram_bytes"):
        bench[k] = None
    bench["details"].pop("controller", None)
    text = readme.render(fig, bench)
    assert "Monte Carlo, " not in text and "n/a instructions on its worst" in text


# ------------------------------------------------------------------ the results files hold no host figures

# Keys ending in _s that are simulated times (not wall times); a new one must be added here on purpose.
SIMULATED_TIME_KEYS = {"disturbed_50ms_saturated_s", "duration_s", "end_s", "motor_lag_s", "motor_time_at_cap_s",
                       "push_times_s", "recovery_s", "time_saturated_s", "time_saturated_s_mean", "window_s",
                       "within_5mm_after_s", "time_saturated_scored_s", "recover_s", "settle_s", "step_settle_s"}
HOST_KEYS = {"date", "commit", "meta", "host", "python", "machine", "platform", "qemu", "cpu_count", "workers",
             "hostname", "time", "timestamp"}
DATE = re.compile(r"\b20\d\d-[01]\d-[0-3]\d\b")
COMMIT = re.compile(r"\bcommit [0-9a-f]{7,40}\b")


def host_figures(obj, path: str = "") -> list[str]:
    """Paths of keys (and string values) that describe the run or the machine rather than the code."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            kl = str(k).lower()
            p = f"{path}/{k}"
            if kl in HOST_KEYS or "wall" in kl or (kl.endswith("_s") and not kl.endswith("_rad_s") and kl not in SIMULATED_TIME_KEYS):
                out.append(p)
            out += host_figures(v, p)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += host_figures(v, f"{path}[{i}]")
    elif isinstance(obj, str) and (DATE.search(obj) or COMMIT.search(obj) or " wall" in obj.lower()):
        out.append(f"{path} = {obj[:80]!r}")
    return out


@pytest.mark.parametrize("path", RESULTS_JSON, ids=lambda p: str(p.relative_to(ROOT)))
def test_results_json_holds_no_date_commit_or_wall_time(path):
    bad = host_figures(json.loads(path.read_text()))
    assert not bad, (f"{path.relative_to(ROOT)} holds run/host figures: print them instead of writing them "
                     "(bench/suite.py host_report, studies/results.py main); a key ending in _s that is a simulated "
                     "time, not a wall time, goes into SIMULATED_TIME_KEYS here: " + ", ".join(bad[:20]))


@pytest.mark.parametrize("path", RESULTS_MD, ids=lambda p: str(p.relative_to(ROOT)))
def test_results_md_holds_no_date_commit_or_wall_time(path):
    text = path.read_text()
    bad = [m.group(0) for rx in (DATE, COMMIT) for m in rx.finditer(text)]
    bad += [line for line in text.splitlines() if "wall time" in line.lower() and "not" not in line.lower()]
    assert not bad, f"{path.relative_to(ROOT)} holds run/host figures: {bad[:10]}"


def test_the_walker_catches_planted_host_figures():
    clean = {"paper": {"run": {"window_s": [0.0, 20.0], "recovery_s": [0.35], "time_saturated_s": 0.0,
                               "rms_pos_err_m": [1e-3, 2e-3, 3e-4]}},
             "gain_sweep": [{"wp_rad_s": 6.0, "disturbed_50ms_saturated_s": 0.1}],
             "summary": {"instr_per_ms": 320.5, "stack_bytes": 244}, "toolchain": {"arm_gcc": "12.2.1"},
             "note": "exact and repeatable"}
    assert host_figures(clean) == []
    for plant in ({"meta": {"x": 1}}, {"date": "x"}, {"commit": "abc1234"}, {"wall_s": 3.2},
                  {"bench": {"paper_flight_fw_c_s": 0.02}}, {"codegen_s": 1.0}, {"montecarlo_1000_s": 4.8},
                  {"note": "at commit 3366545"}, {"note": "2026-12-14"}):
        d = copy.deepcopy(clean)
        d["extra"] = plant
        assert host_figures(d), plant
