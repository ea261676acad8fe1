"""What a vehicle file holds: every physical number of one multicopter, with its unit and its source.

A vehicle module (`vehicles/crazyflie21.py`, ...) defines `VEHICLE = Vehicle(...)`; `vehicles/__init__.py` lists the
modules. From that one object:
  - vehicles/profiles.py derives the controller's gains and limits (`profiles.profile(vehicle)`) by the rules of
    vehicles/design.py;
  - `flatquat codegen` writes them, with the firmware's platform constants, into generated_c/fq_vehicles.[ch], which
    the controller core (`fqc_params_vehicle`) and the Crazyflie app compile (the app built in a firmware tree
    takes the platform constants from the tree's platform_defaults_<platform>.h instead, and a test holds the two
    equal when a tree is given);
  - the simulator builds its plant (`plant()`) and its realistic vehicle (`realism`) from it.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

DEG = 0.017453292519943295   # rad per degree
# The drag (30) of the paper's Section 4.1 simulation: C_D, rho [kg/m^3], A [m^2]. No Crazyflie drag has been
# identified, so the vehicles fly the paper's.
PAPER_DRAG = (0.8, 1.225, 0.01425)


@dataclass(frozen=True)
class Realism:
    """The vehicle between the app and the rigid body, as the firmware path simulates it: its sensing, state
    estimate, build tolerances and battery (sim.params.VehicleParams takes these as its defaults)."""
    acc_lpf_hz: float            # Hz, the firmware's accelerometer low-pass (2nd-order Butterworth at 1 kHz)
    gyro_lpf_hz: float           # Hz, the firmware's gyro low-pass
    acc_noise: float             # m/s^2 RMS per axis after that filter
    acc_bias: float              # m/s^2 per axis, sign drawn per flight
    gyro_noise: float            # rad/s RMS per axis, white at 1 kHz before the gyro filter
    gyro_bias: float             # rad/s per axis, sign drawn per flight
    estimate: str                # "white", or the positioning system whose fitted filter error the estimate has
                                 # (vehicles/estimates/<vehicle>-<system>.json; sim.estimate_model)
    pos_noise: float             # m, state-estimate noise (white, per tick)
    vel_noise: float             # m/s
    att_noise: float             # rad
    est_delay: int               # ms (ticks) of state-estimate delay
    cg_offset: tuple             # m, centre of mass from the rotors' centre, body frame
    motor_spread: float          # per-motor thrust factor drawn uniform in 1 +- this
    sag_frac: float              # battery: the motors' maximum thrust falls by this fraction over sag_time
    sag_time: float              # s


@dataclass(frozen=True)
class Vehicle:
    """One multicopter (an X quadrotor with the Crazyflie's motor numbering and power distribution).

    The firmware's platform constants (platform_defaults_<platform>.h of crazyflie-firmware) are mass, arm_length,
    thrust_min, thrust_max and thrust2torque; `platform` is the firmware's Kconfig platform (CONFIG_PLATFORM_<X>)
    and `defconfig` the configuration that builds it.
    """
    name: str                    # registry key, `--vehicle NAME`
    title: str
    platform: str                # firmware Kconfig platform, e.g. "CF2" (CONFIG_PLATFORM_CF2)
    defconfig: str               # e.g. "cf2_defconfig"
    mass: float                  # kg (CF_MASS)
    J: tuple                     # (Jx, Jy, Jz) kg m^2, principal axes = body axes
    arm_length: float            # m, motor to centre (ARM_LENGTH; the allocation's arm is arm_length / sqrt(2))
    thrust_min: float            # N per motor (THRUST_MIN)
    thrust_max: float            # N per motor at full command (THRUST_MAX)
    thrust2torque: float         # m, yaw torque per N of motor thrust (THRUST2TORQUE)
    motor_lag: float             # s, first-order time constant from command to thrust (nominal)
    motor_lag_worst: float       # s, the slowest motors the design must stay stable with
    realism: Realism
    drag: tuple = PAPER_DRAG     # (C_D, rho kg/m^3, A m^2) of the drag (30) the plant flies
    sources: dict = field(default_factory=dict, compare=False)   # field -> where its value comes from

    def replace(self, **kw) -> "Vehicle":
        return dataclasses.replace(self, **kw)

    @property
    def arm_xy(self) -> float:
        """m: the roll/pitch arm of each motor in the firmware's power distribution (0.707106781 * ARM_LENGTH)."""
        return 0.707106781 * self.arm_length
