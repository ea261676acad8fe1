"""The firmware path: the Crazyflie app itself in the loop on a realistic vehicle (sim/csrc/fqs_fw.h says what the
loop does tick by tick; sim.params.VehicleParams what the vehicle adds, with the source of each default).

`fly(...)` runs the C loop (flatquat.sim._fw_float) in chunks of `chunk_s` seconds: the reference and noise tables
are made per chunk and the figures are streamed in C, so a one-hour flight needs no more memory than a chunk;
the log is decimated by `log_every` ticks (None: no log, figures only).

The random draws of a flight come from one seed, in a fixed order: first the per-flight draws (bias signs, motor
spread) from `np.random.default_rng([seed, 0])`, then the per-tick noise from `np.random.default_rng([seed, 1])`
chunk after chunk, so a flight's draws do not depend on the chunk size.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .params import PlantParams, VehicleParams

REF_COLS = ("pos", "vel", "acc", "jerk")


@lru_cache(maxsize=None)
def load():
    """(ffi, lib) of flatquat.sim._fw_float (built when flatquat was installed)."""
    from ..codegen.bindings import load_extension
    return load_extension("flatquat.sim._fw_float", "float")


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
    max_pos_err_m: tuple
    rms_att_err_deg: float
    max_att_err_deg: float
    max_tilt_deg: float
    time_saturated_s: float          # all ticks: a motor at the cap or floored
    motor_time_at_cap_s: tuple       # per motor, all ticks
    status_share: dict               # FQC_ST_* name -> share of all ticks with that bit
    finite: bool
    duration_s: float
    draws: Draws
    log: np.ndarray | None = None    # (rows, FQS_FW_LOG_COLS)
    info: dict = field(default_factory=dict)


def _status_names() -> dict:
    """FQC_ST_* name -> bit, from the C names."""
    from ..codegen import bindings
    core = bindings.load("float")[1]
    return {name: int(getattr(core, name)) for name in dir(core) if name.startswith("FQC_ST_")}


def fly(traj, plant: PlantParams, v: VehicleParams, seed: int = 0, z0=None, q0=None, t_end: float | None = None,
        score_from_s: float = 0.0, log_every: int | None = 1, chunk_s: float = 10.0, dt: float = 1e-3,
        noise: bool = True, pushes=(), engine: str = "c") -> FlightResult:
    """Fly `traj` through the app on vehicle `v`. The plant's own motor model is turned off (the firmware path
    does the motors); its lag is the vehicle's."""
    from .cloop import plant_struct
    ffi, lib = load()
    pp = plant.replace(motors=False, motor_lag=v.motor_lag)
    if engine != "c":
        raise ValueError(f"engine {engine!r}: the firmware path runs in C here (engine='c')")
    ps = plant_struct(ffi, pp, pushes)
    draws = Draws.of(v, seed)
    vs = vehicle_struct(ffi, v, draws)
    t_end = traj.duration if t_end is None else t_end
    n_total = int(round(t_end / dt))
    st = ffi.new("fqs_state_t *")
    if z0 is None:
        r0 = traj.sample(np.array([0.0]))
        z0 = [*r0.pos[0], *r0.vel[0], 0.0, 0.0, 0.0, pp.mass * pp.g, 0.0, 0.0, 0.0]
        q0 = (1.0, 0.0, 0.0, 0.0)
    st.z, st.q = list(z0), list(q0)
    ctx = ffi.new("fqs_fw_ctx_t *")
    ctx.score_from = int(round(score_from_s / dt))
    run = ffi.new("fqs_fw_run_t *")
    run.dt = dt
    run.log_every = max(1, int(log_every or 1))
    sd = noise_sd(v) if noise else None
    rng = np.random.default_rng([seed, 1])
    chunk = max(1, int(round(chunk_s / dt)))
    logs = []
    finite = True
    for k0 in range(0, n_total, chunk):
        n = min(chunk, n_total - k0)
        t = (k0 + np.arange(n)) * dt
        r = traj.sample(t)
        ref = np.ascontiguousarray(np.hstack([r.pos, r.vel, r.acc, r.jerk, r.yaw[:, :2]]), dtype=np.float64)
        keep = [ref]
        run.k0, run.n_ticks = k0, n
        run.ref = ffi.cast("const double *", ffi.from_buffer(ref))
        run.noise = ffi.NULL
        if sd is not None and np.any(sd > 0):
            nz = np.ascontiguousarray(rng.standard_normal((n, lib.FQS_FW_NOISE_COLS)) * sd)
            keep.append(nz)
            run.noise = ffi.cast("const double *", ffi.from_buffer(nz))
        run.log = ffi.NULL
        if log_every:
            rows = len(range(-(-k0 // run.log_every) * run.log_every, k0 + n, run.log_every))
            L = np.zeros((rows, lib.FQS_FW_LOG_COLS))
            keep.append(L)
            run.log = ffi.cast("double *", ffi.from_buffer(L))
        lib.fqs_run_adapter(ps, vs, st, ctx, run)
        if log_every:
            logs.append(L[:run.n_log])
        if not run.finite:
            finite = False
            break
    ns = max(int(ctx.n_scored), 1)
    names = _status_names()
    share = {k: int(ctx.status_ticks[int(np.log2(b))]) / max(int(ctx.n_ticks), 1) for k, b in names.items()
             if b > 0 and (b & (b - 1)) == 0 and b < 1 << 16}
    return FlightResult(
        rms_pos_err_m=tuple(float(np.sqrt(ctx.sq_err[i] / ns)) for i in range(3)),
        max_pos_err_m=tuple(float(ctx.max_err[i]) for i in range(3)),
        rms_att_err_deg=float(np.sqrt(ctx.sq_att_deg / ns)), max_att_err_deg=float(ctx.max_att_deg),
        max_tilt_deg=float(ctx.max_tilt_deg), time_saturated_s=int(ctx.n_sat) * dt,
        motor_time_at_cap_s=tuple(int(ctx.n_motor_cap[i]) * dt for i in range(4)), status_share=share,
        finite=finite and all(np.isfinite(list(st.z))), duration_s=int(ctx.n_ticks) * dt, draws=draws,
        log=np.vstack(logs) if logs else None, info={"vehicle": v.name, "seed": seed})
