"""The localization service of the simulated Crazyflie (crtp_localization_service.c, port 6): what a lab streams to
the vehicle, and the emergency stop that shares the port.

  ch 0      external position (struct CrtpExtPosition: x, y, z float, m): cflib's `extpos.send_extpos`
  ch 1      generic: type 8 external pose (x, y, z, qx, qy, qz, qw float: `extpos.send_extpose`); types 3 and 4 the
            emergency stop and its watchdog (the supervisor's, supervisor_service.py)

The firmware enqueues an external position or pose into its state estimator, which fuses it with the IMU. The
simulated vehicle models the estimator's output rather than running it, so it takes the newest external measurement
as its estimate's position (and attitude, for a pose) while they arrive (sim/csrc/fqs_fw.h `ext_pos`, `ext_quat`):
a motion-capture system that streams the truth gives the estimate the truth, one that is off moves the vehicle.
A measurement older than EXT_TIMEOUT_MS is dropped and the modelled estimate returns (the streaming stopped).
"""
from __future__ import annotations

import math
import struct

from flatquat.crazyflie.simserver.crtp_common import Malformed

EXT_POSE = 8               # crtp_localization_service.h: EXT_POSE = 8 (generic channel type)
EMERGENCY_STOP, EMERGENCY_STOP_WATCHDOG = 3, 4
# the newest measurement is held this long (a motion-capture stream runs at 100 Hz and more; a gap of 500 ms is
# the commander watchdog's and a stream that stopped)
EXT_TIMEOUT_MS = 500


class Localization:
    """Port 6 (`handle`): the external position and pose, held with their time; the emergency stop to the
    supervisor. `current(ms)` gives (position (3,) or None, attitude [q0..q3] or None) at the vehicle's ms."""

    def __init__(self, supervisor):
        self.supervisor = supervisor
        self.pos, self.quat, self.ms = None, None, None

    def handle(self, ch, data, now_ms: int) -> None:
        if ch == 0:
            if len(data) != 12:
                raise Malformed("external position: 3 floats")
            p = struct.unpack("<fff", data)
            if not all(math.isfinite(x) for x in p):
                raise Malformed("external position not finite")
            self.pos, self.quat, self.ms = p, None, now_ms
        elif ch == 1 and data[:1] == bytes([EXT_POSE]):
            if len(data) != 29:
                raise Malformed("external pose: 7 floats")
            x, y, z, qx, qy, qz, qw = struct.unpack("<7f", data[1:])
            n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
            if not (all(math.isfinite(v) for v in (x, y, z)) and math.isfinite(n) and n > 0.5):
                raise Malformed("external pose not finite or not a rotation")
            sg = -1.0 if qw < 0.0 else 1.0                         # scalar first, q0 >= 0
            self.pos, self.quat, self.ms = (x, y, z), tuple(sg * c / n for c in (qw, qx, qy, qz)), now_ms
        elif ch == 1 and data[:1] in (bytes([EMERGENCY_STOP]), bytes([EMERGENCY_STOP_WATCHDOG])):
            self.supervisor.on_localization(ch, data)
        else:
            raise Malformed("localization: external position, external pose, emergency stop and its watchdog "
                            "are served")

    def current(self, now_ms: int):
        if self.ms is None or now_ms - self.ms > EXT_TIMEOUT_MS:
            return None, None
        return self.pos, self.quat
