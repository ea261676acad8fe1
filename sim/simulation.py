"""One simulation from options: builds the trajectory, the plant, the controller and runs the chosen loop, in C
(sim.cloop: the continuous and the core loop; sim.firmware: the firmware path).

Used by the CLI (`flatquat simulate`), the studies, the Monte Carlo and the tests."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flatquat.sim.metrics import metrics
from flatquat.sim.params import Noise, PlantParams, Push, paper_pushes, plant_profile
from flatquat.sim.run import Run
from flatquat.trajectories.trajectory import Trajectory, make_trajectory


@dataclass
class SimOptions:
    scenario: str = "paper"              # paper | figure8
    period: float = 6.0                  # s, figure-eight period
    trajectory: str | None = None        # Crazyflie 33-column CSV (overrides scenario)
    profile: str = "paper"               # paper | crazyflie
    mode: str | None = None              # continuous | firmware (default: continuous for paper, firmware else)
    precision: str = "float"             # float | double (C core build)
    controller: str = "c"                # the C core (the only controller of the continuous and core loops)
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
    # The firmware path (sim.firmware): None flies the core-level loop above (the controller core fed directly);
    # a vehicle name (sim.params.VEHICLES: "crazyflie21", "ideal") flies the Crazyflie app itself, fed only what
    # the firmware gives it, through the firmware's motor path, on that vehicle (crazyflie profile, firmware mode).
    vehicle: str | None = None
    vehicle_overrides: dict = field(default_factory=dict)   # VehicleParams fields, e.g. {"cg_offset": (..)}
    log_every: int | None = 1            # firmware path: log every this many ticks (None: figures only)
    app_params: tuple = ()               # firmware path: ((PARAM name, value), ...) of the app's group ctrlFq,
                                         # written after its init (sim.firmware.set_app_params), e.g. (("dobBw", 0),)
    score_from_s: float | None = None    # firmware path: score from this time (default: the trajectory's window)
    # The Crazyflie's conventions (sim.trajectory.fly_as_crazyflie): relative None = True for a --trajectory file
    # (start_trajectory(relative=True): shifted to start at the hover point), False for the built-in scenarios
    relative: bool | None = None
    timescale: float = 1.0               # start_trajectory's time scale (> 1 slower)
    takeoff: float | None = None         # m: start on the ground, take off to this height first
    takeoff_duration: float = 2.0        # s
    # The firmware path with the firmware's own state estimator (sim.firmware.fly `estimator`): a positioning
    # system of sim.positioning (NAMES), flown through the filter of the firmware bindings in `bindings` (the
    # folder `make sil-firmware` builds); `simulate` then needs the estimator object (the caller builds it from
    # these two: crazyflie.compare.FirmwareEstimator)
    positioning: str | None = None
    bindings: str | None = None

    def resolved_mode(self) -> str:
        return self.mode or ("continuous" if self.profile == "paper" else "firmware")

    def resolved_relative(self) -> bool:
        return (self.trajectory is not None) if self.relative is None else bool(self.relative)


def build_trajectory(o: SimOptions) -> Trajectory:
    """The reference as flown: the scenario or file, then the Crazyflie's conventions (relative, time scale,
    take-off)."""
    from flatquat.trajectories.trajectory import fly_as_crazyflie
    return fly_as_crazyflie(make_trajectory(o.scenario, o.period, o.trajectory), o.resolved_relative(),
                            o.timescale, o.takeoff, o.takeoff_duration)


def plant_name(o: SimOptions) -> str:
    """The plant's profile: the vehicle file's rigid body on the firmware path (crazyflie21's is the crazyflie
    profile's), else the profile's."""
    if o.vehicle is None:
        return o.profile
    from flatquat.sim.params import vehicle
    body = vehicle(o.vehicle).body
    return "crazyflie" if body == "crazyflie21" else body


def build_plant(o: SimOptions) -> PlantParams:
    kw = {"drag": o.drag}
    if o.motors is not None:
        kw["motors"] = o.motors
    if o.motor_lag is not None:
        kw["motor_lag"] = o.motor_lag
    p = plant_profile(plant_name(o), **kw)
    return p.replace(mass=p.mass * o.mass_scale, J=tuple(np.asarray(p.J) * o.inertia_scale))


def build_pushes(o: SimOptions, p: PlantParams, traj: Trajectory | None = None) -> list[Push]:
    """The paper's pushes (Section 4.3), at their times on the trajectory: after a take-off and with a time scale
    (sim.trajectory.Flown) at t0 + timescale * t, so that they still fall where the paper puts them (the hover)."""
    on = (o.scenario == "paper" and not o.trajectory) if o.pushes is None else o.pushes
    pushes = paper_pushes(plant_profile(plant_name(o)).mass) if on else []
    from flatquat.trajectories.trajectory import Flown
    if isinstance(traj, Flown):
        pushes = [Push(traj.t0 + traj.timescale * q.t0, q.force, q.duration) for q in pushes]
    return pushes


def hover_state(p: PlantParams, pos, vel=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0)):
    """z, q of the plant (sim/csrc/fqs_plant.h fqs_state_t) at `pos` (m) with `vel` (m/s), attitude q (unit, scalar
    first) and body rate `omega` (rad/s), the actuators already producing the hover wrench (m g, no torque)."""
    z = [float(v) for v in (*pos, *vel, *omega)] + [p.mass * p.g, 0.0, 0.0, 0.0]
    return z, tuple(float(v) for v in q)


def initial_state(o: SimOptions, p: PlantParams, traj: Trajectory):
    """At the reference's first point and velocity, level, at the reference's start yaw (a vehicle that took off
    facing where the trajectory starts), then the initial errors."""
    import math

    from flatquat.sim.rotation import quat_exp, quat_mul
    r = traj.sample(0.0)
    pos = r.pos[0] + np.asarray(o.init_pos_err)
    yaw0 = float(r.yaw[0, 0])
    q_yaw = (math.cos(0.5 * yaw0), 0.0, 0.0, math.sin(0.5 * yaw0))
    q0 = quat_mul(q_yaw, quat_exp(tuple(o.init_att_err)))
    return hover_state(p, pos, vel=r.vel[0], q=q0, omega=o.init_rate)


def build_vehicle(o: SimOptions):
    """The vehicle of the firmware path, or None for the core-level loop."""
    if o.vehicle is None:
        return None
    from flatquat.sim.params import vehicle
    kw = dict(o.vehicle_overrides)
    if o.motor_lag is not None:
        kw.setdefault("motor_lag", o.motor_lag)
    return vehicle(o.vehicle, **kw)


def check_options(o: SimOptions) -> None:
    """Combinations the loops cannot fly: one clear error instead of a silent choice."""
    if o.controller != "c":
        raise ValueError(f"controller {o.controller!r}: the controller is the C core (firmware_shim/core)")
    if o.vehicle is not None:
        if o.profile != "crazyflie":
            raise ValueError("the firmware loop (a vehicle) flies the Crazyflie app: it needs --profile crazyflie")
        if o.resolved_mode() != "firmware":
            raise ValueError("the firmware loop (a vehicle) runs at the firmware's rates: mode 'firmware'")
        if o.controller != "c" or o.precision != "float":
            raise ValueError("the firmware loop flies the app as built for the Crazyflie: the C controller in "
                             "float (no --core precision=double)")
        if o.rate_source != "analytic" or o.drag_feedforward or o.params:
            raise ValueError("the firmware loop flies the app's own parameters (its PARAM defaults; --app-param "
                             "sets them): no --core rate_source, drag_feedforward or core parameter overrides")
        if o.noise is not None:
            raise ValueError("the firmware loop draws its own sensor noise from the vehicle (--vehicle ideal for "
                             "none); --core noise is for the core loop")
        if o.att_rate_hz != 500.0 or o.pos_rate_hz != 100.0:
            raise ValueError("the firmware loop runs at the firmware's rates (500/100 Hz): no --core att_rate")
    elif o.app_params:
        raise ValueError("--app-param sets the Crazyflie app's PARAM variables: it needs the firmware loop "
                         "(--profile crazyflie --loop firmware)")
    if o.positioning is not None and o.vehicle is None:
        raise ValueError("a positioning system feeds the firmware's filter on the firmware loop (a vehicle)")


def simulate_vehicle(o: SimOptions, traj, pp, pushes, z0, q0, estimator=None) -> tuple[Run, dict]:
    """The firmware path: the app on the vehicle (sim.firmware), with its streamed figures."""
    from flatquat.sim import firmware
    v = build_vehicle(o)
    fr = firmware.fly(traj, pp, v, seed=o.seed, z0=z0, q0=q0, t_end=o.t_end, pushes=pushes,
                      score_from_s=o.score_from_s if o.score_from_s is not None else
                      (traj.score_window[0] if o.t_end is None else 0.0),
                      log_every=o.log_every, app_params=tuple(o.app_params), estimator=estimator)
    m = {}
    run = None
    if fr.log is not None and len(fr.log):
        L = fr.log
        t = L[:, 0]
        run = Run(t=t, pos=L[:, 1:4], vel=L[:, 4:7], q=L[:, 7:11], omega=L[:, 11:14], ref=traj.sample(t),
                  q_ref=L[:, 14:18], wrench_cmd=L[:, 18:22], wrench=L[:, 22:26], saturated=L[:, 26] > 0,
                  flags=L[:, 27].astype(int),
                  info={"mode": "firmware", "dt": o.dt * (o.log_every or 1), "path": "app",
                        "motors_N": L[:, 28:32], "finite": fr.finite})
        m = metrics(run, window=traj.score_window if o.t_end is None else None, pushes=pushes)
    rms = fr.rms_pos_err_m
    m.update(rms_pos_err_m=list(rms), max_pos_err_m=list(fr.max_pos_err_m),
             rms_pos_err_norm_m=float(np.linalg.norm(rms)), rms_att_err_deg=fr.rms_att_err_deg,
             max_att_err_deg=fr.max_att_err_deg, max_tilt_deg=fr.max_tilt_deg,
             time_saturated_s=fr.time_saturated_s, motor_time_at_cap_s=list(fr.motor_time_at_cap_s),
             status_share={k: v for k, v in fr.status_share.items() if v > 0}, finite=fr.finite,
             duration_s=fr.duration_s, vehicle=v.name, draws={"acc_bias": list(fr.draws.acc_bias),
                                                             "gyro_bias": list(fr.draws.gyro_bias),
                                                             "motor_gain": list(fr.draws.motor_gain)})
    if "app_estimates" in fr.info:   # what the app learnt of the vehicle by the flight's end (LOG ctrlFq)
        m["app_estimates"] = fr.info["app_estimates"]
    if fr.estimate is not None:      # the firmware's filter: its own error against the truth
        m["estimate"] = fr.estimate
    return run, m


def simulate(o: SimOptions, estimator=None) -> tuple[Run, dict]:
    """One flight of `o`. estimator: the firmware's filter for `o.positioning` (sim.firmware.fly `estimator`),
    required with it."""
    check_options(o)
    if (o.positioning is None) != (estimator is None):
        raise ValueError("a positioning system needs the firmware's filter (an estimator), and an estimator a "
                         "positioning system")
    traj = build_trajectory(o)
    pp = build_plant(o)
    pushes = build_pushes(o, pp, traj)
    z0, q0 = initial_state(o, pp, traj)
    mode = o.resolved_mode()
    if o.vehicle is not None:
        run, m = simulate_vehicle(o, traj, pp, pushes, z0, q0, estimator)
        m.update(scenario=traj.name, profile=o.profile, mode=mode, controller="app", precision="float",
                 drag=o.drag, drag_feedforward=False, motor_lag_s=build_vehicle(o).motor_lag, motors=True,
                 rate_source="analytic")
        if run is not None:
            run.info.update(pushes=pushes, traj=traj, plant=pp)
        return run, m
    from flatquat.sim import cloop
    if mode == "continuous":
        run = cloop.simulate_continuous_c(o, traj, pp, pushes, z0, q0)
    elif mode == "firmware":
        run = cloop.simulate_firmware_c(o, traj, pp, pushes, z0, q0)
    else:
        raise ValueError(f"unknown mode {mode!r}")
    m = metrics(run, window=traj.score_window if o.t_end is None else None, pushes=pushes)
    m.update(scenario=traj.name, profile=o.profile, mode=mode, controller=o.controller,
             precision=o.precision if o.controller == "c" else "double(python)", drag=o.drag,
             drag_feedforward=o.drag_feedforward, motor_lag_s=pp.motor_lag, motors=pp.motors,
             rate_source=o.rate_source)
    run.info.update(pushes=pushes, traj=traj, plant=pp)
    return run, m
