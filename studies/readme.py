"""The README's figures block, rendered from the committed results files (nothing in it is typed by hand).

  docs/figures/results.json   written by `flatquat figures` (`make figures`)
  bench/results.json          written by `flatquat bench` (`make bench`)

The block sits between the markers BEGIN and END in README.md. `render(figures, bench)` is the one function that
writes its text; `update(readme)` rewrites the block in place (both commands call it after writing their
results); tests/test_readme_figures.py fails when the README's block differs from what `render` makes of the
committed results files. Only deterministic figures reach the results files (no dates, commits or wall times),
so the block changes only when a measured figure does.
"""
from __future__ import annotations

import json
import textwrap
from pathlib import Path

BEGIN = "<!-- figures:begin -->"
END = "<!-- figures:end -->"
FIGURES_JSON = Path("docs/figures/results.json")   # relative to the README's folder
BENCH_JSON = Path("bench/results.json")

UPDATE_HINT = ("run `flatquat figures` (make figures) or `flatquat bench` (make bench), which rewrite it, or "
               "`python -m flatquat.studies.readme` to re-render it from the committed results files")

# Not measured by this repository (kept here so that the block stays generated): figures quoted with the
# benchmark.
BENCHMARK_TARGET_MM = 10.0                 # the figure-eight benchmark's target: RMS error norm
FIRMWARE_CONTROLLERS_MM = (39.0, 58.0)     # the Crazyflie firmware's controllers on the same benchmark

# Rows of docs/figures/results.json the block quotes. The Crazyflie headline: the firmware path (the app in the
# loop, the firmware's motor path) on the realistic vehicle crazyflie21, with the ideal vehicle of the same path
# beside it; the core-level loop's rows ("crazyflie_core_level") are the previous, idealised figures (comparison).
FW = "firmware_path"
HEADLINE = "figure-8 T=4 s, crazyflie21"                              # studies/results.py HEADLINE
HEADLINE_IDEAL = "figure-8 T=4 s, ideal"
HEADLINE_WHITE = "figure-8 T=4 s, crazyflie21-white"
PREVIOUS = "figure-8 T=4 s, core-level loop, idealised (previous headline)"
FW_ROWS = {"t6": "figure-8 T=6 s, crazyflie21", "t6_ideal": "figure-8 T=6 s, ideal", "hover": "hover, crazyflie21",
           "hover_ideal": "hover, ideal", "cg": "figure-8 T=4 s, crazyflie21, CG offset 5 mm",
           "cg_hover": "hover, crazyflie21, CG offset 5 mm", "m85": "figure-8 T=4 s, crazyflie21, motor m1 at 85 %",
           "m85_hover": "hover, crazyflie21, motor m1 at 85 %",
           "acc": "figure-8 T=4 s, crazyflie21, accelerometer noise 1.0 m/s^2, bias 0.5 m/s^2",
           "m50_hover": "hover, crazyflie21, motor m1 at 50 % for 0.5 s from 4 s"}
CORE = "crazyflie_core_level"
BENCH_ROW = "figure-8 T=4 s, 20 ms lag, drag, {}"                    # rows of CORE


def _sci(x: float) -> str:
    """Two significant figures, exponent without padding: 1.1e-7."""
    mant, _, exp = f"{x:.1e}".partition("e")
    return f"{mant}e{int(exp)}"


def _mm(x_m: float) -> str:
    """A length in metres as millimetres with two significant figures (64, 6.0, 0.28)."""
    v = 1e3 * x_m
    return f"{v:.0f}" if abs(v) >= 9.95 else f"{v:.1f}" if abs(v) >= 0.995 else f"{v:.2g}"


def _len(x_m: float) -> str:
    """A length with its unit: millimetres below a metre (_mm), else metres with two significant figures."""
    return f"{_mm(x_m)} mm" if abs(x_m) < 0.9995 else f"{x_m:.2g} m"


def _hz(f: float | None) -> str:
    return "-" if f is None else f"{f:.0f}"


def _range(vals: list[str]) -> str:
    lo, hi = vals[0], vals[-1]
    return lo if lo == hi else f"{lo}-{hi}"


def _row(case: str, figure: str, how: str = "") -> str:
    return f"| {case} | {figure} | {how} |"


def _paper_rows(r: dict) -> list[str]:
    from flatquat.sim.metrics import RECOVERY_BAND_M     # a push is recovered when the error stays below it
    band = 1e3 * RECOVERY_BAND_M
    P = r["paper"]
    nd = max(P["paper, no drag, no pushes"]["max_pos_err_m"])
    nd_d = max(P["paper, no drag, no pushes (C double)"]["max_pos_err_m"])
    dr = max(P["paper, drag, no pushes"]["max_pos_err_m"])
    rec = sorted(x for x in P["paper, drag, pushes (Fig. 3)"]["recovery_s"] if x is not None)
    n_push = len(P["paper, drag, pushes (Fig. 3)"]["recovery_s"])
    never = n_push - len(rec)
    rec_txt = (f"{len(rec)} of {n_push} pushes recovered to {band:g} mm in {rec[0]:.2f}-{rec[-1]:.2f} s"
               if rec else f"none of the {n_push} pushes recovered to {band:g} mm")
    if rec and never:
        rec_txt += f" ({never} never)"
    st = r["attitude_rate_stability"]
    a, n = st["analytic"], st["numeric"]
    how = "the C core in the paper's loop"
    return [_row("Paper, Section 4.2, no drag", f"max error {_sci(nd)} m (float), {_sci(nd_d)} m (double)", how),
            _row("Paper, with its drag (30); then the three pushes", f"max error {_mm(dr)} mm without the pushes; "
                 f"with them, {rec_txt}", how),
            _row("Table 1's attitude gains, attitude rate", f"stable at {_hz(a['lowest_stable_hz'])} Hz, unstable "
                 f"at {_hz(a['highest_unstable_hz'])} Hz (numerical q_r rates: {_hz(n['lowest_stable_hz'])} / "
                 f"{_hz(n['highest_unstable_hz'])} Hz)", "the firmware loop")]


def _norm(m: dict) -> str:
    return _len(m["rms_pos_err_norm_m"])


def _xyz(m: dict) -> str:
    return "/".join(_mm(x) for x in m["rms_pos_err_m"])


def _crazyflie_rows(r: dict) -> list[str]:
    """The firmware path's rows (the app in the loop, the firmware's motor path): the headline crazyflie21 with the
    ideal vehicle beside it, the stress cases, the Monte Carlo, every other vehicle file, then the core-level loop's
    previous figures, labelled."""
    F, C = r[FW], r[CORE]
    h, hi, hw, prev = F[HEADLINE], F[HEADLINE_IDEAL], F[HEADLINE_WHITE], F[PREVIOUS]
    row = {k: F[v] for k, v in FW_ROWS.items()}
    mx = lambda m: _len(max(m["max_pos_err_m"]))                                         # noqa: E731
    seeds = sorted(h["seeds"]["rms_pos_err_norm_m"])
    k = len(seeds) // 2
    med = seeds[k] if len(seeds) % 2 else 0.5 * (seeds[k - 1] + seeds[k])
    sd = h["seeds"]["seeds"]
    miss = ": missed" if 1e3 * h["rms_pos_err_norm_m"] > BENCHMARK_TARGET_MM else ""
    fw = f"firmware path, seed {h['seed']}"
    out = [_row("**Crazyflie 2.1, figure-eight T = 4 s** (realistic vehicle: the firmware filter's fitted error on "
                "motion capture as its estimate, 20 ms motor lag, the paper's drag unknown to the controller)",
                f"**RMS {_norm(h)}** ({_xyz(h)} mm x/y/z; target {BENCHMARK_TARGET_MM:g} mm{miss}), max {mx(h)}, "
                f"attitude error RMS {h['rms_att_err_deg']:.1f} deg; seeds {sd[0]}-{sd[-1]}: {_len(seeds[0])} to "
                f"{_len(seeds[-1])} (median {_len(med)})", fw),
           _row("the same with the estimate as the truth 5 ms late plus white noise (comparison: the earlier "
                "headline) / on the ideal vehicle (comparison)", f"RMS {_norm(hw)} / {_norm(hi)}", fw),
           _row("Crazyflie 2.1, hover / figure-eight T = 6 s", f"{_norm(row['hover'])} / {_norm(row['t6'])} (ideal "
                f"{_norm(row['hover_ideal'])} / {_norm(row['t6_ideal'])})", fw),
           _row("Crazyflie 2.1, figure-eight T = 4 s: CG 5 mm / a motor at 85 % / accelerometer noise 1 m/s^2 and "
                "bias 0.5 m/s^2",
                f"{_norm(row['cg'])} / {_norm(row['m85'])} / {_norm(row['acc'])} (hover: {_norm(row['cg_hover'])} / "
                f"{_norm(row['m85_hover'])} / -)", fw),
           _row("Crazyflie 2.1, hover, a motor at 50 % for 0.5 s", f"max error {mx(row['m50_hover'])}", fw)]
    mc = r.get("montecarlo")
    if mc:
        rm = mc["rms_pos_err_norm_m"]
        out.append(_row(f"Monte Carlo, {mc['n']} flights, {mc['vehicle']}, figure-eight T = {mc['period']:g} s "
                        "(mass, inertia, initial errors, the vehicle's draws)",
                        f"RMS mean {_len(rm['mean'])}, 95th percentile {_len(rm['p95'])}, max {_len(rm['max'])}; "
                        f"all finite: {'yes' if mc['all_finite'] else 'NO'}", "firmware path"))
    from flatquat import vehicles
    for name in (n for n in vehicles.REGISTRY if n != vehicles.DEFAULT):
        keys = [f"figure-8 T=4 s, {name}", f"hover, {name}", f"paper scenario, pushes, {name}"]
        if all(k in F for k in keys):
            f8, hv, pa = (F[k] for k in keys)
            out.append(_row(f"{vehicles.get(name).title} (`--vehicle {name}`), figure-eight T = 4 s / hover / "
                            "paper scenario", f"{_norm(f8)} ({_xyz(f8)} mm x/y/z) / {_norm(hv)} / {_norm(pa)}",
                            f"firmware path, seed {f8['seed']}, its own motor lag"))
    cnorm = lambda name: _len(C[BENCH_ROW.format(name)]["rms_pos_err_norm_m"])          # noqa: E731
    out.append(_row("Core-level loop, idealised plant (comparison only, not a Crazyflie figure): the previous "
                    "headline / the paper's laws alone / with a matched drag feed-forward",
                    f"{_norm(prev)} / {cnorm('PID alone')} / {cnorm('accel fb, drag ff')} (the firmware's own "
                    f"controllers {FIRMWARE_CONTROLLERS_MM[0]:g}-{FIRMWARE_CONTROLLERS_MM[1]:g} mm, quoted with "
                    "the benchmark)", "the core fed directly"))
    tg = r.get("targets") or {}
    if tg:
        miss = {n: m["missed"] for n, m in tg.items() if m["missed"]}
        out.append(_row("The robust crazyflie profile's targets (studies/targets.py)",
                        f"{len(tg) - len(miss)} of {len(tg)} met" + ("; missed: " + "; ".join(
                            f"{n}: {', '.join(m)}" for n, m in miss.items()) if miss else ""), fw))
    return out


def _target(b: dict, key: str) -> str:
    t = b.get("targets", {}).get(key)
    if not t:
        return ""
    return f" (target {t['limit']}" + (": missed)" if t["status"] == "MISS" else ")")


def _pct(v) -> str:
    return "n/a" if v is None else f"{v:.1f}"


def _n(v) -> str:
    if v is None:
        return "n/a"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _bench_rows(b: dict) -> list[str]:
    d = b.get("details", {})
    ctl = d.get("controller") or {}
    sched = (ctl.get("app") or {}).get("schedule") or ctl.get("schedule") or {}
    src = "the whole app" if str(b.get("schedule_source", "")).startswith("app") else "the core schedule"
    load = sched.get("cpu_load_percent")
    load_txt = "" if load is None else f", {load:.2f} % of the 168 MHz core"
    heap = b.get("heap_symbols")
    heap_txt = "no heap" if heap == 0 else f"{_n(heap)} heap functions referenced"
    how = "emulated STM32F405, `flatquat bench`"
    return [
        _row(f"Cost: {src}", f"{_n(b.get('worst_tick_instr'))} instructions on its worst 1 kHz tick"
             f"{_target(b, 'worst_tick_instr')}, {_n(b.get('instr_per_ms'))} per ms{_target(b, 'instr_per_ms')}"
             f"{load_txt}", how),
        _row("Cost: the generated laws", f"attitude law {_n(b.get('attitude_math_instr'))} instructions"
             f"{_target(b, 'attitude_math_instr')}, position law with the flat map and its exact rates "
             f"{_n(b.get('position_math_instr'))}{_target(b, 'position_math_instr')}; generated code runs "
             f"{_pct(b.get('generated_share_position'))} % / {_pct(b.get('generated_share_attitude'))} % of the "
             "position / attitude step", how),
        _row("Memory", f"{_n(b.get('flash_added_bytes'))} B flash added to a linked image"
             f"{_target(b, 'flash_added_bytes')}, {_n(b.get('static_ram_bytes'))} B static RAM, "
             f"{_n(b.get('stack_bytes'))} B worst-path stack{_target(b, 'stack_bytes')}, "
             f"{_n(b.get('soft_double_instr'))} software-double instructions, {heap_txt}", how)]


WIDTH = 115     # the README's line length


def _wrap(paragraph: str) -> str:
    return textwrap.fill(paragraph, WIDTH, break_long_words=False, break_on_hyphens=False)


def render(results_figures: dict, results_bench: dict) -> str:
    """The block between the markers (markers excluded), from the two results files' contents: one table."""
    return "\n".join([
        "<!-- generated by studies/readme.py from the results files: do not edit by hand -->",
        _wrap("Measured figures, generated by `flatquat figures` (`make figures`, docs/figures/results.json) and "
              "`flatquat bench` (`make bench`, bench/results.json), which rewrite this table; every row's command "
              "is in [docs/figures/results.md](docs/figures/results.md) and [bench/RESULTS.md](bench/RESULTS.md). "
              "The Crazyflie rows not labelled comparison fly the app through the firmware's structs and motor "
              f"path on the realistic vehicle; the headline: `{results_figures[FW][HEADLINE]['command']}`."),
        "",
        "| case | measured | how |",
        "|---|---|---|",
        *_paper_rows(results_figures),
        *_crazyflie_rows(results_figures),
        *_bench_rows(results_bench),
    ]) + "\n"


def _load(path: Path) -> dict:
    return json.loads(path.read_text())


def expected(readme_path: Path) -> str:
    """What the block should hold, from the results files next to the README."""
    root = Path(readme_path).parent
    return render(_load(root / FIGURES_JSON), _load(root / BENCH_JSON))


def split(text: str) -> tuple[str, str, str]:
    """(before BEGIN incl. the marker line, the block, END and after); ValueError without exactly one pair."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"the README must hold exactly one {BEGIN} ... {END} pair")
    head, rest = text.split(BEGIN, 1)
    block, tail = rest.split(END, 1)
    return head + BEGIN + "\n", block.removeprefix("\n"), END + tail


def current(readme_path: Path) -> str:
    return split(Path(readme_path).read_text())[1]


def update(readme_path) -> bool:
    """Rewrite the README's block from the results files; True when the README changed."""
    readme_path = Path(readme_path)
    text = readme_path.read_text()
    head, block, tail = split(text)
    new = expected(readme_path)
    if block == new:
        return False
    readme_path.write_text(head + new + tail)
    return True


def update_checkout() -> bool | None:
    """Update the README of the source checkout from its results files and say so on stderr; None (and nothing
    done) when flatquat runs from an installed package, else whether the README changed."""
    import sys
    from flatquat.paths import source_root
    root = source_root()
    if root is None or not (root / "README.md").is_file():
        return None
    changed = update(root / "README.md")
    print(f"flatquat: README.md figures block {'updated' if changed else 'already up to date'} (studies/readme.py)",
          file=sys.stderr)
    return changed


if __name__ == "__main__":
    if update_checkout() is None:
        print("no source checkout: nothing to update")
