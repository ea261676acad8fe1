"""Python access to the generated C through cffi: `ffi, lib = load("float")` or `load("double")`.

The modules are built by `pip install -e .` (the Makefile's `make codegen` / `make test` do it and rebuild them
when generated_c/ or the controller core changes). Helpers here convert NumPy arrays to C buffers.
"""
from __future__ import annotations

import importlib
from functools import lru_cache

import numpy as np

PRECISIONS = ("float", "double")


@lru_cache(maxsize=None)
def load(precision: str = "float"):
    """Return the (ffi, lib) pair of the float or double build."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, not {precision!r}")
    try:
        mod = importlib.import_module(f"codegen._fq_{precision}")
    except ImportError as e:  # pragma: no cover - message for a user who skipped the build
        raise ImportError("the cffi bindings are not built: run `make codegen` (or `pip install -e .`)") from e
    return mod.ffi, mod.lib


def dtype(precision: str):
    return np.float32 if precision == "float" else np.float64


class Buffers:
    """Allocate C arrays for one precision and read them back as float64 NumPy arrays."""

    def __init__(self, precision: str):
        self.precision = precision
        self.ffi, self.lib = load(precision)
        self.ctype = "float" if precision == "float" else "double"

    def arr(self, values):
        v = np.asarray(values, dtype=np.float64).ravel()
        return self.ffi.new(f"{self.ctype}[{max(len(v), 1)}]", [float(x) for x in v])

    def out(self, n: int):
        return self.ffi.new(f"{self.ctype}[{n}]")

    def scalar_out(self):
        return self.ffi.new(f"{self.ctype} *")

    @staticmethod
    def np(buf, n: int) -> np.ndarray:
        return np.array([buf[i] for i in range(n)], dtype=np.float64)
