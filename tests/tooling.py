"""Shared test helpers: the one gate for optional tools, and the repository layout.

Every optional check goes through `need(tool)` / `need_tools(...)` (ARM toolchain, QEMU, valgrind, the host gcc),
`need_module(name)` (an optional Python dependency: dask.distributed), `need_cflib_examples()` (cflib's example
scripts, downloaded by `make test`) or `need_firmware_tree()`: each skips with
the reason and the Debian package, the pyproject extra (or the variable) that would run it.
With FLATQUAT_REQUIRE_TOOLS=1 (set by .ci/run) a missing tool is a failure instead; nothing else may skip.
A crazyflie-firmware tree cannot be installed from a package registry, so `need_firmware_tree` skips (naming
FLATQUAT_CRAZYFLIE_BASE) even under FLATQUAT_REQUIRE_TOOLS, unless FLATQUAT_REQUIRE_FIRMWARE=1.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from flatquat import paths

ROOT = Path(__file__).resolve().parent.parent
GENERATED = paths.GENERATED_C
CORE = paths.CORE
APP = paths.APP
APP_SOURCES = paths.APP_SOURCES
STANDIN = paths.STANDIN
FUZZ = paths.FUZZ
REQUIRE_TOOLS = os.environ.get("FLATQUAT_REQUIRE_TOOLS") == "1"
REQUIRE_FIRMWARE = os.environ.get("FLATQUAT_REQUIRE_FIRMWARE") == "1"

# The firmware's flags for Cortex-M4F (see shared CRAZYFLIE.md), plus the strict warnings of the hygiene check.
ARM_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os", "-fno-math-errno",
             "-ffunction-sections", "-fdata-sections"]
STRICT = ["-Wall", "-Wextra", "-Wconversion", "-Wdouble-promotion", "-Werror"]

DEBIAN_PACKAGES = {"arm-none-eabi-gcc": "gcc-arm-none-eabi libnewlib-arm-none-eabi",
                   "arm-none-eabi-nm": "binutils-arm-none-eabi", "arm-none-eabi-size": "binutils-arm-none-eabi",
                   "arm-none-eabi-objdump": "binutils-arm-none-eabi",
                   "qemu-system-arm": "qemu-system-arm", "valgrind": "valgrind", "gcc": "gcc"}


def _missing(msg: str, require: bool) -> None:
    if require:
        pytest.fail(msg + "; FLATQUAT_REQUIRE_TOOLS=1 makes this a failure")
    pytest.skip(msg)


def need_tools(*tools: str) -> list[str]:
    """Paths of `tools`, or skip (fail under FLATQUAT_REQUIRE_TOOLS=1) naming every missing one."""
    found = [shutil.which(t) for t in tools]
    missing = [t for t, f in zip(tools, found) if not f]
    if missing:
        pkgs = sorted({DEBIAN_PACKAGES.get(t, t) for t in missing})
        _missing(f"{', '.join(missing)} not found (Debian: apt-get install {' '.join(pkgs)})", REQUIRE_TOOLS)
    return found


def need(tool: str) -> str:
    """Path of `tool`, or skip (fail under FLATQUAT_REQUIRE_TOOLS=1) with the Debian package to install."""
    return need_tools(tool)[0]


# optional Python modules -> the pyproject.toml extra that installs them (`pip install -e ".[dev]"` has them all)
PYTHON_EXTRAS = {"dask.distributed": "distributed"}


def need_module(name: str):
    """The imported module `name`, or skip (fail under FLATQUAT_REQUIRE_TOOLS=1) naming the extra to install."""
    import importlib
    try:
        return importlib.import_module(name)
    except ImportError as e:
        extra = PYTHON_EXTRAS.get(name, "dev")
        _missing(f"{name} not importable ({e}; pip install -e '.[{extra}]')", REQUIRE_TOOLS)


def need_firmware_tree() -> Path:
    """The crazyflie-firmware tree named by FLATQUAT_CRAZYFLIE_BASE, or skip saying so."""
    base = os.environ.get("FLATQUAT_CRAZYFLIE_BASE")
    if not base:
        _missing("set FLATQUAT_CRAZYFLIE_BASE to a crazyflie-firmware tree to run this check", REQUIRE_FIRMWARE)
    p = Path(base)
    if not (p / "src" / "modules" / "interface" / "stabilizer_types.h").is_file():
        pytest.fail(f"FLATQUAT_CRAZYFLIE_BASE={base} is not a crazyflie-firmware tree "
                    "(no src/modules/interface/stabilizer_types.h)")
    return p


def need_cflib_examples() -> Path:
    """The examples/ folder of the pinned cflib release (`make cflib-examples`, which `make test` runs: PyPI's
    source distribution), or skip (fail under FLATQUAT_REQUIRE_TOOLS=1) saying how to get it."""
    found = sorted((ROOT / "build" / "cflib-examples").glob("cflib-*/examples"))
    if not found:
        _missing("cflib's examples not downloaded (make cflib-examples: the pinned cflib's source distribution "
                 "from PyPI)", REQUIRE_TOOLS)
    return found[-1]
