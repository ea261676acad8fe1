"""Simulation benchmarks for `make bench` (issue 4, section 5): wall times on this machine.

  paper_flight_fw_c_s          the 20 s paper flight, firmware mode (1 kHz plant, 500/100 Hz core), C float core,
                               whole loop in C (sim.cloop); target <= 0.3 s
  paper_flight_fw_py_s         the same flight, loop in Python, the C core through cffi
  paper_flight_continuous_s    the paper's set-up (RK4 0.01 s, controller in every stage), C core through cffi
  montecarlo_1000_s            1000 seeded flights (paper scenario, crazyflie profile, noise, +-20 % mass and
                               inertia, initial errors) on 2 worker processes; target <= 30 s
Each single-flight figure is the best of `repeat` runs (the first, which may compile the C loop, is not timed).

`run()` returns the dict; `python -m flatquat.sim.bench` prints it as a Markdown table.
"""
from __future__ import annotations

import os
import time

TARGETS = {"paper_flight_fw_c_s": 0.3, "montecarlo_1000_s": 30.0}


def _best(fn, repeat: int) -> float:
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(repeat: int = 3, mc_flights: int = 1000, workers: int = 2) -> dict:
    from .montecarlo import MCConfig, run_montecarlo
    from .run import SimOptions, simulate
    out = {}
    out["paper_flight_fw_c_s"] = _best(lambda: simulate(SimOptions(mode="firmware", engine="c")), repeat)
    out["paper_flight_fw_py_s"] = _best(lambda: simulate(SimOptions(mode="firmware")), 1)
    out["paper_flight_continuous_s"] = _best(lambda: simulate(SimOptions(mode="continuous")), 1)
    run_montecarlo(MCConfig(n=workers, workers=workers))       # warm-up (builds, imports)
    mc = run_montecarlo(MCConfig(n=mc_flights, workers=workers))
    out["montecarlo_1000_s" if mc_flights == 1000 else f"montecarlo_{mc_flights}_s"] = mc["summary"]["wall_s"]
    out["montecarlo_engine"] = mc["summary"]["engine"]
    out["montecarlo_workers"] = mc["summary"]["workers"]
    out["cpu_count"] = os.cpu_count()
    out["targets"] = dict(TARGETS)
    out["meets_targets"] = {k: out[k] <= v for k, v in TARGETS.items() if k in out}
    return out


def table(r: dict) -> str:
    rows = [("20 s paper flight, firmware mode, C loop + C core (float)", "paper_flight_fw_c_s"),
            ("20 s paper flight, firmware mode, Python loop + C core", "paper_flight_fw_py_s"),
            ("20 s paper flight, continuous mode (RK4 0.01 s), Python loop + C core", "paper_flight_continuous_s"),
            (f"1000-flight Monte Carlo, {r.get('montecarlo_workers')} workers ({r.get('montecarlo_engine')} engine)",
             "montecarlo_1000_s")]
    lines = ["| simulation benchmark | wall time (s) | target (s) |", "|---|---|---|"]
    for label, key in rows:
        if key in r:
            tgt = r["targets"].get(key)
            lines.append(f"| {label} | {r[key]:.3f} | {'' if tgt is None else f'<= {tgt:g}'} |")
    return "\n".join(lines)


def summary_lines(r: dict) -> list[str]:
    """One Markdown bullet text per figure (for bench/run.py's host section, `host["sim"]`)."""
    out = [f"20 s paper flight, firmware mode (1 kHz plant, 500/100 Hz C core, float), loop in C: "
           f"{r['paper_flight_fw_c_s']:.3f} s (target <= {TARGETS['paper_flight_fw_c_s']:g} s); loop in Python: "
           f"{r['paper_flight_fw_py_s']:.3f} s; continuous mode (RK4 0.01 s): {r['paper_flight_continuous_s']:.3f} s."]
    key = "montecarlo_1000_s"
    if key in r:
        out.append(f"1000-flight Monte Carlo (crazyflie profile, noise, +-20 % mass and inertia) on "
                   f"{r['montecarlo_workers']} workers: {r[key]:.2f} s (target <= {TARGETS[key]:g} s).")
    return out


if __name__ == "__main__":
    print(table(run()))
