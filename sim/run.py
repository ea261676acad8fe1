"""One simulation from options: builds the trajectory, the plant, the controller and runs the chosen loop.

Used by the CLI (`flatquat simulate`), the studies, the Monte Carlo and the tests."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .loop import Run, simulate_continuous, simulate_firmware
from .metrics import metrics
from .params import Noise, PlantParams, Push, paper_pushes, plant_profile
from .plant import Plant
from .trajectory import Trajectory, make_trajectory


@dataclass
class SimOptions:
    scenario: str = "paper"              # paper | figure8
    period: float = 6.0                  # s, figure-eight period
    trajectory: str | None = None        # Crazyflie 33-column CSV (overrides scenario)
    profile: str = "paper"               # paper | crazyflie
    mode: str | None = None              # continuous | firmware (default: continuous for paper, firmware else)
    precision: str = "float"             # float | double (C core build)
    controller: str = "c"                # c | python
    engine: str = "python"               # python | c (firmware mode only: the whole loop in C)
    motor_lag: float | None = None       # s (default: 0 for paper, 0 for crazyflie unless given)
    motors: bool | None = None           # per-motor limits (default: profile's)
    drag: bool = True
    drag_feedforward: bool = False
    pushes: bool | None = None           # default: on for the paper scenario
    rate_source: str = "analytic"
    att_rate_hz: float = 500.0           # firmware mode
    pos_rate_hz: float = 100.0           # firmware mode
    h: float = 0.01                      # s, continuous-mode step
    dt: float = 0.001                    # s, firmware-mode plant step
    noise: Noise | None = None
    seed: int = 0
    mass_scale: float = 1.0              # plant / controller model
    inertia_scale: float = 1.0           # plant / controller model
    init_pos_err: tuple = (0.0, 0.0, 0.0)     # m, initial position minus reference
    init_att_err: tuple = (0.0, 0.0, 0.0)     # rad, initial rotation vector
    init_rate: tuple = (0.0, 0.0, 0.0)        # rad/s
    t_end: float | None = None
    params: dict = field(default_factory=dict)    # overrides of fqc_params_t fields (studies), e.g. {"kp_xi": (..)}

    def resolved_mode(self) -> str:
        return self.mode or ("continuous" if self.profile == "paper" else "firmware")


def build_trajectory(o: SimOptions) -> Trajectory:
    return make_trajectory(o.scenario, o.period, o.trajectory)


def build_plant(o: SimOptions) -> PlantParams:
    kw = {"drag": o.drag}
    if o.motors is not None:
        kw["motors"] = o.motors
    if o.motor_lag is not None:
        kw["motor_lag"] = o.motor_lag
    p = plant_profile(o.profile, **kw)
    return p.replace(mass=p.mass * o.mass_scale, J=tuple(np.asarray(p.J) * o.inertia_scale))


def build_pushes(o: SimOptions, p: PlantParams) -> list[Push]:
    on = (o.scenario == "paper" and not o.trajectory) if o.pushes is None else o.pushes
    return paper_pushes(plant_profile(o.profile).mass) if on else []


def build_controller(o: SimOptions):
    """The controller with the *nominal* model of the profile (the plant may be scaled): the C core, or the
    Python reference configured from the core's own profile (one source of numbers)."""
    from . import core
    nominal = plant_profile(o.profile)
    k_drag = nominal.drag_k / nominal.mass if o.drag_feedforward else 0.0      # 1/m
    att_phase = 0.0 if o.resolved_mode() == "continuous" else 1e-3             # s
    if o.controller == "python":
        from .reference import ControllerConfig, ReferenceController
        ffi, lib = core.load("double")
        p = core.make_params(ffi, lib, o.profile, o.rate_source, k_drag, o.att_rate_hz, o.pos_rate_hz, att_phase,
                             o.params)
        return ReferenceController(ControllerConfig.from_core(p, lib))
    ffi, lib = core.load(o.precision)
    p = core.make_params(ffi, lib, o.profile, o.rate_source, k_drag, o.att_rate_hz, o.pos_rate_hz, att_phase,
                         o.params)
    return core.CoreController(precision=o.precision, att_rate_hz=o.att_rate_hz, pos_rate_hz=o.pos_rate_hz,
                               params=p)


def initial_state(o: SimOptions, plant: Plant, traj: Trajectory):
    from .plant import quat_exp
    r = traj.sample(0.0)
    pos = r.pos[0] + np.asarray(o.init_pos_err)
    z, q = plant.initial_state(pos, vel=r.vel[0], q=quat_exp(tuple(o.init_att_err)), omega=o.init_rate)
    return z, q


def simulate(o: SimOptions) -> tuple[Run, dict]:
    traj = build_trajectory(o)
    pp = build_plant(o)
    pushes = build_pushes(o, pp)
    plant = Plant(pp, pushes)
    z0, q0 = initial_state(o, plant, traj)
    mode = o.resolved_mode()
    if mode == "continuous":
        ctrl = build_controller(o)
        run = simulate_continuous(plant, ctrl, traj, h=o.h, t_end=o.t_end, z0=z0, q0=q0)
    elif mode == "firmware":
        if o.engine == "c":
            from .cloop import simulate_firmware_c
            run = simulate_firmware_c(o, traj, pp, pushes, z0, q0)
        else:
            ctrl = build_controller(o)
            rng = np.random.default_rng(o.seed)
            run = simulate_firmware(plant, ctrl, traj, dt=o.dt, t_end=o.t_end, noise=o.noise, rng=rng,
                                    z0=z0, q0=q0)
    else:
        raise ValueError(f"unknown mode {mode!r}")
    m = metrics(run, window=traj.score_window if o.t_end is None else None, pushes=pushes)
    m.update(scenario=traj.name, profile=o.profile, mode=mode, controller=o.controller,
             precision=o.precision if o.controller == "c" else "double(python)", drag=o.drag,
             drag_feedforward=o.drag_feedforward, motor_lag_s=pp.motor_lag, motors=pp.motors,
             rate_source=o.rate_source)
    run.info.update(pushes=pushes, traj=traj, plant=pp)
    return run, m
