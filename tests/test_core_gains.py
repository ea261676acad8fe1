"""The crazyflie profile's gains are the ones firmware_shim/core/gain_design.py derives, and the claims made
there hold: damping of the linearised cascade with a first-order motor lag, and the instability of Table 1's
attitude gains with a lag of a few milliseconds."""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from codegen import bindings
from tooling import ROOT


def gain_design():
    spec = importlib.util.spec_from_file_location("gain_design", ROOT / "firmware_shim" / "core" / "gain_design.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("precision", ["float", "double"])
def test_crazyflie_profile_holds_the_designed_gains(precision):
    ffi, lib = bindings.load(precision)
    p = ffi.new("fqc_params_t *")
    lib.fqc_params_crazyflie(p)
    rtol = 1e-6 if precision == "float" else 1e-12
    for name, values in gain_design().design().items():
        assert np.allclose(list(getattr(p, name)), values, rtol=rtol), name


def test_cascade_damping_with_motor_lag():
    gd = gain_design()
    d = gd.design()
    pos = (d["kp_xi"][0], d["kd_xi"][0], d["ki_xi"][0])
    att = (d["kp_q"][0], d["kd_q"][0], d["ki_q"][0])
    for tau, zmin in [(0.0, 0.85), (0.01, 0.85), (0.02, 0.85), (0.05, 0.4)]:
        z, re = gd.min_damping(pos, att, tau)
        assert z >= zmin, f"damping {z:.3f} at motor lag {tau} s"
        assert re < 0
    yaw = (d["kp_q"][2], d["kd_q"][2])
    for tau in (0.0, 0.02, 0.05):
        assert np.max(gd.attitude_loop_poles(*yaw, tau).real) < 0
    # the attitude loop is well above the position loop (Remark 2)
    assert np.sqrt(att[0]) > 3 * np.sqrt(pos[0] / 1.2)


def test_table_1_attitude_gains_diverge_with_a_few_ms_of_motor_lag():
    gd = gain_design()
    stable = [np.max(gd.attitude_loop_poles(2000.0, 10.0, tau).real) < 0 for tau in (0.0, 0.002, 0.006, 0.01)]
    assert stable == [True, True, False, False]
    z = 10.0 / (2 * np.sqrt(2000.0))
    assert abs(z - 0.11) < 0.005
