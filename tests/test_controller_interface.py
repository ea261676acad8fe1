"""Every controller the firmware path flies has the loop's controller interface
(sim.controller_interface.StabilizerController: name, init(), bind(ffi, k)), and the app and a Python controller
also what the loop records of them (Observed); a class that lacks one, or names its arguments otherwise, fails
here. A Python controller's step has the firmware's signature (control, setpoint, sensors, state, tick)."""
from __future__ import annotations

import inspect

import pytest
from core_level import CoreLevelAdapter

from flatquat.crazyflie.compare import FirmwareController
from flatquat.sim import controller_interface as ci
from flatquat.sim import firmware
from flatquat.sim.firmware import AppController, PythonController

STEP = ["control", "setpoint", "sensors", "state", "tick"]


@pytest.mark.parametrize("cls", [AppController, CoreLevelAdapter, FirmwareController])
def test_the_controllers_have_the_loop_interface(cls):
    assert list(inspect.signature(cls.init).parameters) == ["self"]
    assert list(inspect.signature(cls.bind).parameters) == ["self", "ffi", "k"]
    assert isinstance(getattr(cls, "name", None), str) or "name" in inspect.signature(cls.__init__).parameters


def test_a_python_controller_steps_with_the_firmware_signature():
    names = list(inspect.signature(CoreLevelAdapter.step).parameters)[1:]
    assert names == STEP, f"CoreLevelAdapter.step{tuple(names)}"
    assert issubclass(CoreLevelAdapter, PythonController)


@pytest.mark.parametrize("cls", [AppController, CoreLevelAdapter])
def test_the_app_and_the_core_report_what_the_loop_logs(cls):
    for m in ("status", "q_ref"):
        assert list(inspect.signature(getattr(cls, m)).parameters) == ["self"], m


def test_the_app_instance_is_a_stabilizer_controller_and_binds_its_own_step():
    app = AppController()
    assert isinstance(app, ci.StabilizerController) and isinstance(app, ci.Observed)
    ffi, lib = firmware.load()
    ctx = ffi.new("fqs_fw_ctx_t *")
    app.bind(ffi, ctx.controller)
    k = ctx.controller
    assert k.step == ffi.addressof(lib, "controllerOutOfTree") and k.step_self == ffi.NULL
    assert k.status != ffi.NULL and k.q_ref != ffi.NULL and k.distribute == ffi.NULL


def test_the_loop_refuses_a_controller_without_a_step_function():
    """A fqs_controller_t with no step: the loop says so (-2) instead of calling NULL."""
    from flatquat.sim.cloop import plant_struct
    from flatquat.sim.params import crazyflie_plant, vehicle
    ffi, lib = firmware.load()
    v = vehicle("crazyflie21")
    ctx, run, st = ffi.new("fqs_fw_ctx_t *"), ffi.new("fqs_fw_run_t *"), ffi.new("fqs_state_t *")
    st.q = [1.0, 0.0, 0.0, 0.0]
    run.dt, run.log_every = 1e-3, 1
    vs = firmware.vehicle_struct(ffi, v, firmware.Draws.of(v, 0))
    assert lib.fqs_fw_run(plant_struct(ffi, crazyflie_plant().replace(motors=False)), vs, st, ctx, run) == -2


def test_the_protocol_rejects_a_class_without_bind():
    class NoBind:
        name = "x"

        def init(self):
            pass
    assert not isinstance(NoBind(), ci.StabilizerController)
