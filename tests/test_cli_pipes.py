"""What the system refuses is one line too: a command whose reader leaves (`flatquat ... | head -1`) stops quietly
(exit 0, no BrokenPipeError traceback); a path the system cannot write (codegen --out /proc/nope) is one error line
naming it, exit 2."""
from __future__ import annotations

import subprocess
import sys


def test_a_closed_pipe_is_no_traceback():
    p = subprocess.Popen([sys.executable, "-m", "flatquat.cli", "app-params"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.read(10)                     # read a little, then leave, as head does
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err


def test_a_path_the_system_refuses_is_one_line(capsys):
    """/proc takes no new folder (Linux, where CI runs): the mkdir's OSError becomes the one line, naming it."""
    from flatquat import cli
    assert cli.main(["codegen", "--out", "/proc/flatquat-nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("flatquat: error: /proc/flatquat-nope: "), err
