"""What the numbers of `flatquat`'s options may be and mean: the ranges every command shares (what a flight can
use, each with its reason), the loops, and the quantities of the vehicle (--set NAME=VALUE of VEHICLE_SETTINGS, in
the units the help gives) and of the controller core (--core NAME=VALUE of CORE_SETTINGS): their tables, their
parsing and their mapping onto SimOptions fields. The option helpers and the parsed options are in
flatquat/cli_options.py; the parsers in flatquat/cli.py.
"""
from __future__ import annotations

import argparse
import difflib
import math
from dataclasses import dataclass
from typing import Callable

from flatquat.validate import InputError, integer, real


# ----------------------------------------------------------------------------------------------------------------
# the ranges of the numbers every command shares: what a flight can use, each with its reason. argparse checks
# them before anything runs (`real`, `integer` of flatquat.validate: one line, exit 2).
# ----------------------------------------------------------------------------------------------------------------
MAX_FLIGHT_S = 3600.0
# a flight: at least one step of the 100 Hz position law (0.01 s); at most an hour, several batteries of a
# Crazyflie (about 7 min each); measured: an hour of hover on the firmware path takes 4 s of wall time
DURATION = real(0.01, MAX_FLIGHT_S, unit="s")
# a time within the flight (a fault's start and length)
FLIGHT_TIME = real(0.0, MAX_FLIGHT_S, unit="s")
# the figure-eight's period: at 0.5 s its 1 m lobe asks 1 m x (2 pi / 0.5 s)^2 = 158 m/s^2 (16 g), far past any
# Crazyflie (flown, and it fails); at 600 s its ramp and three laps (4 T) take 2400 s, within an hour
PERIOD = real(0.5, 600.0, unit="s")
# start_trajectory's time scale: ten times faster to ten times slower (the paper scenario's 20 s becomes 2-200 s)
TIME_SCALE = real(0.1, 10.0)
# a height above the ground: 10 m is above any indoor positioning system's volume a Crazyflie flies in
HEIGHT = real(0.0, 10.0, lo_open=True, unit="m")
# the high-level commander's take-off and landing: at least ten position steps (0.1 s), at most a minute
RAMP = real(0.1, 60.0, unit="s")
# a position or a displacement in m: +-100 m, a flight arena of tens of metres with room to spare
POSITION = real(-100.0, 100.0, unit="m")
# a seed: one 32-bit word of numpy's SeedSequence (np.random.default_rng([seed, k]) in sim/firmware.py)
SEED = integer(0, 2**32 - 1)
# a battery voltage: a 1S LiPo, from the firmware's critical level (crazyflie-firmware pm_stm32f4.c,
# PM_BAT_CRITICAL_LOW_VOLTAGE 3.0 V) to 4.2 V, a full cell
VBAT = real(3.0, 4.2, unit="V")
# local worker processes: 64 cores; the results do not depend on how many
WORKERS = integer(1, 64)
# the sensors' ranges as the firmware sets them on the Crazyflie 2.1 and the Brushless (BMI088,
# crazyflie-firmware src/hal/src/sensors_bmi088_bmp3xx.c): SENSORS_BMI088_ACCEL_FS_CFG 24 g, ..._GYRO_FS_CFG
# 2000 deg/s; a noise or a bias beyond them is a saturated sensor, not a noisy one
ACC_RANGE_MPS2 = 24 * 9.81
GYRO_RANGE_DPS = 2000.0


# ----------------------------------------------------------------------------------------------------------------
# the loops, the vehicle's settings (--set) and the controller core's (--core)
# ----------------------------------------------------------------------------------------------------------------
LOOPS = ("continuous", "core", "firmware")
LOOP_HELP = {"continuous": "the paper's loop: the controller core in every RK4 stage of 0.01 s",
             "core": "the controller core fed directly at the firmware's rates (1 kHz plant, 500/100 Hz steps)",
             "firmware": "the Crazyflie app itself on a vehicle, fed only what the firmware gives it"}
DEG = math.pi / 180.0
# the positioning systems of sim/positioning.py (a test holds them equal): a vehicle's fitted estimate models
_POSITIONING = ("mocap", "lighthouse", "lps-twr", "lps-tdoa", "flow")


def default_loop(profile: str) -> str:
    """--loop's default: the paper's loop for the paper profile, the Crazyflie app on its vehicle for crazyflie."""
    return "continuous" if profile == "paper" else "firmware"


def _vehicle_choices() -> list[str]:
    """--vehicle's values: sim.params.VEHICLES (one per vehicle file of vehicles/, and each idealised)."""
    from flatquat.sim.params import VEHICLES
    return list(VEHICLES)


def _default_vehicle() -> str:
    from flatquat import vehicles
    return vehicles.DEFAULT


def _switch(text: str) -> bool:
    if text in ("on", "off"):
        return text == "on"
    raise argparse.ArgumentTypeError(f"must be on or off, got {text!r}")


def _one_of(*values: str):
    def parse(text: str) -> str:
        if text in values:
            return text
        raise argparse.ArgumentTypeError(f"must be {', '.join(values[:-1])} or {values[-1]}, got {text!r}")
    return parse


def _zero_or(parse):
    """0 (none) or a value of `parse` (a `real` of flatquat.validate): motor_lag's 0 or [0.005, 1] s."""
    def either(text: str) -> float:
        try:
            if float(text) == 0.0:
                return 0.0
        except ValueError:
            pass
        try:
            return parse(text)
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"must be 0 or {parse.need}, got {text!r}") from None
    either.need = f"0 or {parse.need}"
    return either


def _xyz(one):
    def parse(text: str) -> tuple:
        parts = text.split(",")
        if len(parts) != 3:
            raise argparse.ArgumentTypeError(f"must be X,Y,Z (three numbers, commas between), got {text!r}")
        return tuple(one(p.strip()) for p in parts)
    return parse


@dataclass(frozen=True)
class Setting:
    """One NAME=VALUE of --set (the vehicle) or --core (the controller core): the value as the user writes it
    (`unit`, `range`; `parse` raises argparse.ArgumentTypeError), times `scale` is the simulation's SI value, which
    goes to `field` of the firmware loop's vehicle (dest "vehicle": sim.params.VehicleParams) or of SimOptions
    (dest "options"), on the `loops` named."""
    name: str
    unit: str
    range: str
    parse: Callable[[str], object]
    what: str
    dest: str = "vehicle"
    scale: float = 1.0
    field: str = ""
    loops: tuple = ("firmware",)

    @property
    def target(self) -> str:
        return self.field or self.name

    def si(self, value):
        if isinstance(value, tuple):
            return tuple(self.scale * x for x in value)
        if isinstance(value, (bool, str)) or self.scale == 1.0:
            return value
        return value * self.scale

    def shown(self, si) -> str:
        """An SI value in the user's unit."""
        if isinstance(si, bool):
            return "on" if si else "off"
        if isinstance(si, (tuple, list)):
            return ",".join(f"{x / self.scale:.4g}" for x in si)
        if isinstance(si, str):
            return si
        return f"{si / self.scale:.4g}"


_EVERY = LOOPS
# Each range is what a flight can use. Noise and bias: within the sensor's range (ACC_RANGE_MPS2, GYRO_RANGE_DPS);
# estimate noise: pos 1 m and vel 10 m/s are five times a failed flight's 0.2 m RMS error and 2 m/s, att 90 deg a
# vehicle on its side; the low-passes: below the 500 Hz Nyquist of the 1 kHz sensor loop; mass and inertia: a
# fifth to five times the model (the Crazyflie's 27-37 g and a payload are well inside); motor_lag, rotor_tau: at
# most 1 s, 50 times the Crazyflie 2.1's 20 ms (a motor that slow never follows a 100 Hz law); motor_lag 0 (none)
# or at least 5 ms: the plant integrates the lag with RK4, stable only for dt / lag <= 2.785, so lag >= 3.6 ms on
# the continuous loop's 0.01 s step (measured: 2 ms diverges there, 4 ms flies); rotor_tau's backward Euler is
# stable for any tau > 0; sag_time: 1 s to the longest flight (no sag: sag_frac=0).
# the firmware's low-passes (lpf2p of filter.c at the 1 kHz IMU rate): none (0), or a cutoff from 1 Hz (a filter
# of a second's lag, far below any the firmware sets: 30 and 80 Hz; below it the filter passes nothing of the noise
# whose RMS after it acc_noise gives) up to Nyquist
LPF_HZ = real(1.0, 500.0, hi_open=True, unit="Hz")
VEHICLE_SETTINGS = {s.name: s for s in (
    Setting("acc_noise", "m/s^2", "[0, 235]", real(0.0, ACC_RANGE_MPS2, unit="m/s^2"),
            "accelerometer noise RMS, after the low-pass"),
    Setting("acc_bias", "m/s^2", "[0, 235]", real(0.0, ACC_RANGE_MPS2, unit="m/s^2"),
            "accelerometer bias per axis (sign drawn)"),
    Setting("acc_lpf_hz", "Hz", "0|[1, 500)", _zero_or(LPF_HZ), "the firmware's accelerometer low-pass (0: none)"),
    Setting("gyro_noise", "deg/s", "[0, 2000]", real(0.0, GYRO_RANGE_DPS, unit="deg/s"),
            "gyro noise per axis (white at 1 kHz)", scale=DEG),
    Setting("gyro_bias", "deg/s", "[0, 2000]", real(0.0, GYRO_RANGE_DPS, unit="deg/s"),
            "gyro bias per axis (sign drawn)", scale=DEG),
    Setting("gyro_lpf_hz", "Hz", "0|[1, 500)", _zero_or(LPF_HZ), "the firmware's gyro low-pass (0: none)"),
    Setting("estimate", "", "white|" + "|".join(_POSITIONING), _one_of("white", *_POSITIONING),
            "the estimate's error: white, or the filter's with that system"),
    Setting("pos_noise", "m", "[0, 1]", real(0.0, 1.0, unit="m"), "position-estimate noise per axis"),
    Setting("vel_noise", "m/s", "[0, 10]", real(0.0, 10.0, unit="m/s"), "velocity-estimate noise per axis"),
    Setting("att_noise", "deg", "[0, 90]", real(0.0, 90.0, unit="deg"), "attitude-estimate noise per axis",
            scale=DEG),
    Setting("est_delay", "ms", "0 to 1000", integer(0, 1000), "state-estimate delay (1 ms ticks)"),
    Setting("cg_offset", "mm", "X,Y,Z; +-100", _xyz(real(-100.0, 100.0, unit="mm")),
            "centre of mass from the rotors', body frame", scale=1e-3),
    Setting("motor_spread", "", "[0, 1)", real(0.0, 1.0, hi_open=True), "per-motor thrust factor 1 +- this (drawn)"),
    Setting("sag_frac", "", "[0, 1)", real(0.0, 1.0, hi_open=True),
            "battery: max thrust falls by this in sag_time"),
    Setting("sag_time", "s", "[1, 3600]", real(1.0, MAX_FLIGHT_S, unit="s"), "the battery's sag time"),
    Setting("motor_lag", "s", "0|[0.005, 1]", _zero_or(real(0.005, 1.0, unit="s")),
            "motor time constant (continuous, core: 0)", dest="options", loops=_EVERY),
    Setting("rotor_tau", "s", "(0, 1]", real(0.0, 1.0, lo_open=True, unit="s"),
            "rotor-speed model instead of motor_lag (0: off)"),
    Setting("mass_scale", "", "[0.2, 5]", real(0.2, 5.0), "plant mass / the controller's model mass",
            dest="options", loops=_EVERY),
    Setting("inertia_scale", "", "[0.2, 5]", real(0.2, 5.0), "plant inertia / the controller's model",
            dest="options", loops=_EVERY),
    Setting("drag", "", "on|off", _switch, "the plant's drag (29)-(30)", dest="options", loops=_EVERY),
    Setting("motors", "", "on|off", _switch, "per-motor limits (default: the profile's)", dest="options",
            loops=("continuous", "core")),
)}

CORE_SETTINGS = {s.name: s for s in (
    Setting("precision", "", "float|double", _one_of("float", "double"), "the C core's build", dest="options",
            loops=("continuous", "core")),
    Setting("rate_source", "", "analytic|jerksnap|numeric", _one_of("analytic", "jerksnap", "numeric"),
            "q_r rates: exact, from jerk/snap, numeric",
            dest="options", loops=("continuous", "core")),
    # at least the position law's 100 Hz (the attitude step runs at least as often), at most the 1 kHz plant tick
    Setting("att_rate", "Hz", "[100, 1000]", real(100.0, 1000.0, unit="Hz"),
            "the attitude step's rate (position: 100 Hz)", dest="options", field="att_rate_hz",
            loops=("continuous", "core")),
    Setting("drag_feedforward", "", "on|off", _switch, "the controller adds the reference's drag",
            dest="options", loops=("continuous", "core")),
    Setting("noise", "", "off|typical", _one_of("off", "typical"),
            "the core loop's sensor noise", dest="options", loops=("core",)),
)}

_OPTION_DEFAULTS = {"motor_lag": None, "mass_scale": 1.0, "inertia_scale": 1.0, "drag": True, "motors": True,
                    "precision": "float", "rate_source": "analytic", "att_rate": 500.0, "drag_feedforward": False}


def _default_shown(s: Setting, vehicle: str) -> str:
    from flatquat.sim.params import VEHICLES
    if s.dest == "vehicle" or s.name == "motor_lag":
        return s.shown(getattr(VEHICLES[vehicle], s.target))
    return s.shown(_OPTION_DEFAULTS[s.name])


def settings_table(option: str, noise_default: str = "off") -> str:
    """The names, units, ranges, defaults and loops of --set (the vehicle; a column per vehicle file) or --core."""
    from flatquat import vehicles
    table = VEHICLE_SETTINGS if option == "--set" else CORE_SETTINGS
    cols = list(vehicles.REGISTRY) if option == "--set" else ["default"]
    rows = [["NAME", "UNIT", "RANGE", *cols, "LOOPS", "WHAT"]]
    for s in table.values():
        if option == "--set":
            defaults = [_default_shown(s, v) for v in cols]
        else:
            defaults = [noise_default if s.name == "noise" else _default_shown(s, "")]
        loops = "all" if s.loops == LOOPS else ", ".join(x[:4] if len(s.loops) > 1 else x for x in s.loops)
        rows.append([s.name, s.unit or "-", s.range, *defaults, loops, s.what])
    width = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    lines = ["  " + "  ".join(c.ljust(w) for c, w in zip(r[:-1], width)) + "  " + r[-1] for r in rows]
    if option == "--set":
        ideal = ", ".join(n for n in _vehicle_choices() if n not in vehicles.REGISTRY)
        head = "--set NAME=VALUE (repeatable): the vehicle, in these units; defaults: the vehicle file's"
        tail = [f"  {ideal}: the same vehicles without filters, noise, bias, delay, CG offset, spread or sag.",
                "  The continuous and core loops fly the profile's plant: motor_lag 0 unless set."]
        return "\n".join([head, *lines, *tail])
    from flatquat.sim.params import TYPICAL_NOISE as n
    head = "--core NAME=VALUE (repeatable): the controller core fed directly (studies and comparisons)"
    tail = [f"  noise=typical: position {1e3 * n.pos:g} mm, velocity {1e3 * n.vel:g} mm/s, attitude "
            f"{1e3 * n.att:g} mrad, gyro {1e3 * n.gyro:g} mrad/s, acceleration {n.acc:g} m/s^2 per axis"]
    return "\n".join([head, *lines, *tail])


class _SettingsAction(argparse.Action):
    """A repeatable NAME=VALUE option; the value `help` prints its table (settings_table) and exits 0."""

    def __init__(self, option_strings, dest, table=None, **kw):
        self.table = table
        super().__init__(option_strings, dest, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        if values.strip() == "help":
            print(self.table())
            parser.exit(0)
        setattr(namespace, self.dest, [*(getattr(namespace, self.dest, None) or []), values])


def parse_settings(items, table: dict, option: str) -> dict:
    """`NAME=VALUE` items of --set or --core -> {name: the value in the user's unit}. One InputError
    `--set NAME: <what>` for a malformed item, an unknown name, a name given twice, a bad or out-of-range value."""
    out = {}
    for item in items or ():
        name, eq, text = item.partition("=")
        name, text = name.strip(), text.strip()
        where = f"{option} {name}" if name else option
        if not eq or not name:
            raise InputError(f"expected NAME=VALUE, got {item!r} (`{option} help` lists the names)", where)
        if name not in table:
            near = difflib.get_close_matches(name, list(table), 1)
            raise InputError("unknown name" + (f" (did you mean {near[0]}?)" if near else "")
                             + f"; `{option} help` lists the names, units and defaults", where)
        if name in out:
            raise InputError("given twice", where)
        try:
            out[name] = table[name].parse(text)
        except argparse.ArgumentTypeError as e:
            raise InputError(str(e), where) from None
    return out


def _refuse_loops(given: dict, table: dict, option: str, loop: str) -> None:
    """A setting the loop does not have: InputError naming it and the loops that have it."""
    for name in given:
        s = table[name]
        if loop in s.loops:
            continue
        if loop == "firmware" and option == "--core":
            why = "the firmware loop flies the app as built, with its own parameters (--app-param sets them)"
        elif loop == "firmware":
            why = "the firmware loop's motors are the vehicle's: the firmware's motor path, always limited"
        elif s.loops == ("firmware",):
            why = (f"a setting of the firmware loop's vehicle (--loop firmware: the app on a vehicle); the {loop} "
                   "loop flies the profile's plant" + (" (its sensor noise: --core noise=typical)" if loop == "core"
                                                       else ""))
        else:
            why = (f"only on the {' and '.join(s.loops)} loop" + ("s" if len(s.loops) > 1 else "")
                   + f", not on the {loop} loop")
        raise InputError(why, f"{option} {name}")


def _settings(items, table, option: str, loop: str, allowed: Callable[[str], str | None] | None) -> dict:
    """NAME=VALUE items of `option` -> {name: user value}, checked against `table`, for `loop`, and by
    `allowed(name)` (a refusal, or None)."""
    given = parse_settings(items, table, option)
    for name in given:
        why = allowed(name) if allowed else None
        if why:
            raise InputError(why, f"{option} {name}")
    _refuse_loops(given, table, option, loop)
    return given


def vehicle_settings(items, loop: str, allowed: Callable[[str], str | None] | None = None) -> dict:
    """--set items -> {name: user value} (the vehicle's settings, VEHICLE_SETTINGS)."""
    given = _settings(items, VEHICLE_SETTINGS, "--set", loop, allowed)
    if "rotor_tau" in given and "motor_lag" in given:
        raise InputError("not with motor_lag: the rotor-speed model replaces the first-order motor lag",
                         "--set rotor_tau")
    return given


def core_settings(items, loop: str, allowed: Callable[[str], str | None] | None = None) -> dict:
    """--core items -> {name: user value} (the controller core's settings, CORE_SETTINGS)."""
    return _settings(items, CORE_SETTINGS, "--core", loop, allowed)


def vehicle_overrides(given: dict) -> dict:
    """The VehicleParams fields of --set values, in SI units."""
    return {VEHICLE_SETTINGS[n].target: VEHICLE_SETTINGS[n].si(v) for n, v in given.items()
            if VEHICLE_SETTINGS[n].dest == "vehicle"}


def _options_fields(given: dict, table: dict) -> dict:
    """The SimOptions fields of --set or --core values."""
    return {table[n].target: table[n].si(v) for n, v in given.items() if table[n].dest == "options"}


def check_flown(duration: float, where) -> None:
    """A runtime guard where no range can reach: a --trajectory file's pieces may add up to less than one step of
    the position law (DURATION's 0.01 s; each piece only > 0), and a flight of no tick has no figures. InputError
    naming the file."""
    if not duration >= DURATION.bounds[0]:
        raise InputError(f"lasts {duration:.3g} s as flown: less than one 0.01 s step of the position law", where)


def _faults(a) -> dict:
    """--motor-fault, --pos-jump, --bad-quat (each number checked by argparse: _add_fault_options) -> VehicleParams
    fault fields."""
    out = {}
    if a.motor_fault is not None:                      # m1-m4 on the command line, the motor's index inside
        m, gain, t0, dur = a.motor_fault
        out["motor_fault"] = (m - 1, gain, t0, dur)
    if a.pos_jump is not None:
        out["pos_jump"] = (a.pos_jump[0], tuple(a.pos_jump[1:]))
    if a.bad_quat is not None:
        out["bad_q"] = tuple(a.bad_quat)
    return out


_FAULT_OPTIONS = {"motor_fault": "--motor-fault", "pos_jump": "--pos-jump", "bad_q": "--bad-quat"}


def loop_and_vehicle(profile: str, loop: str | None, vehicle: str | None, loops=LOOPS) -> tuple[str, str | None]:
    """--loop (default: default_loop(profile), or the first of `loops` that the profile flies) and --vehicle ->
    (loop, the firmware loop's vehicle or None); InputError for a vehicle off the firmware loop, the firmware loop
    off the crazyflie profile."""
    if loop is None:
        loop = default_loop(profile) if default_loop(profile) in loops else loops[0]
    elif loop == "firmware" and profile != "crazyflie":
        raise InputError("the firmware loop flies the Crazyflie app: it needs --profile crazyflie", "--loop")
    if loop != "firmware":
        if vehicle is not None:
            need = "--loop firmware" + (", --profile crazyflie" if profile != "crazyflie" else "")
            raise InputError(f"only on the firmware loop ({need}); the {loop} loop flies the {profile} profile's "
                             "plant", "--vehicle")
        return loop, None
    return loop, vehicle or _default_vehicle()


def loop_fields(loop: str, vehicle: str | None) -> dict:
    """The SimOptions fields of --loop and --vehicle: the mode and the vehicle. Every loop runs in C; the controller
    is the C core on the continuous and core loops, the app on the firmware loop."""
    if loop == "continuous":
        return dict(mode="continuous", vehicle=None, controller="c")
    if loop == "core":
        return dict(mode="firmware", vehicle=None, controller="c")
    return dict(mode="firmware", vehicle=vehicle, controller="c")


