"""cffi (API mode) build of the generated C and the controller core, in two precisions.

`setup.py` names `ffi_float` and `ffi_double` in `cffi_modules`, so `pip install -e .` (run by the Makefile)
builds the extension modules codegen._fq_float and codegen._fq_double from the same sources; the double one is
compiled with -DFQ_DOUBLE. Load them with `codegen.bindings.load("float" | "double")`.
"""
from __future__ import annotations

from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "generated_c"
CORE = ROOT / "firmware_shim" / "core"
CORE_CDEF = CORE / "fq_core_cdef.h"


def _rel(p: Path) -> str:
    # setuptools wants source paths relative to the project root
    return p.relative_to(ROOT).as_posix()


def sources() -> list[str]:
    files = sorted(GEN.glob("fq_*.c"))
    if CORE.is_dir():
        files += sorted(CORE.glob("*.c"))
    return [_rel(p) for p in files]


def make_ffi(precision: str) -> FFI:
    real = {"float": "float", "double": "double"}[precision]
    ffi = FFI()
    cdef = (GEN / "flatquat.cdef").read_text().replace("fq_real_t", real)
    if CORE_CDEF.exists():
        cdef += "\n" + CORE_CDEF.read_text()
    ffi.cdef(cdef)
    headers = ['#include "flatquat.h"']
    if CORE.is_dir():
        headers += [f'#include "{p.name}"' for p in sorted(CORE.glob("*.h")) if p != CORE_CDEF]
    ffi.set_source(
        f"codegen._fq_{precision}",
        "\n".join(headers),
        sources=sources(),
        include_dirs=[_rel(GEN)] + ([_rel(CORE)] if CORE.is_dir() else []),
        define_macros=[("FQ_DOUBLE", "1")] if precision == "double" else [],
        extra_compile_args=["-std=gnu11", "-O2", "-fno-math-errno"],
    )
    return ffi


ffi_float = make_ffi("float")
ffi_double = make_ffi("double")

if __name__ == "__main__":
    for f in (ffi_float, ffi_double):
        f.compile(tmpdir=str(ROOT / "build"), verbose=False)
