"""Benchmark cases of the Crazyflie out-of-tree app (firmware_shim/app/src): controllerOutOfTree() called every
1 kHz tick exactly as the stabilizer calls it, so its real schedule and all its glue (conversions between the
firmware's structs and the core, tick gating, setpoint modes, the core's steps) are counted.

The app is built bare-metal against stand-in headers (firmware_shim/standin/: the names and units of the
firmware's types, not the firmware's headers). The flight is the core bench's trajectory (bench/controller.py)
as the high-level commander would send it: position, velocity, acceleration, jerk and yaw in modeAbs; the state
estimate and the gyro (deg/s) from the measurement. 20 ticks run unmeasured first (init, the first position
tick's mode change), then every tick is measured.
"""
from __future__ import annotations

from pathlib import Path

from flatquat.bench import controller
from flatquat.bench.cases import Case

from flatquat.paths import APP_SOURCES, GENERATED_C, STANDIN as FWSTUB  # the one stand-in of the firmware headers, shared with the tests
WARMUP_TICKS = 20
# FQ_STANDIN_NO_STORAGE_HOOK: the app's paramLogicStorageInit call is the firmware's (param_logic.c), not a
# host's hook: the measured image has neither
APP_CFLAGS = ["-DCRAZYFLIE_FW", "-DFQ_STANDIN_NO_STORAGE_HOOK"]
ENTRY_POINTS = ["controllerOutOfTreeInit", "controllerOutOfTreeTest", "controllerOutOfTree"]

PRELUDE = r"""
#include "autoconf.h" /* first, as in the app: controller.h declares the hooks only with CONFIG_CONTROLLER_OOT */
#include "controller.h"
static setpoint_t bench_sp;
static state_t bench_state;
static sensorData_t bench_sens;
static control_t bench_ctl;

#define BENCH_RAD2DEG 57.29577951308232f

/* the core bench's vector layout (bench/controller.py) -> the firmware's structs and units */
BENCH_IO static void app_fill(const float *x)
{
    bench_sp.position.x = x[0];
    bench_sp.position.y = x[1];
    bench_sp.position.z = x[2];
    bench_sp.velocity.x = x[3];
    bench_sp.velocity.y = x[4];
    bench_sp.velocity.z = x[5];
    bench_sp.acceleration.x = x[6];
    bench_sp.acceleration.y = x[7];
    bench_sp.acceleration.z = x[8];
    bench_sp.jerk.x = x[9];
    bench_sp.jerk.y = x[10];
    bench_sp.jerk.z = x[11];
    bench_sp.attitude.yaw = BENCH_RAD2DEG * x[15];     /* deg */
    bench_sp.attitudeRate.yaw = BENCH_RAD2DEG * x[16]; /* deg/s */
    bench_sp.mode.x = modeAbs;
    bench_sp.mode.y = modeAbs;
    bench_sp.mode.z = modeAbs;
    bench_sp.mode.yaw = modeAbs;
    bench_sp.mode.roll = modeDisable;
    bench_sp.mode.pitch = modeDisable;
    bench_sp.mode.quat = modeDisable;
    bench_state.position.x = x[18];
    bench_state.position.y = x[19];
    bench_state.position.z = x[20];
    bench_state.velocity.x = x[21];
    bench_state.velocity.y = x[22];
    bench_state.velocity.z = x[23];
    bench_state.attitudeQuaternion.w = x[24]; /* scalar last in the firmware */
    bench_state.attitudeQuaternion.x = x[25];
    bench_state.attitudeQuaternion.y = x[26];
    bench_state.attitudeQuaternion.z = x[27];
    bench_sens.gyro.x = BENCH_RAD2DEG * x[28]; /* deg/s */
    bench_sens.gyro.y = BENCH_RAD2DEG * x[29];
    bench_sens.gyro.z = BENCH_RAD2DEG * x[30];
}

BENCH_IO static void app_warmup(const float *x)
{
    controllerOutOfTreeInit();
    for (uint32_t t = 0; t < %(warmup)du; t++) {
        app_fill(x);
        controllerOutOfTree(&bench_ctl, &bench_sp, &bench_sens, &bench_state, t);
    }
}
""" % {"warmup": WARMUP_TICKS}



def sources() -> list[Path]:
    return APP_SOURCES


def include_dirs() -> list[Path]:
    return [FWSTUB, controller.CORE, GENERATED_C]


def schedule_case(n_ticks: int = 20, t0: float = 0.5) -> Case:
    """One vector per 1 kHz tick (tick = WARMUP_TICKS + i), the stabilizer's call."""
    vec = controller._vectors([t0 + 0.001 * (WARMUP_TICKS + k) for k in range(n_ticks)])
    prep = "if (i == 0u) {\n        app_warmup(x);\n    }\n    app_fill(x);"
    thunk = (f"controllerOutOfTree(&bench_ctl, &bench_sp, &bench_sens, &bench_state, {WARMUP_TICKS}u + i);\n"
             "    oi[0] = (int32_t)bench_ctl.controlMode;\n    of[0] = bench_ctl.thrustSi;\n"
             "    for (int k = 0; k < 3; k++) {\n        of[1 + k] = bench_ctl.torque[k];\n    }")
    return Case(name="app: controllerOutOfTree (1 kHz tick)", vectors=vec, in_domain=[True] * n_ticks,
                prepare=prep, thunk=thunk, n_out_f=4, n_out_i=1,
                labels=[f"tick {WARMUP_TICKS + k}" for k in range(n_ticks)])


def tick_kinds(n_ticks: int = 20) -> list[str]:
    """What the app runs on each measured tick (its gating, fq_oot_controller.c: attitude on even ticks, the position
    step's begin, law and end on ticks 1, 3 and 5 mod 10)."""
    kinds = []
    parts = {1: "position begin", 3: "position law", 5: "position end"}   # FQA_POS_LAW_TICK, FQA_POS_END_TICK
    for k in range(n_ticks):
        t = WARMUP_TICKS + k
        kinds.append(parts.get(t % 10, "attitude" if t % 2 == 0 else "none"))
    return kinds
