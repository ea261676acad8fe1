"""Where the C sources are, in a source checkout and in an installed package (one place for every path).

In the repository the C lives in the top-level folders `generated_c/`, `firmware_shim/` and `sim/csrc/`; an
installed flatquat carries the same files as package data under `flatquat/generated_c/`,
`flatquat/firmware_shim/` and `flatquat/sim/csrc/` (pyproject.toml). Build outputs never go next to either: they
go to `cache_dir()`.
"""
from __future__ import annotations

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
_SOURCE_ROOT = PACKAGE.parent


def _data(rel: str) -> Path:
    installed = PACKAGE / rel
    return installed if installed.is_dir() else _SOURCE_ROOT / rel


def source_root() -> Path | None:
    """The repository root when running from a checkout (editable install), else None."""
    return _SOURCE_ROOT if (_SOURCE_ROOT / "pyproject.toml").is_file() and (_SOURCE_ROOT / "symbolic").is_dir() \
        else None


GENERATED_C = _data("generated_c")              # the committed generated C (flatquat.h, fq_*.c)
FIRMWARE_SHIM = _data("firmware_shim")
CORE = FIRMWARE_SHIM / "core"                   # hand-written controller core (fq_controller.[ch])
APP = FIRMWARE_SHIM / "app" / "src"             # the Crazyflie out-of-tree adapter
APP_SOURCES = sorted(APP.glob("*.c"))           # its files, as its Kbuild lists them (tests/test_adapter.py)
STANDIN = FIRMWARE_SHIM / "standin"             # stand-in of the firmware headers (host builds, tests)
FUZZ = FIRMWARE_SHIM / "fuzz"
SIM_CSRC = _data("sim/csrc")                    # the simulation's C plant and loop
BENCH_TARGET = _data("bench/target")            # the bare-metal harness of the emulated STM32F405


def code_digest(files: dict[str, str]) -> str:
    """sha256 of generated files {name: text}: name, NUL, text, NUL, in name order (`flatquat codegen` prints it
    for what it wrote, `flatquat --version` for GENERATED_C)."""
    import hashlib
    h = hashlib.sha256()
    for k in sorted(files):
        h.update(k.encode() + b"\0" + files[k].encode() + b"\0")
    return h.hexdigest()


def generated_c_digest() -> str:
    """code_digest of the files in GENERATED_C (the committed generated C, or the installed copy)."""
    return code_digest({p.name: p.read_text() for p in sorted(GENERATED_C.iterdir()) if p.is_file()})


def cache_dir(*parts: str) -> Path:
    """A build folder flatquat owns: $FLATQUAT_CACHE, else $XDG_CACHE_HOME/flatquat, else ~/.cache/flatquat."""
    base = os.environ.get("FLATQUAT_CACHE")
    root = Path(base) if base else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "flatquat"
    d = root.joinpath(*parts)
    d.mkdir(parents=True, exist_ok=True)
    return d
