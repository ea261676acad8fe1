"""Reference trajectories: the flat output z = [x, y, z, q3] of (15) and its derivatives up to snap.

Every trajectory is evaluated analytically (no numerical differentiation): position in m, velocity m/s,
acceleration m/s^2, jerk m/s^3, snap m/s^4, yaw in rad with its first two derivatives (rad/s, rad/s^2).

* `paper_scenario()`: Section 4.2 of the paper. Straight lines between the waypoints, each timed by the unique
  degree-9 polynomial with zero velocity, acceleration, jerk and snap at both ends, so the reference is continuous
  through snap (the paper does not say how it timed its lines; it used Yalmip/MPT).
* `FigureEight`: x = cx + 1.0 sin(phi), y = cy + 0.5 sin(2 phi), z = 1.0 m, yaw 0, phi' rising from 0 to 2 pi / T
  over one period with the same degree-9 smooth step, then three full-speed laps (scored).
* `Poly7Trajectory`: the Crazyflie high-level commander's piecewise polynomials (pieces of degree 7 in local time,
  8 ascending coefficients for each of x, y, z, yaw, plus a duration), read from and written to the 33-column CSV
  `duration,x^0..x^7,y^0..y^7,z^0..z^7,yaw^0..yaw^7` that cflib uploads.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# s(tau) = 126 tau^5 - 420 tau^6 + 540 tau^7 - 315 tau^8 + 70 tau^9: the unique degree-9 polynomial with s(0)=0,
# s(1)=1 and zero derivatives 1..4 at both ends (ascending coefficients).
SMOOTHSTEP9 = np.array([0, 0, 0, 0, 0, 126, -420, 540, -315, 70], dtype=float)
N_DERIV = 5   # value, first .. fourth derivative (position .. snap)

# The Crazyflie's trajectory memory holds 4096 bytes = 31 pieces of 132 bytes (crazyflie-firmware
# src/modules/src/crtp_commander_high_level.c, TRAJECTORY_MEMORY_SIZE; poly4d = 4 x 8 floats + duration).
CF_MAX_PIECES = 31


@dataclass
class RefSample:
    """Reference at times t (N,): pos/vel/acc/jerk/snap (N, 3) in m, m/s, ..., m/s^4; yaw (N, 3): rad, rad/s,
    rad/s^2."""
    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray
    snap: np.ndarray
    yaw: np.ndarray

    def derivs(self) -> np.ndarray:
        """(5, N, 3): position .. snap."""
        return np.stack([self.pos, self.vel, self.acc, self.jerk, self.snap])

    def row(self, i: int) -> "RefSample":
        return RefSample(*(np.asarray(a[i:i + 1]) for a in
                           (self.t, self.pos, self.vel, self.acc, self.jerk, self.snap, self.yaw)))


def _poly_derivs(coef: np.ndarray, x: np.ndarray, nder: int) -> np.ndarray:
    """Values and derivatives 0..nder-1 of the ascending polynomial `coef` at x: shape (nder, len(x))."""
    out = np.empty((nder, x.size))
    c = np.asarray(coef, dtype=float)
    for k in range(nder):
        out[k] = np.polynomial.polynomial.polyval(x, c) if c.size else 0.0
        c = np.polynomial.polynomial.polyder(c) if c.size > 1 else np.zeros(1)
    return out


def smoothstep9(tau, nder: int = N_DERIV) -> np.ndarray:
    """s(tau) and its derivatives w.r.t. tau, with tau clamped to [0, 1] (derivatives vanish outside)."""
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    tc = np.clip(tau, 0.0, 1.0)
    out = _poly_derivs(SMOOTHSTEP9, tc, nder)
    outside = (tau < 0.0) | (tau > 1.0)
    out[1:, outside] = 0.0
    return out


class Trajectory:
    """Base class. Subclasses implement `_derivs(t) -> (5, N, 3)` and `_yaw(t) -> (N, 3)`."""
    name = "trajectory"
    duration = 0.0                 # s
    score_window = (0.0, 0.0)      # s: the interval the metrics are computed over

    def sample(self, t) -> RefSample:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        d = self._derivs(t)
        return RefSample(t, d[0], d[1], d[2], d[3], d[4], self._yaw(t))

    def _yaw(self, t: np.ndarray) -> np.ndarray:
        return np.zeros((t.size, 3))

    def start_position(self) -> np.ndarray:
        return self.sample(0.0).pos[0]


@dataclass
class Segment:
    t0: float          # s
    t1: float          # s
    p0: np.ndarray     # m
    p1: np.ndarray     # m


class WaypointTrajectory(Trajectory):
    """Hold / straight-line moves between waypoints, each move timed by the degree-9 smooth step."""

    def __init__(self, segments: list[Segment], duration: float, name: str = "waypoints"):
        self.segments = segments
        self.duration = float(duration)
        self.name = name
        self.score_window = (0.0, self.duration)

    def _derivs(self, t):
        out = np.zeros((N_DERIV, t.size, 3))
        first = self.segments[0]
        out[0] = first.p0
        for seg in self.segments:
            D = seg.t1 - seg.t0
            after = t >= seg.t1
            out[0][after] = seg.p1
            inside = (t >= seg.t0) & (t < seg.t1)
            if not inside.any():
                continue
            s = smoothstep9((t[inside] - seg.t0) / D)
            dp = np.asarray(seg.p1) - np.asarray(seg.p0)
            for k in range(N_DERIV):
                out[k][inside] = (np.asarray(seg.p0) if k == 0 else 0.0) + np.outer(s[k] / D**k, dp)
        return out


PAPER_P0 = np.array([1.8, 2.27, 0.6])   # m, t = 0
PAPER_P1 = np.array([2.9, 3.0, 1.2])    # m, hover for 6 s <= t <= 14 s
PAPER_P2 = np.array([3.6, 2.0, 0.6])    # m, t = 20 s
PAPER_PUSH_TIMES = (8.11, 8.57, 14.19)  # s, Section 4.3


def paper_scenario() -> WaypointTrajectory:
    """Section 4.2: [1.8, 2.27, 0.6] (t=0) -> hover [2.9, 3, 1.2] (6..14 s) -> [3.6, 2, 0.6] (t=20 s), q3_r = 0."""
    return WaypointTrajectory([Segment(0.0, 6.0, PAPER_P0, PAPER_P1), Segment(14.0, 20.0, PAPER_P1, PAPER_P2)],
                              duration=20.0, name="paper")


def _sin_chain(g: np.ndarray) -> np.ndarray:
    """Derivatives 0..4 of sin(g(t)) from those of g (Faa di Bruno), g shape (5, N)."""
    s, c = np.sin(g[0]), np.cos(g[0])
    g1, g2, g3, g4 = g[1], g[2], g[3], g[4]
    f = (s, c, -s, -c, s)   # sin, sin', sin'', sin''', sin''''
    return np.stack([
        s,
        f[1] * g1,
        f[2] * g1**2 + f[1] * g2,
        f[3] * g1**3 + 3 * f[2] * g1 * g2 + f[1] * g3,
        f[4] * g1**4 + 6 * f[3] * g1**2 * g2 + f[2] * (3 * g2**2 + 4 * g1 * g3) + f[1] * g4,
    ])


class FigureEight(Trajectory):
    """x = cx + ax sin(phi), y = cy + ay sin(2 phi), z = z0, yaw 0; phi' = (2 pi / T) s(t / T_ramp) (smooth ramp-in
    from hover over one period), then `laps` laps at full speed; scored over the full-speed laps."""

    def __init__(self, period: float = 6.0, laps: int = 3, ax: float = 1.0, ay: float = 0.5,
                 center=(0.0, 0.0, 1.0), ramp: float | None = None):
        self.period = float(period)          # s
        self.ramp = float(period if ramp is None else ramp)   # s
        self.laps = int(laps)
        self.ax, self.ay = float(ax), float(ay)               # m
        self.center = np.asarray(center, dtype=float)         # m
        self.duration = self.ramp + self.laps * self.period
        self.score_window = (self.ramp, self.duration)
        self.name = f"figure8_T{self.period:g}"

    def phase(self, t: np.ndarray) -> np.ndarray:
        """phi (rad) and its derivatives 1..4: shape (5, N)."""
        w0 = 2 * math.pi / self.period
        Tr = self.ramp
        out = np.zeros((N_DERIV, t.size))
        tau = t / Tr
        ramp = tau < 1.0
        s = smoothstep9(tau[ramp])
        # integral of s from 0 to tau: ascending coefficients of S = int s
        S = np.polynomial.polynomial.polyint(SMOOTHSTEP9)
        out[0, ramp] = w0 * Tr * np.polynomial.polynomial.polyval(np.clip(tau[ramp], 0, 1), S)
        out[1, ramp] = w0 * s[0]
        for k in range(2, N_DERIV):
            out[k, ramp] = w0 * s[k - 1] / Tr ** (k - 1)
        full = ~ramp
        out[0, full] = w0 * Tr * 0.5 + w0 * (t[full] - Tr)      # int_0^1 s = 1/2
        out[1, full] = w0
        return out

    def _derivs(self, t):
        ph = self.phase(t)
        out = np.zeros((N_DERIV, t.size, 3))
        out[:, :, 0] = self.ax * _sin_chain(ph)
        out[:, :, 1] = self.ay * _sin_chain(2 * ph)
        out[0] += self.center
        return out


# ----------------------------------------------------------------------------------------------------------------
# Crazyflie high-level commander polynomials
# ----------------------------------------------------------------------------------------------------------------
CSV_HEADER = (["Duration"] + [f"x^{i}" for i in range(8)] + [f"y^{i}" for i in range(8)]
              + [f"z^{i}" for i in range(8)] + [f"yaw^{i}" for i in range(8)])


@dataclass
class Poly7Trajectory(Trajectory):
    """Pieces of degree 7 in local time: durations (P,) in s, coef (P, 4, 8) ascending for x, y, z (m) and yaw
    (rad). After the last piece the vehicle holds the final position (derivatives zero), like the commander."""
    durations: np.ndarray
    coef: np.ndarray
    name: str = "poly7"
    starts: np.ndarray = field(init=False)

    def __post_init__(self):
        self.durations = np.asarray(self.durations, dtype=float).reshape(-1)
        self.coef = np.asarray(self.coef, dtype=float).reshape(-1, 4, 8)
        if self.durations.size != self.coef.shape[0] or self.durations.size == 0:
            raise ValueError("need one duration per piece and at least one piece")
        if not np.all(np.isfinite(self.durations)) or np.any(self.durations <= 0):
            raise ValueError("piece durations must be finite and > 0 s")
        if not np.all(np.isfinite(self.coef)):
            raise ValueError("non-finite polynomial coefficient")
        self.starts = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        self.duration = float(np.sum(self.durations))
        self.score_window = (0.0, self.duration)

    # d^k/dtau^k tau^j = j!/(j-k)! tau^(j-k): the factor of each coefficient j in derivative k (0 for j < k)
    _FAC = np.array([[math.perm(j, k) if j >= k else 0 for j in range(8)] for k in range(N_DERIV)], dtype=float)

    def _eval(self, t: np.ndarray) -> np.ndarray:
        """(5, N, 4): derivatives 0..4 of x, y, z, yaw (the powers of the local time computed once, shifted for
        each derivative)."""
        tc = np.clip(t, 0.0, self.duration)
        idx = np.clip(np.searchsorted(self.starts, tc, side="right") - 1, 0, len(self.durations) - 1)
        tau = tc - self.starts[idx]
        c = self.coef[idx]                                 # (N, 4, 8)
        powers = np.cumprod(np.column_stack([np.ones_like(tau)] + [tau] * 7), axis=1)   # tau^0 .. tau^7
        out = np.empty((N_DERIV, t.size, 4))
        shifted = np.zeros((t.size, 8))
        for k in range(N_DERIV):
            shifted[:, k:] = powers[:, :8 - k] * self._FAC[k, k:]
            shifted[:, :k] = 0.0
            out[k] = np.einsum("nij,nj->ni", c, shifted)
        beyond = t > self.duration
        out[1:, beyond] = 0.0
        return out

    def sample(self, t) -> RefSample:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        d = self._eval(t)                                  # once for the position and the yaw
        return RefSample(t, d[0, :, :3], d[1, :, :3], d[2, :, :3], d[3, :, :3], d[4, :, :3], d[:3, :, 3].T.copy())

    def _derivs(self, t):
        return self._eval(t)[:, :, :3]

    def _yaw(self, t):
        return self._eval(t)[:3, :, 3].T

    # -- CSV -------------------------------------------------------------------------------------------------
    @classmethod
    def read_csv(cls, path, name: str | None = None) -> "Poly7Trajectory":
        """Read the 33-column CSV, checking every cell: fields separated by ',' (a ';', tab or space separator is
        named), 33 numbers a row (a trailing ',' is allowed), all finite, durations > 0 s. Only the first row may be
        a header (no number in it); '#' lines are comments (numpy.savetxt's header). Every refusal is a
        flatquat.validate.InputError naming `file:row:column`."""
        rows = _read_piece_rows(path)
        arr = np.array(rows)
        traj = cls(arr[:, 0], arr[:, 1:].reshape(-1, 4, 8), name=name or Path(path).stem)   # the file's stem
        traj.source = str(path)
        return traj

    def write_csv(self, path) -> None:
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_HEADER)
            for d, c in zip(self.durations, self.coef):
                w.writerow([repr(float(d))] + [repr(float(v)) for v in c.reshape(-1)])

    @classmethod
    def from_trajectory(cls, traj: Trajectory, piece_duration: float) -> "Poly7Trajectory":
        """Degree-7 Hermite pieces matching position, velocity, acceleration and jerk of `traj` at every piece
        boundary (8 conditions for 8 coefficients), so the result is C3 and exact at the knots."""
        n = max(1, int(round(traj.duration / piece_duration)))
        edges = np.linspace(0.0, traj.duration, n + 1)
        ref = traj.sample(edges)
        d = np.stack([ref.pos, ref.vel, ref.acc, ref.jerk])             # (4, n+1, 3)
        yaw = np.stack([ref.yaw[:, 0], ref.yaw[:, 1], ref.yaw[:, 2], np.zeros(n + 1)])   # yaw jerk unknown: 0
        allv = np.concatenate([d, yaw[:, :, None]], axis=2)             # (4, n+1, 4)
        durations = np.diff(edges)
        coef = np.zeros((n, 4, 8))
        for p in range(n):
            D = durations[p]
            A = np.zeros((8, 8))
            for k in range(4):
                A[k, k] = math.factorial(k)
                for jj in range(k, 8):
                    A[4 + k, jj] = math.perm(jj, k) * D ** (jj - k)
            rhs = np.concatenate([allv[:, p, :], allv[:, p + 1, :]], axis=0)   # (8, 4)
            coef[p] = np.linalg.solve(A, rhs).T
        return cls(durations, coef, name=f"{traj.name}_poly7")


class Hover(Trajectory):
    """Hold `position` (m) at yaw 0 for `duration` s, scored after the first `settle` s."""

    def __init__(self, position=(0.0, 0.0, 1.0), duration: float = 10.0, settle: float = 2.0):
        self.position = np.asarray(position, dtype=float)
        self.duration = float(duration)
        self.score_window = (float(settle), self.duration)
        self.name = "hover"

    def _derivs(self, t):
        out = np.zeros((N_DERIV, t.size, 3))
        out[0] = self.position
        return out


class RawStep(Trajectory):
    """A raw position step (no feed-forward: velocity, acceleration and their rates stay 0): hold `start` (m) until
    `t_step` s, then `start + step` (m) to `duration` s; scored from `settle` s after the step (the RMS figures are
    of the settled flight; the step itself is measured by sim.targets.step_figures: undershoot, lowest altitude,
    settling time). The default, 2 m down from 2.3 m to 0.3 m above the floor, settled after 3 s, is the case
    "2 m raw step down" of the robust profile's targets (studies/targets.py)."""

    def __init__(self, start=(0.0, 0.0, 2.3), step=(0.0, 0.0, -2.0), t_step: float = 3.0, duration: float = 9.0,
                 settle: float = 3.0):
        self.start = np.asarray(start, dtype=float)
        self.step = np.asarray(step, dtype=float)
        self.t_step = float(t_step)
        self.duration = float(duration)
        self.score_window = (self.t_step + float(settle), self.duration)
        self.name = "step"

    def _derivs(self, t):
        out = np.zeros((N_DERIV, t.size, 3))
        out[0] = self.start + np.where(np.asarray(t)[:, None] >= self.t_step, 1.0, 0.0) * self.step
        return out


SCENARIOS = ("paper", "figure8", "hover", "step")   # the named scenarios of make_trajectory

CSV_COLUMNS = 33


def _read_piece_rows(path) -> list[list[float]]:
    """The rows of numbers of a trajectory CSV (see Poly7Trajectory.read_csv)."""
    from pathlib import Path

    from flatquat.validate import InputError
    p = Path(path)
    if not p.exists():
        raise InputError("no such file", path)
    if p.is_dir():
        raise InputError("is a directory, not a trajectory file", path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError("not a text file (cannot be read as UTF-8)", path) from None
    except OSError as e:
        raise InputError(e.strerror or str(e), path) from None
    rows, header_seen, first = [], False, True
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if "," not in stripped:
            for sep, what in ((";", "';' (semicolons)"), ("\t", "tabs"), (" ", "spaces")):
                if sep in stripped:
                    raise InputError(f"fields separated by {what}: a Crazyflie trajectory CSV separates them "
                                     "by ','", path, lineno)
        elif ";" in stripped:
            raise InputError("';' in a row: a Crazyflie trajectory CSV separates fields by ',' and writes "
                             "decimals with '.'", path, lineno)
        cells = [c.strip() for c in stripped.split(",")]
        while cells and cells[-1] == "":
            cells.pop()                                       # a trailing ',' (crazyswarm's files have one)
        values = []
        for col, c in enumerate(cells, start=1):
            try:
                values.append(float(c))
            except ValueError:
                values.append(None)
        if first and all(v is None for v in values):          # the header: the first row, no number in it
            first, header_seen = False, True
            continue
        first = False
        for col, (c, v) in enumerate(zip(cells, values), start=1):
            if v is None:
                raise InputError("empty cell" if c == "" else f"{c!r} is not a number"
                                 + ("" if rows or header_seen else " (only a header without numbers may "
                                    "precede the pieces)"), path, lineno, col)
        if len(values) != CSV_COLUMNS:
            hint = (" (t,x,y,z[,yaw] waypoints? `flatquat trajectory` makes pieces of them)"
                    if 3 <= len(values) <= 5 else "")
            raise InputError(f"{len(values)} columns, a piece has {CSV_COLUMNS}: the duration, then 8 ascending "
                             f"coefficients each of x, y, z and yaw{hint}", path, lineno)
        for col, (c, v) in enumerate(zip(cells, values), start=1):
            if not math.isfinite(v):
                raise InputError(f"{c!r} is not finite", path, lineno, col)
        if values[0] <= 0.0:
            raise InputError(f"piece duration {cells[0]} s: must be > 0", path, lineno, 1)
        rows.append(values)
    if not rows:
        raise InputError("a header and no pieces" if header_seen else "empty file: no pieces", path)
    return rows


# ----------------------------------------------------------------------------------------------------------------
# The Crazyflie's conventions (crtp_commander_high_level.c, pptraj.c): take-off, relative start, time scale
# ----------------------------------------------------------------------------------------------------------------
# s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7: the degree-7 rest-to-rest step of the commander's takeoff and
# go_to (piecewise_plan_7th_order_no_jerk: zero velocity, acceleration and jerk at both ends).
SMOOTHSTEP7 = np.array([0, 0, 0, 0, 35, -84, 70, -20], dtype=float)
HOVER_POINT = (0.0, 0.0, 1.0)     # m: where a relative trajectory starts without --takeoff (cflib's and crazyswarm2's
                                  # examples take off to 1 m, then start_trajectory(relative=True))
TAKEOFF_HOLD = 1.0                # s of hover between the end of the take-off and the trajectory's start


class Flown(Trajectory):
    """A trajectory as the high-level commander flies it: `base` time-scaled by `timescale` (start_trajectory's
    time scale: piece durations times the factor, so > 1 is slower; x(t) = base(t / timescale)), shifted by `shift`
    (m; relative=True: the start moved onto the hover point), after an optional take-off: from `ground` (m) straight
    up to `ground + (0, 0, height)` in `takeoff_duration` s by SMOOTHSTEP7, then TAKEOFF_HOLD s of hover, at the
    base's start yaw. Scored over the base's score window, time-scaled and shifted by the take-off."""

    def __init__(self, base: Trajectory, shift=(0.0, 0.0, 0.0), timescale: float = 1.0, takeoff: dict | None = None,
                 relative: bool = False):
        self.base = base
        self.shift = np.asarray(shift, dtype=float)
        self.timescale = float(timescale)
        self.relative = bool(relative)
        self.takeoff = dict(takeoff) if takeoff else None     # {"ground": (3,), "height": m, "duration": s}
        self.t0 = (self.takeoff["duration"] + TAKEOFF_HOLD) if self.takeoff else 0.0
        self.duration = self.t0 + self.timescale * base.duration
        w0, w1 = base.score_window
        self.score_window = (self.t0 + self.timescale * w0, self.t0 + self.timescale * w1)
        self.name = base.name
        self.source = getattr(base, "source", None)

    def knots(self) -> np.ndarray:
        """Times where a piece ends and the next begins (s): the take-off's end, the trajectory's start, the base's
        own knots."""
        inner = self.t0 + self.timescale * np.asarray(_knots(self.base), dtype=float)
        pre = [self.takeoff["duration"], self.t0] if self.takeoff else []
        return np.concatenate([pre, inner])

    def _split(self, t):
        return t < self.t0, (t - self.t0) / self.timescale

    def _both(self, t):
        """(derivatives (5, N, 3), yaw (N, 3)) at t, from one sample of the base."""
        pre, tb = self._split(t)
        out = np.zeros((N_DERIV, t.size, 3))
        yaw = np.zeros((t.size, 3))
        post = ~pre
        if post.any():
            r = self.base.sample(tb[post])
            d = r.derivs()
            for k in range(N_DERIV):
                out[k][post] = d[k] / self.timescale ** k
            out[0][post] += self.shift
            yaw[post] = r.yaw / self.timescale ** np.arange(3)
        if pre.any():
            g = np.asarray(self.takeoff["ground"], dtype=float)
            D, h = self.takeoff["duration"], self.takeoff["height"]
            s = _poly_derivs(SMOOTHSTEP7, np.clip(t[pre] / D, 0.0, 1.0), N_DERIV)
            s[1:, t[pre] >= D] = 0.0
            out[0][pre] = g
            for k in range(N_DERIV):
                out[k][pre, 2] += h * s[k] / D ** k
            yaw[pre, 0] = self.base.sample(0.0).yaw[0, 0]
        return out, yaw

    def sample(self, t) -> RefSample:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        d, yaw = self._both(t)
        return RefSample(t, d[0], d[1], d[2], d[3], d[4], yaw)

    def _derivs(self, t):
        return self._both(t)[0]

    def _yaw(self, t):
        return self._both(t)[1]


def _knots(traj: Trajectory):
    if isinstance(traj, Flown):
        return traj.knots()
    if isinstance(traj, Poly7Trajectory):
        return traj.starts[1:]
    return []


def fly_as_crazyflie(base: Trajectory, relative: bool, timescale: float = 1.0, takeoff: float | None = None,
                     takeoff_duration: float = 2.0, hover_point=HOVER_POINT) -> Trajectory:
    """`base` as the high-level commander flies it (Flown); `base` itself when nothing changes it.

    relative (start_trajectory(relative=True)): shifted to start at the hover point, `hover_point` or, after a
    take-off, (x, y, takeoff) of the ground point below it. absolute: as written; a take-off then starts on the
    ground below the trajectory's first point and rises to `takeoff` m (a different height than the trajectory's
    start is a jump, as on the vehicle: the checks name it)."""
    if not relative and timescale == 1.0 and takeoff is None:
        return base
    start = base.start_position()
    if relative:
        hp = np.array(hover_point, dtype=float)
        if takeoff is not None:
            hp[2] = takeoff
        shift, ground = hp - start, np.array([hp[0], hp[1], 0.0])
    else:
        shift, ground = np.zeros(3), np.array([start[0], start[1], 0.0])
    to = None if takeoff is None else {"ground": ground, "height": float(takeoff), "duration": float(takeoff_duration)}
    return Flown(base, shift=shift, timescale=timescale, takeoff=to, relative=relative)


def make_trajectory(scenario: str = "paper", period: float = 6.0, csv_path: str | None = None) -> Trajectory:
    if csv_path:
        return Poly7Trajectory.read_csv(csv_path)
    if scenario == "hover":
        return Hover()
    if scenario == "paper":
        return paper_scenario()
    if scenario == "figure8":
        return FigureEight(period=period)
    if scenario == "step":
        return RawStep()
    raise ValueError(f"unknown scenario {scenario!r}")
