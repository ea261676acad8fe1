"""The firmware path: the Crazyflie app itself in the loop on a realistic vehicle (sim/csrc/fqs_fw.h says what the
loop does tick by tick; sim.params.VehicleParams what the vehicle adds, with the source of each default).

`fly(...)` runs the C loop (flatquat.sim._fw_float) in chunks of `chunk_s` seconds: the reference and noise tables
are made per chunk and the figures are streamed in C, so a one-hour flight needs no more memory than a chunk;
the log is decimated by `log_every` ticks (None: no log, figures only).

The random draws of a flight come from one seed, in a fixed order: first the per-flight draws (bias signs, motor
spread) from `np.random.default_rng([seed, 0])`, then the per-tick noise from `np.random.default_rng([seed, 1])`
chunk after chunk, so a flight's draws do not depend on the chunk size.

The controller in the loop has the firmware's interface (sim.controller_interface.StabilizerController): the app
(`AppController`, the default), a controller written in Python (`PythonController`: its step called back from the C
loop each tick) or the firmware's own controllers from its bindings (crazyflie.compare.FirmwareController, with the
firmware's own power distribution). One loop flies them all: fqs_fw_run of sim/csrc/fqs_fw.c.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from flatquat.sim import estimate_model
from flatquat.sim.fw_module import load
from flatquat.sim.params import PlantParams, VehicleParams

REF_COLS = ("pos", "vel", "acc", "jerk")


@lru_cache(maxsize=None)
def filter_noise_gain(cutoff_hz: float, sample_hz: float = 1000.0) -> float:
    """sum h[n]^2 of the firmware's low-pass (the C one): white noise of variance s^2 leaves it with s^2 * gain."""
    if cutoff_hz <= 0.0:
        return 1.0
    ffi, lib = load()
    f = ffi.new("fqs_lpf2p_t *")
    lib.fqs_lpf2p_init(f, sample_hz, cutoff_hz)
    h = [lib.fqs_lpf2p_apply(f, 1.0)] + [lib.fqs_lpf2p_apply(f, 0.0) for _ in range(4999)]
    return float(np.sum(np.square(h)))


@dataclass
class Draws:
    """The per-flight random draws of a vehicle (deterministic per seed)."""
    acc_bias: tuple          # m/s^2, body
    gyro_bias: tuple         # rad/s, body
    motor_gain: tuple        # per motor

    @classmethod
    def of(cls, v: VehicleParams, seed: int) -> "Draws":
        rng = np.random.default_rng([seed, 0])
        sa, sg = rng.choice([-1.0, 1.0], 3), rng.choice([-1.0, 1.0], 3)
        gains = 1.0 + v.motor_spread * rng.uniform(-1.0, 1.0, 4)
        return cls(tuple(v.acc_bias * sa), tuple(v.gyro_bias * sg), tuple(gains))


def noise_sd(v: VehicleParams) -> np.ndarray:
    """Per-column standard deviations of the tick noise (FQS_FW_NOISE_COLS): the accelerometer's before the filter,
    so that after it the RMS is v.acc_noise."""
    acc_pre = v.acc_noise / np.sqrt(filter_noise_gain(v.acc_lpf_hz))
    return np.repeat([acc_pre, v.gyro_noise, v.pos_noise, v.vel_noise, v.att_noise], 3)


def vehicle_struct(ffi, v: VehicleParams, d: Draws):
    s = ffi.new("fqs_vehicle_t *")
    s.acc_lpf_hz, s.gyro_lpf_hz = v.acc_lpf_hz, v.gyro_lpf_hz
    s.acc_bias, s.gyro_bias = list(d.acc_bias), list(d.gyro_bias)
    s.est_delay = int(v.est_delay)
    s.cg_offset = list(v.cg_offset)
    s.motor_gain = list(d.motor_gain)
    s.thrust_max, s.arm_length, s.thrust2torque = v.thrust_max, v.arm_length, v.thrust2torque
    s.sag_frac, s.sag_time = v.sag_frac, v.sag_time
    s.rotor_tau = v.rotor_tau
    s.fault_motor = -1
    if v.motor_fault is not None:
        s.fault_motor, s.fault_gain, s.fault_t0, s.fault_dur = v.motor_fault
    s.jump_t = -1.0
    if v.pos_jump is not None:
        s.jump_t, s.jump_dpos = v.pos_jump[0], list(v.pos_jump[1])
    s.badq_t = -1.0
    if v.bad_q is not None:
        s.badq_t, s.badq_n, s.badq_kind = v.bad_q
    return s


@dataclass
class FlightResult:
    """Streamed figures of a firmware-path flight (over the scored ticks unless stated) and the decimated log."""
    rms_pos_err_m: tuple
    max_pos_err_m: tuple             # per axis
    max_pos_err_norm_m: float
    rms_att_err_deg: float           # against the controller's reference attitude (nan: it reports none)
    max_att_err_deg: float
    max_tilt_deg: float
    time_saturated_s: float          # all ticks: a motor at the cap or floored
    motor_time_at_cap_s: tuple       # per motor, all ticks
    status_share: dict               # FQC_ST_* name -> share of all ticks with that bit
    finite: bool
    duration_s: float
    draws: Draws
    nonfinite_control_ticks: int = 0           # all ticks: a NaN or inf in control_t
    t_nonfinite_control_s: float | None = None  # the first of them
    diverged: str = ""                          # "error > 1 m at 2.31 s" (with diverged_m / flipped_deg), or ""
    control_mode: int = 0                       # control_t.controlMode as the controller last wrote it
    log: np.ndarray | None = None    # (rows, FQS_FW_LOG_COLS)
    info: dict = field(default_factory=dict)
    estimate: dict | None = None     # with an estimator in the loop: `EstimateResult` figures, else None
    estimate_log: np.ndarray | None = None   # with an estimator and a log: (rows, FQS_EST_LOG_COLS), the state
                                             # the controller read on the logged ticks: p[3], v[3], q[4]


def _status_names() -> dict:
    """FQC_ST_* name -> bit, from the C names."""
    from flatquat.codegen import bindings
    core = bindings.load("float")[1]
    return {name: int(getattr(core, name)) for name in dir(core) if name.startswith("FQC_ST_")}


def _initial_state(traj, pp: PlantParams, z0, q0):
    """z (13), q of the flight's start: by default hovering at the reference's first point, actuators at m g."""
    if z0 is None:
        r0 = traj.sample(np.array([0.0]))
        return [*r0.pos[0], *r0.vel[0], 0.0, 0.0, 0.0, pp.mass * pp.g, 0.0, 0.0, 0.0], (1.0, 0.0, 0.0, 0.0)
    return list(z0), tuple(q0)


GRAV_MPS2 = 9.81    # pptraj.c GRAV


def body_rate_feedforward(acc: np.ndarray, jerk: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """pptraj.c poly4d_eval's omega.x, omega.y (rad/s) from the flat outputs' acceleration, jerk (rows) and yaw
    (rad), which the high-level commander sends as attitudeRate.roll / .pitch (in deg/s)."""
    thrust = acc + np.array([0.0, 0.0, GRAV_MPS2])
    tn = np.linalg.norm(thrust, axis=1, keepdims=True)
    zb = thrust / tn
    xw = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
    yb = np.cross(zb, xw)
    yb /= np.linalg.norm(yb, axis=1, keepdims=True)
    xb = np.cross(yb, zb)
    h = (jerk - zb * np.sum(jerk * zb, axis=1, keepdims=True)) / tn
    return np.stack([-np.sum(h * yb, axis=1), np.sum(h * xb, axis=1)], axis=1)


def estimate_error(v: VehicleParams, seed: int, dt: float):
    """The draw of the vehicle's fitted estimate model (sim.estimate_model.EstimateError), None for "white"."""
    if v.estimate == estimate_model.WHITE:
        return None
    return estimate_model.EstimateModel(v.body, v.estimate).process(seed, dt)


def _tables(traj, v: VehicleParams, seed: int, n_total: int, chunk: int, dt: float, noise: bool,
            model: bool = True):
    """Per chunk (k0, n, ref (n x FQS_FW_REF_COLS), noise (n x FQS_FW_NOISE_COLS) or None), drawn in the order the
    module docstring gives; the estimate model's error (model: with the model estimate, not the filter) is added to
    the white noise's columns of the estimate (6-14)."""
    sd = noise_sd(v) if noise else None
    rng = np.random.default_rng([seed, 1])
    coloured = estimate_error(v, seed, dt) if noise and model else None
    for k0 in range(0, n_total, chunk):
        n = min(chunk, n_total - k0)
        t = (k0 + np.arange(n)) * dt
        r = traj.sample(t)
        ff = body_rate_feedforward(r.acc, r.jerk, r.yaw[:, 0])
        ref = np.ascontiguousarray(np.hstack([r.pos, r.vel, r.acc, r.jerk, r.yaw[:, :2], ff]), dtype=np.float64)
        nz = None
        if sd is not None and np.any(sd > 0):
            nz = rng.standard_normal((n, len(sd))) * sd
        if coloured is not None:
            nz = np.zeros((n, len(sd))) if nz is None else nz
            nz[:, 6:15] += coloured.chunk(t, np.linalg.norm(r.acc, axis=1))
        yield k0, n, ref, None if nz is None else np.ascontiguousarray(nz)


def fly(traj, plant: PlantParams, v: VehicleParams, seed: int = 0, z0=None, q0=None, t_end: float | None = None,
        score_from_s: float = 0.0, log_every: int | None = 1, chunk_s: float = 10.0, dt: float = 1e-3,
        noise: bool = True, pushes=(), app_params: tuple = (), controller=None, diverged_m: float = 0.0,
        flipped_deg: float = 0.0, estimator=None) -> FlightResult:
    """Fly `traj` on vehicle `v` through `controller` (a StabilizerController; None: the app, `AppController`).
    The plant's own motor model is turned off (the firmware path does the motors); its lag is the vehicle's.
    app_params: ((PARAM name, value), ...) of the app's group ctrlFq, written after its init, before its first
    tick (`set_app_params`). diverged_m, flipped_deg: the position error (m) and tilt (deg) past which the flight
    counts as diverged (`FlightResult.diverged`; 0: not checked). estimator: None (the estimate is the truth
    delayed plus white noise: VehicleParams est_delay, pos_noise, vel_noise, att_noise, plus the coloured error of its
    fitted `estimate` model), or the firmware's own
    filter fed by a positioning system (an object with `positioning`, a sim.positioning system, and
    `bind(ffi, kf, p0, yaw0)` filling the fqs_kalman_t `kf` with the filter initialised at position p0 (m) and
    yaw0 (rad): crazyflie.compare.FirmwareEstimator); the positioning system's noise draws come from
    `np.random.default_rng([seed, 2])`, so the other draws of the flight stay those of the same flight without it."""
    from flatquat.sim.cloop import plant_struct
    ffi, lib = load()
    ctrl = AppController() if controller is None else controller
    if app_params and not isinstance(ctrl, AppController):
        raise ValueError("app_params set the app's PARAM variables: they need the app in the loop")
    set_platform(lib, v)
    pp = plant.replace(motors=False, motor_lag=0.0 if v.rotor_tau > 0 else v.motor_lag)
    ps = plant_struct(ffi, pp, pushes)
    draws = Draws.of(v, seed)
    vs = vehicle_struct(ffi, v, draws)
    t_end = traj.duration if t_end is None else t_end
    n_total = int(round(t_end / dt))
    st = ffi.new("fqs_state_t *")
    z0, q0 = _initial_state(traj, pp, z0, q0)
    st.z, st.q = list(z0), list(q0)
    ctx = ffi.new("fqs_fw_ctx_t *")
    ctx.score_from = int(round(score_from_s / dt))
    ctx.diverged_m, ctx.flipped_deg = diverged_m, flipped_deg
    est = None
    if estimator is not None:
        est = bind_estimator(ffi, lib, estimator, v, z0, q0, dt, seed)
        ctx.estimator = est
    ctrl.init()                                  # from boot
    ctrl.bind(ffi, ctx.controller)
    if app_params:
        set_app_params(ffi, lib, app_params)
    run = ffi.new("fqs_fw_run_t *")
    run.dt = dt
    run.log_every = max(1, int(log_every or 1))
    chunk = max(1, int(round(chunk_s / dt)))
    logs, est_logs = [], []
    finite = True
    est_rng = np.random.default_rng([seed, 2])
    for k0, n, ref, nz in _tables(traj, v, seed, n_total, chunk, dt, noise, model=estimator is None):
        keep = [ref]
        run.k0, run.n_ticks = k0, n
        run.ref = ffi.cast("const double *", ffi.from_buffer(ref))
        run.noise = ffi.NULL
        if nz is not None:
            keep.append(nz)
            run.noise = ffi.cast("const double *", ffi.from_buffer(nz))
        run.log = ffi.NULL
        if log_every:
            rows = len(range(-(-k0 // run.log_every) * run.log_every, k0 + n, run.log_every))
            L = np.zeros((rows, lib.FQS_FW_LOG_COLS))
            keep.append(L)
            run.log = ffi.cast("double *", ffi.from_buffer(L))
        if est is not None:
            run.est_noise = ffi.NULL
            if noise:
                en = np.ascontiguousarray(est_rng.standard_normal((n, lib.FQS_EST_NOISE_COLS)))
                keep.append(en)
                run.est_noise = ffi.cast("const double *", ffi.from_buffer(en))
            run.est_log = ffi.NULL
            if log_every:
                EL = np.zeros((rows, lib.FQS_EST_LOG_COLS))
                keep.append(EL)
                run.est_log = ffi.cast("double *", ffi.from_buffer(EL))
        rc = lib.fqs_fw_run(ps, vs, st, ctx, run)
        ctrl_error = getattr(ctrl, "error", None)
        if ctrl_error is not None:               # a Python controller raised in its callback
            raise ctrl_error
        if rc == -2:
            raise ValueError(f"controller {ctrl.name!r} bound no step function")
        if log_every:
            logs.append(L[:run.n_log])
            if est is not None:
                est_logs.append(EL[:run.n_log])
        if not run.finite:
            finite = False
            break
    r = _result(ctx, dt, finite and all(np.isfinite(list(st.z))), draws, logs,
                {"vehicle": v.name, "seed": seed, "controller": ctrl.name})
    if isinstance(ctrl, AppController):
        r.info["app_estimates"] = ctrl.estimates()
    if est is not None:
        r.estimate = _estimate_result(est, estimator, dt)
        r.estimate_log = np.vstack(est_logs) if est_logs else None
        r.info["positioning"] = estimator.positioning.name
    return r


def bind_estimator(ffi, lib, estimator, v: VehicleParams, z0, q0, dt: float, seed: int = 0):
    """fqs_estimator_t of `estimator` (see `fly`), its filter initialised at the flight's first pose as a user sets
    the firmware's kalman.initialX/Y/Z/Yaw (Crazyswarm sets them per vehicle) before take-off."""
    if v.pos_jump is not None or v.bad_q is not None:
        raise ValueError("the estimate's faults (pos_jump, bad_q) act on the model estimate, not on the "
                         "firmware's filter")
    pos = estimator.positioning
    pos.check(dt, lib.FQS_EST_MAX_LATENCY)
    est = ffi.new("fqs_estimator_t *")
    w, x, y, z = q0
    yaw0 = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    estimator.bind(ffi, est.kf, tuple(z0[:3]), yaw0)
    pos.fill(lib, est.pos, dt)
    if hasattr(pos, "prime"):            # what the system holds from before the flight (the TWR tag's gate)
        pos.prime(est, tuple(z0[:3]), np.random.default_rng([seed, 3]))
    return est


JITTER_CUTOFF_HZ = 5.0     # above the figure-eight's content (0.25 Hz and its harmonics) and the position loop's


def jitter(log: np.ndarray, dt: float, from_s: float = 0.0, cutoff_hz: float = JITTER_CUTOFF_HZ) -> dict:
    """The high-pass part of a flight's motor commands and tilt, over the ticks from `from_s`: a log of every tick
    (`fly` with log_every=1: the motors' commanded thrust, N, in columns 28-31; q in 7-10) through a zero-phase
    second-order Butterworth high-pass at `cutoff_hz` (scipy sosfiltfilt over the whole log, then the window kept).
    motor_jitter_mN: the RMS over the window and the four motors (mN); tilt_jitter_deg: the RMS of the high-pass
    part of the body z axis's two horizontal components, R(q) e_z of (2) (rad for small angles), as an angle (deg).
    What it separates: the thrust and tilt a reference asks for (slow) from what noise in the estimate and the
    sensors makes of them (fast)."""
    from scipy.signal import butter, sosfiltfilt
    t = log[:, 0]
    keep = t >= from_s - 1e-9
    if keep.sum() < 16 or abs((t[1] - t[0]) - dt) > 1e-9:
        raise ValueError("jitter needs a log of every tick (log_every=1) over at least 16 ticks")
    sos = butter(2, cutoff_hz, btype="high", fs=1.0 / dt, output="sos")
    motors = sosfiltfilt(sos, log[:, 28:32], axis=0)[keep]
    q = log[:, 7:11]
    ez = np.stack([2 * (q[:, 0] * q[:, 2] + q[:, 1] * q[:, 3]), 2 * (q[:, 2] * q[:, 3] - q[:, 0] * q[:, 1])], axis=1)
    tilt = sosfiltfilt(sos, ez, axis=0)[keep]
    return {"cutoff_hz": cutoff_hz, "motor_jitter_mN": float(1e3 * np.sqrt(np.mean(motors ** 2))),
            "tilt_jitter_deg": float(np.degrees(np.sqrt(np.mean(np.sum(tilt ** 2, axis=1)))))}


def _estimate_result(est, estimator, dt: float) -> dict:
    """The figures of the estimate the controller read against the truth (scored window) and the filter's
    counters."""
    ns = max(int(est.n_scored), 1)
    rms_p = [float(np.sqrt(est.sq_pos[i] / ns)) for i in range(3)]
    rms_v = [float(np.sqrt(est.sq_vel[i] / ns)) for i in range(3)]
    return {"positioning": estimator.positioning.name,
            "rms_pos_err_m": rms_p, "rms_pos_err_norm_m": float(np.linalg.norm(rms_p)),
            "rms_vel_err_mps": rms_v, "rms_vel_err_norm_mps": float(np.linalg.norm(rms_v)),
            "rms_att_err_deg": float(np.sqrt(est.sq_att_deg / ns)), "max_pos_err_m": float(est.max_pos_err),
            "finite": bool(est.finite), "predictions": int(est.n_predict), "measurements": int(est.n_measurements),
            "gated": int(est.n_gated), "resets": int(est.n_resets)}


def _result(ctx, dt: float, finite: bool, draws: Draws, logs: list, info: dict) -> FlightResult:
    """FlightResult of the streamed figures `ctx` (fqs_fw_ctx_t)."""
    ns = max(int(ctx.n_scored), 1)
    names = _status_names()
    share = {k: int(ctx.status_ticks[int(np.log2(b))]) / max(int(ctx.n_ticks), 1) for k, b in names.items()
             if b > 0 and (b & (b - 1)) == 0 and b < 1 << 16}
    scored_att = ctx.controller.q_ref != load()[0].NULL     # the controller reports a reference attitude
    diverged = ""
    if ctx.t_diverged >= 0.0:
        what = {1: f"error > {ctx.diverged_m:g} m", 2: f"tilt > {ctx.flipped_deg:g} deg"}[int(ctx.diverged_kind)]
        diverged = f"{what} at {ctx.t_diverged:.2f} s"
    return FlightResult(
        rms_pos_err_m=tuple(float(np.sqrt(ctx.sq_err[i] / ns)) for i in range(3)),
        max_pos_err_m=tuple(float(ctx.max_err[i]) for i in range(3)), max_pos_err_norm_m=float(ctx.max_err_norm),
        rms_att_err_deg=float(np.sqrt(ctx.sq_att_deg / ns)) if scored_att else math.nan,
        max_att_err_deg=float(ctx.max_att_deg) if scored_att else math.nan,
        max_tilt_deg=float(ctx.max_tilt_deg), time_saturated_s=int(ctx.n_sat) * dt,
        motor_time_at_cap_s=tuple(int(ctx.n_motor_cap[i]) * dt for i in range(4)), status_share=share,
        finite=finite, duration_s=int(ctx.n_ticks) * dt, draws=draws,
        nonfinite_control_ticks=int(ctx.n_bad_control),
        t_nonfinite_control_s=float(ctx.t_bad_control) if ctx.n_bad_control else None, diverged=diverged,
        control_mode=int(ctx.control.controlMode), log=np.vstack(logs) if logs else None, info=info)


class AppController:
    """The Crazyflie app itself: controllerOutOfTree of flatquat.sim._fw_float (the module the loop links), with
    its LOG variables status and qr0..qr3 (the world-frame reference attitude) recorded by the loop."""

    name = "app"

    def __init__(self):
        ffi, lib = load()
        self.ffi, self.lib = ffi, lib
        logs = _var_table(ffi, lib.fq_standin_log_group_ctrlFq())
        self._status = ffi.cast("uint32_t *", logs["status"])
        self._qr = ffi.cast("float *", logs["qr0"])        # qr0..qr3 are one float[4] (fq_oot_controller.c)
        self._mass = ffi.cast("float *", logs["mass"])
        self._eta = ffi.cast("float *", logs["eta1"])      # eta1..eta4 are one float[4]

    def init(self) -> None:
        self.lib.controllerOutOfTreeInit()

    def bind(self, ffi, k) -> None:
        k.step = ffi.addressof(self.lib, "controllerOutOfTree")
        k.status, k.q_ref = self._status, self._qr

    def status(self) -> int:
        return int(self._status[0])

    def q_ref(self) -> list:
        return [self._qr[i] for i in range(4)]

    def estimates(self) -> dict:
        """What the app has learnt of the vehicle (LOG ctrlFq.mass, eta1..eta4): the mass estimate (kg) and each
        motor's effectiveness, M1..M4 (mean 1; fq_app_motors.c, design note 'Motor effectiveness')."""
        return {"mass_kg": float(self._mass[0]), "motor_effectiveness": [float(self._eta[i]) for i in range(4)]}


class PythonController:
    """A controller written in Python in the loop: the C loop calls `step(control, setpoint, sensors, state, tick)`
    back every tick (a cffi callback on the loop's own structs), and records `status()` and `q_ref()` after it.
    Subclasses give name, init and step (and status, q_ref when they have them). An exception in step stops the
    flight: `fly` raises it after the chunk (the callback writes nothing more)."""

    name = "python"

    def status(self) -> int:
        return 0

    def q_ref(self):
        return None

    def bind(self, ffi, k) -> None:
        self.error = None
        self._loop_status = ffi.new("uint32_t *")
        self._loop_qr = ffi.new("float[4]")

        def tick(control, setpoint, sensors, state, t):
            if self.error is not None:
                return
            try:
                self.step(control, setpoint, sensors, state, t)
                self._loop_status[0] = self.status()
                qr = self.q_ref()
                if qr is not None:
                    for i in range(4):
                        self._loop_qr[i] = qr[i]
            except BaseException as e:       # noqa: BLE001 (re-raised by fly)
                self.error = e

        self._loop_callback = ffi.callback("fqs_controller_fn", tick)
        k.step = self._loop_callback
        k.status = self._loop_status
        k.q_ref = self._loop_qr if type(self).q_ref is not PythonController.q_ref else ffi.NULL   # it has one


def _var_table(ffi, t) -> dict:
    """name -> address of a stand-in PARAM/LOG table (fq_standin_var_t, terminated by a NULL name)."""
    out = {}
    i = 0
    while t[i].name != ffi.NULL:
        out[ffi.string(t[i].name).decode()] = t[i].address
        i += 1
    return out


class AppParamsRejected(ValueError):
    """The app refused a set of PARAM values (controllerOutOfTreeTest): `names` are the parameters written."""

    def __init__(self, message: str, names: tuple = ()):
        super().__init__(message)
        self.names = tuple(names)

    def __reduce__(self):                        # across the Monte Carlo's worker processes, names kept
        return type(self), (str(self), self.names)


def set_app_params(ffi, lib, values) -> None:
    """Write PARAM variables of the app's group ctrlFq, as cfclient / cflib's param.set_value do: each (name, value)
    of `values` into its variable (float or uint8 by its PARAM type), then its callback (the firmware's param task
    runs it after a write; the app hands the set to the core on its next position tick). Call after
    controllerOutOfTreeInit (which restores the defaults). ValueError names an unknown parameter, a value that is not
    finite or not a whole number for an integer parameter, or a set the app rejects (controllerOutOfTreeTest)."""
    table = param_table(ffi, lib)
    for name, value in values:
        if name not in table:
            raise ValueError(f"unknown app parameter ctrlFq.{name} (one of {', '.join(sorted(table))})")
        value = float(value)
        e = table[name]
        kind = e.type & 0xFF
        if not math.isfinite(value):
            raise ValueError(f"app parameter ctrlFq.{name}: {value} is not finite")
        if kind == lib.PARAM_FLOAT:
            ffi.cast("float *", e.address)[0] = value
        elif kind == lib.PARAM_UINT8 and value == int(value) and 0 <= value <= 255:
            ffi.cast("uint8_t *", e.address)[0] = int(value)
        else:
            raise ValueError(f"app parameter ctrlFq.{name}: {value:g} is not a value of its type")
        if e.callback != ffi.NULL:
            e.callback()
    if values and not lib.controllerOutOfTreeTest():
        raise AppParamsRejected("app parameters " + ", ".join(f"ctrlFq.{n}={v:g}" for n, v in values) +
                                ": the app rejects the set (fqc_params_valid)", tuple(n for n, _ in values))


def param_table(ffi, lib) -> dict:
    """name -> the PARAM entry (name, type, address, callback) of the app's group ctrlFq, as the stand-in's
    PARAM_GROUP table holds it."""
    table = {}
    t = lib.fq_standin_param_group_ctrlFq()
    i = 0
    while t[i].name != ffi.NULL:
        table[ffi.string(t[i].name).decode()] = t[i]
        i += 1
    return table


def set_platform(lib, v: VehicleParams) -> None:
    """Build the app for v's vehicle file: the platform constants (CF_MASS, ARM_LENGTH, THRUST_MIN, THRUST_MAX,
    THRUST2TORQUE), the thrust reserve and the profile that controllerOutOfTreeInit reads (the stand-in's
    fq_standin_platform: a firmware build compiles them in, firmware_shim/standin/platform_defaults.h)."""
    from flatquat import vehicles
    from flatquat.vehicles import profiles
    body = vehicles.get(v.body)
    P = lib.fq_standin_platform
    P.vehicle = list(vehicles.REGISTRY).index(body.name)          # FQ_VEHICLE_* (generated in registry order)
    P.cf_mass, P.arm_length, P.thrust_min = body.mass, body.arm_length, body.thrust_min
    P.thrust_max, P.thrust2torque = body.thrust_max, body.thrust2torque
    P.thrust_reserve = profiles.thrust_reserve_frac(body)


def app_params(v: VehicleParams | None = None, values: tuple = ()):
    """fqc_params_t (float core, flatquat.codegen) as the app holds it after controllerOutOfTreeInit on vehicle v
    (default: the platform set last) and the PARAM writes `values` ((name, value), ...: `set_app_params`): the app's
    own struct, copied from its address (that of the PARAM table's ctrlFq.KpXi_x, less its offset)."""
    from flatquat.codegen import bindings
    cffi_, clib = bindings.load("float")
    ffi, lib = load()
    if v is not None:
        set_platform(lib, v)
    lib.controllerOutOfTreeInit()
    if values:
        set_app_params(ffi, lib, values)
    table = {k: int(ffi.cast("uintptr_t", a)) for k, a in _var_table(ffi, lib.fq_standin_param_group_ctrlFq()).items()}
    base = table["KpXi_x"] - cffi_.offsetof("fqc_params_t", "kp_xi")           # &fqa_app.user
    p = cffi_.new("fqc_params_t *")
    cffi_.memmove(p, cffi_.cast("void *", base), cffi_.sizeof("fqc_params_t"))
    return p


@dataclass(frozen=True)
class AppLimits:
    """The limits the Crazyflie app flies with on a vehicle, from its own fqc_params_t (`app_limits`): what the
    trajectory checks (trajectories/checks.py) hold a flight to."""
    thrust_max_N: float       # total-thrust cap of the position layer
    tilt_max_rad: float       # the reference's tilt limit
    mass_kg: float            # the mass the app assumes (CF_MASS, or its PARAM)


def app_limits(v: VehicleParams, values: tuple = ()) -> AppLimits:
    """The limits the app flies with on vehicle v after its init and the PARAM writes `values` ((name, value), ...
    as `fly`'s app_params)."""
    p = app_params(v, values)
    return AppLimits(thrust_max_N=float(p.thrust_max), tilt_max_rad=float(p.tilt_max), mass_kg=float(p.mass))
