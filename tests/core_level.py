"""The core-level loop of tests/test_firmware_path.py: the controller core (flatquat.codegen, float build) fed
exactly what the Crazyflie app's adapter passes it, written in Python from fq_oot_controller.c, flown through the
firmware path's C loop as a Python controller (sim.firmware.PythonController: called back every tick). Equal to the
app's flight to float rounding, it holds the adapter (conversions, snap, parameters, gating) to the core."""
from __future__ import annotations

import math

import numpy as np

from flatquat.sim import firmware
from flatquat.sim.firmware import PythonController

G_MPS2 = 9.81    # m/s^2 per G: the firmware's GRAVITY_MAGNITUDE, as the adapter converts state->acc


def f32(x: float) -> float:
    """x rounded to single precision (as a C float assignment): each float operation the adapter does is written
    here as f32 of the same operation in double on float operands (for + - * / that is the float result exactly)."""
    return float(np.float32(x))


class CoreLevelAdapter(PythonController):
    """The core-level loop fed exactly what the adapter passes: fq_oot_controller.c's high-level-commander path
    re-done in Python around the controller core of flatquat.codegen (float build), with the adapter's
    conversions (attitudeQuaternion x,y,z,w -> scalar first, gyro deg/s -> rad/s, state->acc G -> m/s^2 with
    9.81, setpoint yaw and yaw rate deg -> rad; every product rounded to float as the adapter's float arithmetic),
    its snap from jerk differences ((jerk - jerk_prev) / dt_pos in float; 0 on a mode's first position tick and
    when not finite), its parameters (`app_params`), its gating (attitude step on even stabilizer ticks, the
    position step's three parts on ticks 1, 3 and 5 mod 10 as with posSplit's default, control untouched
    otherwise), its mode start (position reference tag, integrators reset) and its control_t output
    (controlModeForceTorque). Same call as controllerOutOfTree.

    Covers the setpoints the firmware path sends (x, y, z modeAbs in the world frame, yaw modeAbs): any other
    setpoint raises, rather than pretend."""

    name = "core"

    def __init__(self, snap: bool = True):
        from flatquat.codegen import bindings
        self.ffi, self.lib = bindings.load("float")
        fffi, flib = firmware.load()
        self.mode_abs, self.force_torque = int(flib.modeAbs), int(flib.controlModeForceTorque)
        self.snap = snap                     # False: an adapter that does not derive the snap (snap 0), for the
                                             # comparison in tests/test_firmware_path.py
        self.deg2rad = f32(0.017453292519943295)
        self.g = f32(G_MPS2)

    def init(self):
        ffi, lib = self.ffi, self.lib
        self.p = firmware.app_params()
        self.s = ffi.new("fqc_state_t *")
        lib.fqc_init(self.s, self.p)
        self.ref = ffi.new("fqc_reference_t *")
        self.meas = ffi.new("fqc_measurement_t *")       # the position step's (fqa_app.meas)
        self.meas_att = ffi.new("fqc_measurement_t *")   # the attitude step's (fqa_app.meas_att)
        self.out = ffi.new("fqc_output_t *")
        self.qw = ffi.new("float[4]", [1.0, 0.0, 0.0, 0.0])
        self.dt = self.s.p.dt_pos
        self.fresh, self.last_mode, self.mode_tag, self.jerk_tag = True, None, 0, 0
        self._status = 0

    def status(self) -> int:
        return self._status

    def q_ref(self):
        return list(self.qw)

    def _attitude(self, state, m):
        aq = state.attitudeQuaternion
        m.q[0], m.q[1], m.q[2], m.q[3] = aq.w, aq.x, aq.y, aq.z          # x, y, z, w -> scalar first

    def step(self, control, setpoint, sensors, state, tick: int) -> None:
        if tick % 2 == 0:                                                 # ATTITUDE_RATE: even ticks
            self._attitude_tick(control, sensors, state)
        elif (tick - 1) % 10 == 0:                                        # POSITION_RATE shifted by one
            self._position_tick(setpoint, state)
        elif (tick - 3) % 10 == 0:                                        # FQA_POS_LAW_TICK
            self._status = int(self.lib.fqc_position_law(self.s, self.ref, self.meas))
        elif (tick - 5) % 10 == 0:                                        # FQA_POS_END_TICK
            self._status = int(self.lib.fqc_position_end(self.s, self.ref, self.meas))
            self.lib.fqc_reference_world(self.s, self.qw)

    def _position_tick(self, sp, state):
        lib, m, r = self.lib, self.meas, self.ref
        md = sp.mode
        mode = (md.x, md.y, md.z, md.roll, md.pitch, md.yaw, md.quat)
        A = self.mode_abs
        if not (md.x == md.y == md.z == md.yaw == A and not sp.velocity_body):
            raise ValueError("CoreLevelAdapter covers the high-level commander's setpoint (x, y, z, yaw modeAbs)")
        self._attitude(state, m)
        for i, c in enumerate("xyz"):
            m.pos[i] = getattr(state.position, c)
            m.vel[i] = getattr(state.velocity, c)
            m.acc[i] = f32(self.g * getattr(state.acc, c))                # G -> m/s^2, float
        if self.fresh or mode != self.last_mode:                          # begin_mode
            # (the carrot and the held heading: read only by velocity-mode axes and a non-modeAbs yaw)
            self.mode_tag = (self.mode_tag + 1) & 0xFF
            r.mode = self.mode_tag
            lib.fqc_reset_integrators(self.s)
            self.last_mode, self.fresh = mode, False
        yaw = f32(self.deg2rad * sp.attitude.yaw)                         # deg -> rad
        rate = f32(self.deg2rad * sp.attitudeRate.yaw)
        if not math.isfinite(yaw):
            yaw = lib.fqc_twist_yaw(m.q)
        r.yaw, r.yaw_rate = yaw, rate
        have_prev = self.jerk_tag == self.mode_tag
        for i, c in enumerate("xyz"):
            r.pos[i] = getattr(sp.position, c)
            r.vel[i] = getattr(sp.velocity, c)
            r.acc[i] = getattr(sp.acceleration, c)
            j = getattr(sp.jerk, c)
            snap = f32(f32(j - r.jerk[i]) / self.dt)                      # float (jerk - jerk_prev) / dt_pos
            r.snap[i] = snap if (self.snap and have_prev and math.isfinite(snap)) else 0.0
            r.jerk[i] = j
        self.jerk_tag = self.mode_tag
        self._status = int(lib.fqc_position_begin(self.s, r, m))
        if not self.s.have_ref:                                           # the first reference: whole (the app)
            self._status = int(lib.fqc_position_law(self.s, r, m))
            self._status = int(lib.fqc_position_end(self.s, r, m))
            lib.fqc_reference_world(self.s, self.qw)

    def _attitude_tick(self, control, sensors, state):
        if self.fresh:                                                    # before the first position tick
            control.controlMode = self.force_torque
            control.thrustSi = control.torque[0] = control.torque[1] = control.torque[2] = 0.0
            return
        m, out = self.meas_att, self.out
        self._attitude(state, m)
        g = sensors.gyro
        m.omega[0], m.omega[1], m.omega[2] = (f32(self.deg2rad * g.x), f32(self.deg2rad * g.y),
                                              f32(self.deg2rad * g.z))  # deg/s -> rad/s, float
        self.lib.fqc_attitude_step(self.s, m, out)
        control.controlMode = self.force_torque
        control.thrustSi = out.thrust
        control.torque[0], control.torque[1], control.torque[2] = out.torque[0], out.torque[1], out.torque[2]
        self._status = int(out.status)
