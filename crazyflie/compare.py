"""Side by side with the firmware's own controllers: PID, Mellinger, Brescianini, Lee and the
flatquat app flown through the firmware's own Python bindings (`cffirmware`, built from the user's tree with the
app compiled in: `make sil-firmware CRAZYFLIE_BASE=<tree>`, crazyflie/sil_firmware.py), on the same vehicle, the same
trajectory and the same random draws.

The loop is the firmware path's one loop (sim.firmware.fly: fqs_fw_run of sim/csrc/fqs_fw.c), so the same sensing
(the firmware's lpf2p on accelerometer and gyro, biases, noise), the same estimate (delay, noise, faults; or, with
a positioning system, the firmware's own filter from the bindings: FirmwareEstimator), the same
setpoint, the same vehicle (motor gains, battery, CG offset, faults, lag) and plant, the same tables and draws per
seed as every firmware-path flight. What differs is that everything between the controller and the PWM is the
firmware's compiled code: the C functions of the bindings' shared object, called from the loop's C
(`FirmwareController`: the controller interface of sim.controller_interface):

  structs     setpoint_t, state_t, sensorData_t, control_t, motors_thrust_uncapped_t / _pwm_t: the stand-in's,
              which tests/test_cross_firmware.py holds to the firmware's layout, field for field;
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
  setpoint    the high-level commander's (crtp_commander_high_level.c), as in every firmware-path flight:
              position, velocity, acceleration, jerk, attitude.yaw, modes x, y, z, yaw = modeAbs, attitudeRate.roll
              / .pitch the body-rate feed-forward pptraj.c computes from the flat outputs (Mellinger flies it; the
              app reads only the yaw rate), attitudeRate.yaw the yaw rate.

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

import multiprocessing
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flatquat.sim import firmware
from flatquat.sim.params import PlantParams, VehicleParams

ENV = "FLATQUAT_SIL_FIRMWARE"
MAKE_HINT = "make sil-firmware CRAZYFLIE_BASE=<tree>"
CONTROLLERS = ("pid", "mellinger", "brescianini", "lee", "flatquat")
LABELS = {"pid": "PID", "mellinger": "Mellinger", "brescianini": "Brescianini", "lee": "Lee",
          "flatquat": "flatquat (app)"}
DIVERGED_M = 1.0          # position error that counts as divergence
FLIPPED_DEG = 90.0        # tilt that counts as divergence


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
        except ImportError as e:             # e.g. built by another Python, or a library it links is gone
            raise BindingsMissing(f"{d}: the cffirmware bindings there do not import ({str(e).splitlines()[0]}): "
                                  f"rebuild them with `{MAKE_HINT}`") from None
        finally:
            sys.path.remove(str(d))
    if Path(mod.__file__).resolve().parent != d:
        raise BindingsMissing(f"another cffirmware is loaded ({mod.__file__}); one per process")
    if not hasattr(mod, "controllerOutOfTree"):
        raise BindingsMissing(f"{d}: these bindings have no controllerOutOfTree (the firmware's stock ones?): "
                              f"build them with `{MAKE_HINT}`")
    return mod


class FirmwareController:
    """One of the firmware's controllers (or the app as the firmware builds it) from its bindings, with its init,
    in the firmware path's loop with the firmware's own power distribution (sim.controller_interface): the C
    functions of the bindings' module, called from the loop's C."""

    # name -> (init, step, the step's kind): "plain" as controller.h calls one, "self" on a controllerX_t of its own
    FUNCTIONS = {"pid": ("controllerPidInit", "controllerPid", "plain"),
                 "mellinger": ("controllerMellingerInit", "controllerMellinger", "self"),
                 "brescianini": ("controllerBrescianiniInit", "controllerBrescianini", "plain"),
                 "lee": ("controllerLeeInit", "controllerLee", "self"),
                 "flatquat": ("controllerOutOfTreeInit", "controllerOutOfTree", "plain")}

    def __init__(self, cf, name: str):
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}: one of {', '.join(CONTROLLERS)}")
        self.cf, self.name = cf, name
        self.self_ = None

    def init(self) -> None:
        cf = self.cf
        init, _, kind = self.FUNCTIONS[self.name]
        cf.powerDistributionInit()
        if kind == "self":      # controllerMellinger_t / controllerLee_t: the firmware's defaults
            self.self_ = getattr(cf, init.replace("Init", "_t"))()
            getattr(cf, init)(self.self_)
        else:
            getattr(cf, init)()
        if self.name == "flatquat" and not cf.controllerOutOfTreeTest():
            raise RuntimeError("controllerOutOfTreeTest failed after controllerOutOfTreeInit")

    def bind(self, ffi, k) -> None:
        _, step, kind = self.FUNCTIONS[self.name]
        fn = _c_functions(self.cf)
        if kind == "self":
            k.step_self = ffi.cast("fqs_controller_self_fn", fn(step))
            k.self = ffi.cast("void *", int(self.self_.this))     # the SWIG object's C pointer
        else:
            k.step = ffi.cast("fqs_controller_fn", fn(step))
        k.distribute = ffi.cast("fqs_distribute_fn", fn("powerDistribution"))
        k.cap = ffi.cast("fqs_cap_fn", fn("powerDistributionCap"))


class FirmwareEstimator:
    """The firmware's own extended Kalman filter (kalman_core.c, its measurement models, axis3fSubSampler.c) from
    its bindings, fed by a positioning system (sim.positioning), in the firmware path's loop (sim.firmware.fly
    `estimator`; sim/csrc/fqs_estimator.h runs it as estimator_kalman.c's task does): the C functions of the
    bindings' module called from the loop's C, on the bindings' own kalmanCoreData_t, kalmanCoreParams_t,
    Axis3fSubSampler_t and OutlierFilterTdoaState_t (allocated by SWIG, so their layout is the firmware's)."""

    # fqs_kalman_t field -> the firmware's function
    FUNCTIONS = {"init": "kalmanCoreInit", "predict": "kalmanCorePredict",
                 "process_noise": "kalmanCoreAddProcessNoise", "finalize": "kalmanCoreFinalize",
                 "externalize": "kalmanCoreExternalizeState", "update_pose": "kalmanCoreUpdateWithPose",
                 "update_distance": "kalmanCoreUpdateWithDistance", "update_tdoa": "kalmanCoreUpdateWithTdoa",
                 "update_flow": "kalmanCoreUpdateWithFlow", "update_tof": "kalmanCoreUpdateWithTof",
                 "tdoa_outlier_reset": "outlierFilterTdoaReset", "scalar_update": "kalmanCoreScalarUpdate",
                 "ss_init": "axis3fSubSamplerInit", "ss_accumulate": "axis3fSubSamplerAccumulate",
                 "ss_finalize": "axis3fSubSamplerFinalize"}
    TYPES = {"init": "fqs_kc_init_fn", "predict": "fqs_kc_predict_fn", "process_noise": "fqs_kc_process_noise_fn",
             "finalize": "fqs_kc_finalize_fn", "externalize": "fqs_kc_externalize_fn",
             "update_pose": "fqs_kc_pose_fn", "update_distance": "fqs_kc_distance_fn",
             "update_tdoa": "fqs_kc_tdoa_fn", "update_flow": "fqs_kc_flow_fn", "update_tof": "fqs_kc_tof_fn",
             "tdoa_outlier_reset": "fqs_outlier_reset_fn", "scalar_update": "fqs_kc_scalar_fn",
             "ss_init": "fqs_subsampler_init_fn",
             "ss_accumulate": "fqs_subsampler_accumulate_fn", "ss_finalize": "fqs_subsampler_finalize_fn"}

    def __init__(self, cf, positioning):
        from flatquat.sim import positioning as positioning_
        self.cf = cf
        self.positioning = positioning_.get(positioning) if isinstance(positioning, str) else positioning
        self.name = f"kalman+{self.positioning.name}"

    def bind(self, ffi, kf, p0, yaw0: float) -> None:
        """kf (fqs_kalman_t): the functions and the filter's structs, its parameters kalmanCoreDefaultParams
        (kalman_core_params_defaults.h: the bindings' platform, cf2) with initialX/Y/Z = p0 and initialYaw =
        yaw0 (the PARAMs kalman.initialX ... that a user, or Crazyswarm per vehicle, sets before take-off)."""
        cf = self.cf
        self._core = cf.kalmanCoreData_t()
        self._params = cf.kalmanCoreParams_t()
        cf.kalmanCoreDefaultParams(self._params)
        self._params.initialX, self._params.initialY, self._params.initialZ = (float(x) for x in p0)
        self._params.initialYaw = float(yaw0)
        self._acc, self._gyro = cf.Axis3fSubSampler_t(), cf.Axis3fSubSampler_t()
        self._tdoa_outlier = cf.OutlierFilterTdoaState_t()      # estimator_kalman.c outlierFilterTdoaState
        fn = _c_functions(cf)
        for f, name in self.FUNCTIONS.items():
            setattr(kf, f, ffi.cast(self.TYPES[f], fn(name)))
        kf.core = ffi.cast("void *", int(self._core.this))       # the SWIG objects' C pointers
        kf.params = ffi.cast("void *", int(self._params.this))
        kf.acc_ss = ffi.cast("void *", int(self._acc.this))
        kf.gyro_ss = ffi.cast("void *", int(self._gyro.this))
        kf.tdoa_outlier = ffi.cast("void *", int(self._tdoa_outlier.this))
        self._P = ffi.cast("float *", int(self._core.P))           # kalmanCoreData_t.P[KC_STATE_DIM][KC_STATE_DIM]

    def position_variance(self, axis: int) -> float:
        """m^2: the filter's covariance of its position state on `axis` (P[KC_STATE_X + axis][same]; kalman_core.h:
        the states X, Y, Z first, KC_STATE_DIM 9), as estimator_kalman.c logs it (kalman.varPX ..)."""
        return float(self._P[axis * 9 + axis])


def _c_functions(cf):
    """name -> address of a C function of the bindings' shared object (the controllers, the power distribution
    and the estimator are plain C symbols of _cffirmware*.so; the loop calls them on the stand-in's structs, which
    tests/test_cross_firmware.py holds to the firmware's layout, or on the bindings' own)."""
    import cffi
    so = next(Path(cf.__file__).parent.glob("_cffirmware*.so"))
    abi = cffi.FFI()
    names = sorted({f for fs in FirmwareController.FUNCTIONS.values() for f in fs[:2]} |
                   {"powerDistribution", "powerDistributionCap"} | set(FirmwareEstimator.FUNCTIONS.values()))
    abi.cdef("".join(f"void {n}(void);\n" for n in names))
    lib = abi.dlopen(str(so))
    return lambda name: int(abi.cast("uintptr_t", getattr(lib, name)))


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
    estimate: dict | None = None      # with --positioning: the filter's own error (sim.firmware.FlightResult)
    jitter: dict | None = None        # motor and tilt jitter over the scored window (sim.firmware.jitter); None
                                      # for a flight that did not stay finite

    @property
    def rms_pos_err_norm_m(self) -> float:
        return float(np.linalg.norm(self.rms_pos_err_m))


LOG_COLS = 18             # t, p[3], v[3], q[4], omega[3], motor thrust[4] N


def fly(controller: str, traj, plant: PlantParams, v: VehicleParams, bindings=None, seed: int = 0, z0=None,
        q0=None, t_end: float | None = None, score_from_s: float = 0.0, log_every: int | None = None,
        chunk_s: float = 10.0, dt: float = 1e-3, noise: bool = True, pushes=(), positioning=None) -> CompareResult:
    """One flight of `controller` through the firmware's bindings, in this process (the firmware's statics as
    they are: `run_flights` gives each flight a fresh process). Same arguments as sim.firmware.fly; positioning
    (a sim.positioning name or system): the firmware's own filter makes the estimate (FirmwareEstimator)."""
    cf = load_bindings(bindings)
    estimator = FirmwareEstimator(cf, positioning) if positioning else None
    # every tick logged for the jitter (firmware.jitter), then decimated to log_every
    r = firmware.fly(traj, plant, v, seed=seed, z0=z0, q0=q0, t_end=t_end, score_from_s=score_from_s,
                     log_every=1, chunk_s=chunk_s, dt=dt, noise=noise, pushes=pushes,
                     controller=FirmwareController(cf, controller), diverged_m=DIVERGED_M, flipped_deg=FLIPPED_DEG,
                     estimator=estimator)
    modes = {cf.controlModeLegacy: "legacy", cf.controlModeForceTorque: "force-torque",
             cf.controlModeForce: "force"}
    note = r.diverged if r.finite else "not finite" + (f" (after {r.diverged})" if r.diverged else "")
    if r.nonfinite_control_ticks:
        note = (note + "; " if note else "") + \
            f"non-finite control_t on {r.nonfinite_control_ticks} ticks from {r.t_nonfinite_control_s:.3f} s"
    jit = firmware.jitter(r.log, dt, score_from_s) if r.finite and len(r.log) >= 16 else None
    estimate = r.estimate
    if estimate is not None and r.estimate_log is not None and len(r.log):
        # the tracking error against the estimate, what the controller sees (beside the truth's and the estimate's)
        keep = r.log[:, 0] >= score_from_s - 1e-9
        ref = traj.sample(r.log[keep, 0]).pos
        d = r.estimate_log[keep, 0:3] - ref
        estimate = {**estimate, "rms_err_vs_estimate_m": float(np.sqrt(np.mean(np.sum(d * d, axis=1))))}
    log = None
    if log_every:            # t, p, v, q, omega, motor thrust
        log = np.hstack([r.log[::log_every, :14], r.log[::log_every, 28:32]])
    return CompareResult(controller=controller, rms_pos_err_m=r.rms_pos_err_m, max_pos_err_m=r.max_pos_err_norm_m,
                         max_tilt_deg=r.max_tilt_deg, time_saturated_s=r.time_saturated_s, finite=r.finite,
                         stable=r.finite and not r.diverged and not r.nonfinite_control_ticks, note=note,
                         nonfinite_control_ticks=r.nonfinite_control_ticks,
                         control_mode=modes.get(r.control_mode, str(r.control_mode)), duration_s=r.duration_s,
                         log=log, info={"vehicle": v.name, "seed": seed, "bindings": str(bindings_dir(bindings))},
                         estimate=estimate, jitter=jit)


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
    positioning: str | None = None    # a sim.positioning name: the firmware's own filter makes the estimate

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
            score_from_s=score, log_every=job.log_every, pushes=pushes, positioning=job.positioning)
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
            "saturated s", "motor jitter mN", "tilt jitter deg", "stable")
    est = any(r.estimate is not None for r in results)     # the firmware's filter: its own error beside
    if est:
        head = head[:-1] + ("est. pos mm", "err vs est. mm", "est. vel mm/s", "est. att deg") + head[-1:]
    rows = []
    for r in results:
        stable = "yes" if r.stable else f"no: {r.note}"
        e = r.estimate or {}
        vs = e.get("rms_err_vs_estimate_m")
        extra = ((f"{1e3 * e['rms_pos_err_norm_m']:.1f}", f"{1e3 * vs:.1f}" if vs is not None else "",
                  f"{1e3 * e['rms_vel_err_norm_mps']:.0f}", f"{e['rms_att_err_deg']:.2f}") if e
                 else ("", "", "", "")) if est else ()
        j = r.jitter or {}
        rows.append((r.info.get("label", ""), LABELS.get(r.controller, r.controller), r.control_mode,
                     f"{1e3 * r.rms_pos_err_norm_m:.1f}", "/".join(f"{1e3 * x:.1f}" for x in r.rms_pos_err_m),
                     f"{1e3 * r.max_pos_err_m:.1f}", f"{r.max_tilt_deg:.1f}", f"{r.time_saturated_s:.2f}",
                     f"{j['motor_jitter_mN']:.2f}" if j else "", f"{j['tilt_jitter_deg']:.3f}" if j else "",
                     *extra, stable))
    w = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    line = lambda cells: "| " + " | ".join(str(c).ljust(n) for c, n in zip(cells, w)) + " |"   # noqa: E731
    out = ([title] if title else []) + [line(head), "|" + "|".join("-" * (n + 2) for n in w) + "|"]
    return "\n".join(out + [line(r) for r in rows])


# -- a coloured model of the estimate's error, fitted to flights with the firmware's filter ------------------------
FIT_CASES = (("hover", None), ("figure8", 4.0))
# the hover's window: long against the slowest fitted correlation (Loco's about 1.4 s), so that the per-flight mean
# is the filter's bias, not a slow wander, and the correlation time is not shortened by the mean's removal
HOVER_FIT_S = 60.0


def fit_case(scenario: str, period, vehicle: str = "crazyflie21", motor_lag: float = 0.02):
    """`flight_setup` of one FIT_CASES case: the hover lasting HOVER_FIT_S."""
    from flatquat.sim.simulation import SimOptions
    from flatquat.trajectories.trajectory import Hover
    o = SimOptions(scenario=scenario, period=period or 6.0, profile="crazyflie", vehicle=vehicle,
                   vehicle_overrides={"motor_lag": motor_lag})
    traj, pp, v, pushes, z0, q0, score = flight_setup(o)
    if scenario == "hover":
        traj = Hover(position=traj.position, duration=HOVER_FIT_S, settle=traj.score_window[0])
    return traj, pp, v, pushes, z0, q0, score


def fit_estimate_model(bindings=None, positioning: str = "mocap", seeds=(0, 1, 2), vehicle: str = "crazyflie21",
                       motor_lag: float = 0.02, cases=FIT_CASES) -> dict:
    """Fly the app with the firmware's filter fed by `positioning` on each case (scenario, figure-eight period)
    and seed, in this process, and fit sim.estimate_model's Gauss-Markov model to the estimate's error over each
    flight's scored window: {case: {quantity: [per axis {rms, sd, bias_rms, tau_s, acf_min} over the seeds:
    `_combine`]}} with the flights' settings."""
    from flatquat.sim import estimate_model
    cf = load_bindings(bindings)
    out = {"positioning": positioning, "vehicle": vehicle, "motor_lag_s": motor_lag, "seeds": list(seeds),
           "controller": "app", "cases": {}}
    for scenario, period in cases:
        traj, pp, v, pushes, z0, q0, score = fit_case(scenario, period, vehicle, motor_lag)
        fits = []
        for seed in seeds:
            r = firmware.fly(traj, pp, v, seed=seed, z0=z0, q0=q0, score_from_s=score, log_every=1, pushes=pushes,
                             estimator=FirmwareEstimator(cf, positioning))
            keep = r.log[:, 0] >= score - 1e-9
            errs = estimate_model.estimate_errors(r.estimate_log[keep], r.log[keep])
            fits.append(estimate_model.fit_errors(errs, float(r.log[1, 0] - r.log[0, 0])))
        tw = np.arange(int(np.ceil(score / 1e-3)), int(traj.duration / 1e-3)) * 1e-3
        out["cases"][traj.name] = {"window_s": [score, traj.duration],
                                   "ref_acc_ms": float(np.mean(np.sum(traj.sample(tw).acc ** 2, axis=1))),
                                   **{q: [_combine([f[q][j] for f in fits]) for j in range(3)] for q in fits[0]}}
    return out


def _combine(fits: list) -> dict:
    """One axis's fits over the seeds: rms and sd as root mean squares, the per-flight mean (whose sign follows
    the drawn biases) as its root mean square `bias_rms`, tau_s averaged, acf_min the lowest."""
    rms = lambda k: float(np.sqrt(np.mean([f[k] ** 2 for f in fits])))   # noqa: E731
    return {"rms": rms("rms"), "sd": rms("sd"), "bias_rms": rms("mean"),
            "tau_s": float(np.mean([f["tau_s"] for f in fits])), "acf_min": float(min(f["acf_min"] for f in fits))}


def fit_main(argv=None) -> int:
    """`python -m flatquat.crazyflie.compare --bindings DIR --out FILE.json [--positioning mocap]`: the fit of
    `fit_estimate_model`, written with the command that made it."""
    import argparse
    import json
    ap = argparse.ArgumentParser(prog="python -m flatquat.crazyflie.compare",
                                 description="fit the estimate-error model to flights with the firmware's filter")
    ap.add_argument("--bindings", required=True, help="the build folder of `make sil-firmware`")
    ap.add_argument("--positioning", default="mocap", help="a sim.positioning system (default mocap)")
    ap.add_argument("--vehicle", default="crazyflie21", help="a vehicle file (default crazyflie21)")
    ap.add_argument("--out", required=True, help="the JSON file to write")
    a = ap.parse_args(argv)
    fit = fit_estimate_model(a.bindings, a.positioning, vehicle=a.vehicle)
    from flatquat.crazyflie.sil_firmware import loaded_stamp
    fit["firmware"] = loaded_stamp(bindings_dir(a.bindings)).get("firmware")
    fit["command"] = (f"python -m flatquat.crazyflie.compare --bindings build/sil-firmware --vehicle {a.vehicle} "
                      f"--positioning {a.positioning} --out vehicles/estimates/{Path(a.out).name}")
    fit["units"] = {"pos": "m", "vel": "m/s", "att": "rad (rotation vector, body frame)", "tau_s": "s",
                    "ref_acc_ms": "m^2/s^4, the mean of the reference's |acceleration|^2 over the window"}
    with open(a.out, "w") as fh:
        json.dump(fit, fh, indent=1)
        fh.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(fit_main())
