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
               "`python -m flatquat.readme` to re-render it from the committed results files")

# Not measured by this repository (kept here so that the block stays generated): the issue's own figures.
BENCHMARK_TARGET_MM = 10.0                 # issue 4: RMS error of the figure-eight benchmark
FIRMWARE_CONTROLLERS_MM = (39.0, 58.0)     # issue 4: the Crazyflie firmware's controllers on the same benchmark

# Rows of docs/figures/results.json the block quotes.
BENCH_ROW = "figure-8 T=4 s, 20 ms lag, drag, {}"


def _sci(x: float) -> str:
    """Two significant figures, exponent without padding: 1.1e-7."""
    mant, _, exp = f"{x:.1e}".partition("e")
    return f"{mant}e{int(exp)}"


def _mm(x_m: float) -> str:
    """A length in metres as millimetres with two significant figures (64, 6.0, 0.28)."""
    v = 1e3 * x_m
    return f"{v:.0f}" if abs(v) >= 9.95 else f"{v:.1f}" if abs(v) >= 0.995 else f"{v:.2g}"


def _hz(f: float | None) -> str:
    return "-" if f is None else f"{f:.0f}"


def _range(vals: list[str]) -> str:
    lo, hi = vals[0], vals[-1]
    return lo if lo == hi else f"{lo}-{hi}"


def _figures_text(r: dict) -> str:
    from .sim.metrics import RECOVERY_BAND_M     # a push is recovered when the error stays below it
    band = 1e3 * RECOVERY_BAND_M
    P, C = r["paper"], r["crazyflie"]
    nd = max(P["paper, no drag, no pushes"]["max_pos_err_m"])
    nd_d = max(P["paper, no drag, no pushes (C double)"]["max_pos_err_m"])
    dr = max(P["paper, drag, no pushes"]["max_pos_err_m"])
    rec = sorted(x for x in P["paper, drag, pushes (Fig. 3)"]["recovery_s"] if x is not None)
    n_push = len(P["paper, drag, pushes (Fig. 3)"]["recovery_s"])
    never = n_push - len(rec)
    count = {1: "one", 2: "two", 3: "three", 4: "four"}.get(n_push, str(n_push))
    rec_txt = (f"the {count} pushes are recovered to {band:g} mm in {rec[0]:.2f}-{rec[-1]:.2f} s"
               if rec else f"none of the {count} pushes is recovered to {band:g} mm")
    if rec and never:
        rec_txt += f" ({never} never)"
    st = r["attitude_rate_stability"]
    a, n = st["analytic"], st["numeric"]
    row = lambda name: C[BENCH_ROW.format(name)]                                         # noqa: E731
    fb = row("accel fb")
    norm = lambda name: _mm(row(name)["rms_pos_err_norm_m"])                             # noqa: E731
    off = [row(f"accel fb, drag ff x{s} of the plant's")["rms_pos_err_norm_m"] for s in ("0.5", "1.5", "2")]
    lag50 = C["figure-8 T=4 s, 50 ms lag, drag, accel fb"]["rms_pos_err_norm_m"]
    txt = (f"Simulation (`flatquat figures`, C core in the loop): without drag the paper scenario is tracked to "
           f"{_sci(nd)} m (float build; {_sci(nd_d)} m double), with the paper's drag to {_mm(dr)} mm max; "
           f"{rec_txt}. Table 1's attitude gains are stable at a {_hz(a['lowest_stable_hz'])} Hz attitude rate "
           f"and unstable at {_hz(a['highest_unstable_hz'])} Hz in the firmware loop ({_hz(n['lowest_stable_hz'])} "
           f"/ {_hz(n['highest_unstable_hz'])} Hz with numerical q_r rates). Crazyflie benchmark (figure-eight "
           f"T = 4 s, motor limits, 20 ms motor lag, the paper's drag, which the controller is not told): RMS error "
           + "/".join(_mm(x) for x in fb["rms_pos_err_m"])
           + f" mm (x/y/z; norm {_mm(fb['rms_pos_err_norm_m'])} mm, target {BENCHMARK_TARGET_MM:g} mm; "
           f"{_mm(lag50)} mm with 50 ms of lag, {norm('accel fb, sensor noise')} mm with sensor noise; "
           f"{norm('accel fb, rates numeric')} mm with `--rate-source numeric`, {norm('accel fb, rates jerksnap')} "
           f"mm with `jerksnap`) with the crazyflie profile's acceleration feedback; the paper's laws alone, PID on "
           f"position, reach {norm('PID alone')} mm (the firmware's own controllers "
           f"{FIRMWARE_CONTROLLERS_MM[0]:g}-{FIRMWARE_CONTROLLERS_MM[1]:g} mm, issue 4's figures); with the drag "
           f"feed-forward of a matched coefficient as well, {norm('accel fb, drag ff')} mm "
           f"({_mm(min(off))}-{_mm(max(off))} mm with the coefficient off by x0.5-x2).")
    mc = r.get("montecarlo")
    if mc:
        rm = mc["rms_pos_err_norm_m"]
        txt += (f" Monte Carlo ({mc['n']} seeded flights, {mc['scenario']} scenario, {mc['profile']} profile, "
                f"mass and inertia spread, initial errors, sensor noise): RMS error norm median "
                f"{_mm(rm['median'])} mm, 95th percentile {_mm(rm['p95'])} mm, max {_mm(rm['max'])} mm; all "
                f"finite: {'yes' if mc['all_finite'] else 'NO'}.")
    return txt + (" All measured figures (tracking tables, rate sources, attitude-rate stability, the Crazyflie "
                  "benchmark, robustness, Monte Carlo): [docs/figures/results.md](docs/figures/results.md).")


def _target(b: dict, key: str) -> str:
    t = b.get("targets", {}).get(key)
    if not t:
        return ""
    return f"target {t['limit']}" + (": missed" if t["status"] == "MISS" else "")


def _n(v) -> str:
    if v is None:
        return "n/a"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _bench_text(b: dict) -> str:
    d = b.get("details", {})
    ctl = d.get("controller") or {}
    sched = (ctl.get("app") or {}).get("schedule") or ctl.get("schedule") or {}
    src = "the whole app" if str(b.get("schedule_source", "")).startswith("app") else "the core schedule"
    load = sched.get("cpu_load_percent")
    load_txt = "" if load is None else f", {load:.2f} % of the 168 MHz core"
    heap = b.get("heap_symbols")
    heap_txt = "no heap" if heap == 0 else f"{_n(heap)} heap functions referenced"
    return (f"Emulated STM32F405 (`flatquat bench`): the generated attitude law {_n(b.get('attitude_math_instr'))} "
            f"instructions ({_target(b, 'attitude_math_instr')}), the position law with the flat map and its exact "
            f"rates {_n(b.get('position_math_instr'))} ({_target(b, 'position_math_instr')}); {src} "
            f"{_n(b.get('worst_tick_instr'))} instructions on its worst 1 kHz tick ({_target(b, 'worst_tick_instr')}) "
            f"and {_n(b.get('instr_per_ms'))} per ms on average ({_target(b, 'instr_per_ms')}){load_txt}; "
            f"{_n(b.get('soft_double_instr'))} software-double instructions, {heap_txt}, "
            f"{_n(b.get('stack_bytes'))} B worst-path stack ({_target(b, 'stack_bytes')}), "
            f"{_n(b.get('flash_added_bytes'))} B flash added to a linked firmware image "
            f"({_target(b, 'flash_added_bytes')}), "
            f"{_n(b.get('static_ram_bytes'))} B static RAM. Where the instructions go, per function and per "
            f"step: [bench/RESULTS.md](bench/RESULTS.md).")


WIDTH = 115     # the README's line length


def _wrap(paragraph: str) -> str:
    return textwrap.fill(paragraph, WIDTH, break_long_words=False, break_on_hyphens=False)


def render(results_figures: dict, results_bench: dict) -> str:
    """The block between the markers (markers excluded), from the two results files' contents."""
    return "\n".join(_wrap(p) if p and not p.startswith("<!--") else p for p in [
        "<!-- generated by flatquat/readme.py from the results files: do not edit by hand -->",
        "Measured figures, generated by `flatquat figures` (`make figures`, docs/figures/results.json) and "
        "`flatquat bench` (`make bench`, bench/results.json), which rewrite this block:",
        "",
        _figures_text(results_figures),
        "",
        _bench_text(results_bench),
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
    from .paths import source_root
    root = source_root()
    if root is None or not (root / "README.md").is_file():
        return None
    changed = update(root / "README.md")
    print(f"flatquat: README.md figures block {'updated' if changed else 'already up to date'} (flatquat/readme.py)",
          file=sys.stderr)
    return changed


if __name__ == "__main__":
    if update_checkout() is None:
        print("no source checkout: nothing to update")
