"""The firmware path (sim/firmware.py, one loop: fqs_fw_run of sim/csrc/fqs_fw.c): the adapter path equals a
core-level loop fed exactly what the adapter passes the core, so that the two cannot drift apart, and what the
loop reads of the app is the app's own.

  * the app's parameters (`app_params` against the app's own struct);
  * the same flight through the app and through `CoreLevelAdapter` (tests/core_level.py: the controller core fed
    the adapter's conversions, its snap from the commander's jerk, its parameters and gating, flown in the same C
    loop as a Python controller): equal to float rounding (measured: bit for bit); a core-level loop fed snap 0,
    as the adapter was before, is not (mm apart); the same with every fault, pushes and the rotor-speed model,
    and in 0.7 s chunks (the loop's state carried across calls) against one chunk.
"""
from __future__ import annotations

import numpy as np
import pytest

from core_level import CoreLevelAdapter

from flatquat.sim import firmware
from flatquat.sim.params import Push, crazyflie_plant, vehicle
from flatquat.trajectories.trajectory import FigureEight

T_END = 2.5   # s
SEED = 7
POS, Q, OMEGA, QREF, WCMD, SAT, STATUS, MOTOR = (slice(1, 4), slice(7, 11), slice(11, 14), slice(14, 18),
                                                 slice(18, 22), 26, 27, slice(28, 32))
# (the fault and bad-q windows end where k dt and t0 + n dt round apart: fqs_fw.c's in_window guard matters)
FAULTS = dict(motor_fault=(2, 0.6, 0.8, 0.16), pos_jump=(1.2, (0.02, -0.01, 0.0)), bad_q=(2.047, 3, 0),
              sag_time=3.0, est_delay=7, rotor_tau=0.03)


def _case(name):
    v = vehicle("crazyflie21", **(FAULTS if name == "faults" else {}))
    pushes = [Push(0.5, (0.02, 0.0, 0.0), 0.1)] if name == "faults" else []
    return FigureEight(period=4.0), crazyflie_plant(), v, pushes


def _max_diffs(a, b) -> dict:
    d = np.abs(a.log - b.log)
    return {"pos_m": d[:, POS].max(), "q": d[:, Q].max(), "omega_rad_s": d[:, OMEGA].max(),
            "q_ref": d[:, QREF].max(), "thrust_N": d[:, 18].max(), "torque_Nm": d[:, 19:22].max(),
            "motor_N": d[:, MOTOR].max(), "status": d[:, STATUS].max(), "sat": d[:, SAT].max()}


def test_app_params_are_the_parameters_the_app_flies_with():
    """`app_params` (the crazyflie profile, params_for_platform transcribed, the PARAM table's values) is the
    app's own fqc_params_t after controllerOutOfTreeInit, field for field (including those without a PARAM:
    dt_pos, dt_att, att_phase, g, the reference clamps)."""
    from flatquat.codegen import bindings
    cffi_, _ = bindings.load("float")
    p = firmware.app_params()
    ffi, lib = firmware.load()
    lib.controllerOutOfTreeInit()
    table = firmware._var_table(ffi, lib.fq_standin_param_group_ctrlFq())
    base = int(ffi.cast("uintptr_t", table["KpXi_x"])) - cffi_.offsetof("fqc_params_t", "kp_xi")
    user = cffi_.cast("fqc_params_t *", base)                          # the app's fqa_app.user
    for name, f in cffi_.typeof("fqc_params_t").fields:
        a, b = getattr(p, name), getattr(user, name)
        if f.type.kind == "array":
            a, b = list(a), list(b)
        assert a == b, name
    assert p.dt_pos == np.float32(0.01) and p.mass == np.float32(0.029)


@pytest.mark.slow
def test_adapter_path_equals_core_level_loop():
    """The adapter path (the app's controllerOutOfTree) and a core-level loop fed exactly what the adapter passes
    (CoreLevelAdapter: x,y,z,w -> scalar first, deg/s -> rad/s, G -> m/s^2, yaw deg -> rad, the snap from jerk
    differences, the app's parameters and gating, its control_t) fly the same trajectory on the same seed in the
    same loop to float rounding (measured: bit for bit). The same core-level loop with snap 0 (an adapter that does
    not derive the snap) is millimetres off: the check sees a drift of that size. The core-level loop does not
    transcribe the adapter's velocity from the position: the app flies with it off (PARAM velSrc 0; with it on the
    two part by 9 um here), and tests/test_adapter.py and tests/test_steps.py hold that step."""
    traj, pp, v, pushes = _case("realistic")
    app = firmware.fly(traj, pp, v, seed=SEED, t_end=T_END, app_params=(("velSrc", 0),))
    core = firmware.fly(traj, pp, v, seed=SEED, t_end=T_END, controller=CoreLevelAdapter())
    assert app.finite and core.finite and core.info["controller"] == "core"
    assert app.log.shape == core.log.shape == (int(T_END * 1000), 32)
    d = _max_diffs(core, app)
    print("\nadapter path - core-level loop, max |difference|: " + ", ".join(f"{k} {v:.1e}" for k, v in d.items()))
    assert d["pos_m"] <= 1e-6 and d["q"] <= 1e-6 and d["omega_rad_s"] <= 1e-5 and d["q_ref"] <= 1e-6
    assert d["thrust_N"] <= 1e-6 and d["torque_Nm"] <= 1e-8 and d["motor_N"] <= 1e-6
    assert d["status"] == 0 and d["sat"] == 0
    assert app.status_share == core.status_share and app.motor_time_at_cap_s == core.motor_time_at_cap_s
    assert np.allclose(app.rms_pos_err_m, core.rms_pos_err_m, rtol=0, atol=1e-6)
    assert abs(app.rms_att_err_deg - core.rms_att_err_deg) <= 1e-4
    old = firmware.fly(traj, pp, v, seed=SEED, t_end=T_END, controller=CoreLevelAdapter(snap=False))
    d_old = _max_diffs(old, app)
    print(f"core-level loop with snap 0 - adapter path: pos {d_old['pos_m']:.1e} m")
    assert d_old["pos_m"] > 1e-4


@pytest.mark.slow
def test_a_flight_in_chunks_is_the_flight_in_one():
    """Every fault, pushes and the rotor-speed model, flown in 0.7 s chunks (the loop's filters, estimate history,
    held control_t and figures carried across calls) and in one: the same flight bit for bit; and the faults
    happened."""
    traj, pp, v, pushes = _case("faults")
    one = firmware.fly(traj, pp, v, seed=SEED, t_end=T_END, pushes=pushes)
    chunks = firmware.fly(traj, pp, v, seed=SEED, t_end=T_END, pushes=pushes, chunk_s=0.7)
    assert one.finite and chunks.finite and one.log.shape == chunks.log.shape == (int(T_END * 1000), 32)
    assert np.array_equal(one.log, chunks.log)
    assert one.rms_pos_err_m == chunks.rms_pos_err_m and one.status_share == chunks.status_share
    assert one.max_pos_err_norm_m == chunks.max_pos_err_norm_m and one.time_saturated_s == chunks.time_saturated_s
    assert one.status_share["FQC_ST_BAD_INPUT"] > 0 and np.max(one.log[:, MOTOR]) > 0


def test_a_python_controller_that_raises_stops_the_flight():
    """An exception in a Python controller's step is raised by fly (not printed and flown on)."""
    class Broken(CoreLevelAdapter):
        def step(self, control, setpoint, sensors, state, tick):
            if tick == 50:
                raise ZeroDivisionError("tick 50")
            super().step(control, setpoint, sensors, state, tick)
    traj, pp, v, _ = _case("realistic")
    with pytest.raises(ZeroDivisionError, match="tick 50"):
        firmware.fly(traj, pp, v, seed=SEED, t_end=0.2, controller=Broken())
