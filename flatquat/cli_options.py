"""The options several `flatquat` commands share, and what they mean: the loops, the vehicle's settings (--set
NAME=VALUE of VEHICLE_SETTINGS, in the units the help gives) and the controller core's (--core NAME=VALUE of
CORE_SETTINGS), their tables and their parsing, the faults (--motor-fault, --pos-jump, --bad-quat, --pushes), the
shared `_add_*` option helpers, and the parsed options of simulate and montecarlo -> SimOptions and MCConfig.

The parsers themselves are all in flatquat/cli.py (one per command, in one place); this module is of its layer.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from flatquat.validate import InputError, fields, integer, real
from flatquat.cli_settings import (CORE_SETTINGS, DURATION, FLIGHT_TIME, POSITION, RAMP, TIME_SCALE,
                                   VEHICLE_SETTINGS, _FAULT_OPTIONS, _SettingsAction, _faults, _options_fields,
                                   _vehicle_choices, check_flown, core_settings, loop_and_vehicle, loop_fields,
                                   parse_settings, settings_table, vehicle_overrides, vehicle_settings)


# ----------------------------------------------------------------------------------------------------------------
# options several commands share, defined once
# ----------------------------------------------------------------------------------------------------------------
class _Formatter(argparse.HelpFormatter):
    """argparse's help, the epilog as written (a table)."""

    def _fill_text(self, text, width, indent):
        if text.startswith("\x00"):
            return text[1:]
        return super()._fill_text(text, width, indent)

    def _format_action_invocation(self, action):
        if isinstance(action, _PairAction):       # each option string with its own metavar
            return ", ".join(f"{o} {m}" for o, m in action.metavars.items())
        return super()._format_action_invocation(action)


class _PairAction(argparse.Action):
    """Two options that only mean something together, as one entry of the help: each option string stores its
    value into its own dest (`metavars`: option string -> metavar; dest: the option's name without dashes)."""

    def __init__(self, option_strings, dest, metavars: dict, **kw):
        self.metavars = metavars
        super().__init__(option_strings, dest, metavar=next(iter(metavars.values())), **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, option_string.lstrip("-").replace("-", "_"), values)


POSITIONING_ANCHORS_HELP = ("lps-twr and lps-tdoa take their anchors as SYSTEM:ANCHORS, a preset (box8, the "
                            "default, or paper6) or a JSON file of the same form")


def positioning_system(text: str) -> str:
    """An argparse type: `text` if sim.positioning knows it (with its anchors), else the reason in one line."""
    import argparse
    from flatquat.sim import positioning
    try:
        positioning.get(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def _add_positioning(g) -> None:
    """--positioning SYSTEM with --bindings DIR (simulate): the firmware's own state estimator in the loop."""
    from flatquat.sim.positioning import NAMES
    g.add_argument("--positioning", "--bindings", action=_PairAction, dest="positioning", default=None,
                   metavars={"--positioning": "SYSTEM", "--bindings": "DIR"},
                   help=f"the firmware's own state estimator (its extended Kalman filter, from the firmware "
                        f"bindings in DIR built by `make sil-firmware CRAZYFLIE_BASE=<tree>`) in the firmware loop, "
                        f"fed by the positioning system SYSTEM, one of {', '.join(NAMES)} (mocap: an external pose "
                        f"as cflib's send_extpose sends it; {POSITIONING_ANCHORS_HELP}); both options together "
                        f"(default: the estimate is the vehicle's model of that filter's error, --set estimate)")


def positioning_fields(a, loop: str) -> dict:
    """--positioning / --bindings -> the SimOptions fields positioning, bindings; InputError naming the option."""
    pos, bindings = getattr(a, "positioning", None), getattr(a, "bindings", None)
    if pos is None and bindings is None:
        return {}
    if pos is None:
        raise InputError("the firmware bindings of the filter that --positioning puts in the loop: only with "
                         "--positioning", "--bindings")
    from flatquat.sim import positioning
    try:
        positioning.get(pos)
    except ValueError as e:
        raise InputError(str(e), "--positioning") from None
    if bindings is None:
        raise InputError("needs the firmware's filter: give its bindings with --bindings DIR (built by `make "
                         f"sil-firmware CRAZYFLIE_BASE=<tree>`), or fly its fitted error with --set "
                         f"estimate={pos.split(':')[0]}", "--positioning")
    if loop != "firmware":
        raise InputError(f"feeds the firmware's filter on the firmware loop (--loop firmware); the {loop} loop has "
                         "none", "--positioning")
    return {"positioning": pos, "bindings": bindings}


def _raw(text: str) -> str:
    return "\x00" + text


def _add_vehicle_options(g, default_help: str, core_loop: bool = True) -> None:
    """--vehicle and --set (simulate, montecarlo, compare)."""
    g.add_argument("--vehicle", choices=_vehicle_choices(), default=None, metavar="NAME",
                   help=f"the firmware loop's vehicle, one of {', '.join(_vehicle_choices())}: a vehicle file of "
                        f"vehicles/ (cf21bl: the Crazyflie 2.1 Brushless), idealised (ideal is crazyflie21's: no "
                        f"sensor noise, bias, delay, CG offset, spread or sag), or with the earlier white-noise "
                        f"estimate (<name>-white: 1 mm, 10 mm/s, 0.5 deg, 5 ms) ({default_help})")
    g.add_argument("--set", action=_SettingsAction, table=lambda: settings_table("--set"), default=[],
                   metavar="NAME=VALUE",
                   help="set a quantity of the vehicle, in the unit `--set help` lists with the names and the "
                        "defaults (repeatable), e.g. --set cg_offset=5,0,0 (mm) --set gyro_noise=0.5 (deg/s) --set "
                        "est_delay=10 (ms) --set motor_lag=0.05 (s)")


def _add_core_option(g, noise_default: str, extra: str = "") -> None:
    g.add_argument("--core", action=_SettingsAction, table=lambda: settings_table("--core", noise_default),
                   default=[], metavar="NAME=VALUE",
                   help="set the controller core's build, rates and inputs on the continuous and core loops "
                        "(repeatable; `--core help` lists them): precision=float|double, "
                        "rate_source=analytic|jerksnap|numeric, att_rate=HZ, drag_feedforward=on|off, "
                        f"noise=off|typical (core loop; default {noise_default}){extra}")


def _add_fault_options(g) -> None:
    """The vehicle's faults (simulate, compare); the firmware loop."""
    # MOTOR: the firmware's numbering, m1-m4 (power_distribution_quadrotor.c, the motor.m1-m4 logs); GAIN up to 2: a motor giving more
    # than it is asked (a mismatched propeller) as well as a weak or dead one; DUR up to 1e9 s, "until the end": the
    # figures' commands write a motor weak for the whole flight so (docs/figures/results.md, `1 0.85 0 1e9`);
    # TICKS of the 1 kHz estimate, at most 10 s of them; KIND one of the two bad quaternions fqs_fw.c writes
    g.add_argument("--motor-fault", action=fields(("MOTOR", integer(1, 4)), ("GAIN", real(0.0, 2.0)),
                                                  ("T0", FLIGHT_TIME), ("DUR", real(0.0, 1e9, unit="s"))),
                   help="motor MOTOR (1-4: m1-m4, as the firmware numbers them) at GAIN (0-2) of its thrust from "
                        "T0 s (0-3600) for DUR s (0-1e9: 1e9 until the end; firmware loop)")
    g.add_argument("--pos-jump", action=fields(("T", FLIGHT_TIME), ("DX", POSITION), ("DY", POSITION),
                                               ("DZ", POSITION)),
                   help="the position estimate jumps by (DX, DY, DZ) m (+-100) at T s (0-3600), a re-acquisition "
                        "(firmware loop)")
    g.add_argument("--bad-quat", action=fields(("T", FLIGHT_TIME), ("TICKS", integer(1, 10000)),
                                               ("KIND", integer(0, 1))),
                   help="a bad attitude estimate from T s (0-3600) for TICKS 1 ms ticks (1-10000): KIND 0 NaN, 1 "
                        "norm 2 (firmware loop)")


def _add_pushes(g, default_help: str) -> None:
    g.add_argument("--pushes", choices=["on", "off"], default=None,
                   help=f"the paper's pushes at 8.11, 8.57, 14.19 s of the trajectory (default {default_help})")


def _pushes(a) -> bool | None:
    return None if a.pushes is None else a.pushes == "on"


def _add_app_param(g, when: str) -> None:
    g.add_argument("--app-param", action="append", default=[], metavar="NAME=VALUE",
                   help=f"set a PARAM of the app's group ctrlFq {when}, as cfclient does (repeatable), e.g. "
                        "dobBw=0 turns the disturbance estimate off")


def app_params_from(items, check_names: bool = True) -> tuple:
    """--app-param NAME=VALUE ... -> ((name, value), ...); InputError naming the option for a malformed one."""
    from flatquat.crazyflie.paramtable import parse_app_params
    try:
        return tuple(parse_app_params(items, check_names=check_names))
    except ValueError as e:
        raise InputError(str(e), "--app-param") from None


def _add_plot_format(g) -> None:
    from flatquat.sim.plots import FORMATS
    g.add_argument("--plot-format", choices=FORMATS, default="png",
                   help="png (1600 x 1000 px, the default), or vector: pdf, svg")


def _add_time_scale(g, what: str) -> None:
    g.add_argument("--time-scale", type=TIME_SCALE, default=1.0, metavar="F",
                   help=f"time scale of the trajectory as start_trajectory's, 0.1-10: > 1 slower, < 1 faster "
                        f"(default 1){what}")


def _add_coordinates(g, what: str) -> None:
    g.add_argument("--coordinates", choices=["relative", "absolute"], default=None,
                   help="relative: shifted to start at the hover point, as start_trajectory(relative=True); "
                        f"absolute: the trajectory's own coordinates ({what})")


def _add_takeoff_duration(g, default: str) -> None:
    g.add_argument("--takeoff-duration", type=RAMP, default=None, metavar="S",
                   help=f"duration of the high-level commander's take-off in s, 0.1-60 (default {default})")


def _add_piece_options(g) -> None:
    """--pieces / --piece-duration / --max-pieces: how a written trajectory is cut (flatquat trajectory and
    flatquat simulate --write-trajectory)."""
    from flatquat.trajectories.trajectory import CF_MAX_PIECES
    # a file for a memory larger than the Crazyflie's 31 pieces, up to 100 pieces: the fit's cost grows fast
    # (measured, `flatquat trajectory --scenario figure8 --pieces N --max-pieces N`: 31 pieces 1.2 s, 100 1.4 s,
    # 300 7 s, 1000 109 s); a piece at least one 0.01 s step
    pieces = integer(1, 100)
    g.add_argument("--pieces", type=pieces, metavar="N",
                   help="write this many equal pieces, 1-100 (default: the trajectory's own pieces when they fit, "
                        "else 0.5 s pieces, at most --max-pieces)")
    g.add_argument("--piece-duration", type=DURATION, metavar="S",
                   help="pieces of about this duration (s, 0.01-3600) instead of --pieces")
    g.add_argument("--max-pieces", type=pieces, default=CF_MAX_PIECES, metavar="N",
                   help=f"refuse more pieces than this, 1-100 (default {CF_MAX_PIECES}: the Crazyflie's trajectory "
                        "memory holds 31 pieces of 4 x 8 floats)")


def _log_every(log_every: int | None, duration: float | None) -> int | None:
    """--log-every, or 1 tick, decimated for long flights so that the log stays under 100000 rows."""
    if log_every is not None:
        return log_every or None
    if duration is None:
        return 1
    ticks = int(round(duration * 1000.0))        # 1 kHz
    return max(1, -(-ticks // 100000))           # ceil


# ----------------------------------------------------------------------------------------------------------------
# the parsed options -> what the modules below take (SimOptions, MCConfig)
# ----------------------------------------------------------------------------------------------------------------
def simulate_options(a):
    """The parsed options of `flatquat simulate` -> SimOptions. What argparse cannot see alone (values inside an
    option with several numbers, options that only mean something together): InputError naming the option."""
    from flatquat.sim.simulation import SimOptions
    if a.period is not None and a.scenario != "figure8":
        raise InputError("only with --scenario figure8", "--period")
    if a.takeoff_duration is not None and a.takeoff is None:
        raise InputError("only with --takeoff", "--takeoff-duration")
    loop, vehicle = loop_and_vehicle(a.profile, a.loop, a.vehicle)
    vset = vehicle_settings(a.set, loop)
    core = core_settings(a.core, loop)
    faults = _faults(a)
    if faults and loop != "firmware":
        raise InputError(f"a fault of the firmware loop's vehicle (--loop firmware); the {loop} loop has none",
                         _FAULT_OPTIONS[next(iter(faults))])
    if a.app_param and loop != "firmware":
        raise InputError("sets the Crazyflie app's PARAMs: only on the firmware loop (the core's settings: --core)",
                         "--app-param")
    from flatquat.sim.params import TYPICAL_NOISE
    fields = _options_fields(core, CORE_SETTINGS)
    if "noise" in fields:
        fields["noise"] = TYPICAL_NOISE if fields["noise"] == "typical" else None
    return SimOptions(scenario=a.scenario or "paper", period=6.0 if a.period is None else a.period,
                      trajectory=a.trajectory, profile=a.profile, **loop_fields(loop, vehicle),
                      **_options_fields(vset, VEHICLE_SETTINGS), **fields, pushes=_pushes(a), seed=a.seed,
                      vehicle_overrides={**vehicle_overrides(vset), **faults},
                      log_every=_log_every(a.log_every, a.duration), t_end=a.duration,
                      app_params=app_params_from(a.app_param) if loop == "firmware" else (),
                      relative=None if a.coordinates is None else a.coordinates == "relative",
                      timescale=a.time_scale, takeoff=a.takeoff,
                      takeoff_duration=2.0 if a.takeoff_duration is None else a.takeoff_duration,
                      **positioning_fields(a, loop))


def _montecarlo_config(a):
    """The parsed options of `flatquat montecarlo` -> MCConfig; InputError naming the option."""
    from flatquat.sim.params import TYPICAL_NOISE, Noise
    from flatquat.studies.montecarlo import MCConfig
    loop, vehicle = loop_and_vehicle(a.profile, a.loop, a.vehicle, loops=("core", "firmware"))

    def no_draws(name):
        if name in ("mass_scale", "inertia_scale"):
            return f"drawn per flight here (--{name.split('_')[0]}-spread)"
        if name in ("drag", "motors"):
            return "not in the Monte Carlo: it flies the profile's plant"
        return None

    vset = vehicle_settings(a.set, loop, no_draws)
    if loop == "firmware":
        for name in parse_settings(a.core, CORE_SETTINGS, "--core"):
            why = {"precision": f"the firmware loop (--vehicle {vehicle}) flies the app as built: float",
                   "noise": f"the firmware loop (--vehicle {vehicle}) draws its vehicle's own sensor noise; "
                            "--vehicle ideal has none, --loop core is the loop --core noise applies to"}
            raise InputError(why.get(name, "the firmware loop flies the app as built, with its own parameters"),
                             f"--core {name}")
    core = core_settings(a.core, loop, lambda n: None if n in ("precision", "noise") else "not in the Monte Carlo")
    if a.period is not None and (a.scenario != "figure8" or a.trajectory):
        raise InputError("only --scenario figure8 has a period", "--period")
    if a.workers is not None and a.scheduler:
        raise InputError("with --scheduler the cluster's workers fly the flights", "--workers")
    trajectory = None
    if a.trajectory:
        from flatquat.trajectories.trajectory import make_trajectory
        try:
            # read (and refused) here, before any flight
            check_flown(make_trajectory(csv_path=a.trajectory).duration, a.trajectory)
        except (OSError, ValueError) as e:
            msg = str(e) if isinstance(e, InputError) or str(e).startswith(a.trajectory) else f"{a.trajectory}: {e}"
            raise InputError(msg) from None
        trajectory = str(Path(a.trajectory).resolve())
    d = MCConfig()
    return MCConfig(n=a.n, seed=a.seed, scenario=a.scenario, period=a.period or d.period, profile=a.profile,
                    motor_lag=VEHICLE_SETTINGS["motor_lag"].si(vset["motor_lag"]) if "motor_lag" in vset else None,
                    precision=core.get("precision", d.precision), mass_spread=a.mass_spread,
                    inertia_spread=a.inertia_spread, pos_err=a.pos_err, att_err=a.att_err,
                    noise=Noise() if core.get("noise") == "off" else TYPICAL_NOISE, workers=a.workers or d.workers,
                    vehicle=vehicle, vehicle_overrides=vehicle_overrides(vset), trajectory=trajectory,
                    **positioning_fields(a, loop))
