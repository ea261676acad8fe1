"""Shared test helpers: external tools that may be absent, and the repository layout.

Tests that need the ARM toolchain, QEMU or valgrind call `need(tool)`: it skips with a clear reason when the tool
is missing, except when FLATQUAT_REQUIRE_TOOLS=1 (set by .ci/run), where a missing tool fails the test.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated_c"
REQUIRE_TOOLS = os.environ.get("FLATQUAT_REQUIRE_TOOLS") == "1"

# The firmware's flags for Cortex-M4F (see shared CRAZYFLIE.md), plus the strict warnings of the hygiene check.
ARM_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os", "-fno-math-errno",
             "-ffunction-sections", "-fdata-sections"]
STRICT = ["-Wall", "-Wextra", "-Wconversion", "-Wdouble-promotion", "-Werror"]

DEBIAN_PACKAGES = {"arm-none-eabi-gcc": "gcc-arm-none-eabi libnewlib-arm-none-eabi",
                   "arm-none-eabi-nm": "gcc-arm-none-eabi (binutils-arm-none-eabi)",
                   "qemu-system-arm": "qemu-system-arm", "valgrind": "valgrind", "gcc": "gcc"}


def need(tool: str) -> str:
    """Path of `tool`, or skip (fail under FLATQUAT_REQUIRE_TOOLS=1) with the Debian package to install."""
    path = shutil.which(tool)
    if path:
        return path
    msg = f"{tool} not found (Debian: apt-get install {DEBIAN_PACKAGES.get(tool, tool)})"
    if REQUIRE_TOOLS:
        pytest.fail(msg + "; FLATQUAT_REQUIRE_TOOLS=1 makes this a failure")
    pytest.skip(msg)
