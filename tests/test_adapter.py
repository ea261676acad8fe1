"""The Crazyflie adapter (firmware_shim/app/src/fq_oot_controller.c) compiled on the host against the firmware
stand-in (firmware_shim/standin) and driven from Python through cffi: unit and convention conversions, every
setpoint mode, the tick gating, the output mode, the PARAM/LOG groups.

The module is built once per session into a temporary folder (host gcc, -Werror).
"""
from __future__ import annotations

import importlib.util
import math
import re
import sys

import numpy as np
import pytest
from cffi import FFI

import tooling
from flatquat.codegen.build_bindings import header_cdef
from tooling import need

from flatquat.sim.rotation import quat_mul
from flight import axis_angle_quat, crazyflie_vehicle

APP = tooling.APP
APP_SOURCES = tooling.APP_SOURCES
CORE = tooling.CORE
GEN = tooling.GENERATED
STANDIN = tooling.STANDIN
G = 9.81
DEG = math.pi / 180

# The declarations come from the stand-in headers themselves (their CDEF blocks); the two accessors are what the
# stand-in's PARAM_GROUP_STOP / LOG_GROUP_STOP macros define for the adapter's group.
HEADERS = ("imu_types.h", "stabilizer_types.h", "controller.h", "param.h", "log.h")
GROUP = "ctrlFq"
ACCESSORS = (f"const fq_standin_var_t *fq_standin_param_group_{GROUP}(void);\n"
             f"const fq_standin_var_t *fq_standin_log_group_{GROUP}(void);\n")


def adapter_cdef() -> str:
    return "".join(header_cdef(STANDIN / h) for h in HEADERS) + ACCESSORS


CFLAGS = ["-std=gnu11", "-O1", "-fno-math-errno", "-Wall", "-Wextra", "-Wdouble-promotion", "-Wmissing-braces",
          "-Werror", "-Wno-unused-parameter"]


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    need("gcc")
    d = tmp_path_factory.mktemp("adapter")
    ffi = FFI()
    ffi.cdef(adapter_cdef())
    ffi.set_source("_fq_adapter", '#include "autoconf.h"\n#include "controller.h"\n#include "param.h"\n#include "log.h"\n'
                   + ACCESSORS,
                   sources=[str(f) for f in APP_SOURCES],
                   include_dirs=[str(STANDIN), str(CORE), str(GEN)],
                   extra_compile_args=["-std=gnu11", "-O1", "-fno-math-errno"])
    so = ffi.compile(tmpdir=str(d))
    spec = importlib.util.spec_from_file_location("_fq_adapter", so)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sys.modules.setdefault("_fq_adapter", mod)
    return App(mod.ffi, mod.lib)


class App:
    def __init__(self, ffi, lib):
        self.ffi, self.lib = ffi, lib
        self.params = self._table(lib.fq_standin_param_group_ctrlFq())
        self.logs = self._table(lib.fq_standin_log_group_ctrlFq())

    def _table(self, t):
        out = {}
        self.callbacks = getattr(self, "callbacks", {})
        i = 0
        while t[i].name != self.ffi.NULL:
            name = self.ffi.string(t[i].name).decode()
            out[name] = (t[i].type, t[i].address)
            if t[i].callback != self.ffi.NULL:
                self.callbacks[name] = t[i].callback
            i += 1
        self_group = self.ffi.string(t[i].group).decode()
        out["__group__"] = (0, self_group)
        return out

    def _ptr(self, table, name):
        typ, addr = table[name]
        ctype = {1: "uint8_t *", 3: "uint32_t *", 4: "float *", 7: "float *"}[typ & 0xFF]   # PARAM_PERSISTENT above
        if table is self.logs and typ == 1:
            ctype = "uint8_t *"
        return self.ffi.cast(ctype, addr)

    def log(self, name):
        return self._ptr(self.logs, name)[0]

    def param(self, name):
        return self._ptr(self.params, name)[0]

    def set_param(self, name, value):
        """A write as the firmware's param task does it: the variable, then its callback (if it has one)."""
        self._ptr(self.params, name)[0] = value
        if name in self.callbacks:
            self.callbacks[name]()


class Sim:
    """Firmware structs of one stabilizer loop, plus the tick counter (starts at 1, as stabilizer.c)."""

    def __init__(self, app):
        self.app = app
        ffi = app.ffi
        self.control = ffi.new("control_t *")
        self.sp = ffi.new("setpoint_t *")
        self.sensors = ffi.new("sensorData_t *")
        self.state = ffi.new("state_t *")
        self.tick = 1
        app.lib.controllerOutOfTreeInit()
        self.set_state()

    def set_state(self, pos=(0, 0, 1), vel=(0, 0, 0), q=(1, 0, 0, 0), gyro_dps=(0, 0, 0), acc_g=(0, 0, 0)):
        st = self.state
        st.position.x, st.position.y, st.position.z = pos
        st.velocity.x, st.velocity.y, st.velocity.z = vel
        st.acc.x, st.acc.y, st.acc.z = acc_g                  # G, world frame, z without gravity
        # firmware order x, y, z, w; q is scalar first
        st.attitudeQuaternion.w, st.attitudeQuaternion.x, st.attitudeQuaternion.y, st.attitudeQuaternion.z = q
        self.sensors.gyro.x, self.sensors.gyro.y, self.sensors.gyro.z = gyro_dps

    def position_mode(self, pos=(0, 0, 1), vel=(0, 0, 0), acc=(0, 0, 0), jerk=(0, 0, 0), yaw_deg=0.0):
        sp = self.sp
        lib = self.app.lib
        sp.mode.x = sp.mode.y = sp.mode.z = lib.modeAbs
        sp.mode.roll = sp.mode.pitch = lib.modeDisable
        sp.mode.yaw = lib.modeAbs
        sp.mode.quat = lib.modeDisable
        sp.position.x, sp.position.y, sp.position.z = pos
        sp.velocity.x, sp.velocity.y, sp.velocity.z = vel
        sp.acceleration.x, sp.acceleration.y, sp.acceleration.z = acc
        sp.jerk.x, sp.jerk.y, sp.jerk.z = jerk
        sp.attitude.yaw = yaw_deg

    def step(self, n=1):
        for _ in range(n):
            self.app.lib.controllerOutOfTree(self.control, self.sp, self.sensors, self.state, self.tick)
            self.tick += 1

    def run_to(self, tick_mod, period=10):
        while self.tick % period != tick_mod:
            self.step()

    def torque(self):
        return np.array([self.control.torque[i] for i in range(3)])

    def q_ref(self):
        return np.array([self.app.log(f"qr{i}") for i in range(4)])


def qdist(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return min(np.abs(a - b).max(), np.abs(a + b).max())


# ---------------------------------------------------------------------------------------------------------------

def test_the_kbuild_compiles_every_file_of_the_app():
    """The firmware builds the app from its Kbuild's objects, the host builds from flatquat.paths.APP_SOURCES (every
    .c of the folder): the two lists are one, so a file split off the app is in both."""
    objs = re.findall(r"^obj-y \+= (\S+)\.o$", (APP / "Kbuild").read_text(), re.M)
    assert sorted(objs) == [p.stem for p in APP_SOURCES] and len(objs) >= 2


def test_adapter_compiles_warning_free_on_the_host(tmp_path):
    import subprocess
    cc = need("gcc")
    for src in APP_SOURCES:
        r = subprocess.run([cc, *CFLAGS, "-Wconversion", f"-I{STANDIN}", f"-I{CORE}", f"-I{GEN}", "-c", str(src),
                            "-o", str(tmp_path / "x.o")], capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr == "", r.stderr


def test_param_and_log_groups(app):
    """Group + name fit the firmware's 24 characters, names are unique, every entry points somewhere."""
    for table, kind in ((app.params, "param"), (app.logs, "log")):
        group = table["__group__"][1]
        assert group == "ctrlFq"
        names = [k for k in table if k != "__group__"]
        assert len(names) == len(set(names))
        for n in names:
            assert len(group) + len(n) + 2 <= 26, f"{kind} {group}.{n} too long"
            assert table[n][1] != app.ffi.NULL
    for n in ("KpXi_x", "KdXi_z", "KiQ_z", "mass", "thrustMax", "rateSrc", "reset", "dragK", "tiltMax"):
        assert n in app.params
    for n in ("errX", "qr0", "qr3", "thrust", "tauX", "tauZ", "status", "chartYaw", "intX"):
        assert n in app.logs


def test_init_uses_the_platform_values(app):
    Sim(app)
    assert app.lib.controllerOutOfTreeTest()
    assert math.isclose(app.param("mass"), 0.029, rel_tol=1e-6)
    from flatquat.vehicles import design
    assert math.isclose(app.param("thrustMax"), design.THRUST_LIMIT, rel_tol=1e-6)
    assert math.isclose(app.param("tiltMax"), design.TILT_MAX, rel_tol=1e-5)
    assert math.isclose(app.param("tauMax_x"), 4 * 0.707106781 * 0.046 * 0.25 * 0.12, rel_tol=1e-5)
    assert math.isclose(app.param("tauMax_z"), 4 * 0.0069928948992470565 * 0.25 * 0.12, rel_tol=1e-5)
    app.set_param("mass", -1.0)
    assert not app.lib.controllerOutOfTreeTest()
    Sim(app)   # init restores


def test_tick_gating_and_output_mode(app):
    """Position step on ticks 1 mod 10, attitude step on even ticks, no tick does both, control untouched on
    every other tick; the output is controlModeForceTorque with every field set."""
    sim = Sim(app)
    sim.position_mode(pos=(0.1, 0, 1))
    c = sim.control
    for t in range(1, 61):
        c.controlMode = app.lib.controlModeLegacy
        c.thrustSi = c.torque[0] = c.torque[1] = c.torque[2] = -123.0
        sim.tick = t
        sim.step()
        changed = c.controlMode != app.lib.controlModeLegacy
        if t % 2 == 0:
            if t > 2:
                assert changed and c.controlMode == app.lib.controlModeForceTorque
                assert all(math.isfinite(v) and v != -123.0 for v in (c.thrustSi, *sim.torque()))
        else:
            assert not changed and c.thrustSi == -123.0 and all(sim.torque() == -123.0), f"tick {t}"
        if t % 10 == 1:
            assert math.isclose(app.log("errX"), 0.1, rel_tol=1e-6)
    # hover: thrust m g, torque ~0
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    sim.step(40)
    sim.run_to(0, 2)
    sim.step()
    assert math.isclose(sim.control.thrustSi, 0.029 * G, rel_tol=1e-5)
    assert np.abs(sim.torque()).max() < 1e-9


def test_quaternion_order_and_gyro_units(app):
    """state quaternion {x, y, z, w} (w is the scalar) and gyro in deg/s: a vehicle at yaw 90 deg spinning at
    57.3 deg/s about z, with a reference at yaw 90 deg, gets exactly the core's damping torque -J (2 Kd) qv_dot."""
    sim = Sim(app)
    q = axis_angle_quat([0, 0, 1], math.pi / 2)
    sim.set_state(q=q, gyro_dps=(0, 0, 180 / math.pi))
    sim.position_mode(pos=(0, 0, 1), yaw_deg=90.0)
    sim.step(200)                                         # the lead on the feedback ('Attitude layer') has settled
    sim.run_to(0, 2)
    sim.step()
    tau = sim.torque()
    assert abs(tau[0]) < 1e-9 and abs(tau[1]) < 1e-9
    # CTC (26)-(27) about z with qv_err = 0: tau_z = J_z Q (Kd (0 - qv_dot)) + ..., qv_dot_z = q0/2 omega_z,
    # Q_zz qv_dot_z = omega_z (in the chart the vehicle is level at yaw 0: Q = 2 I)
    Jz, Kd = app.param("J_z"), app.param("KdQ_z")
    assert math.isclose(tau[2], -Jz * Kd * 1.0, rel_tol=1e-3) or tau[2] == -app.param("tauMax_z")
    # the wrong order (x taken as the scalar) would put a 180 deg error on the yaw axis
    assert abs(app.log("qerrZ")) < 1e-6


def test_acceleration_in_g_feeds_the_disturbance_estimate(app):
    """state->acc is in G, world frame, z without gravity: a level vehicle held on its setpoint with a measured
    +0.05 G along x and -0.02 G along y (a push the thrust does not explain), the core's estimate (LOG distX, distY)
    settles at 0.05 and -0.02 * 9.81 m/s^2 (z is not checked: the held vehicle does not climb with the thrust the
    estimate asks for); PARAM dobBw = 0 turns the estimate off."""
    sim = Sim(app)
    sim.set_state(acc_g=(0.05, -0.02, 0.0))
    sim.position_mode(pos=(0, 0, 1))
    sim.step(1000)
    assert math.isclose(app.log("distX"), 0.05 * 9.81, rel_tol=1e-3)
    assert math.isclose(app.log("distY"), -0.02 * 9.81, rel_tol=1e-3)
    sim = Sim(app)
    app.set_param("dobBw", 0.0)                           # after the init (which restores the profile)
    sim.set_state(acc_g=(0.05, 0.0, 0.0))
    sim.position_mode(pos=(0, 0, 1))
    sim.step(1000)
    assert app.log("distX") == 0.0


def test_legacy_attitude_is_not_used(app):
    """state->attitude (legacy Euler, pitch inverted) is ignored: only the quaternion counts."""
    outs = []
    for pitch in (0.0, 30.0):
        sim = Sim(app)
        sim.state.attitude.pitch = pitch
        sim.position_mode(pos=(0.05, 0, 1))
        sim.step(25)
        outs.append((sim.control.thrustSi, *sim.torque()))
    assert outs[0] == outs[1]


def test_high_level_commander_position_mode(app):
    sim = Sim(app)
    sim.set_state(pos=(1, 2, 0.5), vel=(0.1, 0, 0))
    sim.position_mode(pos=(1.12, 1.9, 0.6), vel=(0.3, 0, 0), acc=(0.5, 0, 0), jerk=(1.0, 0, 0), yaw_deg=45.0)
    sim.sp.attitudeRate.yaw = 10.0
    sim.step(12)
    assert np.allclose([app.log("errX"), app.log("errY"), app.log("errZ")], [0.12, -0.1, 0.1], atol=1e-6)
    assert np.allclose([app.log("verrX"), app.log("verrY")], [0.2, 0.0], atol=1e-6)
    # heading 45 deg: the twist yaw of the world reference
    q = sim.q_ref()
    assert math.isclose(2 * math.atan2(q[3], q[0]), 45 * DEG, abs_tol=1e-5)


def test_full_state_setpoint_takes_yaw_from_the_quaternion(app):
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    sp = sim.sp
    sp.mode.yaw = app.lib.modeDisable
    sp.mode.quat = app.lib.modeAbs
    qs = axis_angle_quat([0, 0, 1], -2.5)
    sp.attitudeQuaternion.w, sp.attitudeQuaternion.x, sp.attitudeQuaternion.y, sp.attitudeQuaternion.z = qs
    sp.attitude.yaw = 77.0   # ignored
    sim.step(12)
    q = sim.q_ref()
    assert math.isclose(2 * math.atan2(q[3], q[0]), -2.5, abs_tol=1e-5)


def test_velocity_mode_integrates_the_position_reference(app):
    sim = Sim(app)
    sp = sim.sp
    sim.set_state(pos=(1, 1, 1))
    sp.mode.x = sp.mode.y = sp.mode.z = app.lib.modeVelocity
    sp.mode.yaw = app.lib.modeVelocity
    sp.velocity.x, sp.velocity.y, sp.velocity.z = 0.5, 0.0, -0.2
    sp.attitudeRate.yaw = 90.0   # deg/s
    sim.step(1 + 10 * 20 + 4)    # 21 position steps, the last one's end (4 ticks after its begin) included
    # the reference velocity follows the setpoint's through the first-order model (0.234 s: the firmware's velocity
    # mode, PID_VEL_X_KP 25 deg per m/s) from the vehicle's (0), the position reference integrates it from where
    # the mode began (the vehicle stays put); |dv| / tau = 2.3 m/s^2 stays under the 3.57 m/s^2 cap
    tau, dt = 0.234, 0.01
    vx = vz = cx = cz = 0.0
    for _ in range(21):
        vx, vz = vx + (0.5 - vx) / tau * dt, vz + (-0.2 - vz) / tau * dt
        cx, cz = cx + vx * dt, cz + vz * dt
    assert math.isclose(app.log("errX"), cx, rel_tol=1e-3) and cx < 0.5 * 0.21 / 2
    assert math.isclose(app.log("errZ"), cz, rel_tol=1e-3)
    assert math.isclose(app.log("verrX"), vx, rel_tol=1e-4) and 0.25 < vx < 0.4     # 0.9 time constants in
    q = sim.q_ref()
    assert math.isclose(2 * math.atan2(q[3], q[0]), 90 * DEG * 0.21, abs_tol=1e-3)


def test_a_velocity_step_is_reached_at_the_firmwares_velocity_mode_acceleration(app):
    """A 2 m/s step: the reference velocity changes by at most 3.57 m/s^2 (g tan 20 deg, the firmware's velocity-mode
    tilt limit) per position step, not 2 / 0.234 s; a NaN velocity goes to the core as it is (refused) and the
    reference velocity does not take it."""
    sim = Sim(app)
    sp = sim.sp
    sim.set_state(pos=(0, 0, 1))
    sp.mode.x = sp.mode.y = sp.mode.z = app.lib.modeVelocity
    sp.velocity.x = 2.0
    sim.step(1 + 4)              # one position step, its end included
    assert math.isclose(app.log("verrX"), 3.57 * 0.01, rel_tol=1e-4)
    sim.step(10)
    assert math.isclose(app.log("verrX"), 2 * 3.57 * 0.01, rel_tol=1e-4)
    sp.velocity.x = math.nan
    sim.step(10)
    assert app.log("status") & 1                 # FQC_ST_BAD_INPUT
    sp.velocity.x = 0.0
    sim.step(10)                 # on from the ramp's last finite value, towards 0
    assert 0.0 < app.log("verrX") < 2 * 3.57 * 0.01


def test_hover_setpoint_body_velocity(app):
    """Hover packets: z absolute, x/y velocity in the body (yaw) frame."""
    sim = Sim(app)
    sp = sim.sp
    sim.set_state(q=axis_angle_quat([0, 0, 1], math.pi / 2))
    sp.mode.z = app.lib.modeAbs
    sp.position.z = 1.0
    sp.mode.x = sp.mode.y = app.lib.modeVelocity
    sp.mode.yaw = app.lib.modeVelocity
    sp.velocity_body = True
    sp.velocity.x = 0.4           # forward, the vehicle faces +y
    sim.step(3012)                # 3 s: the reference velocity has reached the setpoint's (13 time constants)
    assert math.isclose(app.log("verrY"), 0.4, rel_tol=1e-4)
    assert abs(app.log("verrX")) < 1e-6


def test_manual_attitude_mode(app):
    """roll/pitch (legacy pitch sign) + yaw rate + thrust: q_ref = qz qy qx with pitch = -setpoint pitch."""
    sim = Sim(app)
    sp = sim.sp
    sp.mode.roll = sp.mode.pitch = app.lib.modeAbs
    sp.mode.yaw = app.lib.modeVelocity
    sp.attitude.roll, sp.attitude.pitch = 10.0, 5.0
    sp.attitudeRate.yaw = 0.0
    sp.thrust = 40000.0
    sim.step(12)
    q_exp = quat_mul(axis_angle_quat([0, 1, 0], -5 * DEG), axis_angle_quat([1, 0, 0], 10 * DEG))
    assert qdist(sim.q_ref(), q_exp) < 1e-5
    assert math.isclose(sim.control.thrustSi, 40000 / 65535 * 4 * 0.12, rel_tol=1e-5)
    assert sim.control.controlMode == app.lib.controlModeForceTorque


@pytest.mark.parametrize("kind", ["all_disabled", "manual_zero_thrust"])
def test_everything_disabled_stops_the_motors_and_resets(app, kind):
    sim = Sim(app)
    sim.position_mode(pos=(0.03, 0, 1.0))
    sim.step(300)
    assert app.log("intX") != 0
    sp = sim.sp
    if kind == "all_disabled":
        sp.mode.x = sp.mode.y = sp.mode.z = sp.mode.yaw = app.lib.modeDisable
    else:
        sp.mode.x = sp.mode.y = sp.mode.z = app.lib.modeDisable
        sp.mode.roll = sp.mode.pitch = app.lib.modeAbs
        sp.thrust = 0.0
    sim.step(12)
    assert sim.control.controlMode == app.lib.controlModeForceTorque
    assert sim.control.thrustSi == 0.0 and np.all(sim.torque() == 0.0)
    assert app.log("intX") == 0.0


def test_mode_change_and_reset_parameter_reset_the_integrators(app):
    sim = Sim(app)
    sim.position_mode(pos=(0.03, 0, 1.0))
    sim.step(300)
    assert app.log("intX") != 0
    sim.sp.mode.yaw = app.lib.modeVelocity     # any change of setpoint->mode
    sim.step(10)
    assert abs(app.log("intX")) <= 0.05 * 0.01 * 1.0001
    sim.step(300)
    assert app.log("intX") != 0
    app.set_param("reset", 1)
    sim.step(10)
    assert app.param("reset") == 0
    assert abs(app.log("intX")) <= 0.05 * 0.01 * 1.0001


def test_parameters_reach_the_core(app):
    sim = Sim(app)
    sim.position_mode(pos=(0.1, 0, 1))
    sim.step(2)
    app.set_param("KpXi_x", 0.0)
    app.set_param("KdXi_x", 0.0)
    app.set_param("KiXi_x", 0.0)
    sim.step(12)   # through the next position step's begin (tick 11: the set handed over) and law (tick 13)
    assert abs(app.log("accX")) < 1e-9


def test_parameter_writes_are_validated_before_the_core_uses_them(app):
    """Every core parameter has a callback; an invalid write stops the motors (FQC_ST_BAD_PARAMS) from the next
    position tick on, a valid one flies again: the core never runs on an unvalidated value."""
    sim = Sim(app)
    names = [k for k in app.params if k != "__group__"]
    assert set(names) - set(app.callbacks) == {"reset", "posSplit", "velSrc", "etaTau"}   # the app's own: read, and
    # checked, on the next position tick
    sim.position_mode(pos=(0, 0, 1))
    sim.step(30)
    tau_max = app.param("tauMax_x")
    app.set_param("tauMax_x", -1.0)
    sim.step(10)
    sim.run_to(0, 2)
    sim.step()
    assert app.log("status") & 256
    assert sim.control.thrustSi == 0.0 and np.all(sim.torque() == 0.0)
    app.set_param("tauMax_x", tau_max)
    sim.step(21)
    sim.run_to(0, 2)
    sim.step()
    assert app.log("status") & 256 == 0
    assert math.isclose(sim.control.thrustSi, 0.029 * G, rel_tol=1e-3)


@pytest.mark.parametrize("name, value", [("rateSrc", 2), ("q3Src", 1), ("iQFrame", 0), ("dragK", 0.24)])
def test_features_the_app_leaves_out_are_refused(app, name, value):
    """The app is built without the numerical rates, q3 given directly, the chart-frame integrator and the drag
    feed-forward (fq_core_unity.c): asking for one is an invalid set (FQC_ST_BAD_PARAMS, motors off), not a silent
    change; the value back flies again."""
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    sim.step(30)
    old = app.param(name)
    app.set_param(name, value)
    sim.step(10)
    sim.run_to(0, 2)
    sim.step()
    assert app.log("status") & 256 and sim.control.thrustSi == 0.0
    app.set_param(name, old)
    sim.step(21)
    sim.run_to(0, 2)
    sim.step()
    assert app.log("status") & 256 == 0


@pytest.mark.parametrize("split", [1, 0])
def test_the_position_step_takes_effect_on_its_end_tick(app, split):
    """posSplit 1 (default): the position step's three parts on ticks 1, 3, 5 mod 10, its reference in the log
    from tick 5 on; posSplit 0: the whole step on tick 1, the reference from tick 1 on (a moving reference: q_r
    changes every position step)."""
    sim = Sim(app)
    assert app.param("posSplit") == 1
    app.set_param("posSplit", split)
    sim.position_mode(pos=(0, 0, 1), vel=(0.5, 0.0, 0.0), acc=(2.0, 0.0, 0.0))
    sim.step(21)                                  # ticks 1..21: two position periods and a begin
    changed = []
    q_prev = sim.q_ref()
    for _ in range(19):                           # ticks 22..40: the setpoint moves on from tick 22 on
        sim.sp.acceleration.x += 0.1              # a new reference every tick: q_r changes when a step ends
        t = sim.tick
        sim.step()
        q = sim.q_ref()
        if not np.array_equal(q, q_prev):
            changed.append(t)
        q_prev = q
    assert changed == ([35] if split else [31]), changed   # the step that began on tick 31


def test_bad_state_gives_a_finite_command(app):
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    sim.step(30)
    thrust = sim.control.thrustSi
    sim.set_state(pos=(math.nan, 0, 1), q=(math.nan, 0, 0, 0), gyro_dps=(math.inf, 0, 0))
    sim.step(30)
    assert math.isfinite(sim.control.thrustSi) and np.all(np.isfinite(sim.torque()))
    assert np.all(sim.torque() == 0) and sim.control.thrustSi == thrust
    assert app.log("status") & 1


def test_altitude_hold_packets_hold_x_y(app):
    """z enabled, x/y disabled (zDistance, altHold): x and y hold where the mode began."""
    sim = Sim(app)
    sim.set_state(pos=(0.5, -0.5, 0.8))
    sp = sim.sp
    sp.mode.z = app.lib.modeAbs
    sp.position.z = 0.92
    sp.mode.roll = sp.mode.pitch = app.lib.modeAbs
    sp.attitude.roll = 20.0
    sim.step(1)
    sim.set_state(pos=(0.6, -0.5, 0.8))
    sim.step(10)
    assert math.isclose(app.log("errX"), -0.1, rel_tol=1e-5)
    assert math.isclose(app.log("errZ"), 0.12, rel_tol=1e-5)


def test_closed_loop_through_the_adapter(app):
    """The adapter flies: the firmware-convention structs around the simulator's plant (tests/flight.py), a 0.3 m
    step and a yaw of 120 deg, motors with 20 ms lag: within 2 cm and 2 deg after 6 s."""
    sim = Sim(app)
    plant = crazyflie_vehicle(0.02)
    plant.pos = [0.0, 0.0, 1.0]
    sim.position_mode(pos=(0.3, 0, 1.0), yaw_deg=120.0)
    for k in range(6000):
        acc = plant.acceleration()                                                       # m/s^2
        sim.set_state(pos=plant.pos, vel=plant.vel, q=plant.q, gyro_dps=[w / DEG for w in plant.omega],
                      acc_g=[a / 9.81 for a in acc])
        sim.step()
        plant.command(sim.control.thrustSi, sim.torque())
        plant.step(0.001)
    assert np.linalg.norm(np.array(plant.pos) - [0.3, 0, 1.0]) < 0.02
    q = plant.q
    assert abs(math.remainder(2 * math.atan2(q[3], q[0]) - 120 * DEG, 2 * math.pi)) < 2 * DEG


def _f32(x):
    return float(np.float32(x))


def _snap_expected(j_now, j_prev, dt=0.01):
    """The adapter's float arithmetic: (jerk - jerk_prev) / dt_pos, each operation rounded to float."""
    return _f32(_f32(_f32(j_now) - _f32(j_prev)) / _f32(dt))


def _position_tick(sim, jerk):
    """Set the setpoint's jerk, then run the 10 ticks from a position tick (1 mod 10) on."""
    assert sim.tick % 10 == 1
    sim.sp.jerk.x, sim.sp.jerk.y, sim.sp.jerk.z = jerk
    sim.step(10)
    return [sim.app.log(f"snap{c}") for c in "XYZ"]


def test_snap_from_the_commanders_jerk_ramp(app):
    """setpoint_t has no snap: the adapter derives it from successive jerks of the high-level commander's
    setpoint, snap = (jerk - jerk_prev) / dt_pos per axis (world frame, float); 0 on the first position tick after
    init (no previous jerk). A jerk ramp of slope (2, -0.5, 0.25) m/s^3 per position tick is a snap of
    (200, -50, 25) m/s^4."""
    assert "snapX" in app.logs and "snapZ" in app.logs
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    slope = (2.0, -0.5, 0.25)
    jerks = [tuple(0.3 + s * n for s in slope) for n in range(8)]
    prev = None
    for n, j in enumerate(jerks):
        snap = _position_tick(sim, j)
        if n == 0:
            assert snap == [0.0, 0.0, 0.0], "no previous jerk on the first position tick after init"
        else:
            assert snap == [_snap_expected(j[i], prev[i]) for i in range(3)], f"position tick {n}"
            assert np.allclose(snap, [200.0, -50.0, 25.0], rtol=1e-4)
        assert app.log("status") & 1 == 0
        prev = j
    # (that the snap reaches the core: tests/test_firmware_path.py, the adapter path equal to a core-level loop fed
    # this snap, and unequal to one fed snap 0)


def test_snap_resets_on_a_mode_change_and_on_axes_without_jerk(app):
    """The snap is 0 on the first position tick after any setpoint mode change (the previous jerk belongs to the
    old mode), 0 on an axis that carries no jerk (velocity mode), and a non-finite jerk does not leave a
    non-finite snap behind (one BAD_INPUT step, not two)."""
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    slope = 1.5
    n = 0

    def jerk():
        return (0.1 + slope * n, 0.2 - slope * n, 0.05 * n)

    ramp = [_f32(slope / 0.01), _f32(-slope / 0.01), _f32(0.05 / 0.01)]
    for n in range(4):
        snap = _position_tick(sim, jerk())
    assert np.allclose(snap, ramp, rtol=1e-4)
    # a mode change that keeps x, y, z, yaw modeAbs (mode.quat): snap 0 on its first position tick, then the ramp
    sim.sp.mode.quat = app.lib.modeAbs
    n = 4
    assert _position_tick(sim, jerk()) == [0.0, 0.0, 0.0]
    n = 5
    assert np.allclose(_position_tick(sim, jerk()), ramp, rtol=1e-4)
    # x in velocity mode: no jerk on x (snap 0 there), y and z keep theirs after the mode's first tick
    sim.sp.mode.x = app.lib.modeVelocity
    n = 6
    assert _position_tick(sim, jerk()) == [0.0, 0.0, 0.0]
    n = 7
    snap = _position_tick(sim, jerk())
    assert snap[0] == 0.0 and np.allclose(snap[1:], ramp[1:], rtol=1e-4)
    # a NaN jerk: that step is BAD_INPUT; the next finite jerk gives snap 0 on that axis, not NaN
    sim.sp.mode.x = app.lib.modeAbs
    n = 8
    _position_tick(sim, jerk())                       # mode change
    n = 9
    snap = _position_tick(sim, (math.nan, *jerk()[1:]))
    assert app.log("status") & 1
    n = 10
    snap = _position_tick(sim, jerk())
    assert app.log("status") & 1 == 0
    assert snap[0] == 0.0 and np.allclose(snap[1:], ramp[1:], rtol=1e-4)
    n = 11
    assert np.allclose(_position_tick(sim, jerk()), ramp, rtol=1e-4)


STAGE_BITS = 512 | 1024   # FQC_ST_YAW_YIELD | FQC_ST_DESCENT (fq_controller.h)


def test_payload_seeds_the_mass_estimate_and_the_stage_is_logged(app):
    """PARAM payload [kg] (a deck's mass) seeds the core's mass estimate: LOG mass = mass + payload after the next
    position tick; LOG stage is 0 (nominal) in a hover the motors can give, and 1 (the yaw gives way) with its status
    bit when the yaw torque does not fit: a yaw rate sensed but no room (a command at the thrust limit)."""
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    sim.step(40)
    assert math.isclose(app.log("mass"), 0.029, rel_tol=1e-3)
    assert app.log("stage") == 0 and app.log("status") & STAGE_BITS == 0
    app.set_param("payload", 0.0044)                      # kg: the AI deck
    sim.step(10)
    assert math.isclose(app.log("mass"), 0.0334, rel_tol=1e-4)
    app.set_param("payload", 0.0)
    sim.step(10)
    assert math.isclose(app.log("mass"), 0.029, rel_tol=1e-3)
    sim.set_state(pos=(0, 0, 0.5), gyro_dps=(0, 0, 300.0))   # 0.5 m low (the thrust at its limit), spinning at 5 rad/s
    sim.step(20)
    assert app.log("stage") in (1, 2)
    assert app.log("status") & STAGE_BITS


def _drift(app, sim, v_state, v_pos=0.2, ticks=1500, noise_m=0.0, seed=0):
    """Fly a held hover setpoint while the estimate's position moves along x at v_pos (m/s) and its velocity says
    v_state, with white noise of noise_m (m) on each tick's position; the law's velocity error (LOG verrX = v_ref
    - v_used) over the last 500 ticks."""
    rng = np.random.default_rng(seed)
    sim.position_mode(pos=(0, 0, 1))
    out = []
    for k in range(ticks):
        t = k * 1e-3
        sim.set_state(pos=(v_pos * t + noise_m * rng.standard_normal(), 0, 1), vel=(v_state, 0, 0))
        sim.step()
        if k >= ticks - 500:
            out.append(app.log("verrX"))
    return np.array(out)


def test_velocity_follows_the_position_where_the_estimate_disagrees_with_itself(app):
    """Velocity from the position (the adapter's design note): an estimate whose position moves at 0.2 m/s while its
    velocity says 0 (a filter whose model misses an acceleration) gives the law 0.2 m/s (within the threshold: 2
    sigma of the correction's noise, here what is left of its start in the variance after 3 s); an estimate that
    agrees with itself (velocity 0.2 m/s) gives the law its velocity as it is, and so does one whose position carries
    1 mm of white noise per tick (a 10 ms difference of 141 mm/s RMS: within the correction's noise, not beyond it).
    PARAM velSrc = 0 reads the estimate's velocity."""
    e = _drift(app, Sim(app), v_state=0.0, ticks=3000)
    assert np.all(np.abs(e + 0.2) < 0.02), e.min()
    e = _drift(app, Sim(app), v_state=0.2)
    assert np.all(np.abs(e + 0.2) < 1e-4)
    e = _drift(app, Sim(app), v_state=0.2, noise_m=1e-3)
    assert np.sqrt(np.mean((e + 0.2) ** 2)) < 0.01
    sim = Sim(app)
    app.set_param("velSrc", 0)                           # after the init (which restores the default)
    e = _drift(app, sim, v_state=0.0)
    assert np.all(e == 0.0)


def test_velocity_correction_restarts_after_a_bad_position(app):
    """A non-finite position does not stick in the correction: a few ticks of NaN, then the inconsistent estimate
    of the test above, and the law reads the 0.2 m/s again; a jump of the position by 1 m moves the used velocity by
    at most the clamp of one step's inconsistency (0.5 m/s) low-passed, not by 100 m/s."""
    sim = Sim(app)
    _drift(app, sim, v_state=0.0, ticks=500)
    sim.set_state(pos=(math.nan, 0, 1))
    sim.step(30)
    e = _drift(app, sim, v_state=0.0, ticks=3000)
    assert np.all(np.abs(e + 0.2) < 0.02)
    sim = Sim(app)
    sim.position_mode(pos=(0, 0, 1))
    sim.set_state(pos=(0, 0, 1))
    sim.step(1000)
    sim.set_state(pos=(1.0, 0, 1))
    worst = 0.0
    for _ in range(100):
        sim.step()
        worst = max(worst, abs(app.log("verrX")))
    assert worst <= 0.5
