"""cffi needs setup.py for `cffi_modules`; everything else lives in pyproject.toml.

Builds the extension modules at install time, from the C sources of the source tree:
  flatquat.codegen._fq_float / _fq_double   the generated C and the controller core (codegen/build_bindings.py)
  flatquat.sim._cloop_float / _cloop_double the simulation's C plant and core-level firmware-mode loop with them
                                            (sim/build_cloop.py)
  flatquat.sim._fw_float                    the firmware-path loop: the plant with the Crazyflie app itself
                                            (controllerOutOfTree) and the firmware's motor path (sim/build_fw.py)
A missing C compiler fails the install with the compiler's error: there is no fallback.
"""
from setuptools import setup

setup(cffi_modules=["codegen/build_bindings.py:ffi_float", "codegen/build_bindings.py:ffi_double",
                    "sim/build_cloop.py:ffi_float", "sim/build_cloop.py:ffi_double",
                    "sim/build_fw.py:ffi_float"])
