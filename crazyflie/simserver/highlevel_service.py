"""The high-level commander of the simulated Crazyflie and its planner.

  port 8    high-level commander (crtp_commander_high_level.c, planner.c, pptraj.c): takeoff 2, land 2, stop,
            go to (1 and 2), define trajectory, start trajectory (1 and 2: time scale, relative, reversed);
            answered [cmd, ., ., ret]

It runs at 100 Hz (RATE_HL_COMMANDER) and, when idle, sends the null setpoint (motors off) at its priority. Its
trajectories are read from the trajectory memory (memory_service.py) as uncompressed poly4d pieces (pptraj.h).
"""
from __future__ import annotations

import errno
import math
import struct
from dataclasses import dataclass

import numpy as np

from flatquat.crazyflie.simserver.commander_service import null_setpoint
from flatquat.crazyflie.simserver.crtp_common import PORT_HL, Malformed, log
from flatquat.crazyflie.simserver.memory_service import TRAJECTORY_MEMORY_SIZE
from flatquat.sim.firmware import body_rate_feedforward

NUM_TRAJECTORY_DEFINITIONS = 10                         # crtp_commander_high_level.h
POLY4D_BYTES = 132                                      # pptraj.h: float p[4][8] + float duration


# ---------------------------------------------------------------------------------------------------------------
# The high-level commander's planner (planner.c, pptraj.c): degree-7 pieces of x, y, z, yaw in local time
# ---------------------------------------------------------------------------------------------------------------
def _deriv_row(k: int, tau: float) -> np.ndarray:
    """d^k/dtau^k of [1, tau, ..., tau^7]."""
    return np.array([math.perm(j, k) * tau ** (j - k) if j >= k else 0.0 for j in range(8)])


def plan_no_jerk(duration: float, p0, v0, a0, p1, v1, a1) -> np.ndarray:
    """piecewise_plan_7th_order_no_jerk: one piece (4, 8) with position, velocity, acceleration given and jerk 0
    at both ends (p0..a1 are 4-vectors x, y, z, yaw)."""
    A = np.array([_deriv_row(k, 0.0) for k in range(4)] + [_deriv_row(k, duration) for k in range(4)])
    rhs = np.array([p0, v0, a0, np.zeros(4), p1, v1, a1, np.zeros(4)], dtype=float)   # (8, 4)
    return np.linalg.solve(A, rhs).T


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class Eval:
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray
    yaw: float
    yaw_rate: float


class Planner:
    """planner.c: IDLE (stopped: the null setpoint), FLYING, LANDING (IDLE when finished), DISABLED; a piecewise
    trajectory with t_begin, time scale, reversed, and the shift and yaw rotation of a relative start
    (pptraj.c traj_eval_transform)."""
    IDLE, FLYING, LANDING, DISABLED = "idle", "flying", "landing", "disabled"

    def __init__(self):
        self.state = self.IDLE
        self.pieces: list = []          # [(duration, coef (4, 8))]
        self.t_begin = 0.0
        self.timescale = 1.0
        self.reversed = False
        self.shift = np.zeros(3)        # m
        self.shift_yaw = 0.0            # rad

    @property
    def duration(self) -> float:
        return sum(d for d, _ in self.pieces) * self.timescale

    def finished(self, t: float) -> bool:
        return t - self.t_begin >= self.duration

    def eval(self, t: float) -> Eval:
        total = sum(d for d, _ in self.pieces)
        s = (t - self.t_begin) / self.timescale
        sign = 1.0
        out = np.zeros((4, 4))               # derivative k x axis
        if s >= total:                       # hold the end (derivatives 0): the last piece's, or reversed the first's
            d, c = (0.0, self.pieces[0][1]) if self.reversed else self.pieces[-1]
            out[0] = c @ _deriv_row(0, d)
        else:
            if self.reversed:
                s, sign = total - s, -1.0
            s = max(s, 0.0)
            for d, c in self.pieces:
                if s <= d:
                    for k in range(4):
                        out[k] = c @ _deriv_row(k, s) * (sign ** k) / self.timescale ** k
                    break
                s -= d
        if self.reversed:                    # piecewise_eval_reversed: the shift of the position only
            out[0, :3] += self.shift
        else:                                # traj_eval_transform: position, velocity and acceleration rotated
            c, s_ = math.cos(self.shift_yaw), math.sin(self.shift_yaw)   # about z by shift_yaw (the jerk is not,
            rz = np.array([[c, -s_], [s_, c]])                           # as there), yaw shifted, position moved
            for k in range(3):
                out[k, :2] = rz @ out[k, :2]
            out[0, 3] += self.shift_yaw
            out[0, :3] += self.shift
        return Eval(out[0, :3], out[1, :3], out[2, :3], out[3, :3], float(out[0, 3]), float(out[1, 3]))

    def current_goal(self, t: float) -> Eval | None:
        if self.state == self.LANDING and self.finished(t):
            self.state = self.IDLE
            return self.eval(t)
        if self.state in (self.FLYING, self.LANDING):
            return self.eval(t)
        return None

    def _one_piece(self, t: float, duration: float, p0, v0, a0, p1, v1=None, a1=None):
        z = np.zeros(4)
        self.pieces = [(duration, plan_no_jerk(duration, p0, v0, a0, p1, z if v1 is None else v1,
                                               z if a1 is None else a1))]
        self.t_begin, self.timescale, self.reversed, self.shift, self.shift_yaw = t, 1.0, False, np.zeros(3), 0.0

    def takeoff_or_land(self, t, pos, yaw, height, hover_yaw, duration, landing: bool) -> int:
        if landing and self.state == self.LANDING:
            return 1
        if not landing and self.state != self.IDLE:
            return 1
        goal_yaw = _wrap(yaw) + _wrap(_wrap(hover_yaw) - _wrap(yaw))
        self._one_piece(t, duration, [*pos, _wrap(yaw)], np.zeros(4), np.zeros(4), [pos[0], pos[1], height,
                                                                                    goal_yaw])
        self.state = self.LANDING if landing else self.FLYING
        return 0

    def go_to(self, t, cur: Eval, relative: bool, linear: bool, goal, goal_yaw, duration) -> int:
        goal = np.asarray(goal, dtype=float) + (cur.pos if relative else 0.0)
        goal_yaw = goal_yaw + (cur.yaw if relative else 0.0)
        yaw0 = _wrap(cur.yaw)
        dyaw = _wrap(_wrap(goal_yaw) - yaw0)
        if linear:
            v = np.append((goal - cur.pos) / duration, dyaw / duration)
            self._one_piece(t, duration, [*cur.pos, yaw0], v, np.zeros(4), [*goal, yaw0 + dyaw], v)
        else:
            self._one_piece(t, duration, [*cur.pos, yaw0], np.append(cur.vel, cur.yaw_rate),
                            np.append(cur.acc, 0.0), [*goal, yaw0 + dyaw])
        self.state = self.FLYING
        return 0

    def start_trajectory(self, t, pieces, timescale, reversed_, relative, relative_yaw, start_from, start_yaw):
        self.pieces = pieces
        self.t_begin, self.timescale, self.reversed = t, timescale, reversed_
        self.shift, self.shift_yaw = np.zeros(3), 0.0
        self.state = self.FLYING
        first = self.eval(t)
        if relative:                         # plan_start_trajectory: the shift of the unrotated start, then the
            self.shift = np.asarray(start_from, dtype=float) - first.pos     # rotation (relative yaw only with
            if relative_yaw:                                                 # a relative position, as there)
                self.shift_yaw = _wrap(_wrap(start_yaw) - _wrap(first.yaw))
        return 0


# ---------------------------------------------------------------------------------------------------------------
# The service
# ---------------------------------------------------------------------------------------------------------------
class HighLevelCommander:
    """Port 8: `handle`; `setpoint` is its 100 Hz tick. Holds the planner, the trajectory definitions and the
    position it starts from (the state it was last told, or its own goal); reads the trajectory memory."""

    def __init__(self, send, veh, memory):
        self.send = send
        self.veh = veh
        self.memory = memory
        self.planner = Planner()
        self.hl_pos, self.hl_vel, self.hl_yaw = np.zeros(3), np.zeros(3), 0.0
        self.traj_defs: dict = {}            # id -> (type, offset, n_pieces)

    def stop(self) -> None:
        """crtpCommanderHighLevelStop: the planner idle."""
        self.planner.state = Planner.IDLE

    def tell_state(self) -> None:
        """crtpCommanderHighLevelTellState: start the next plan from the vehicle's estimate."""
        st = self.veh.ctx.state
        self.hl_pos = np.array([st.position.x, st.position.y, st.position.z])
        self.hl_vel = np.array([st.velocity.x, st.velocity.y, st.velocity.z])
        self.hl_yaw = math.radians(st.attitude.yaw)

    def handle(self, ch, data):
        if ch != 0:
            raise Malformed("high-level commander channel")
        cmd, body = data[0], data[1:]
        t = self.veh.t
        pl = self.planner
        ret = 0
        if cmd == 0:                                                       # set group mask (all groups here)
            struct.unpack("<B", body)
        elif cmd in (7, 8):                                                # takeoff 2, land 2
            _, height, yaw, use_current, duration = struct.unpack("<Bff?f", body)
            if not (duration > 0 and math.isfinite(duration) and math.isfinite(height)):
                raise Malformed(f"takeoff/land duration {duration}, height {height}")
            hover_yaw = self.hl_yaw if use_current else yaw
            ret = pl.takeoff_or_land(t, self.hl_pos, self.hl_yaw, height, hover_yaw, duration, landing=cmd == 8)
        elif cmd == 3:                                                     # stop
            struct.unpack("<B", body)
            self.stop()
        elif cmd in (4, 12):
            if cmd == 4:
                _, rel, x, y, z, yaw, duration = struct.unpack("<BBfffff", body)
                linear = 0
            else:
                _, rel, linear, x, y, z, yaw, duration = struct.unpack("<BBBfffff", body)
            if not (duration > 0 and all(math.isfinite(v) for v in (x, y, z, yaw, duration))):
                raise Malformed("go to: non-finite target or duration <= 0")
            cur = pl.current_goal(t) if pl.state in (pl.FLYING, pl.LANDING) else None
            if cur is None:
                cur = Eval(self.hl_pos.copy(), self.hl_vel.copy(), np.zeros(3), np.zeros(3), self.hl_yaw, 0.0)
            ret = pl.go_to(t, cur, bool(rel), bool(linear), (x, y, z), yaw, duration)
        elif cmd in (5, 13):
            if cmd == 5:
                _, rel, rev, tid, scale = struct.unpack("<BBBBf", body)
                rel_yaw = 0
            else:
                _, rel, rel_yaw, rev, tid, scale = struct.unpack("<BBBBBf", body)
            d = self.traj_defs.get(tid)
            if d is None or d[0] != 0 or not (scale > 0 and math.isfinite(scale)):
                ret = errno.ENOEXEC if d is None or d[0] != 0 else errno.EINVAL
            else:
                pieces = self._pieces(d[1], d[2])
                ret = pl.start_trajectory(t, pieces, scale, bool(rev), bool(rel), bool(rel_yaw), self.hl_pos,
                                          self.hl_yaw)
        elif cmd == 6:                                                     # define trajectory
            tid, loc, ttype, offset, n = struct.unpack("<BBBIB", body)
            if tid >= NUM_TRAJECTORY_DEFINITIONS:
                ret = errno.ENOEXEC
            elif loc != 1 or ttype != 0:
                ret = errno.ENOEXEC                                        # memory, uncompressed poly4d only
            elif offset + n * POLY4D_BYTES > TRAJECTORY_MEMORY_SIZE or n == 0:
                ret = errno.ENOMEM                                         # does not fit the memory
            else:
                self.traj_defs[tid] = (ttype, offset, n)
        else:
            ret = errno.ENOEXEC
            log.warning("high-level command %d not served", cmd)
        self.send(PORT_HL, 0, bytes([cmd]) + (data[1:3] + b"\0\0")[:2] + bytes([ret & 0xFF]))

    def _pieces(self, offset: int, n: int) -> list:
        mem = self.memory.traj_mem
        out = []
        for i in range(n):
            vals = struct.unpack("<33f", mem[offset + i * POLY4D_BYTES: offset + (i + 1) * POLY4D_BYTES])
            coef = np.array(vals[:32], dtype=float).reshape(4, 8)
            out.append((float(vals[32]), coef))
        if not all(d > 0 and math.isfinite(d) for d, _ in out) or not all(np.all(np.isfinite(c)) for _, c in out):
            raise Malformed("trajectory memory holds a piece with a bad duration or coefficient")
        return out

    def setpoint(self) -> dict | None:
        """crtpCommanderHighLevelGetSetpoint at 100 Hz: the planner's goal, the null setpoint when idle, None
        when disabled (the vehicle's estimate told it in both)."""
        pl = self.planner
        if pl.state in (pl.IDLE, pl.DISABLED):
            self.tell_state()
            return null_setpoint() if pl.state == pl.IDLE else None
        ev = pl.current_goal(self.veh.t)
        sp = null_setpoint()
        sp["mode"] = {"x": "abs", "y": "abs", "z": "abs", "yaw": "abs"}
        sp["position"], sp["velocity"] = tuple(ev.pos), tuple(ev.vel)
        sp["acceleration"], sp["jerk"] = tuple(ev.acc), tuple(ev.jerk)
        sp["attitude"] = (0.0, 0.0, math.degrees(ev.yaw))
        # attitudeRate.roll / .pitch: pptraj.c's omega.x, omega.y of the flat outputs (crtp_commander_high_level.c)
        wx, wy = body_rate_feedforward(ev.acc[None, :], ev.jerk[None, :], np.array([ev.yaw]))[0]
        sp["attitudeRate"] = (math.degrees(wx), math.degrees(wy), math.degrees(ev.yaw_rate))
        self.hl_pos, self.hl_vel, self.hl_yaw = ev.pos.copy(), ev.vel.copy(), ev.yaw
        return sp
