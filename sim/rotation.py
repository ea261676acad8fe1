"""The unit-quaternion helpers of (3) that the Python side builds states, initial attitudes and measurements with.
The plant itself is C (sim/csrc/fqs_plant.h: (29), (30), (3), (10), motors, lag, pushes), stepped inside the C
loops (sim.cloop, sim.firmware); tests/plant_reference.py is the Python transcription it is tested against.
"""
from __future__ import annotations

import math



def quat_mul(p, q):
    """Hamilton product p (x) q, scalar first (the product of (3))."""
    p0, p1, p2, p3 = p
    q0, q1, q2, q3 = q
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0)


def quat_exp(u):
    """Unit quaternion of the rotation vector u (rad): [cos(|u|/2), sin(|u|/2) u/|u|]."""
    ux, uy, uz = u
    th2 = ux * ux + uy * uy + uz * uz
    if th2 < 1e-12:
        c = 1.0 - th2 / 8.0 + th2 * th2 / 384.0
        s = 0.5 - th2 / 48.0 + th2 * th2 / 3840.0      # sin(th/2)/th
    else:
        th = math.sqrt(th2)
        c = math.cos(0.5 * th)
        s = math.sin(0.5 * th) / th
    return (c, s * ux, s * uy, s * uz)
