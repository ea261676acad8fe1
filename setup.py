"""cffi needs setup.py for `cffi_modules`; everything else lives in pyproject.toml.

Builds the two Python extension modules of the generated C (and the controller core): float and double.
"""
from setuptools import setup

setup(cffi_modules=["codegen/build_bindings.py:ffi_float", "codegen/build_bindings.py:ffi_double"])
