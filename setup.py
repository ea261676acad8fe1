"""cffi needs setup.py for `cffi_modules`; everything else lives in pyproject.toml.

Builds the extension modules at install time, from the C sources of the source tree:
  flatquat.codegen._fq_float / _fq_double   the generated C and the controller core (codegen/build_bindings.py)
  flatquat.sim._cloop_float / _cloop_double the simulation's C plant and core-level firmware-mode loop with them
                                            (sim/build_cloop.py)
  flatquat.sim._fw_float                    the firmware-path loop: the plant with the Crazyflie app itself
                                            (controllerOutOfTree) and the firmware's motor path (sim/build_fw.py)
A missing C compiler fails the install with the compiler's error: there is no fallback.
"""
from pathlib import Path

from setuptools import setup
from setuptools.command.build_ext import build_ext

# An editable install (make codegen) builds in place: the compiled modules go to build/ext/<package path>/, outside
# the package folders, and the packages flatquat.codegen and flatquat.sim look there too (their __init__.py).
# _get_inplace_equivalent is where setuptools (pinned, 80.9.0: Makefile) decides that place for an in-place build.
EXT_DIR = Path(__file__).resolve().parent / "build" / "ext"


class BuildExt(build_ext):
    def _get_inplace_equivalent(self, build_py, ext):
        inplace_file, regular_file = super()._get_inplace_equivalent(build_py, ext)
        package = self.get_ext_fullname(ext.name).split(".")[:-1]
        target = EXT_DIR.joinpath(*package)
        target.mkdir(parents=True, exist_ok=True)
        return str(target / Path(inplace_file).name), regular_file


setup(cmdclass={"build_ext": BuildExt}, cffi_modules=["codegen/build_bindings.py:ffi_float", "codegen/build_bindings.py:ffi_double",
                    "sim/build_cloop.py:ffi_float", "sim/build_cloop.py:ffi_double",
                    "sim/build_fw.py:ffi_float"])
