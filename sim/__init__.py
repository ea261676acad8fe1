"""The simulated vehicle, one engine in C (csrc/: the plant, the continuous and core-level loops, the firmware
path) that Python drives and observes: the vehicle's parameters, noise and pushes (params); the continuous and
core-level loops (cloop) and the firmware path, the Crazyflie app or any controller with the firmware's interface
fed as the firmware feeds it (firmware; that interface: controller_interface); the C core's parameters through
cffi (c_core); a flight's log (run), its figures (metrics), plots (plots) and the motor allocation they read
(allocation); the quaternion helpers (rotation); the symbolic model as Python functions for the feasibility report
(sympy_model); one simulation from options (simulation).

Nothing runs at import.
"""

# An editable install's compiled modules (setup.py BuildExt): build/ext/flatquat/sim/ of the checkout.
from pathlib import Path as _Path

_EXT = _Path(__file__).resolve().parent.parent / "build" / "ext" / "flatquat" / "sim"
if _EXT.is_dir():
    __path__.append(str(_EXT))
