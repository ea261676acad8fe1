"""A logged closed-loop run: what every loop (sim.cloop, the firmware path sim.firmware) returns to Python."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flatquat.trajectories.trajectory import RefSample


@dataclass
class Run:
    """Logged closed-loop run; arrays over the log times t (s)."""
    t: np.ndarray
    pos: np.ndarray            # (N, 3) m
    vel: np.ndarray            # (N, 3) m/s
    q: np.ndarray              # (N, 4) body-to-world quaternion, hemisphere q0 >= 0
    omega: np.ndarray          # (N, 3) rad/s
    ref: RefSample             # reference at t
    q_ref: np.ndarray          # (N, 4)
    wrench_cmd: np.ndarray     # (N, 4) commanded thrust N, torque N m
    wrench: np.ndarray         # (N, 4) applied (after motor limits and lag)
    saturated: np.ndarray      # (N,) bool: a motor was outside [0, THRUST_MAX] before clipping
    flags: np.ndarray          # (N,) int: controller status flags
    info: dict = field(default_factory=dict)

    @property
    def pos_err(self) -> np.ndarray:
        return self.ref.pos - self.pos
