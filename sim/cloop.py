"""The firmware-mode loop in C (sim/csrc): plant RK4 at 1 kHz and the controller core's steps, no Python per tick.

`load(precision)` returns the (ffi, lib) pair of the module built from sim/build_cloop.py: the one installed by
setup.py if present, else compiled on first use into build/sim_cloop/ (rebuilt when a source changes).
"""
from __future__ import annotations

import importlib
import importlib.util
import sys
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "build" / "sim_cloop"


def _newest_source_mtime() -> float:
    from . import build_cloop
    files = build_cloop.source_files() + build_cloop.header_files() + [Path(build_cloop.__file__)]
    return max(f.stat().st_mtime for f in files if f.exists())


@lru_cache(maxsize=None)
def load(precision: str = "double"):
    name = f"sim._cloop_{precision}"
    try:
        mod = importlib.import_module(name)
        if Path(mod.__file__).stat().st_mtime >= _newest_source_mtime():
            return mod.ffi, mod.lib
    except ImportError:
        pass
    BUILD.mkdir(parents=True, exist_ok=True)
    so = sorted(BUILD.glob(f"sim/_cloop_{precision}*.so"))
    if not so or so[0].stat().st_mtime < _newest_source_mtime():
        from . import build_cloop
        ffi = build_cloop.make_ffi(precision, absolute=True)
        ffi.compile(tmpdir=str(BUILD), verbose=False)
        so = sorted(BUILD.glob(f"sim/_cloop_{precision}*.so"))
    spec = importlib.util.spec_from_file_location(name, so[0])
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sys.modules[name] = mod
    return mod.ffi, mod.lib


def available() -> bool:
    try:
        from .build_cloop import has_core
        if not has_core():
            return False
        load("float")
        return True
    except Exception:   # noqa: BLE001 - no compiler, no core: the Python loop is used
        return False


def plant_struct(ffi, p, pushes=()):
    """fqs_plant_t from PlantParams and pushes."""
    s = ffi.new("fqs_plant_t *")
    s.mass, s.g, s.drag_k = p.mass, p.g, p.drag_k
    s.J = list(p.J)
    s.motors = 1 if p.motors else 0
    s.arm_length, s.thrust_max, s.thrust2torque, s.motor_lag = p.arm_length, p.thrust_max, p.thrust2torque, \
        p.motor_lag
    if len(pushes) > 8:
        raise ValueError("at most 8 pushes in the C loop")
    s.n_push = len(pushes)
    for i, ps in enumerate(pushes):
        s.push_t0[i], s.push_dur[i] = ps.t0, ps.duration
        s.push_f[i] = list(ps.force)
    return s
