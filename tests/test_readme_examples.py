"""The README's command examples run as written (issue 14): every `flatquat ...` line of its ```sh blocks is run
through the CLI in a scratch folder and must exit 0. A command's own input files are made here: `my_trajectory.csv`
is the figure-eight written by `flatquat trajectory --scenario figure8`. Two departures, both in the flight count
only: a Monte Carlo's -n is capped at MC_CAP flights (the README's 1000 and 100000 are what a user runs; the
figures do not matter here), and `--rerun K` then replays flight K mod MC_CAP. The Dask line runs against a
LocalCluster this test starts at the README's address; `compare` needs the firmware's bindings
(`make sil-firmware`), so it runs only with FLATQUAT_CRAZYFLIE_BASE (tests/tooling.py)."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

import tooling
from flatquat.cli import main

pytestmark = pytest.mark.slow
README = Path(__file__).resolve().parents[1] / "README.md"
MC_CAP = 6


def readme_commands() -> list[str]:
    out = []
    for block in re.findall(r"^```sh\n(.*?)^```", README.read_text(), re.S | re.M):
        for line in block.splitlines():
            cmd = line.split("#", 1)[0].strip()
            if cmd.startswith((".venv/bin/flatquat ", "flatquat ")):
                out.append(cmd)
    return out


def test_the_readme_has_examples():
    cmds = readme_commands()
    assert len(cmds) >= 8 and any(" simulate " in c for c in cmds) and any(" montecarlo " in c for c in cmds)


def _argv(cmd: str) -> list[str]:
    argv = shlex.split(cmd)[1:]
    if argv[0] == "montecarlo":
        n = argv.index("-n")
        argv[n + 1] = str(min(int(argv[n + 1]), MC_CAP))
        if "--rerun" in argv:
            k = argv.index("--rerun")
            argv[k + 1] = str(int(argv[k + 1]) % MC_CAP)
    return argv


@pytest.mark.parametrize("cmd", readme_commands())
def test_a_readme_command_runs(cmd, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if "my_trajectory.csv" in cmd:
        assert main(["trajectory", "--scenario", "figure8", "--out", "my_trajectory.csv"]) == 0
    argv = _argv(cmd)
    if argv[0] == "compare":
        tooling.need_firmware_tree()
        build = Path(__file__).resolve().parents[1] / "build" / "sil-firmware"
        if not build.is_dir():
            pytest.fail("FLATQUAT_CRAZYFLIE_BASE is set but build/sil-firmware is missing: make sil-firmware")
        argv[argv.index("build/sil-firmware")] = str(build)
    if "--scheduler" in argv:
        distributed = tooling.need_module("dask.distributed")
        addr = argv[argv.index("--scheduler") + 1]
        port = int(addr.rsplit(":", 1)[1])
        with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, scheduler_port=port,
                                      host="127.0.0.1", dashboard_address=None):
            assert main(argv) == 0, cmd
        return
    assert main(argv) == 0, cmd
