"""What `flatquat simulate` (and `flatquat figures`) does with SimOptions once parsed: the flight, checked, flown
and reported (FlightOutput, run_flight: the trajectory's warnings, the table, the JSON and figures), and the writing of
a trajectory as the Crazyflie's degree-7 pieces with its feasibility report (flatquat trajectory and flatquat simulate
--write-trajectory).

The parsers are all in flatquat/cli.py; this module is of its layer.
"""
from __future__ import annotations

import json
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from flatquat.cli_settings import (check_flown)
from flatquat.validate import InputError, make_output_dir


# ----------------------------------------------------------------------------------------------------------------
# a flight of SimOptions, and its output
# ----------------------------------------------------------------------------------------------------------------
@contextmanager
def input_errors(*kinds):
    """A ValueError (or one of `kinds`) of the modules below -> InputError (one line, exit 2): what only they can
    find wrong with the user's options, e.g. an --app-param the app rejects, known once its init has run."""
    try:
        yield
    except InputError:
        raise
    except (ValueError, *kinds) as e:
        from flatquat.sim.firmware import AppParamsRejected
        if isinstance(e, AppParamsRejected):      # say each one's range, from the code (`flatquat app-params`)
            from flatquat.crazyflie.paramtable import rows
            rng = {r["name"]: r["range"] for r in rows()[0]}
            raise InputError(f"{e}: each must be " + "; ".join(f"{n} {rng[n]}" for n in dict.fromkeys(e.names)
                                                                if n in rng) +
                             ", and the set as a whole valid (`flatquat app-params` lists them)") from e
        raise InputError(str(e)) from e


@dataclass
class FlightOutput:
    """What a flight writes and prints beyond its table (simulate's output options)."""
    json: Path | None = None
    plot: Path | None = None
    plot_format: str = "png"
    feasibility: bool = False
    write_trajectory: Path | None = None
    pieces: int | None = None
    piece_duration: float | None = None
    max_pieces: int | None = None
    strict: bool = False

    def __post_init__(self):
        if self.max_pieces is None:
            from flatquat.trajectories.trajectory import CF_MAX_PIECES
            self.max_pieces = CF_MAX_PIECES

    @classmethod
    def of(cls, a) -> "FlightOutput":
        return cls(json=a.json, plot=a.plot, plot_format=a.plot_format, feasibility=a.feasibility,
                   write_trajectory=a.write_trajectory, pieces=a.pieces, piece_duration=a.piece_duration,
                   max_pieces=a.max_pieces, strict=a.strict)


def run_flight(o, out: FlightOutput) -> int:
    """One flight of SimOptions `o`, checked, flown and reported as `flatquat simulate` does: the trajectory's
    warnings, the table, the JSON and figures of `out`. Exit status: 0, 1 (a failed flight, or --strict), 2."""
    from flatquat.sim.metrics import format_table
    from flatquat.sim.simulation import build_plant, build_trajectory, check_options, simulate
    with input_errors():
        check_options(o)
    if out.plot:
        make_output_dir(out.plot, "--plot")  # before the flight: a folder that cannot be made costs no flight
    traj = build_trajectory(o)              # a bad file: InputError naming file:row:column
    if o.t_end is None:
        check_flown(traj.duration, o.trajectory)
    from flatquat.trajectories.checks import check_flight, gross_error
    with input_errors():                     # the app's limits after its --app-param writes
        chk = check_flight(o, traj)
    for w in chk.warnings:                   # every flight: one line per problem of the trajectory as flown
        print(f"flatquat: warning: {w}", file=sys.stderr)
    from flatquat.trajectories.trajectory import Flown
    if isinstance(traj, Flown):             # say how a file (or a moved scenario) is placed before flying it
        print(f"{getattr(traj, 'source', None) or traj.name}: {_convention(traj)}")
    if out.feasibility:
        print(json.dumps(_jsonable(chk.report), indent=1))
    if out.write_trajectory:                # written also under --strict (e.g. to refit a file with too many pieces)
        rc = _write_pieces(out, traj, out.write_trajectory, build_plant(o), "flatquat simulate")
        if rc:
            return rc
    if chk.warnings and out.strict:
        print(f"flatquat: {len(chk.warnings)} warning{'s' if len(chk.warnings) > 1 else ''} about the trajectory "
              "and --strict: not flown", file=sys.stderr)
        return 1
    estimator = None
    if o.positioning is not None:           # the firmware's own filter, from its bindings
        from flatquat.crazyflie.compare import BindingsMissing, FirmwareEstimator, load_bindings
        with input_errors(BindingsMissing):
            estimator = FirmwareEstimator(load_bindings(o.bindings), o.positioning)
    t0 = time.perf_counter()
    with input_errors(ImportError):
        run, m = simulate(o, estimator)
    wall = time.perf_counter() - t0
    label = f"{m['scenario']}, {o.profile}, {m['mode']}, " + (f"app on {m['vehicle']}" if o.vehicle else o.controller)
    if run is not None:
        print(format_table({label: m}))
    if run is not None and m.get("motors"):
        if o.vehicle:                    # the firmware path counts every tick (sim.firmware.FlightResult)
            where, ref_s = "over the whole flight", chk.report["time_saturated_s"]
        else:
            where = f"in the scored window {m['window_s'][0]:.3g}-{m['window_s'][1]:.3g} s"
            ref_s = chk.report["time_saturated_scored_s"]
        print(f"sat (s): time a commanded motor was outside [0, THRUST_MAX] (before clipping) {where}; the "
              f"reference's exact demand is outside for {ref_s:.3g} s of it")
    share = m.get("status_share") or {}
    yaw_s, desc_s = share.get("FQC_ST_YAW_YIELD", 0.0), share.get("FQC_ST_DESCENT", 0.0)
    if run is not None and o.vehicle:   # the app's stages of degradation (LOG ctrlFq.stage), 0 % too
        print(f"stages at the motors: the yaw gave way {100 * yaw_s:.3g} % of the ticks, the thrust (a descent, the "
              f"yaw rate held at its bound) {100 * desc_s:.3g} %")
    if run is not None and m.get("max_att_err_deg", 0.0) > 90.0:   # a heading turned more than a quarter turn
        print("attitude error: the angle of the rotation from the reference attitude to the attitude (q and -q "
              "are one rotation), 0 to 180 deg; near 180 deg the vehicle's heading is half a turn from the "
              "reference's (a yaw spin)")
    m["trajectory_warnings"] = list(chk.warnings)
    m["convention"] = _convention(traj)
    if m.get("estimate"):
        print(estimate_line(m["estimate"]))
    if m.get("app_estimates"):
        print(app_estimates_line(m["app_estimates"]))
    if o.vehicle:
        print(f"{label}: {m['duration_s']:.2f} s flown, RMS position error {1e3 * m['rms_pos_err_norm_m']:.2f} mm, "
              f"attitude error RMS {m['rms_att_err_deg']:.2f} deg, max tilt {m['max_tilt_deg']:.1f} deg, "
              f"saturated {m['time_saturated_s']:.2f} s ({wall:.1f} s wall)")
    else:
        print(f"({wall:.1f} s wall)")
    if out.json:
        with open(out.json, "w") as fh:
            json.dump(_jsonable(m), fh, indent=1)
    if out.plot:
        if run is None:
            print("flatquat simulate: error: --plot needs a log (--log-every >= 1)", file=sys.stderr)
            return 2
        from flatquat.sim.plots import all_figures
        paths = all_figures(run, out.plot, plot_prefix(o.trajectory, m["scenario"], o.profile),
                            pushes=run.info["pushes"], label=plot_label(o.trajectory, o.profile),
                            fmt=out.plot_format)
        print("wrote " + ", ".join(paths))
    fail = gross_error(m) if m["finite"] else "the flight diverged (non-finite state)"
    if fail:
        print(f"flatquat: flight failed: {fail}", file=sys.stderr)
        return 1
    return 0


def estimate_line(e: dict) -> str:
    """One line of the firmware filter's own error (sim.firmware.FlightResult.estimate)."""
    return (f"estimate (the firmware's filter, {e['positioning']}): RMS position error "
            f"{1e3 * e['rms_pos_err_norm_m']:.2f} mm (x/y/z {'/'.join(f'{1e3 * x:.2f}' for x in e['rms_pos_err_m'])}),"
            f" velocity {1e3 * e['rms_vel_err_norm_mps']:.1f} mm/s, attitude {e['rms_att_err_deg']:.2f} deg; "
            f"{e['predictions']} predictions, {e['measurements']} measurements"
            + (f" ({e['gated']} ranges kept out by the tag's gate)" if e.get("gated") else "")
            + f", {e['resets']} resets")


def app_estimates_line(e: dict) -> str:
    """What the app learnt of the vehicle by the end of the flight (LOG ctrlFq.mass, eta1..eta4)."""
    eta = "/".join(f"{x:.3f}" for x in e["motor_effectiveness"])
    return (f"the app's estimates at the end: mass {1e3 * e['mass_kg']:.1f} g, motor effectiveness M1..M4 {eta} "
            "(mean 1; a worn motor shows low with its yaw torque, a CG offset as the two motors on its side low; "
            "the mass is what the thrust carries, so the motors' common loss counts in it)")


def _convention(traj) -> str:
    """How the flight placed the trajectory (printed, and written to the JSON as "convention")."""
    from flatquat.trajectories.trajectory import Flown
    if not isinstance(traj, Flown):
        return "absolute: the trajectory's own coordinates, the vehicle hovering at its first point at t = 0"
    parts = []
    if traj.takeoff:
        g = traj.takeoff["ground"]
        parts.append(f"take-off from the ground at ({g[0]:.3g}, {g[1]:.3g}, 0) m to {traj.takeoff['height']:.3g} m "
                     f"in {traj.takeoff['duration']:.3g} s, {traj.t0 - traj.takeoff['duration']:.3g} s of hover")
    if traj.relative:
        p = traj.sample(traj.t0).pos[0]
        parts.append(f"relative: shifted by ({traj.shift[0]:.4g}, {traj.shift[1]:.4g}, {traj.shift[2]:.4g}) m to "
                     f"start at the hover point ({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g}) m")
    else:
        parts.append("absolute: the trajectory's own coordinates")
    if traj.timescale != 1.0:
        parts.append(f"time scale {traj.timescale:g}")
    return "; ".join(parts)


def plot_prefix(trajectory: str | None, scenario: str, profile: str) -> str:
    """Figure file names start with the input's stem (a CSV's file name without .csv; a scenario's name, e.g.
    figure8_T4) and the profile, so that two inputs never overwrite each other's figures."""
    return f"{Path(trajectory).stem if trajectory else scenario}_{profile}"


def plot_label(trajectory: str | None, profile: str) -> str:
    return f"{Path(trajectory).name}, {profile} profile" if trajectory else f"{profile} profile"


def _jsonable(m: dict) -> dict:
    out = {}
    for k, v in m.items():
        if isinstance(v, (str, int, float, bool, list, type(None))):
            out[k] = v
        elif isinstance(v, tuple):
            out[k] = list(v)
        elif isinstance(v, dict):
            out[k] = _jsonable(v)
        else:
            out[k] = str(v)
    return out


# ----------------------------------------------------------------------------------------------------------------
# a trajectory as the Crazyflie's degree-7 pieces, with its feasibility report (trajectories/mintraj.py)
# ----------------------------------------------------------------------------------------------------------------
def _pieces_of(a, traj, refit_always: bool = False):
    """traj as the pieces the options ask for: (Poly7Trajectory, fit error in m or None when traj is written as
    it is)."""
    from flatquat.trajectories import mintraj
    from flatquat.trajectories.trajectory import Poly7Trajectory
    if a.pieces is not None and a.piece_duration is not None:
        raise mintraj.WaypointError("--pieces, --piece-duration: give one of them")
    own = isinstance(traj, Poly7Trajectory) and not refit_always
    if own and a.pieces is None and a.piece_duration is None and traj.durations.size <= a.max_pieces:
        return traj, None
    n = mintraj.resolve_pieces(traj.duration, a.pieces, a.piece_duration, a.max_pieces)
    p7 = mintraj.fit_pieces(traj, n)
    return p7, mintraj.fit_error(traj, p7)


def _pieces_report(p7, plant, limits, fit_err) -> tuple[dict, list[str]]:
    import numpy as np
    from flatquat.trajectories import mintraj
    chk = mintraj.check_limits(p7, plant, limits)
    rep = chk["report"]
    rep.update(pieces=int(p7.durations.size), duration_s=float(p7.duration),
               piece_durations_s=[float(d) for d in p7.durations],
               max_knot_jump=[float(x) for x in np.abs(mintraj.knot_jumps(p7)).max(axis=(0, 2))[:5]]
               if p7.durations.size > 1 else [0.0] * 5,
               fit_error_m=fit_err, convention="absolute: the positions as given (cflib's "
               "start_trajectory(relative=True) flies them shifted to start at the hover point)")
    return rep, chk["violations"]


def _print_pieces(path, rep, viol, prog) -> None:
    fit = "" if rep["fit_error_m"] is None else f", {1e3 * rep['fit_error_m']:.3g} mm from the source"
    d = rep["piece_durations_s"]
    dur = f"{d[0]:.3g} s" if max(d) - min(d) < 1e-9 else f"{min(d):.3g}-{max(d):.3g} s"
    print(f"wrote {path}: {rep['pieces']} pieces of {dur} ({rep['duration_s']:.3g} s{fit}; absolute positions)")
    mot = (f", motors {rep['min_motor_thrust_N']:.3f}-{rep['max_motor_thrust_N']:.3f} N of {rep['motor_limit_N']}"
           if rep["motor_limit_N"] else "")
    print(f"feasibility ({rep['profile']}): max speed {rep['max_speed_m_s']:.2f} m/s, acceleration "
          f"{rep['max_acc_m_s2']:.2f} m/s^2, tilt {rep['max_tilt_deg']:.1f} deg, body rate "
          f"{rep['max_body_rate_rad_s']:.2f} rad/s{mot}, saturated {rep['time_saturated_s']:.3g} s: "
          + ("within the limits" if not viol else "outside the limits"))
    for w in viol:
        print(f"{prog}: warning: {w}", file=sys.stderr)


def _write_pieces(a, traj, path, plant, prog) -> int:
    """--write-trajectory of flatquat simulate: the reference as pieces, with its feasibility report."""
    from flatquat.trajectories import mintraj
    from flatquat.validate import InputError
    try:
        p7, err = _pieces_of(a, traj)
        p7.write_csv(path)
    except InputError as e:
        print(f"flatquat: error: {e}", file=sys.stderr)
        return 2
    rep, viol = _pieces_report(p7, plant, mintraj.Limits(), err)
    _print_pieces(path, rep, viol, prog)
    return 0
