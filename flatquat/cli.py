"""The `flatquat` command: one entry point for everything a user runs, and every command's options.

  flatquat codegen [--out generated_c] [--check]   derive with SymPy, write (or compare) the generated C
  flatquat simulate --scenario figure8 --period 4 --profile crazyflie --json out.json
  flatquat montecarlo -n 1000 --seed 1
  flatquat figures [--out docs/figures]            the paper's figures and docs/figures/results.md
  flatquat bench                                   cost figures on the emulated STM32F405 (bench/RESULTS.md)
  flatquat compare --bindings build/sil-firmware   PID, Mellinger, Brescianini, Lee and the app: one table
  flatquat trajectory waypoints.csv -o traj.csv    minimum-snap degree-7 pieces for the Crazyflie (33 columns)
  flatquat app-params [--update | --check]          the app's ctrlFq parameter table (firmware_shim/README.md)
  flatquat sim-server [--speed 4]                  a simulated Crazyflie for cflib (udp://127.0.0.1:19850)
  flatquat fly --onboard --trajectory traj.csv     fly it (or a real Crazyflie: --uri radio://0/80/2M/E7E7E7E7E7)
  flatquat --version

One parser per command, each beside its main, here or (compare, sim-server, fly) in flatquat/cli_crazyflie.py: the
modules below take what the options mean (SimOptions, MCConfig, FlyOptions,
keyword arguments), never an argv. The same thing has the same option in every command: the trajectory's placement
(--coordinates, --takeoff, --takeoff-duration, --time-scale), the loop (--loop), the vehicle (--vehicle and the
repeatable --set NAME=VALUE of VEHICLE_SETTINGS, in the units the help gives), the controller core's settings
(--core NAME=VALUE of CORE_SETTINGS), the faults (--motor-fault, --pos-jump, --bad-quat, --pushes). Those shared
options, their tables and what the parsed options mean (simulate_options, the Monte Carlo's MCConfig) are in
flatquat/cli_options.py and flatquat/cli_settings.py; a flight's run and output (run_flight, FlightOutput) and the writing of degree-7 pieces in
flatquat/cli_flight.py; the Crazyflie integration's commands (compare, sim-server, fly) in flatquat/cli_crazyflie.py.

The Makefile targets call these. This module is the top layer: it imports every other one, none imports it.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from flatquat import __version__
from flatquat.cli_crazyflie import compare_main, fly_main, sim_server_main   # the Crazyflie integration's commands
from flatquat.cli_flight import FlightOutput, _jsonable, _pieces_of, _pieces_report, _print_pieces, run_flight
from flatquat.cli_options import (_add_app_param, _add_coordinates, _add_core_option, _add_fault_options,
                                  _add_piece_options, _add_plot_format, _add_positioning, _add_pushes,
                                  _add_takeoff_duration, _add_time_scale, _add_vehicle_options, _Formatter,
                                  _montecarlo_config, _raw, simulate_options)
from flatquat.cli_settings import (DURATION, GYRO_RANGE_DPS, HEIGHT, LOOP_HELP, LOOPS, MAX_FLIGHT_S, PERIOD, SEED,
                                   WORKERS, loop_and_vehicle, loop_fields, settings_table)
from flatquat.validate import InputError, Parser, integer, make_output_dir, output_dir, output_file, real


def codegen_main(argv: list[str]) -> int:
    p = Parser(prog="flatquat codegen", description="write generated_c/ from symbolic/")
    p.add_argument("--out", type=output_dir, default=Path("generated_c"), help="output folder (default generated_c)")
    p.add_argument("--check", action="store_true",
                   help="write nothing; compare with --out, print a unified diff and exit 1 when they differ")
    a = p.parse_args(argv)
    from flatquat.codegen import generate
    t = time.perf_counter()
    if a.check:
        diff = generate.compare(a.out)
        if diff:
            print(diff, end="")
            print(f"flatquat codegen: {a.out} is stale; update it with `flatquat codegen --out {a.out}` "
                  "(or `make codegen`)", file=sys.stderr)
            return 1
        print(f"flatquat codegen: {a.out} is up to date")
        return 0
    files = generate.write(a.out)
    print(f"flatquat codegen: {len(files)} files in {a.out} ({time.perf_counter() - t:.1f} s, "
          f"sha256 {generate.digest(files)[:16]})")
    return 0




# ----------------------------------------------------------------------------------------------------------------
# flatquat simulate
# ----------------------------------------------------------------------------------------------------------------
def _simulate_parser() -> argparse.ArgumentParser:
    from flatquat.trajectories.trajectory import SCENARIOS
    loops = "; ".join(f"{k}: {v}" for k, v in LOOP_HELP.items())
    ap = Parser(prog="flatquat simulate", formatter_class=_Formatter,
                description="Closed-loop flight of the controller (the generated C core by default). The trajectory "
                            "is checked before the flight (feasibility, continuity, the Crazyflie's trajectory memory, "
                            "yaw in degrees): one warning line per problem.",
                epilog=_raw(settings_table("--set") + "\n\n" + settings_table("--core") + "\n"))
    t = ap.add_argument_group("trajectory")
    src = t.add_mutually_exclusive_group()
    src.add_argument("--scenario", choices=list(SCENARIOS), default=None,
                     help="paper (the default): Section 4.2; figure8: --period; hover: 10 s at (0, 0, 1) m, scored "
                          "from 2 s; step: a raw 2 m step down from (0, 0, 2.3) m at 3 s (no feed-forward), scored "
                          "from 3 s after it")
    src.add_argument("--trajectory", metavar="FILE.csv",
                     help="Crazyflie high-level-commander polynomials (33 columns: duration, 8 coefficients each of "
                          "x, y, z, yaw)")
    t.add_argument("--period", type=PERIOD, default=None, metavar="S",
                   help="figure-eight period T in s, 0.5-600 (default 6; --scenario figure8 only)")
    _add_coordinates(t, "default: relative for a --trajectory file, absolute for the scenarios")
    t.add_argument("--takeoff", type=HEIGHT, metavar="HEIGHT",
                   help="start on the ground and take off to HEIGHT m (0-10) first, as the high-level commander's "
                        "takeoff (degree-7 rise, --takeoff-duration, then 1 s of hover); the hover point becomes (0, "
                        "0, HEIGHT) with --coordinates relative")
    _add_takeoff_duration(t, "2, as cflib's examples; with --takeoff")
    _add_time_scale(t, "")
    t.add_argument("--duration", type=DURATION, metavar="S",
                   help="fly this long, 0.01-3600 s (default: the trajectory's duration)")
    t.add_argument("--strict", action="store_true",
                   help="a warning about the trajectory is an error: exit 1 before flying (--feasibility and "
                        "--write-trajectory are still written)")
    v = ap.add_argument_group("vehicle and controller")
    v.add_argument("--profile", choices=["paper", "crazyflie"], default="paper",
                   help="the controller's profile and the plant: paper (Table 1, the default) or crazyflie")
    v.add_argument("--loop", choices=LOOPS, default=None,
                   help=f"{loops}. Default: continuous with --profile paper, firmware with --profile crazyflie")
    _add_vehicle_options(v, "default crazyflie21")
    v.add_argument("--seed", type=SEED, default=0,
                   help="seed of the noise and the vehicle's draws, 0 to 2**32-1 (default 0)")
    _add_app_param(v, "after its init (firmware loop)")
    _add_positioning(v)
    f = ap.add_argument_group("faults")
    _add_pushes(f, "on for the paper scenario, off otherwise")
    _add_fault_options(f)
    o = ap.add_argument_group("output")
    o.add_argument("--json", type=output_file, metavar="FILE", help="write the metrics as JSON")
    o.add_argument("--plot", type=output_dir, metavar="DIR",
                   help="write the figures into DIR as <input stem>_<profile>_<figure>.<format>: quaternion, "
                        "position, error, attitude (roll/pitch/yaw, attitude error in deg), commands (thrust, "
                        "body torque, motors), 3d")
    _add_plot_format(o)
    # at most an hour of 1 kHz ticks: one row per flight
    o.add_argument("--log-every", type=integer(0, int(MAX_FLIGHT_S * 1000)), default=None, metavar="TICKS",
                   help="log every this many ticks, 0-3600000 (default 1, coarser beyond 100 s of flight so that the "
                        "log stays under 100000 rows); 0: figures only, no plots")
    o.add_argument("--feasibility", action="store_true",
                   help="print the whole feasibility report of the trajectory (JSON)")
    o.add_argument("--write-trajectory", type=output_file, metavar="FILE.csv",
                   help="write the reference as Crazyflie degree-7 pieces continuous through snap (flatquat "
                        "trajectory does the same without a flight): the trajectory as flown (after "
                        "--coordinates, --time-scale, --takeoff), absolute coordinates")
    _add_piece_options(o)
    c = ap.add_argument_group("studies and comparisons")
    _add_core_option(c, "off")
    return ap






def simulate_main(argv: list[str]) -> int:
    a = _simulate_parser().parse_args(argv)
    return run_flight(simulate_options(a), FlightOutput.of(a))   # InputError: one line, exit 2 (main)




# ----------------------------------------------------------------------------------------------------------------
# flatquat montecarlo
# ----------------------------------------------------------------------------------------------------------------
# -n: 1 to 100000 flights (the figures fly 1000; 100000 are 100 times that, hours on a few cores)
MC_FLIGHTS_MAX = 100_000
MC_FLIGHTS = integer(1, MC_FLIGHTS_MAX)


def _montecarlo_parser():
    from flatquat.studies.montecarlo import MCConfig
    d = MCConfig()
    ap = Parser(prog="flatquat montecarlo", formatter_class=_Formatter,
                description="Seeded Monte Carlo over mass, inertia, initial error and noise (studies/montecarlo.py). "
                            "Flight K draws from (--seed, K) alone: --rerun K replays it, and the results do not "
                            "depend on --workers or --scheduler.",
                epilog=_raw(settings_table("--set") + "\n\n" + settings_table("--core", "typical") + "\n"))
    ap.add_argument("-n", type=MC_FLIGHTS, default=d.n, metavar="N",
                    help=f"number of flights, 1-100000 (default {d.n})")
    ap.add_argument("--seed", type=SEED, default=d.seed,
                    help=f"seed of every flight's draws: flight K uses (seed, K), 0 to 2**32-1 (default {d.seed})")
    t = ap.add_argument_group("trajectory")
    src = t.add_mutually_exclusive_group()
    src.add_argument("--scenario", choices=["paper", "figure8"], default=d.scenario,
                     help=f"the reference flown (default {d.scenario}); as flatquat simulate")
    src.add_argument("--trajectory", metavar="FILE.csv",
                     help="a Crazyflie 33-column CSV of degree-7 pieces instead of --scenario (with --scheduler: a "
                          "path every worker can read)")
    t.add_argument("--period", type=PERIOD, default=None, metavar="S",
                   help=f"figure-eight period T in s, 0.5-600 (default {d.period:g}; --scenario figure8 only)")
    v = ap.add_argument_group("vehicle and controller")
    v.add_argument("--profile", choices=["paper", "crazyflie"], default=d.profile,
                   help=f"controller profile and plant (default {d.profile})")
    v.add_argument("--loop", choices=["core", "firmware"], default=None,
                   help=f"core: {LOOP_HELP['core']}, with --core noise; firmware: {LOOP_HELP['firmware']}, its "
                        "draws per flight. Default: firmware with --profile crazyflie, core with --profile paper")
    _add_vehicle_options(v, "default crazyflie21; here every flight draws its own biases, motor spread and CG "
                            "direction, a --set cg_offset sets the offset's size and height")
    _add_core_option(v, "typical", "; here only precision and noise")
    _add_positioning(v)
    dr = ap.add_argument_group("the draws of each flight")
    # the spreads keep the drawn mass and inertia factors 1 +- FRAC within --set mass_scale's [0.2, 5]; the initial
    # errors: 1 m std is five times a failed flight's 0.2 m RMS, pi rad a rotation vector's largest norm
    spread = real(0.0, 0.8)
    dr.add_argument("--mass-spread", type=spread, default=d.mass_spread, metavar="FRAC",
                    help=f"plant mass uniform in model x (1 +- FRAC), FRAC in [0, 0.8] (default {d.mass_spread:g})")
    dr.add_argument("--inertia-spread", type=spread, default=d.inertia_spread,
                    metavar="FRAC", help="plant inertia uniform in model x (1 +- FRAC), one factor, FRAC in [0, 0.8] "
                                         f"(default {d.inertia_spread:g})")
    dr.add_argument("--pos-err", type=real(0.0, 1.0, unit="m"), default=d.pos_err, metavar="M",
                    help=f"initial position error, std per axis in m, 0-1 (default {d.pos_err:g})")
    dr.add_argument("--att-err", type=real(0.0, math.pi, unit="rad"), default=d.att_err, metavar="RAD",
                    help="initial attitude error, std of the rotation vector per axis in rad, 0-pi (default "
                         f"{d.att_err:g})")
    run = ap.add_argument_group("where and how the flights run")
    run.add_argument("--workers", type=WORKERS, default=None,
                     help=f"local processes flying in parallel, 1-64 (default {d.workers}; at most the cores; not with "
                          "--scheduler, whose cluster has its own)")
    run.add_argument("--scheduler", metavar="ADDRESS",
                     help="run the flights on the Dask distributed cluster of this scheduler (e.g. "
                          "tcp://127.0.0.1:8786; pip install 'flatquat[distributed]'; every worker needs flatquat "
                          "installed); the same per-flight function and results as the local run")
    run.add_argument("--rerun", type=integer(0, MC_FLIGHTS_MAX - 1), metavar="K",
                     help="fly only flight K (0 to N-1) of the run these options describe and print its draws and "
                          "figures: the same as flight K in the whole run's --json; with --plot, its time series "
                          "(as flatquat simulate --plot)")
    run.add_argument("--progress", choices=["auto", "always", "never"], default="auto",
                     help="progress on stderr: a bar on a terminal (auto, the default), lines every 10 %% also "
                          "when not a terminal (always), or none (never)")
    out = ap.add_argument_group("output")
    out.add_argument("--plot", type=output_dir, metavar="DIR",
                     help="write the histogram montecarlo_<input stem>_<profile>.<format> into DIR (with --rerun K: "
                          "flight K's figures, montecarlo_<input stem>_<profile>_flight<K>_<figure>.<format>)")
    _add_plot_format(out)
    out.add_argument("--json", type=output_file, metavar="FILE",
                     help="write the summary, the configuration and every flight's draws and figures as JSON")
    return ap




def montecarlo_main(argv: list[str]) -> int:
    a = _montecarlo_parser().parse_args(argv)
    from flatquat.studies.montecarlo import (SchedulerError, flight_text, preflight, rerun, run_montecarlo,
                                             summary_text, to_json, write_json)
    prog = "flatquat montecarlo"
    try:
        cfg = _montecarlo_config(a)
        warnings = preflight(cfg)       # the nominal flight's trajectory, as simulate checks it
    except (InputError, ValueError) as e:
        print(f"flatquat: error: {e}", file=sys.stderr)
        return 2
    for w in warnings:
        print(f"flatquat: warning: {w}", file=sys.stderr)
    if a.rerun is not None:
        if a.rerun >= cfg.n:
            print(f"flatquat: error: --rerun: flight {a.rerun} is not one of the {cfg.n} flights (0 to "
                  f"{cfg.n - 1}; -n {cfg.n})", file=sys.stderr)
            return 2
        f = rerun(cfg, a.rerun)
        print(flight_text(f))
        if a.json:
            write_json({"rerun": a.rerun, "config": cfg.as_json(), "flights": [f]}, a.json)
        if a.plot:
            from flatquat.studies.montecarlo import replay
            from flatquat.sim.plots import all_figures
            run, _ = replay(cfg, a.rerun)
            paths = all_figures(run, a.plot, f"montecarlo_{cfg.name()}_{cfg.profile}_flight{a.rerun}",
                                pushes=[], label=f"Monte Carlo flight {a.rerun}, seed {cfg.seed}",
                                fmt=a.plot_format)
            print("wrote " + ", ".join(paths))
        if not f["finite"]:
            print(f"{prog}: flight {a.rerun} is not finite", file=sys.stderr)
            return 1
        return 0
    show = a.progress == "always" or (a.progress == "auto" and sys.stderr.isatty())
    try:
        res = run_montecarlo(cfg, scheduler=a.scheduler, progress=show)
    except SchedulerError as e:
        print(f"flatquat: error: {e}", file=sys.stderr)
        return 2
    print(summary_text(res))
    if a.json:
        write_json(to_json(res), a.json)
    if a.plot:
        from flatquat.studies.montecarlo import plot_histogram
        print("wrote " + plot_histogram(res, a.plot, a.plot_format))
    bad = res["summary"]["non_finite_flights"]
    if bad:
        print(f"{prog}: {len(bad)} of {cfg.n} flights not finite (flights {', '.join(map(str, bad[:10]))}"
              f"{', ...' if len(bad) > 10 else ''}): replay one alone with --rerun {bad[0]}", file=sys.stderr)
        return 1
    return 0


# ----------------------------------------------------------------------------------------------------------------
# flatquat compare
# ----------------------------------------------------------------------------------------------------------------
def trajectory_main(argv: list[str]) -> int:
    from flatquat import validate as v
    ap = v.Parser(prog="flatquat trajectory",
                  description="Waypoints (a CSV of t,x,y,z[,yaw], or uav_trajectories' x,y,z waypoint file) or a "
                              "scenario -> the Crazyflie high-level commander's 33-column CSV of degree-7 pieces: "
                              "minimum snap through the waypoints, continuous through snap, timed to keep the "
                              "vehicle's limits; prints the feasibility report (trajectories/mintraj.py).")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("waypoints", nargs="?", metavar="WAYPOINTS.csv",
                     help="rows t,x,y,z[,yaw] (s, m, rad; optional header naming the columns) or x,y,z (no times: "
                          "allocated from the limits)")
    src.add_argument("--scenario", choices=["paper", "figure8", "hover"],
                     help="write a scenario of flatquat simulate instead (no flight)")
    ap.add_argument("--period", type=PERIOD, default=6.0, help="figure-eight period T in s, 0.5-600 (default 6)")
    ap.add_argument("-o", "--out", type=v.output_file, metavar="FILE.csv",
                    help="the 33-column CSV to write (default <input stem>_poly7.csv here)")
    ap.add_argument("--profile", choices=["crazyflie", "paper"], default="crazyflie",
                    help="the vehicle whose limits the report and the time allocation use (default crazyflie)")
    lim = ap.add_argument_group("time allocation: every limit the reference keeps")
    # v-max, a-max: 0.1 m/s and 0.1 m/s^2 keep a 100 m leg under an hour (1000 s at 0.1 m/s, 2 x sqrt(100 m /
    # 0.1 m/s^2) = 63 s); 100 m/s and 100 m/s^2 (10 g) are past any Crazyflie. rate-max: the gyro's 2000 deg/s
    # (35 rad/s, GYRO_RANGE_DPS); tilt and motor fraction: their own bounds
    lim.add_argument("--v-max", type=v.real(0.1, 100.0, unit="m/s"), default=None, metavar="M/S",
                     help="speed, 0.1-100 (default: 1 m/s for waypoints without times, else not limited)")
    lim.add_argument("--a-max", type=v.real(0.1, 100.0, unit="m/s^2"), default=None, metavar="M/S2",
                     help="reference acceleration, gravity not included, 0.1-100 (default: 2 m/s^2 for waypoints "
                          "without times, else not limited)")
    lim.add_argument("--motor-frac", type=v.real(0.0, 1.0, lo_open=True), default=0.85, metavar="FRAC",
                     help="largest motor thrust as a fraction of THRUST_MAX (default 0.85)")
    lim.add_argument("--tilt-max", type=v.real(0.0, 90.0, lo_open=True, hi_open=True), default=None,
                     metavar="DEG", help="tilt (default the controller's domain guard, flatquat.vehicles.design.TILT_MAX)")
    lim.add_argument("--rate-max", type=v.real(0.1, math.radians(GYRO_RANGE_DPS), unit="rad/s"), default=6.0,
                     metavar="RAD/S", help="body rate of the exact reference attitude, 0.1-34.9 (default 6 rad/s)")
    lim.add_argument("--keep-times", action="store_true",
                     help="keep the file's times even when they break a limit (then warn); default: stretch them")
    _add_piece_options(ap.add_argument_group("the written pieces (degree 7, continuous through snap)"))
    ap.add_argument("--json", type=v.output_file, metavar="FILE", help="write the feasibility report as JSON")
    ap.add_argument("--strict", action="store_true",
                    help="exit 1 when the written pieces break a limit or a check of flatquat simulate warns")
    ap.add_argument("--tolerance", type=v.real(0.0, 1.0, lo_open=True, unit="m"), default=0.01, metavar="M",
                    help="the pieces may pass at most this far from a waypoint at its time, else nothing is written "
                         "and the exit status is 1 (default 0.01 m: the order of the app's tracking error, "
                         "docs/figures; more pieces, --max-pieces, or fewer waypoints bring them closer)")
    a = ap.parse_args(argv)
    from flatquat.trajectories import mintraj
    from flatquat.sim.params import plant_profile
    from flatquat.trajectories.trajectory import make_trajectory
    from flatquat.validate import InputError
    plant = plant_profile(a.profile)
    limits = mintraj.Limits(v_max=a.v_max, a_max=a.a_max, motor_frac=a.motor_frac, rate_max=a.rate_max,
                            tilt_max=None if a.tilt_max is None else math.radians(a.tilt_max))
    extra = {}
    try:
        if a.scenario:
            traj = make_trajectory(a.scenario, a.period)
            stem = traj.name
            p7, err = _pieces_of(a, traj, refit_always=True)
        else:
            wp = mintraj.read_waypoints(a.waypoints)
            stem = wp.source
            if wp.t is None:
                limits.v_max = a.v_max or mintraj.V_GUESS
                limits.a_max = a.a_max or mintraj.A_GUESS
            al = mintraj.allocate(wp, plant, limits, keep_times=a.keep_times)
            extra = {"waypoints": len(wp), "waypoint_format": wp.fmt, "time_stretch": al.stretch,
                     "knot_times_s": [float(x) for x in al.times]}
            if wp.t is None:
                print(f"{a.waypoints}: {len(wp)} waypoints ({wp.fmt}), times allocated: {al.times[-1]:.3g} s")
            elif al.stretch > 1.0:
                print(f"{a.waypoints}: {len(wp)} waypoints, times stretched x{al.stretch:.3g} "
                      f"({wp.t[-1]:.3g} s -> {al.times[-1]:.3g} s) to keep the limits (--keep-times: as given)")
            p7, err = _pieces_of(a, al.traj)
            for w in wp.warnings:
                print(f"flatquat trajectory: warning: {w}", file=sys.stderr)
            dist = wp.distances(p7, al.times)
            k = max(range(len(dist)), key=lambda i: dist[i])
            extra["max_waypoint_distance_m"] = float(dist[k])
            if dist[k] > a.tolerance:
                print(f"flatquat trajectory: error: the pieces pass {1e3 * dist[k]:.3g} mm from waypoint {k + 1} "
                      f"(t = {al.times[k]:.3g} s), beyond --tolerance {1e3 * a.tolerance:g} mm: nothing written "
                      f"({len(p7.durations)} pieces for {len(wp)} waypoints: --max-pieces or fewer waypoints)",
                      file=sys.stderr)
                return 1
            print(f"{a.waypoints}: the pieces pass within {1e3 * dist[k]:.2f} mm of every waypoint (largest: "
                  f"waypoint {k + 1} at t = {al.times[k]:.3g} s)")
        out = a.out or Path(f"{stem}_poly7.csv")
        p7.write_csv(out)
    except InputError as e:
        print(f"flatquat: error: {e}", file=sys.stderr)
        return 2
    rep, viol = _pieces_report(p7, plant, limits, err)
    rep.update(extra)
    _print_pieces(out, rep, viol, "flatquat trajectory")
    # the checks of every command that flies (trajectories/checks.py), on the written file as `flatquat simulate
    # --trajectory OUT` and `flatquat fly` fly it: with the crazyflie profile on the Crazyflie 2.1 with the app's
    # limits (fly's CHECK_VEHICLE)
    from flatquat.crazyflie.groundstation import CHECK_VEHICLE
    from flatquat.sim.simulation import SimOptions
    from flatquat.trajectories.checks import check_flight
    checks = check_flight(SimOptions(trajectory=str(out), profile=a.profile,
                                     vehicle=CHECK_VEHICLE if a.profile == "crazyflie" else None)).warnings
    for w in checks:
        print(f"flatquat: warning: {w}", file=sys.stderr)
    rep["warnings"] = checks
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(_jsonable(rep), fh, indent=1)
    return 1 if ((viol or checks) and a.strict) else 0


def app_params_main(argv: list[str]) -> int:
    ap = Parser(prog="flatquat app-params",
                description="The Crazyflie app's ctrlFq parameter table (name, type, default, unit, range), "
                            "generated from the code: the PARAM declarations of firmware_shim/app/src/*.c, the "
                            "fqc_params_t comments, fqc_params_valid and the app's values after its init "
                            "(crazyflie/paramtable.py). Prints it; --update writes it into firmware_shim/README.md.")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--update", action="store_true", help="rewrite the table block of --readme")
    g.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 with a unified diff when the block of --readme differs")
    ap.add_argument("--readme", type=output_file, default=None, metavar="FILE",
                    help="the README holding the block (default firmware_shim/README.md)")
    a = ap.parse_args(argv)
    import difflib
    from flatquat.crazyflie import paramtable
    table = paramtable.markdown()
    if not (a.update or a.check):
        print(table)
        return 0
    path = a.readme or paramtable.readme_path()
    try:
        old = path.read_text()
        new = paramtable.replace_block(old, table)
    except (OSError, ValueError) as e:
        raise InputError(str(e), path) from None
    if a.check:
        if new != old:
            sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), new.splitlines(True), str(path),
                                                       "generated"))
            print(f"flatquat app-params: {path} is stale; update it with `flatquat app-params --update`",
                  file=sys.stderr)
            return 1
        print(f"flatquat app-params: {path} is up to date")
        return 0
    if new != old:
        path.write_text(new)
    print(f"flatquat app-params: {path} {'updated' if new != old else 'already up to date'}")
    return 0


# ----------------------------------------------------------------------------------------------------------------
# flatquat figures, flatquat bench
# ----------------------------------------------------------------------------------------------------------------
def figure_flights() -> list:
    """The flights `flatquat figures` draws: the paper scenario on each profile's default loop, as `flatquat
    simulate --scenario paper --profile P` flies it."""
    from flatquat.sim.simulation import SimOptions
    out = []
    for profile in ("paper", "crazyflie"):
        loop, vehicle = loop_and_vehicle(profile, None, None)
        out.append(SimOptions(scenario="paper", profile=profile, **loop_fields(loop, vehicle)))
    return out


def figures_main(argv: list[str]) -> int:
    ap = Parser(prog="flatquat figures", description="the paper's Fig. 2/3/5 redrawn and docs/figures/results.md")
    ap.add_argument("--out", type=output_dir, default=Path("docs/figures"), help="output folder (default docs/figures)")
    ap.add_argument("--mc", type=integer(0, MC_FLIGHTS_MAX), default=1000,
                    help="Monte Carlo flights, 0-100000 (0: none; default 1000)")
    ap.add_argument("--no-figures", action="store_true", help="the tables only, no PNG")
    a = ap.parse_args(argv)
    make_output_dir(a.out, "--out")
    if not a.no_figures:
        for o in figure_flights():
            rc = run_flight(o, FlightOutput(plot=a.out))
            if rc:
                return rc
    from flatquat.studies import results
    rc = results.run(a.out, a.mc, with_figures=not a.no_figures)
    if not rc:
        from flatquat.studies import readme
        readme.update_checkout()             # the README's figures block from the committed results files
    return rc


def bench_main(argv: list[str]) -> int:
    from flatquat.bench import suite
    p = Parser(prog="flatquat bench", description=" ".join(suite.__doc__.split("\n\n")[0].split()))
    # every vector is an emulator run of every function: 1000 is 60 times the default's cost
    p.add_argument("--vectors", type=integer(1, 1000), default=16,
                   help="random in-domain input vectors per function, 1-1000 (default 16)")
    p.add_argument("--build-dir", type=output_dir, default=None,
                   help="build folder (default: flatquat's cache folder, $FLATQUAT_CACHE/bench or "
                        "~/.cache/flatquat/bench)")
    p.add_argument("--no-host", action="store_true", help="skip the host figures")
    p.add_argument("--no-baseline", action="store_true", help="skip the SymPy ccode baseline")
    p.add_argument("--no-core", action="store_true", help="skip the controller core (and the app)")
    p.add_argument("--no-app", action="store_true", help="skip the out-of-tree app")
    p.add_argument("--no-sim", action="store_true", help="skip the simulation benchmarks (studies/walltime.py)")
    p.add_argument("--out", type=output_dir, default=suite.BENCH,
                   help="where RESULTS.md and results.json go (default bench/)")
    rc = suite.run_and_write(p.parse_args(argv))
    if not rc:
        from flatquat.studies import readme
        readme.update_checkout()             # the README's figures block from the committed results files
    return rc


# ----------------------------------------------------------------------------------------------------------------
# flatquat sim-server, flatquat fly
# ----------------------------------------------------------------------------------------------------------------
COMMANDS = {"codegen": (codegen_main, "derive with SymPy and write the generated C"),
            "simulate": (simulate_main, "closed-loop flight of the controller"),
            "montecarlo": (montecarlo_main, "seeded Monte Carlo over the vehicle and the initial state"),
            "figures": (figures_main, "the paper's figures and the studies (docs/figures)"),
            "bench": (bench_main, "cost figures on the emulated STM32F405 and the host"),
            "compare": (compare_main, "the firmware's own controllers and this app side by side (its bindings)"),
            "trajectory": (trajectory_main, "waypoints or a scenario -> the Crazyflie's degree-7 pieces (CSV)"),
            "app-params": (app_params_main, "the app's ctrlFq parameter table from the code (firmware_shim/README.md)"),
            "sim-server": (sim_server_main, "a simulated Crazyflie for cflib over UDP (udp://127.0.0.1:19850)"),
            "fly": (fly_main, "fly a Crazyflie or the sim-server with cflib (--onboard, --offboard)")}


def version_text() -> str:
    """`flatquat --version`: the package version and the sha256 of the generated C it carries (as `flatquat codegen`
    prints it), so that a report names the exact generated code."""
    from flatquat.paths import GENERATED_C, generated_c_digest
    try:
        h = generated_c_digest()[:16]
    except OSError:
        h = f"unavailable ({GENERATED_C} not readable)"
    return f"flatquat {__version__} (generated C sha256 {h})"


def _top_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="flatquat", description=__doc__.splitlines()[0],
                formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog="flatquat CMD --help: the options of one command. A bad option or input file is refused "
                       "with one line `flatquat: error: <where>: <what>` and exit status 2.")
    ap.add_argument("--version", action="version", version=version_text(),
                    help="print the version and the generated C's sha256, and exit")
    ap.add_argument("--debug", action="store_true",
                    help="on an error, print the Python traceback as well as the one-line message")
    sub = ap.add_subparsers(dest="command", metavar="CMD", title="commands")
    for name, (_, text) in COMMANDS.items():
        sub.add_parser(name, help=text, add_help=False)
    return ap


def main(argv: list[str] | None = None) -> int:
    """The `flatquat` command: `flatquat [--debug] CMD [options]`. An InputError (a bad option value found after
    parsing, a bad file) is one line on stderr and exit 2; with --debug the traceback too."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [x for x in argv if x != "--debug"]
    if not argv or argv[0] not in COMMANDS:
        ap = _top_parser()
        if not argv:
            ap.print_help(sys.stderr)
            return 2
        try:
            ap.parse_args(argv)      # --version, --help (exit 0), or an error naming the command (exit 2)
        except SystemExit as e:
            return e.code if isinstance(e.code, int) else 2
        return 2
    try:
        return COMMANDS[argv[0]][0](argv[1:])
    except SystemExit as e:               # a parser's refusal (2) or --help (0)
        return e.code if isinstance(e.code, int) else 2
    except InputError as e:
        if debug:
            import traceback
            traceback.print_exc()
        print(f"flatquat: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:               # `flatquat ... | head`: the reader left; nothing more to say to it
        _quiet_stdout()
        return 0
    except OSError as e:                  # a path the system refused (e.g. --out /proc/nope): one line naming it
        if debug:
            import traceback
            traceback.print_exc()
        where = f"{e.filename}: " if e.filename else ""
        print(f"flatquat: error: {where}{e.strerror or e}", file=sys.stderr)
        return 2


def _quiet_stdout() -> None:
    """After a broken pipe: stdout onto /dev/null, so that the interpreter's flush at exit raises nothing (the
    Python documentation's recipe for SIGPIPE, 'Note on SIGPIPE' in the signal module)."""
    import os
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
