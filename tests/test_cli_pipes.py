"""A command whose reader leaves (`flatquat ... | head -1`) stops quietly: exit 0, no BrokenPipeError traceback."""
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
