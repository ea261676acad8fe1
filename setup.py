"""cffi needs setup.py for `cffi_modules`; everything else lives in pyproject.toml.

Builds the extension modules at install time, from the C sources of the source tree:
  flatquat.codegen._fq_float / _fq_double   the generated C and the controller core (codegen/build_bindings.py)
  flatquat.sim._cloop_float / _cloop_double the simulation's C plant and firmware-mode loop with them
                                            (sim/build_cloop.py)
A missing C compiler fails the install with the compiler's error: there is no fallback.
"""
from setuptools import setup

setup(cffi_modules=["codegen/build_bindings.py:ffi_float", "codegen/build_bindings.py:ffi_double",
                    "sim/build_cloop.py:ffi_float", "sim/build_cloop.py:ffi_double"])
