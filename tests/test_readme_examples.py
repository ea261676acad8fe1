"""The README's and the docs pages' command examples run as written: every ```sh block of README.md and docs/*.md
that holds `flatquat` commands is run
in order in a scratch folder (a block is one session: a file one line writes, the next reads), each command
through the CLI, and each must exit 0. `flatquat sim-server` lines start the server in the background for the rest
of the block (stopped at its end). A command's own input files are made here: `my_trajectory.csv` is the
figure-eight written by `flatquat trajectory --scenario figure8`. Two departures, both in the flight count only: a
Monte Carlo's -n is capped at MC_CAP flights (the README's 1000 and 100000 are what a user runs; the figures do not
matter here), and `--rerun K` then replays flight K mod MC_CAP. The Dask line runs against a LocalCluster this test
starts at the README's address; `compare` and a command with `--bindings` need the firmware's bindings (`make
sil-firmware`), so such a block runs only with FLATQUAT_CRAZYFLIE_BASE (tests/tooling.py)."""
from __future__ import annotations

import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

import pytest

import tooling
from flatquat.cli import main

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
MC_CAP = 6


def readme_blocks() -> list[list[str]]:
    out = []
    text = "".join(page.read_text() for page in PAGES)
    for block in re.findall(r"^```sh\n(.*?)^```", text, re.S | re.M):
        cmds = []
        for line in block.splitlines():
            cmd = line.split("#", 1)[0].strip()
            if cmd.startswith((".venv/bin/flatquat ", "flatquat ")):
                cmds.append(cmd)
        if cmds:
            out.append(cmds)
    return out


def test_the_readme_has_examples():
    cmds = [c for b in readme_blocks() for c in b]
    assert len(cmds) >= 8
    for sub in ("simulate", "montecarlo", "trajectory", "sim-server", "fly", "compare"):
        assert any(shlex.split(c)[1] == sub for c in cmds), sub


def _argv(cmd: str) -> list[str]:
    argv = shlex.split(cmd)[1:]
    if argv[0] == "montecarlo":
        n = argv.index("-n")
        argv[n + 1] = str(min(int(argv[n + 1]), MC_CAP))
        if "--rerun" in argv:
            k = argv.index("--rerun")
            argv[k + 1] = str(int(argv[k + 1]) % MC_CAP)
    return argv


def _wait_udp_server(proc, seconds=30.0):
    """Until the sim-server answers cflib's scan (or fail with its output)."""
    import cflib.crtp
    cflib.crtp.init_drivers()
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            pytest.fail(f"sim-server exited: {proc.stdout.read()}")
        if any("udp://127.0.0.1:19850" in i[0] for i in cflib.crtp.scan_interfaces()):
            return
        time.sleep(0.3)
    pytest.fail("sim-server did not answer within 30 s")


@pytest.mark.parametrize("cmds", readme_blocks(), ids=lambda b: shlex.split(b[0])[1])
def test_a_readme_block_runs(cmds, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if any(shlex.split(c)[1] == "compare" or "--bindings" in shlex.split(c) for c in cmds):
        tooling.need_firmware_tree()
        if not (ROOT / "build" / "sil-firmware").is_dir():
            pytest.fail("FLATQUAT_CRAZYFLIE_BASE is set but build/sil-firmware is missing: make sil-firmware")
    if any("my_trajectory.csv" in c for c in cmds):
        assert main(["trajectory", "--scenario", "figure8", "--out", "my_trajectory.csv"]) == 0
    servers = []
    try:
        for cmd in cmds:
            argv = _argv(cmd)
            if "build/sil-firmware" in argv:      # the bindings the tree's `make sil-firmware` built here
                argv[argv.index("build/sil-firmware")] = str(ROOT / "build" / "sil-firmware")
            if argv[0] == "sim-server":
                exe = Path(sys.executable).with_name("flatquat")
                p = subprocess.Popen([str(exe), *argv], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                servers.append(p)
                _wait_udp_server(p)
                continue
            if argv[0] == "compare" or "--bindings" in argv:
                # in a process of its own, as a user runs it: one cffirmware per process, and this session may
                # have loaded another already (tests/test_compare.py builds its own)
                exe = Path(sys.executable).with_name("flatquat")
                r = subprocess.run([str(exe), *argv], capture_output=True, text=True, timeout=900)
                assert r.returncode == 0, f"{cmd}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
                continue
            if "--scheduler" in argv:
                distributed = tooling.need_module("dask.distributed")
                port = int(argv[argv.index("--scheduler") + 1].rsplit(":", 1)[1])
                with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                              scheduler_port=port, host="127.0.0.1", dashboard_address=None):
                    assert main(argv) == 0, cmd
                continue
            assert main(argv) == 0, cmd
    finally:
        for p in servers:
            p.terminate()
            p.wait(timeout=20)
