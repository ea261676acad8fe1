"""The C controller core (firmware_shim/core) in the simulation loops, through the cffi bindings.

Placeholder until the core exists: `crazyflie_gains` gives interim gains for the Python reference controller.
"""
from __future__ import annotations


def crazyflie_gains() -> dict:
    return {"kp_pos": (100.0,) * 3, "kd_pos": (16.0,) * 3, "ki_pos": (20.0,) * 3,
            "kp_att": (900.0,) * 3, "kd_att": (45.0,) * 3, "ki_att": (1.0,) * 3}


class CoreController:
    def __init__(self, **kw):
        raise ImportError("the C controller core (firmware_shim/core) is not available yet; use --controller python")
