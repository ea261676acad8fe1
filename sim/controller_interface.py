"""The one controller interface the firmware path flies: the firmware's own (controller.h), as the C loop calls it.

The loop (fqs_fw_run of sim/csrc/fqs_fw.c) calls its controller as the stabilizer calls one: every 1 kHz tick
`step(&control, &setpoint, &sensors, &state, tick)` with the firmware's control_t, setpoint_t, sensorData_t,
state_t and the stabilizer tick (1, 2, ...), control_t kept between ticks. In C that is fqs_controller_t (the step
function, or one on its own state, what the loop records of the controller, and optionally the firmware's own
power distribution); in Python a controller is an object with

  name            what the results call it;
  init()          its init function, as at boot (before the first tick);
  bind(ffi, k)    write the loop's fqs_controller_t k: its C step function (and self), its status and reference
                  attitude to record, its motor path.

Three kinds fly through it: the Crazyflie app (sim.firmware.AppController: controllerOutOfTree), a controller
written in Python (sim.firmware.PythonController: its step(control, setpoint, sensors, state, tick) called back
from C, as tests/core_level.py feeds the bare controller core what the adapter passes it), and the firmware's own
controllers from its bindings (crazyflie.compare.FirmwareController: PID, Mellinger, Brescianini, Lee, the app as
the firmware builds it, with the firmware's powerDistribution). The app and a Python controller also report what
they log (`Observed`). tests/test_controller_interface.py holds every implementation to these signatures.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class StabilizerController(Protocol):
    name: str

    def init(self) -> None:
        """The controller's init function, as at boot."""

    def bind(self, ffi, k) -> None:
        """Write the loop's fqs_controller_t `k` (a cdata of the loop's ffi): the controller's C step function."""


@runtime_checkable
class Observed(Protocol):
    """What the app logs (its LOG group ctrlFq) that the loop records."""

    def status(self) -> int:
        """The FQC_ST_* status word of the last step."""

    def q_ref(self) -> list:
        """The world-frame reference attitude [q0, q1, q2, q3] of the last position step."""
