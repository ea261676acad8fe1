"""The closed loops in C (sim/csrc/fqs_loop.h), driven and observed from Python: the continuous loop (the paper's
ode4 set-up) and the core loop (the firmware's rates), the controller core on the C plant, no Python per step.

`load(precision)` returns the (ffi, lib) pair of the module sim/build_cloop.py describes, compiled when flatquat
was installed. A missing or stale module is an ImportError that says how to build it: there is no fallback.
"""
from __future__ import annotations

from functools import lru_cache

from flatquat import paths
from flatquat.codegen.bindings import CORE_SOURCES, load_extension


@lru_cache(maxsize=None)
def load(precision: str = "double"):
    """(ffi, lib) of flatquat.sim._cloop_<precision>, built when flatquat was installed (setup.py)."""
    return load_extension(f"flatquat.sim._cloop_{precision}", precision, CORE_SOURCES + (paths.SIM_CSRC,))


def plant_struct(ffi, p, pushes=()):
    """fqs_plant_t from PlantParams and pushes."""
    s = ffi.new("fqs_plant_t *")
    s.mass, s.g, s.drag_k = p.mass, p.g, p.drag_k
    s.J = list(p.J)
    s.motors = 1 if p.motors else 0
    s.arm_length, s.thrust_max, s.thrust2torque, s.motor_lag = p.arm_length, p.thrust_max, p.thrust2torque, \
        p.motor_lag
    if len(pushes) > len(s.push_t0):
        raise ValueError(f"at most {len(s.push_t0)} pushes in the C loop (FQS_MAX_PUSHES)")
    s.n_push = len(pushes)
    for i, ps in enumerate(pushes):
        s.push_t0[i], s.push_dur[i] = ps.t0, ps.duration
        s.push_f[i] = list(ps.force)
    return s


def ref_table(traj, n_ticks: int, dt: float):
    """(n_ticks + 1, 18) reference at the ticks: pos, vel, acc, jerk, snap, yaw (rad, rad/s, rad/s^2)."""
    import numpy as np
    r = traj.sample(np.arange(n_ticks + 1) * dt)
    return np.ascontiguousarray(np.hstack([r.pos, r.vel, r.acc, r.jerk, r.snap, r.yaw]), dtype=np.float64)


def run_c(ffi, lib, plant_s, ctrl_s, z0, q0, ref, noise=None, dt=1e-3, pos_div=10, att_div=2, log_every=1,
          score_from=0, log=True):
    """Run the C loop over len(ref) - 1 ticks; returns (log array or None, fqs_run_t, final state)."""
    import numpy as np
    n_ticks = ref.shape[0] - 1
    if ref.shape[1] != lib.FQS_REF_COLS:
        raise ValueError(f"reference table has {ref.shape[1]} columns, the C loop reads {lib.FQS_REF_COLS}")
    st = ffi.new("fqs_state_t *")
    st.z, st.q = list(z0), list(q0)
    R = ffi.new("fqs_run_t *")
    R.n_ticks, R.dt, R.pos_div, R.pos_offset, R.att_div, R.att_offset = n_ticks, dt, pos_div, 0, att_div, \
        1 % att_div
    keep = [ref]
    R.ref = ffi.cast("const double *", ffi.from_buffer(ref))
    if noise is not None:
        keep.append(noise)
        R.noise = ffi.cast("const double *", ffi.from_buffer(noise))
    R.log_every = log_every
    R.score_from = score_from
    L = None
    if log:
        L = np.zeros((n_ticks // log_every + 1, lib.FQS_LOG_COLS))
        keep.append(L)
        R.log = ffi.cast("double *", ffi.from_buffer(L))
    lib.fqs_run_firmware(plant_s, ctrl_s, st, R)
    return (L[:R.n_log] if L is not None else None), R, st


def core_state(ffi, lib, o, att_phase: float):
    """The controller core of the options, initialised, with the *nominal* model of the profile (the plant may be
    scaled): rate source, drag feed-forward, rates and parameter overrides applied."""
    from flatquat.sim import c_core as core
    from flatquat.sim.params import plant_profile
    nominal = plant_profile(o.profile)
    k_drag = nominal.drag_k / nominal.mass if o.drag_feedforward else 0.0      # 1/m
    p = core.make_params(ffi, lib, o.profile, o.rate_source, k_drag, o.att_rate_hz, o.pos_rate_hz, att_phase,
                         o.params)
    cs = ffi.new("fqc_state_t *")
    lib.fqc_init(cs, p)
    cs.mode = 1          # the loops' reference mode tag: no spurious reset on the first step
    return cs


def _run(L, traj, info: dict):
    """The Run of a log of FQS_LOG_COLS columns."""
    from flatquat.sim.run import Run
    t = L[:, 0]
    return Run(t=t, pos=L[:, 1:4], vel=L[:, 4:7], q=L[:, 7:11], omega=L[:, 11:14], ref=traj.sample(t),
               q_ref=L[:, 14:18], wrench_cmd=L[:, 18:22], wrench=L[:, 22:26], saturated=L[:, 26] > 0,
               flags=L[:, 27].astype(int), info=info)


def simulate_firmware_c(o, traj, pp, pushes, z0, q0):
    """The core loop of sim.simulation.simulate: the controller core at the firmware's rates (position o.pos_rate_hz,
    attitude o.att_rate_hz, the attitude step 1 ms after a position step) on the plant at 1 kHz (o.dt), with the
    core-level noise of o.noise drawn from o.seed."""
    import numpy as np
    from flatquat.sim.params import noise_table
    ffi, lib = load(o.precision)
    cs = core_state(ffi, lib, o, 1e-3)
    t_end = traj.duration if o.t_end is None else o.t_end
    n = int(round(t_end / o.dt))
    ref = ref_table(traj, n, o.dt)
    nz = noise_table(o.noise, n, np.random.default_rng(o.seed))
    L, R, _ = run_c(ffi, lib, plant_struct(ffi, pp, pushes), cs, z0, q0, ref, nz, o.dt,
                    max(1, int(round(1000.0 / o.pos_rate_hz))), max(1, int(round(1000.0 / o.att_rate_hz))))
    return _run(L, traj, {"mode": "firmware", "dt": o.dt, "finite": bool(R.finite)})


def simulate_continuous_c(o, traj, pp, pushes, z0, q0):
    """The continuous loop of sim.simulation.simulate (the paper's Simulink set-up, ode4 with the step o.h, the
    core inside every stage, its integrators ODE states: sim/csrc/fqs_loop.h), from z0, q0 over the trajectory
    or o.t_end."""
    import numpy as np
    ffi, lib = load(o.precision)
    cs = core_state(ffi, lib, o, 0.0)      # every stage runs both steps at once: no phase between them
    t_end = traj.duration if o.t_end is None else o.t_end
    n = int(round(t_end / o.h))
    ref = ref_table(traj, 2 * n, 0.5 * o.h)          # the stage times t, t + h/2, t + h
    st = ffi.new("fqs_state_t *")
    st.z, st.q = list(z0), list(q0)
    L = np.zeros((n + 1, lib.FQS_LOG_COLS))
    R = ffi.new("fqs_cont_run_t *")
    R.n_steps, R.h = n, o.h
    R.ref = ffi.cast("const double *", ffi.from_buffer(ref))
    R.log = ffi.cast("double *", ffi.from_buffer(L))
    lib.fqs_run_continuous(plant_struct(ffi, pp, pushes), cs, st, R)
    return _run(L[:R.n_log], traj, {"mode": "continuous", "h": o.h, "finite": bool(R.finite)})
