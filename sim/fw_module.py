"""The firmware path's compiled module, flatquat.sim._fw_float (the loop of sim/csrc, the app, its stand-in and the
controller core, built when flatquat was installed): one loader for sim.firmware and the estimate model."""
from __future__ import annotations

from functools import lru_cache


@lru_cache(maxsize=None)
def load():
    """(ffi, lib) of flatquat.sim._fw_float."""
    from flatquat import paths
    from flatquat.codegen.bindings import CORE_SOURCES, load_extension
    return load_extension("flatquat.sim._fw_float", "float",
                          CORE_SOURCES + (paths.SIM_CSRC, paths.APP, paths.STANDIN))
