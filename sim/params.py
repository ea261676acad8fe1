"""The simulated vehicle's parameters: the rigid body (PlantParams) and, on the firmware path, what lies between
the app and the rigid body (VehicleParams). The numbers are the vehicle files' (vehicles/<name>.py, each with its
source); the paper's plant is Section 4.1 of the paper: m = 0.025 kg, J = diag(4.856, 4.856, 8.801)e-3 kg m^2,
C_D = 0.8, rho = 1.225 kg/m^3, A = 0.01425 m^2 (drag (30)), no motor data (no motor limits).
g = 9.81 m/s^2 for both (the paper gives no value).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from flatquat import vehicles as _vehicles
from flatquat.vehicles import paper
from flatquat.vehicles.model import PAPER_DRAG, Vehicle

G = 9.81   # m/s^2


@dataclass
class PlantParams:
    mass: float                                  # kg
    J: tuple                                     # (Jx, Jy, Jz) kg m^2, principal axes = body axes
    g: float = G                                 # m/s^2
    CD: float = PAPER_DRAG[0]                    # drag coefficient (30), dimensionless
    rho: float = PAPER_DRAG[1]                   # air density (30), kg/m^3
    A: float = PAPER_DRAG[2]                     # cross-section (30), m^2
    drag: bool = True                            # (29)-(30) on/off
    motors: bool = False                         # per-motor limits through the Crazyflie force-torque allocation
    arm_length: float = 0.0                      # m, motor to centre (the allocation uses 0.707106781 * this)
    thrust_max: float = 0.0                      # N per motor
    thrust2torque: float = 0.0                   # m, yaw torque per unit motor thrust
    motor_lag: float = 0.0                       # s, first-order time constant of the motors (0: none)
    name: str = "custom"

    @property
    def drag_k(self) -> float:
        """1/2 rho C_D A in kg/m: F_D = -drag_k |v| v (30)."""
        return 0.5 * self.rho * self.CD * self.A if self.drag else 0.0

    def replace(self, **kw) -> "PlantParams":
        return dataclasses.replace(self, **kw)


def paper_plant(**kw) -> PlantParams:
    """Section 4.1. The paper gives no motors: no motor limits; the per-motor figures (feasibility, the plots) use
    the Crazyflie 2.1's allocation, reported, never limiting."""
    cf = _vehicles.get("crazyflie21")
    p = PlantParams(mass=paper.MASS, J=tuple(paper.J), motors=False, arm_length=cf.arm_length,
                    thrust_max=cf.thrust_max, thrust2torque=cf.thrust2torque, name="paper")
    return p.replace(**kw)


def vehicle_plant(v: Vehicle, **kw) -> PlantParams:
    """The rigid body of a vehicle file with its motors' limits (no lag: the caller sets the loop's)."""
    CD, rho, A = v.drag
    p = PlantParams(mass=v.mass, J=tuple(v.J), CD=CD, rho=rho, A=A, motors=True, arm_length=v.arm_length,
                    thrust_max=v.thrust_max, thrust2torque=v.thrust2torque, name=v.name)
    return p.replace(**kw)


def crazyflie_plant(**kw) -> PlantParams:
    """The crazyflie profile's plant: the crazyflie21 vehicle."""
    return vehicle_plant(_vehicles.get("crazyflie21"), **{"name": "crazyflie", **kw})


def plant_profile(name: str, **kw) -> PlantParams:
    """"paper", "crazyflie" (the crazyflie21 vehicle) or a vehicle of vehicles/."""
    if name == "paper":
        return paper_plant(**kw)
    if name == "crazyflie":
        return crazyflie_plant(**kw)
    if name in _vehicles.REGISTRY:
        return vehicle_plant(_vehicles.get(name), **kw)
    raise ValueError(f"unknown profile {name!r}")


@dataclass
class Push:
    """A rectangular external force (world frame, N) on [t0, t0 + duration) s."""
    t0: float
    force: tuple
    duration: float = 0.1

    def active(self, t: float) -> bool:
        # a 1e-9 s guard so a push starting on a grid point is seen by the stage evaluated at that point
        return self.t0 - 1e-9 <= t < self.t0 + self.duration - 1e-9


def paper_pushes(mass: float) -> list[Push]:
    """The three pushes of Section 4.3 at t = 8.11, 8.57, 14.19 s, 0.1 s long. The paper gives no forces: we choose
    impulses that change the velocity by 0.1, 0.3 and 0.3 m/s (the first 'no significant effect', the other two
    'heavier'), horizontal, in three different directions. Forces scale with the mass (0.025 kg: 25, 75, 75 mN)."""
    dv = [(0.1, 0.0, 0.0), (0.0, -0.3, 0.0), (-0.3 / np.sqrt(2), 0.3 / np.sqrt(2), 0.0)]   # m/s
    dur = 0.1   # s
    return [Push(t, tuple(mass * np.asarray(d) / dur), dur) for t, d in zip((8.11, 8.57, 14.19), dv)]


@dataclass
class Noise:
    """White measurement noise, standard deviations: position m, velocity m/s, attitude rad (small rotation of the
    measured quaternion), gyro rad/s, acceleration m/s^2 (world frame, the Crazyflie's state->acc). Sampled once
    per 1 kHz tick (firmware mode only)."""
    pos: float = 0.0
    vel: float = 0.0
    att: float = 0.0
    gyro: float = 0.0
    acc: float = 0.0

    def any(self) -> bool:
        return any(v > 0 for v in (self.pos, self.vel, self.att, self.gyro, self.acc))


NOISE_COLS = 15   # per tick: pos[3] m, vel[3] m/s, attitude rotation vector[3] rad, gyro[3] rad/s, acc[3] m/s^2


def noise_table(noise: Noise | None, n_ticks: int, rng: np.random.Generator):
    """(n_ticks + 1, NOISE_COLS) draws for the ticks 0..n_ticks, or None without noise: one table for the Python
    and the C loop (sim/csrc/fqs_loop.h FQS_NOISE_COLS), so both see the same noise for a seed."""
    if noise is None or not noise.any():
        return None
    sd = np.repeat([noise.pos, noise.vel, noise.att, noise.gyro, noise.acc], 3)
    return np.ascontiguousarray(rng.standard_normal((n_ticks + 1, NOISE_COLS)) * sd)


# Noise levels for the Monte Carlo: a Crazyflie with a motion-capture/lighthouse position estimate and its IMU.
# acc: 0.1 m/s^2, our assumption for the firmware's low-passed accelerometer in flight (the BMI088's own noise,
# 175 ug/sqrt(Hz) over ~230 Hz, is 0.03 m/s^2; propeller vibration left after the firmware's filter adds to it).
TYPICAL_NOISE = Noise(pos=1e-3, vel=5e-3, att=2e-3, gyro=5e-3, acc=0.1)


# -- the vehicle beyond the rigid body: what the firmware path (sim/firmware.py, sim/csrc/fqs_fw.h) adds -----------
DEG = np.pi / 180.0


@dataclass(frozen=True)
class VehicleParams:
    """A vehicle between the app and the rigid body: its sensing, estimate, motors and battery, on the firmware
    path. `vehicle(name)` builds one from a vehicle file (vehicles/<body>.py: its Realism and motors, each value
    with its source):
      acc_lpf_hz, gyro_lpf_hz      Hz     the firmware's 2nd-order Butterworth low-passes at the 1 kHz IMU rate
      acc_noise                    m/s^2  RMS per axis after that filter (white at 1 kHz before it)
      acc_bias                     m/s^2  per axis, sign drawn per flight
      gyro_noise, gyro_bias        rad/s  per axis, white at 1 kHz before the gyro filter (bias sign per flight)
      estimate                            the state estimate's error: "white" (only the white noise and delay
                                          below), or a positioning system whose fitted model of the firmware's
                                          filter (sim.estimate_model.EstimateModel, vehicles/estimates/) adds
                                          its coloured error; the firmware's filter itself replaces both
                                          (sim.firmware.fly `estimator`)
      pos_noise m, vel_noise m/s, att_noise rad: state-estimate noise (white, per tick)
      est_delay                    ms     state-estimate delay (ticks)
      cg_offset                    m      centre of mass from the rotors' centre, body frame: a body torque
                                          -c x (T e_z)
      motor_spread                        per-motor thrust factor drawn uniform in 1 +- spread
      sag_frac over sag_time s            battery: the maximum motor thrust falls by sag_frac over sag_time
      motor_lag                    s      first-order motor time constant (the plant's, on the wrench)
      rotor_tau                    s      > 0: the rotor-speed model instead (each rotor's speed follows its
                                          command with this time constant, thrust ~ speed^2; the plant lag off)
      thrust_max N, arm_length m, thrust2torque m: the firmware's platform constants (the app's and the motors')
    Faults (off by default): motor_fault (motor index, gain, t0 s, duration s); pos_jump (t s, (dx, dy, dz) m), a
    re-acquisition of the position estimate; bad_q (t s, ticks, kind 0 NaN / 1 norm 2) of the attitude estimate.
    """
    name: str
    body: str                    # the vehicle file (vehicles.REGISTRY): rigid body, platform, controller profile
    acc_lpf_hz: float
    gyro_lpf_hz: float
    acc_noise: float
    acc_bias: float
    gyro_noise: float
    gyro_bias: float
    estimate: str
    pos_noise: float
    vel_noise: float
    att_noise: float
    est_delay: int
    cg_offset: tuple
    motor_spread: float
    sag_frac: float
    sag_time: float
    motor_lag: float
    thrust_max: float
    arm_length: float
    thrust2torque: float
    rotor_tau: float = 0.0
    motor_fault: tuple | None = None
    pos_jump: tuple | None = None
    bad_q: tuple | None = None

    def replace(self, **kw) -> "VehicleParams":
        return dataclasses.replace(self, **kw)


def vehicle_params(v: Vehicle, name: str | None = None) -> VehicleParams:
    """The realistic vehicle of a vehicle file."""
    r = dataclasses.asdict(v.realism)
    r["cg_offset"] = tuple(r["cg_offset"])
    return VehicleParams(name=name or v.name, body=v.name, motor_lag=v.motor_lag, thrust_max=v.thrust_max,
                         arm_length=v.arm_length, thrust2torque=v.thrust2torque, **r)


def idealised(vp: VehicleParams, name: str) -> VehicleParams:
    """The same vehicle without its imperfections, for comparison rows only: no filter, noise, bias, delay, CG
    offset, spread or sag (the motors' limits and lag stay: they are the firmware's and the plant's)."""
    return vp.replace(name=name, acc_lpf_hz=0.0, gyro_lpf_hz=0.0, acc_noise=0.0, acc_bias=0.0, gyro_noise=0.0,
                      gyro_bias=0.0, estimate="white", pos_noise=0.0, vel_noise=0.0, att_noise=0.0, est_delay=0,
                      cg_offset=(0.0, 0.0, 0.0), motor_spread=0.0, sag_frac=0.0)


def white_estimate(vp: VehicleParams, name: str) -> VehicleParams:
    """The same vehicle with the estimate every figure had before the firmware's filter was in the loop: the truth
    5 ms late plus white noise of 1 mm, 10 mm/s and 0.5 deg per tick (an assumption of a motion-capture-grade
    estimate, no filter modelled), for comparison rows and for the tests of the controller's own behaviour."""
    return vp.replace(name=name, estimate="white", pos_noise=1e-3, vel_noise=0.01, att_noise=0.5 * DEG,
                      est_delay=5)


def _ideal_name(name: str) -> str:
    return "ideal" if name == _vehicles.DEFAULT else f"{name}-ideal"


# Every vehicle file as its realistic vehicle, each idealised (`ideal`, crazyflie21's: the comparison rows of the
# figures, and <name>-ideal for the others) and each with the white-noise estimate (<name>-white).
VEHICLES = {n: vehicle_params(v) for n, v in _vehicles.REGISTRY.items()}
VEHICLES.update({_ideal_name(n): idealised(vp, _ideal_name(n)) for n, vp in list(VEHICLES.items())}
                | {f"{n}-white": white_estimate(VEHICLES[n], f"{n}-white") for n in _vehicles.REGISTRY})


def vehicle(name: str, **kw) -> VehicleParams:
    if name not in VEHICLES:
        raise ValueError(f"unknown vehicle {name!r}: one of {', '.join(VEHICLES)}")
    return VEHICLES[name].replace(**kw)
