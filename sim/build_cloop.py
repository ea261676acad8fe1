"""cffi (API mode) build of the simulation's C loop: sim/csrc/*.c (plant, firmware-mode loop) linked with the
generated C and the controller core; the plant in double, the controller in float or double.

`setup.py` lists `ffi_float` and `ffi_double` in `cffi_modules`: installing flatquat compiles the modules
flatquat.sim._cloop_float and flatquat.sim._cloop_double. Declarations are read from the headers
(codegen/build_bindings.py `header_cdef`), none is copied here.

cffi executes this file (it is not imported): it loads codegen/build_bindings.py by path for the shared helpers.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parent.parent
CSRC = ROOT / "sim" / "csrc"

_spec = importlib.util.spec_from_file_location("_flatquat_build_bindings", ROOT / "codegen" / "build_bindings.py")
bb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bb)


def source_files() -> list[Path]:
    return [CSRC / "fqs_plant.c", CSRC / "fqs_loop.c"] + bb.sources()


def headers() -> list[Path]:
    return bb.headers() + [CSRC / "fqs_plant.h", CSRC / "fqs_loop.h"]


def make_ffi(precision: str) -> FFI:
    ffi = FFI()
    ffi.cdef(bb.real_typedef(precision) + "".join(bb.header_cdef(h) for h in headers()))
    ffi.set_source(f"flatquat.sim._cloop_{precision}", "".join(f'#include "{h.name}"\n' for h in headers()),
                   sources=[bb._rel(f) for f in source_files()],
                   include_dirs=[bb._rel(CSRC), bb._rel(bb.GEN), bb._rel(bb.CORE)],
                   define_macros=[("FQ_DOUBLE", "1")] if precision == "double" else [],
                   extra_compile_args=bb.CFLAGS)
    return ffi


def ffi_float() -> FFI:      # cffi_modules calls these (no work at import)
    return make_ffi("float")


def ffi_double() -> FFI:
    return make_ffi("double")
