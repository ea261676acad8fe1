"""cffi (API mode) build of the firmware-path loop: sim/csrc/fqs_fw.c and the plant with the Crazyflie app itself
(firmware_shim/app/src: controllerOutOfTree, which compiles in the controller core and the generated C),
against the stand-in of the firmware headers (firmware_shim/standin), its platform constants chosen per flight
(FQ_STANDIN_RUNTIME_PLATFORM: one build flies every vehicle of vehicles/). Float only: the app is what flies, in single
precision (its logs and control_t are float).

`setup.py` lists `ffi_float` in `cffi_modules`: installing flatquat compiles the module
flatquat.sim._fw_float. Declarations are read from the headers (codegen/build_bindings.py
`header_cdef`). cffi executes this file (it is not imported).
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parent.parent
CSRC = ROOT / "sim" / "csrc"
APP = ROOT / "firmware_shim" / "app" / "src"
APP_SOURCES = sorted(APP.glob("*.c"))   # the app's files (flatquat.paths.APP_SOURCES: this runs before it installs)
STANDIN = ROOT / "firmware_shim" / "standin"

_spec = importlib.util.spec_from_file_location("_flatquat_build_bindings", ROOT / "codegen" / "build_bindings.py")
bb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bb)

LOG_GROUP = "ctrlFq"   # the app's PARAM/LOG group: the stand-in's macros define one accessor per group
# The firmware's types and the OOT hooks (controller.h declares them inside its CDEF block, under
# CONFIG_CONTROLLER_OOT of autoconf.h), so Python can fill setpoint_t, state_t, sensorData_t and call
# controllerOutOfTree (sim/firmware.py binds it into the loop, `AppController`).
STANDIN_HEADERS = ("imu_types.h", "stabilizer_types.h", "controller.h", "param.h", "platform_defaults.h")


def source_files() -> list[Path]:
    return [CSRC / "fqs_plant.c", CSRC / "fqs_estimator.c", CSRC / "fqs_fw.c", *APP_SOURCES]


def headers() -> list[Path]:
    return [CSRC / "fqs_plant.h", CSRC / "fqs_estimator.h", CSRC / "fqs_fw.h"]


def cdef() -> str:
    standin = "".join(bb.header_cdef(STANDIN / h) for h in STANDIN_HEADERS)
    accessors = (f"const fq_standin_var_t *fq_standin_param_group_{LOG_GROUP}(void);\n"
                 f"const fq_standin_var_t *fq_standin_log_group_{LOG_GROUP}(void);\n")
    return standin + "".join(bb.header_cdef(h) for h in headers()) + accessors   # fqs_fw.h uses the firmware types


def make_ffi(precision: str = "float") -> FFI:
    if precision != "float":
        raise ValueError("the app is built in float only (what flies)")
    ffi = FFI()
    ffi.cdef(cdef())
    ffi.set_source(f"flatquat.sim._fw_{precision}",
                   '#include "fqs_fw.h"\n#include "autoconf.h"\n#include "controller.h"\n#include "param.h"\n#include "platform_defaults.h"\n'
                   f"const fq_standin_var_t *fq_standin_param_group_{LOG_GROUP}(void);\n"
                   f"const fq_standin_var_t *fq_standin_log_group_{LOG_GROUP}(void);\n",
                   sources=[bb._rel(f) for f in source_files()],
                   include_dirs=[bb._rel(CSRC), bb._rel(STANDIN), bb._rel(bb.CORE), bb._rel(bb.GEN)],
                   # one build flies every vehicle: the platform constants are chosen per flight
                   define_macros=[("FQ_STANDIN_RUNTIME_PLATFORM", "1")],
                   extra_compile_args=bb.CFLAGS + ["-Wall", "-Werror"])
    return ffi


def ffi_float() -> FFI:      # cffi_modules calls it (no work at import)
    return make_ffi("float")
