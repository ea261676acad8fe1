"""Simulation benchmarks for `make bench`: wall times on this machine.

  paper_flight_fw_c_s          the 20 s paper flight, firmware mode (1 kHz plant, 500/100 Hz core), C float core,
                               whole loop in C (sim.cloop); target <= 0.3 s
  paper_flight_continuous_s    the paper's set-up (RK4 0.01 s, controller in every stage), whole loop in C
  montecarlo_1000_s            1000 seeded flights (paper scenario, crazyflie profile, noise, +-20 % mass and
                               inertia, initial errors) on 2 worker processes; target <= 30 s
  firmware_1h_cpu_s            a one-hour flight on the firmware path (the app on the crazyflie21 vehicle,
  firmware_1h_peak_rss_mb      figure-eight then hover, figures streamed, no log): CPU seconds and peak
                               memory of the process that flies it; targets <= 60 s, <= 500 MB
  file_1h_wall_s               a one-hour flight of a trajectory file as a user runs it (`flatquat simulate
  file_1h_peak_rss_mb          --profile crazyflie --trajectory F --duration 3600`: the figure-eight T = 4 s
                               pieces, then their end held; the command's own log, checks and figures): wall
                               seconds and peak memory; targets <= 60 s, <= 200 MB (any one-hour flight)
Each single-flight figure is the best of `repeat` runs (the first, which may compile the C loop, is not timed).

`run()` returns the dict; `python -m flatquat.studies.walltime` prints it as a Markdown table.
"""
from __future__ import annotations

import os
import time

TARGETS = {"paper_flight_fw_c_s": 0.3, "montecarlo_1000_s": 30.0, "firmware_1h_cpu_s": 60.0,
           "firmware_1h_peak_rss_mb": 500.0, "file_1h_wall_s": 60.0, "file_1h_peak_rss_mb": 200.0}

_LONG_FLIGHT = """
import json, resource, time
from flatquat.sim.simulation import SimOptions, simulate
t0 = time.process_time()
_, m = simulate(SimOptions(scenario="figure8", period=4.0, profile="crazyflie", vehicle="crazyflie21",
                           t_end=3600.0, log_every=None))
cpu = time.process_time() - t0
# VmHWM: this process's peak resident memory since its exec (ru_maxrss would keep the forking parent's peak)
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:")]
peak = float(hwm[0].split()[1]) / 1024.0 if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"cpu_s": cpu, "peak_rss_mb": peak,
                  "finite": m["finite"], "duration_s": m["duration_s"]}))
"""

_FILE_FLIGHT = """
import contextlib, io, json, os, resource, sys, tempfile, time
from flatquat import cli
with tempfile.TemporaryDirectory() as d:
    f = os.path.join(d, "figure8.csv")
    with contextlib.redirect_stdout(io.StringIO()):
        assert cli.main(["trajectory", "--scenario", "figure8", "--period", "4", "-o", f]) == 0
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        rc = cli.main(["simulate", "--profile", "crazyflie", "--trajectory", f, "--duration", "3600"])
    wall = time.perf_counter() - t0
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:")]
peak = float(hwm[0].split()[1]) / 1024.0 if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"wall_s": wall, "peak_rss_mb": peak, "rc": rc}))
"""


def _in_fresh_process(script: str) -> dict:
    """A script's last JSON line, run in a fresh process (its peak memory is the flight's alone)."""
    import json
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def long_flight() -> dict:
    """The one-hour firmware-path flight."""
    return _in_fresh_process(_LONG_FLIGHT)


def file_flight() -> dict:
    """The one-hour flight of a trajectory file through the command line."""
    return _in_fresh_process(_FILE_FLIGHT)


def _best(fn, repeat: int) -> float:
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(repeat: int = 3, mc_flights: int = 1000, workers: int = 2) -> dict:
    from flatquat.studies.montecarlo import MCConfig, run_montecarlo
    from flatquat.sim.simulation import SimOptions, simulate
    out = {}
    out["paper_flight_fw_c_s"] = _best(lambda: simulate(SimOptions(mode="firmware")), repeat)
    out["paper_flight_continuous_s"] = _best(lambda: simulate(SimOptions(mode="continuous")), repeat)
    run_montecarlo(MCConfig(n=workers, workers=workers))       # warm-up (builds, imports)
    mc = run_montecarlo(MCConfig(n=mc_flights, workers=workers))
    out["montecarlo_1000_s" if mc_flights == 1000 else f"montecarlo_{mc_flights}_s"] = mc["summary"]["wall_s"]
    out["montecarlo_workers"] = mc["summary"]["workers"]
    lf = long_flight()
    out["firmware_1h_cpu_s"], out["firmware_1h_peak_rss_mb"] = lf["cpu_s"], lf["peak_rss_mb"]
    ff = file_flight()
    out["file_1h_wall_s"], out["file_1h_peak_rss_mb"] = ff["wall_s"], ff["peak_rss_mb"]
    out["cpu_count"] = os.cpu_count()
    out["targets"] = dict(TARGETS)
    out["meets_targets"] = {k: out[k] <= v for k, v in TARGETS.items() if k in out}
    return out


def table(r: dict) -> str:
    rows = [("20 s paper flight, firmware mode, C loop + C core (float)", "paper_flight_fw_c_s"),
            ("20 s paper flight, continuous mode (RK4 0.01 s), C loop + C core (float)", "paper_flight_continuous_s"),
            (f"1000-flight Monte Carlo, {r.get('montecarlo_workers')} workers (C loop)",
             "montecarlo_1000_s"),
            ("1 h flight, firmware path (app on crazyflie21): CPU time", "firmware_1h_cpu_s"),
            ("the same: peak memory of its process (MB, not s)", "firmware_1h_peak_rss_mb"),
            ("1 h flight of a trajectory file, `flatquat simulate --trajectory F --duration 3600`: wall time",
             "file_1h_wall_s"),
            ("the same: peak memory of its process (MB, not s)", "file_1h_peak_rss_mb")]
    lines = ["| simulation benchmark | wall time (s) | target (s) |", "|---|---|---|"]
    for label, key in rows:
        if key in r:
            tgt = r["targets"].get(key)
            lines.append(f"| {label} | {r[key]:.3f} | {'' if tgt is None else f'<= {tgt:g}'} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table(run()))
