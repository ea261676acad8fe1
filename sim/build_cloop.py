"""cffi (API mode) build of the simulation's C loop: sim/csrc/*.c (plant, firmware-mode loop) linked with the
generated C and the controller core, in double (plant) with the controller in float or double.

Two ways to build:
  * `setup.py` may list "sim/build_cloop.py:ffi_float" and "sim/build_cloop.py:ffi_double" in cffi_modules
    (modules sim._cloop_float, sim._cloop_double, built by `pip install -e .`);
  * otherwise `sim.cloop.load()` compiles them on first use into build/sim_cloop/ (needs a C compiler) and
    rebuilds when a source is newer than the module.
"""
from __future__ import annotations

from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parent.parent
CSRC = ROOT / "sim" / "csrc"
GEN = ROOT / "generated_c"
CORE = ROOT / "firmware_shim" / "core"


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def has_core() -> bool:
    return (CORE / "fq_controller.h").exists() and any(CORE.glob("*.c"))


def source_files() -> list[Path]:
    files = sorted(CSRC.glob("*.c"))
    if not has_core():
        files = [f for f in files if f.name != "fqs_loop.c"]
    files += sorted(GEN.glob("fq_*.c"))
    if has_core():
        files += sorted(CORE.glob("*.c"))
    return files


def header_files() -> list[Path]:
    return sorted(CSRC.glob("*.h")) + sorted(GEN.glob("*.h")) + sorted(CORE.glob("*.h"))


def core_cdef() -> str:
    """Declarations of the controller core for cffi: firmware_shim/core/fq_core_cdef.h when it exists, else the
    plain declarations of fq_controller.h (integer #defines, typedefs, prototypes; no other preprocessor lines)."""
    cdef = CORE / "fq_core_cdef.h"
    if cdef.exists():
        return cdef.read_text()
    out = []
    for line in (CORE / "fq_controller.h").read_text().splitlines():
        st = line.strip()
        if st.startswith("#"):
            parts = st.split()
            if len(parts) >= 3 and parts[0] == "#define" and parts[2].lstrip("-").isdigit():
                out.append(" ".join(parts[:3]))
            continue
        if st.startswith('extern "C"') or st == "}" and out and out[-1].strip() == "":
            continue
        out.append(line)
    text = "\n".join(out)
    return text.replace('extern "C" {', "")


def _cdef_text(name: str) -> str:
    """Plain declarations of a csrc header (between the CDEF markers)."""
    text = (CSRC / name).read_text()
    a, b = text.index("/* CDEF-BEGIN */"), text.index("/* CDEF-END */")
    return text[a + len("/* CDEF-BEGIN */"):b]


PLANT_CDEF = """
typedef struct {
    double mass; double J[3]; double g; double drag_k; int motors; double arm_length; double thrust_max;
    double thrust2torque; double motor_lag; int n_push; double push_t0[8]; double push_dur[8];
    double push_f[8][3];
} fqs_plant_t;
typedef struct { double z[13]; double q[4]; } fqs_state_t;
int fqs_saturate(const fqs_plant_t *p, const double w[4], double out[4]);
void fqs_plant_step(const fqs_plant_t *p, double t, fqs_state_t *s, const double w_cmd[4], double h);
void fqs_applied_wrench(const fqs_plant_t *p, const fqs_state_t *s, const double w_cmd[4], double out[4]);
void fqs_quat_mul(const double a[4], const double b[4], double out[4]);
void fqs_quat_exp(const double u[3], double out[4]);
"""


def make_ffi(precision: str, module: str | None = None, absolute: bool = False) -> FFI:
    """absolute: source paths absolute (for FFI.compile, which runs in its own folder); setup.py wants them
    relative to the project root."""
    rel = (lambda p: str(p)) if absolute else _rel
    ffi = FFI()
    real = {"float": "float", "double": "double"}[precision]
    cdef = (GEN / "flatquat.cdef").read_text().replace("fq_real_t", real) + PLANT_CDEF
    headers = ['#include "flatquat.h"', '#include "fqs_plant.h"']
    if has_core():
        cdef += core_cdef() + _cdef_text("fqs_loop.h")
        headers += ['#include "fq_controller.h"', '#include "fqs_loop.h"']
    ffi.cdef(cdef)
    ffi.set_source(module or f"sim._cloop_{precision}", "\n".join(headers),
                   sources=[rel(f) for f in source_files()],
                   include_dirs=[rel(CSRC), rel(GEN)] + ([rel(CORE)] if CORE.is_dir() else []),
                   define_macros=[("FQ_DOUBLE", "1")] if precision == "double" else [],
                   extra_compile_args=["-std=gnu11", "-O2", "-fno-math-errno"])
    return ffi


ffi_float = make_ffi("float")
ffi_double = make_ffi("double")
