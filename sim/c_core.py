"""The C controller core (firmware_shim/core/fq_controller.h) from Python, through cffi: its parameter profiles
with the simulation's choices applied (`make_params`), the friendly names of its rate sources, its gains.

The (ffi, lib) pair is the bindings' (`flatquat.codegen.bindings.load(precision)`). Float build by default, double
on request. The loops that fly it run in C (sim.cloop: sim/csrc/fqs_loop.h) and take a fqc_params_t from here.
"""
from __future__ import annotations

from functools import lru_cache


# The CLI's friendly names of the rate sources, mapped in this one place onto the C names (FQC_RATES_*).
RATE_SOURCE_NAMES = {"analytic": "FQC_RATES_ANALYTIC", "jerksnap": "FQC_RATES_REFERENCE",
                     "numeric": "FQC_RATES_NUMERICAL"}


def rate_source_value(lib, name: str) -> int:
    """The FQC_RATES_* value of a friendly name (or of the C name itself)."""
    c_name = RATE_SOURCE_NAMES.get(name, name)
    if not c_name.startswith("FQC_RATES_") or not hasattr(lib, c_name):
        raise ValueError(f"unknown rate source {name!r}: one of {', '.join(RATE_SOURCE_NAMES)}")
    return getattr(lib, c_name)


@lru_cache(maxsize=None)
def load(precision: str = "float"):
    """(ffi, lib) with the controller core, float or double (the bindings of flatquat.codegen)."""
    from flatquat.codegen import bindings
    return bindings.load(precision)


def make_params(ffi, lib, profile: str, rate_source: str = "analytic", k_drag: float = 0.0,
                att_rate_hz: float = 500.0, pos_rate_hz: float = 100.0, att_phase: float | None = None,
                overrides: dict | None = None):
    """fqc_params_t of a profile with the simulation's choices applied (and `overrides`: field -> value)."""
    p = ffi.new("fqc_params_t *")
    {"paper": lib.fqc_params_paper, "crazyflie": lib.fqc_params_crazyflie}[profile](p)
    p.rate_source = rate_source_value(lib, rate_source)
    p.k_drag = k_drag
    p.dt_att = 1.0 / att_rate_hz
    p.dt_pos = 1.0 / pos_rate_hz
    p.att_phase = 1e-3 if att_phase is None else att_phase
    for k, v in (overrides or {}).items():
        setattr(p, k, list(v) if isinstance(v, (tuple, list)) else v)
    if not lib.fqc_params_valid(p):
        raise ValueError("invalid controller parameters")
    return p


def params_dict(p) -> dict:
    """The gains and model of a fqc_params_t as Python tuples."""
    t = lambda a: tuple(float(a[i]) for i in range(3))   # noqa: E731
    return {"mass": float(p.mass), "g": float(p.g), "J": t(p.J), "kp_pos": t(p.kp_xi), "kd_pos": t(p.kd_xi),
            "ki_pos": t(p.ki_xi), "kp_att": t(p.kp_q), "kd_att": t(p.kd_q), "ki_att": t(p.ki_q)}


def crazyflie_gains() -> dict:
    """The core's crazyflie-profile gains (firmware_shim/core; one source)."""
    ffi, lib = load("double")
    p = ffi.new("fqc_params_t *")
    lib.fqc_params_crazyflie(p)
    d = params_dict(p)
    return {k: d[k] for k in ("kp_pos", "kd_pos", "ki_pos", "kp_att", "kd_att", "ki_att")}
