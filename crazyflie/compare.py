"""Side by side with the firmware's own controllers: PID, Mellinger, Brescianini, Lee and the
flatquat app flown through the firmware's own Python bindings (`cffirmware`, built from the user's tree with the
app compiled in: `make sil-firmware CRAZYFLIE_BASE=<tree>`, crazyflie/sil_firmware.py), on the same vehicle, the same
trajectory and the same random draws.

The loop is the firmware path's Python engine (sim/firmware_python.py `fly_python`, sim/csrc/fqs_fw.h) tick for tick:
both run `firmware.Flight`, so the same sensing (the firmware's lpf2p on accelerometer and gyro, biases, noise),
the same estimate (delay, noise, faults), the same setpoint, the same vehicle (motor gains, battery, CG offset,
faults, lag) and plant, the same tables and draws per seed. What differs is that everything between the
controller and the PWM is the firmware's compiled code, called through its bindings:

  structs     setpoint_t, state_t, sensorData_t, control_t, motors_thrust_uncapped_t / _pwm_t of cffirmware:
              the firmware's own layout (the firmware path uses the stand-in's through cffi);
  controller  controllerPid (controllerPidInit), controllerMellinger and controllerLee on their own
              controllerMellinger_t / controllerLee_t (controllerMellingerInit / controllerLeeInit: the firmware's
              defaults), controllerBrescianini (controllerBrescianiniInit), controllerOutOfTree (the app,
              controllerOutOfTreeInit); called every 1 kHz tick with tick = k + 1, control_t kept between ticks
              as the stabilizer keeps it. INDI is not in the firmware's bindings (bindings/setup.py does not
              compile controller_indi.c), so it is not flown;
  motors      the firmware's powerDistribution (legacy mode for PID and Mellinger: roll/pitch/yaw int16 and
              thrust in PWM; force-torque for Brescianini, Lee and the app) and powerDistributionCap (idle thrust
              0), from the bindings; then PWM -> thrust linearly (THRUST_MAX per motor at full scale) as in the
              firmware path. The stabilizer's battery-voltage compensation (motorsCompensateBatteryVoltage,
              motors.c: hardware, not in the bindings) is not modelled, for any controller.
  setpoint    the high-level commander's (crtp_commander_high_level.c): position, velocity, acceleration, jerk,
              attitude.yaw, modes x, y, z, yaw = modeAbs; as there, attitudeRate.roll / .pitch carry the body-rate
              feed-forward pptraj.c computes from the flat outputs (Mellinger flies it; the app reads only the yaw
              rate); attitudeRate.yaw is the yaw rate as in the firmware path.

Each flight runs in a fresh process (multiprocessing "spawn"): the firmware's controllers keep state in C
statics that their init functions do not all reset (PID's attitude controller initialises once,
Brescianini's integrators are function statics), so every flight starts from the firmware's boot state
whatever flew before it. Figures per flight: RMS and max position error over the scored window (the
trajectory's, as `flatquat simulate`), max tilt, time with a motor saturated (capped by powerDistributionCap,
at the battery's limit, or at zero PWM while another motor runs), finite, and stable: finite, the position
error under 1 m and the tilt under 90 deg throughout, and no tick with a non-finite control_t (the power
distribution turns a NaN thrust or torque into 0 PWM, so such a flight may stay up and still be wrong).
"""
from __future__ import annotations

import math
import multiprocessing
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flatquat.sim import firmware_python as fw
from flatquat.sim.params import PlantParams, VehicleParams

ENV = "FLATQUAT_SIL_FIRMWARE"
MAKE_HINT = "make sil-firmware CRAZYFLIE_BASE=<tree>"
CONTROLLERS = ("pid", "mellinger", "brescianini", "lee", "flatquat")
LABELS = {"pid": "PID", "mellinger": "Mellinger", "brescianini": "Brescianini", "lee": "Lee",
          "flatquat": "flatquat (app)"}
DIVERGED_M = 1.0          # position error that counts as divergence
FLIPPED_DEG = 90.0        # tilt that counts as divergence
GRAV = 9.81               # pptraj.c GRAV


class BindingsMissing(RuntimeError):
    pass


def bindings_dir(path=None) -> Path:
    """The build folder of `make sil-firmware` (`path`, else $FLATQUAT_SIL_FIRMWARE), checked."""
    d = path or os.environ.get(ENV)
    if not d:
        raise BindingsMissing(f"no firmware bindings: build them with `{MAKE_HINT}` and pass --bindings "
                              f"build/sil-firmware (or set {ENV})")
    d = Path(d).resolve()
    if not (d / "cffirmware.py").is_file() or not any(d.glob("_cffirmware*.so")):
        raise BindingsMissing(f"{d} holds no cffirmware bindings: build them with `{MAKE_HINT}`")
    return d


def load_bindings(path=None):
    """cffirmware from `bindings_dir(path)`, with controllerOutOfTree (the stock bindings lack it)."""
    d = bindings_dir(path)
    mod = sys.modules.get("cffirmware")
    if mod is None:
        sys.path.insert(0, str(d))
        try:
            import cffirmware as mod
        finally:
            sys.path.remove(str(d))
    if Path(mod.__file__).resolve().parent != d:
        raise BindingsMissing(f"another cffirmware is loaded ({mod.__file__}); one per process")
    if not hasattr(mod, "controllerOutOfTree"):
        raise BindingsMissing(f"{d}: these bindings have no controllerOutOfTree (the firmware's stock ones?): "
                              f"build them with `{MAKE_HINT}`")
    return mod


class FirmwareController:
    """One of the firmware's controllers (or the app) through cffirmware, with its init."""

    def __init__(self, cf, name: str):
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}: one of {', '.join(CONTROLLERS)}")
        self.cf, self.name = cf, name
        self.self_ = None
        self._step = None

    def step(self, control, setpoint, sensors, state, tick: int) -> None:
        """One stabilizer tick (sim.controller_interface.StabilizerController), after init()."""
        self._step(control, setpoint, sensors, state, tick)

    def init(self):
        cf = self.cf
        if self.name == "pid":
            cf.controllerPidInit()
            self._step = cf.controllerPid
        elif self.name == "mellinger":
            self.self_ = cf.controllerMellinger_t()
            cf.controllerMellingerInit(self.self_)
            s = self.self_
            self._step = lambda c, sp, se, st, k: cf.controllerMellinger(s, c, sp, se, st, k)
        elif self.name == "brescianini":
            cf.controllerBrescianiniInit()
            self._step = cf.controllerBrescianini
        elif self.name == "lee":
            self.self_ = cf.controllerLee_t()
            cf.controllerLeeInit(self.self_)
            s = self.self_
            self._step = lambda c, sp, se, st, k: cf.controllerLee(s, c, sp, se, st, k)
        else:
            cf.controllerOutOfTreeInit()
            if not cf.controllerOutOfTreeTest():
                raise RuntimeError("controllerOutOfTreeTest failed after controllerOutOfTreeInit")
            self._step = cf.controllerOutOfTree


def body_rate_feedforward(ref: np.ndarray) -> np.ndarray:
    """pptraj.c poly4d_eval's omega.x, omega.y (rad/s) from the reference rows (acc, jerk, yaw), which the
    high-level commander sends as attitudeRate.roll / .pitch (in deg/s)."""
    acc, jerk, yaw = ref[:, 6:9], ref[:, 9:12], ref[:, 12]
    thrust = acc + np.array([0.0, 0.0, GRAV])
    tn = np.linalg.norm(thrust, axis=1, keepdims=True)
    zb = thrust / tn
    xw = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
    yb = np.cross(zb, xw)
    yb /= np.linalg.norm(yb, axis=1, keepdims=True)
    xb = np.cross(yb, zb)
    h = (jerk - zb * np.sum(jerk * zb, axis=1, keepdims=True)) / tn
    return np.stack([-np.sum(h * yb, axis=1), np.sum(h * xb, axis=1)], axis=1)


@dataclass
class CompareResult:
    controller: str
    rms_pos_err_m: tuple          # per axis, scored window
    max_pos_err_m: float          # max |position error| (norm), scored window
    max_tilt_deg: float           # scored window
    time_saturated_s: float       # all ticks
    finite: bool
    stable: bool
    note: str                     # why not stable, or ""
    control_mode: str             # the controller's control_t mode ("legacy", "force-torque", "force")
    nonfinite_control_ticks: int  # ticks the controller wrote a NaN or inf into control_t
    duration_s: float
    log: np.ndarray | None = None     # (rows, LOG_COLS): t, p[3], v[3], q[4], omega[3], motor thrust[4] N
    info: dict = field(default_factory=dict)

    @property
    def rms_pos_err_norm_m(self) -> float:
        return float(np.linalg.norm(self.rms_pos_err_m))


LOG_COLS = 18


def fly(controller: str, traj, plant: PlantParams, v: VehicleParams, bindings=None, seed: int = 0, z0=None,
        q0=None, t_end: float | None = None, score_from_s: float = 0.0, log_every: int | None = None,
        chunk_s: float = 10.0, dt: float = 1e-3, noise: bool = True, pushes=()) -> CompareResult:
    """One flight of `controller` through the firmware's bindings, in this process (the firmware's statics as
    they are: `run_flights` gives each flight a fresh process). Same arguments as firmware_python.fly_python."""
    from flatquat.sim.firmware_python import RAD2DEG, _clamp1
    cf = load_bindings(bindings)
    ctrl = FirmwareController(cf, controller)
    # the firmware's structs (control_t between ticks as the stabilizer keeps it)
    control, sp = cf.control_t(), cf.setpoint_t()
    sensors, state = cf.sensorData_t(), cf.state_t()
    unc, pwm = cf.motors_thrust_uncapped_t(), cf.motors_thrust_pwm_t()
    pm = pwm.motors
    fl = fw.Flight(traj, plant, v, (sensors, state, sp), cf, seed=seed, z0=z0, q0=q0, t_end=t_end, chunk_s=chunk_s,
                   dt=dt, noise=noise, pushes=pushes, log_every=log_every, log_cols=LOG_COLS,
                   rate_ff=body_rate_feedforward)
    modes = {cf.controlModeLegacy: "legacy", cf.controlModeForceTorque: "force-torque",
             cf.controlModeForce: "force"}
    cf.powerDistributionInit()
    ctrl.init()                               # from boot
    score_from = int(round(score_from_s / dt))
    sq_err, max_err, max_tilt, n_scored, n_sat, n_ticks = [0.0] * 3, 0.0, 0.0, 0, 0, 0
    diverged = ""
    n_bad, t_bad = 0, None                    # ticks with a non-finite control_t, the first one
    legacy = cf.controlModeLegacy
    thrust_max = fl.V.thrust_max
    for k, t, r, z, q, log in fl.ticks():
        ctrl.step(control, sp, sensors, state, k + 1)
        if control.controlMode == legacy:
            bad = not math.isfinite(control.thrust)
        else:
            bad = not (math.isfinite(control.thrustSi) and math.isfinite(control.torqueX) and
                       math.isfinite(control.torqueY) and math.isfinite(control.torqueZ))
        if bad:                                   # (the power distribution turns NaN into 0 PWM)
            n_bad += 1
            t_bad = t if t_bad is None else t_bad
        # the firmware's power distribution and cap (bindings), PWM -> thrust, then the vehicle
        cf.powerDistribution(control, unc)
        sat = bool(cf.powerDistributionCap(unc, pwm))
        p4 = (pm.m1, pm.m2, pm.m3, pm.m4)
        motor = [c / fw.PWM_MAX * thrust_max for c in p4]
        if min(p4) == 0 and max(p4) > 0:
            sat = True                            # a motor floored while another runs
        sat = sat or any(fl.at_cap(t, motor))
        fl.actuate(t, motor)
        n_sat += sat
        n_ticks += 1
        err = (abs(r[0] - z[0]), abs(r[1] - z[1]), abs(r[2] - z[2]))
        en = math.sqrt(err[0] * err[0] + err[1] * err[1] + err[2] * err[2])
        cz = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
        tilt = math.acos(_clamp1(cz)) * RAD2DEG
        if not diverged and (en > DIVERGED_M or tilt > FLIPPED_DEG):
            diverged = (f"error > {DIVERGED_M:g} m" if en > DIVERGED_M else f"tilt > {FLIPPED_DEG:g} deg") + \
                f" at {t:.2f} s"
        if k >= score_from:
            for j in range(3):
                sq_err[j] += err[j] * err[j]
            max_err = max(max_err, en)
            max_tilt = max(max_tilt, tilt)
            n_scored += 1
        if log is not None:
            sg = -1.0 if q[0] < 0.0 else 1.0     # logged in the hemisphere q0 >= 0
            log.append([t, *z[0:6], *(sg * x for x in q), *z[6:9], *motor])
    finite = fl.finite
    seen_mode = control.controlMode           # as the controller last wrote it
    note = diverged if finite else "not finite" + (f" (after {diverged})" if diverged else "")
    if n_bad:
        note = (note + "; " if note else "") + f"non-finite control_t on {n_bad} ticks from {t_bad:.3f} s"
    ns = max(n_scored, 1)
    return CompareResult(controller=controller, rms_pos_err_m=tuple(math.sqrt(s / ns) for s in sq_err),
                         max_pos_err_m=max_err, max_tilt_deg=max_tilt, time_saturated_s=n_sat * dt, finite=finite,
                         stable=finite and not diverged and not n_bad, note=note, nonfinite_control_ticks=n_bad,
                         control_mode=modes.get(seen_mode, str(seen_mode)), duration_s=n_ticks * dt,
                         log=np.vstack(fl.logs) if fl.logs else None,
                         info={"vehicle": v.name, "seed": seed, "bindings": str(bindings_dir(bindings))})


# -- many flights, each in a fresh process --------------------------------------------------------------------
@dataclass
class Job:
    """One flight of `run_flights`: a scenario (SimOptions fields: scenario, period, trajectory, t_end, pushes,
    seed, vehicle, vehicle_overrides) and a controller."""
    controller: str
    scenario: str = "figure8"
    period: float = 4.0
    trajectory: str | None = None
    t_end: float | None = None
    pushes: bool | None = None
    seed: int = 0
    vehicle: str = "crazyflie21"
    vehicle_overrides: dict = field(default_factory=dict)
    log_every: int | None = None
    label: str = ""

    def options(self):
        from flatquat.sim.simulation import SimOptions
        return SimOptions(scenario=self.scenario, period=self.period, trajectory=self.trajectory,
                          profile="crazyflie", t_end=self.t_end, pushes=self.pushes, seed=self.seed,
                          vehicle=self.vehicle, vehicle_overrides=dict(self.vehicle_overrides))


def flight_setup(o):
    """(traj, plant, vehicle, pushes, z0, q0, score_from_s) of SimOptions `o`, exactly as `flatquat simulate`
    builds them for the firmware path (sim.run)."""
    from flatquat.sim.simulation import build_plant, build_pushes, build_trajectory, build_vehicle, initial_state
    traj = build_trajectory(o)
    pp = build_plant(o)
    pushes = build_pushes(o, pp)
    z0, q0 = initial_state(o, pp, traj)
    score = traj.score_window[0] if o.t_end is None else 0.0
    return traj, pp, build_vehicle(o), pushes, z0, q0, score


def fly_job(job: Job, bindings=None) -> CompareResult:
    o = job.options()
    traj, pp, v, pushes, z0, q0, score = flight_setup(o)
    r = fly(job.controller, traj, pp, v, bindings=bindings, seed=o.seed, z0=z0, q0=q0, t_end=o.t_end,
            score_from_s=score, log_every=job.log_every, pushes=pushes)
    r.info.update(scenario=traj.name, label=job.label or traj.name)
    return r


def _worker(args):
    job, bindings = args
    return fly_job(job, bindings)


def run_flights(jobs: list[Job], bindings=None, workers: int = 2) -> list[CompareResult]:
    """Every job in a fresh process (spawn, one flight per process: the firmware's statics from boot), in order."""
    d = str(bindings_dir(bindings))
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(processes=max(1, min(workers, len(jobs))), maxtasksperchild=1) as pool:
        return pool.map(_worker, [(j, d) for j in jobs], chunksize=1)


def format_table(results: list[CompareResult], title: str = "") -> str:
    head = ("scenario", "controller", "control_t", "RMS err mm", "RMS x/y/z mm", "max err mm", "max tilt deg",
            "saturated s", "stable")
    rows = []
    for r in results:
        stable = "yes" if r.stable else f"no: {r.note}"
        rows.append((r.info.get("label", ""), LABELS.get(r.controller, r.controller), r.control_mode,
                     f"{1e3 * r.rms_pos_err_norm_m:.1f}", "/".join(f"{1e3 * x:.1f}" for x in r.rms_pos_err_m),
                     f"{1e3 * r.max_pos_err_m:.1f}", f"{r.max_tilt_deg:.1f}", f"{r.time_saturated_s:.2f}",
                     stable))
    w = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    line = lambda cells: "| " + " | ".join(str(c).ljust(n) for c, n in zip(cells, w)) + " |"   # noqa: E731
    out = ([title] if title else []) + [line(head), "|" + "|".join("-" * (n + 2) for n in w) + "|"]
    return "\n".join(out + [line(r) for r in rows])
