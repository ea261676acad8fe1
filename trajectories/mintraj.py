"""Minimum-snap trajectories for the Crazyflie's high-level commander: waypoints -> degree-7 pieces.

* `read_waypoints(path)`: a CSV of `t,x,y,z[,yaw]` (a header row is optional; a header may name the columns in
  any order) or uav_trajectories' waypoint file (`genTrajectory -i waypoints.csv`: `x,y,z` per row, no times, no
  header). Every refusal is one `WaypointError` line `<file>:<row>:<column>: <what>` (rows and columns from 1).
* `min_snap(times, values)`: the piecewise degree-7 polynomial through the waypoints at the given times that
  minimises the integral of the squared snap, continuous through snap at the knots, at rest at both ends
  (velocity, acceleration and jerk zero). Its optimality conditions make it C6 at the interior knots (the
  Euler-Lagrange equation of int snap^2 is x^(8) = 0 on each piece with x^(5), x^(6) continuous where only the
  position is fixed): tests/test_mintraj.py checks both that and that no admissible perturbation lowers the cost.
* `fit_pieces(traj, pieces)`: any `Trajectory` (the scenarios, a min-snap trajectory with too many pieces for the
  Crazyflie's memory) as a chosen number of equal pieces: least squares on dense samples, continuous through snap,
  the source's position, velocity, acceleration and jerk kept at both ends.
* `allocate_times(waypoints, limits, plant)`: time allocation that respects the vehicle's limits: a first guess
  from the speed and acceleration limits, then every duration stretched by one factor until the feasibility report
  (`metrics.feasibility`: the exact flat inputs, per-motor thrusts through the Crazyflie allocation) is inside the
  motor headroom, the controller's tilt limit (`design.TILT_MAX`) and the body-rate limit.

Linear algebra only (NumPy): each problem is an equality-constrained least-squares problem solved through its KKT
system. Every piece is written in normalised time tau = t / D in [0, 1] while it is solved (conditioning), then
converted to the commander's ascending coefficients in local time t (x(t) = sum c_j t^j, t in [0, D], s).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flatquat.validate import InputError

from flatquat.trajectories.trajectory import CF_MAX_PIECES, Poly7Trajectory, Trajectory

DEG = 7                  # polynomial degree of the commander's pieces
NC = DEG + 1             # coefficients per piece and axis
SNAP = 4                 # the derivative whose square is minimised
CONT = 4                 # continuity at the knots: derivatives 0..CONT (through snap)


class WaypointError(InputError):
    """A waypoint file or a trajectory request that cannot be used: one line naming the file, row and column
    (flatquat.validate's InputError with the whole line as its text)."""


# ----------------------------------------------------------------------------------------------------------------
# waypoint files
# ----------------------------------------------------------------------------------------------------------------
@dataclass
class Waypoints:
    pos: np.ndarray                      # (N, 3) m
    t: np.ndarray | None = None          # (N,) s, strictly increasing from t[0]; None: to be allocated
    yaw: np.ndarray | None = None        # (N,) rad (unwrapped); None: yaw 0
    source: str = "waypoints"
    fmt: str = ""                        # which layout was read
    warnings: list = field(default_factory=list)   # what the file's values suggest was meant otherwise

    def __len__(self):
        return self.pos.shape[0]

    def distances(self, traj: Trajectory, times) -> np.ndarray:
        """(N,) m: how far `traj` passes from each waypoint at its (allocated) time."""
        return np.linalg.norm(traj.sample(np.asarray(times, dtype=float)).pos - self.pos, axis=1)


_NAMES = {"t": "t", "time": "t", "x": "x", "y": "y", "z": "z", "yaw": "yaw"}


def read_waypoints(path) -> Waypoints:
    """Waypoints from `t,x,y,z[,yaw]` (optional header, or a header naming the columns) or from uav_trajectories'
    3-column `x,y,z` file. Raises WaypointError `<file>:<row>:<column>: <what>`."""
    path = Path(path)
    name = str(path)
    if path.is_dir():
        raise WaypointError(f"{name}: is a directory, not a waypoint file")
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise WaypointError(f"{name}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise WaypointError(f"{name}: cannot be read ({e.__class__.__name__})") from None
    rows = [(i + 1, rec) for i, rec in enumerate(csv.reader(text.splitlines()))]
    rows = [(r, [c.strip() for c in rec]) for r, rec in rows if any(c.strip() for c in rec)]
    if not rows:
        raise WaypointError(f"{name}: empty file: expected rows t,x,y,z[,yaw] or x,y,z")
    header = None
    first_r, first = rows[0]
    if len(first) == 1 and any(s in first[0] for s in (";", "\t")):
        raise WaypointError(f"{name}:{first_r}:1: the separator must be ',' (found "
                            f"{'; ' if ';' in first[0] else 'a tab'})")
    if all(not _is_number(c) for c in first):
        header = [c.lower() for c in first]
        rows = rows[1:]
        bad = [j for j, c in enumerate(header) if c not in _NAMES]
        if bad:
            raise WaypointError(f"{name}:{first_r}:{bad[0] + 1}: unknown column {first[bad[0]]!r} "
                                "(t, x, y, z, yaw)")
        cols = [_NAMES[c] for c in header]
        if len(set(cols)) != len(cols) or not {"x", "y", "z"} <= set(cols):
            raise WaypointError(f"{name}:{first_r}:1: the header must name x, y, z once each (and t, yaw)")
        if not rows:
            raise WaypointError(f"{name}: a header and no waypoints")
    ncol = len(rows[0][1]) if header is None else len(header)
    if header is None:
        layouts = {3: ["x", "y", "z"], 4: ["t", "x", "y", "z"], 5: ["t", "x", "y", "z", "yaw"]}
        if ncol not in layouts:
            raise WaypointError(f"{name}:{rows[0][0]}:1: {ncol} columns: expected 3 (x,y,z, uav_trajectories), "
                                "4 (t,x,y,z) or 5 (t,x,y,z,yaw)")
        cols = layouts[ncol]
    vals = np.empty((len(rows), ncol))
    for k, (r, rec) in enumerate(rows):
        if len(rec) != ncol:
            raise WaypointError(f"{name}:{r}:{min(len(rec), ncol) + 1}: {len(rec)} columns, expected {ncol}")
        for j, c in enumerate(rec):
            try:
                v = float(c)
            except ValueError:
                raise WaypointError(f"{name}:{r}:{j + 1}: not a number: {c!r}") from None
            if not math.isfinite(v):
                raise WaypointError(f"{name}:{r}:{j + 1}: not finite: {c!r}")
            vals[k, j] = v
    if vals.shape[0] < 2:
        raise WaypointError(f"{name}: one waypoint: need at least two")
    col = {c: vals[:, j] for j, c in enumerate(cols)}
    t = col.get("t")
    if t is not None:
        d = np.diff(t)
        if np.any(d <= 0):
            k = int(np.argmax(d <= 0)) + 1
            raise WaypointError(f"{name}:{rows[k][0]}:{cols.index('t') + 1}: time {t[k]:g} s does not increase "
                                f"(previous {t[k - 1]:g} s)")
        t = t - t[0]
    warnings = []
    if "yaw" in col and np.max(np.abs(col["yaw"])) > 2 * math.pi:     # more than a turn at one waypoint
        k = int(np.argmax(np.abs(col["yaw"])))
        big = float(col["yaw"][k])
        warnings.append(f"{name}:{rows[k][0]}:{cols.index('yaw') + 1}: yaw {big:g} rad is more than a turn: it "
                        f"looks like degrees (the waypoints' yaw is in rad; {big:g} deg = {math.radians(big):.4g} "
                        "rad)")
    yaw = np.unwrap(col["yaw"]) if "yaw" in col else None
    fmt = ",".join(cols) + (" (header)" if header else "")
    return Waypoints(np.stack([col["x"], col["y"], col["z"]], axis=1), t, yaw, source=path.stem, fmt=fmt,
                     warnings=warnings)


def _is_number(c: str) -> bool:
    try:
        float(c)
        return True
    except ValueError:
        return False


# ----------------------------------------------------------------------------------------------------------------
# the polynomial algebra (normalised time tau in [0, 1])
# ----------------------------------------------------------------------------------------------------------------
def _row(k: int, tau: float) -> np.ndarray:
    """d^k/dtau^k of [1, tau, ..., tau^7] at tau."""
    out = np.zeros(NC)
    for j in range(k, NC):
        out[j] = math.perm(j, k) * tau ** (j - k)
    return out


def _snap_gram() -> np.ndarray:
    """int_0^1 (d^4/dtau^4 tau^i)(d^4/dtau^4 tau^j) dtau."""
    H = np.zeros((NC, NC))
    for i in range(SNAP, NC):
        for j in range(SNAP, NC):
            H[i, j] = math.perm(i, SNAP) * math.perm(j, SNAP) / (i + j - 2 * SNAP + 1)
    return H


class _Problem:
    """Equality-constrained quadratic problem in the coefficients of P pieces (one axis): the normalised
    coefficients c (P*8,), x(t) on piece p = sum_j c[p, j] ((t - t_p) / D_p)^j."""

    def __init__(self, durations):
        self.D = np.asarray(durations, dtype=float)
        self.P = self.D.size
        self.n = self.P * NC
        self.A, self.b = [], []
        self.H = np.zeros((self.n, self.n))
        self.g = np.zeros(self.n)

    def _sl(self, p):
        return slice(p * NC, (p + 1) * NC)

    def fix(self, p: int, k: int, tau: float, value: float):
        """d^k x/dt^k on piece p at tau equals value (in SI units per s^k)."""
        a = np.zeros(self.n)
        a[self._sl(p)] = _row(k, tau) / self.D[p] ** k
        self.A.append(a)
        self.b.append(value)

    def continuous(self, p: int, k: int):
        """d^k x/dt^k continuous from piece p to p+1."""
        a = np.zeros(self.n)
        a[self._sl(p)] = _row(k, 1.0) / self.D[p] ** k
        a[self._sl(p + 1)] -= _row(k, 0.0) / self.D[p + 1] ** k
        self.A.append(a)
        self.b.append(0.0)

    def add_snap(self, weight: float = 1.0):
        """+ weight * int snap^2 dt = weight * sum_p D_p^-7 c_p' G c_p."""
        G = _snap_gram()
        for p in range(self.P):
            self.H[self._sl(p), self._sl(p)] += weight * G / self.D[p] ** (2 * SNAP - 1)

    def add_fit(self, p: int, taus: np.ndarray, values: np.ndarray, weight: float = 1.0):
        """+ weight * sum (x(tau_s) - value_s)^2 on piece p."""
        F = np.stack([_row(0, float(s)) for s in taus])
        sl = self._sl(p)
        self.H[sl, sl] += weight * F.T @ F
        self.g[sl] += weight * F.T @ values

    def solve(self) -> np.ndarray:
        """argmin c' H c - 2 g' c subject to A c = b, through the KKT system; (P, 8) normalised coefficients."""
        A = np.array(self.A).reshape(-1, self.n)
        b = np.array(self.b)
        m = A.shape[0]
        # equilibrate: every constraint row and the objective to unit size (the D^-k factors span decades)
        rs = np.maximum(np.abs(A).max(axis=1), 1e-300)
        A, b = A / rs[:, None], b / rs
        hs = max(np.abs(self.H).max(), 1e-300)
        K = np.zeros((self.n + m, self.n + m))
        K[:self.n, :self.n] = self.H / hs
        K[:self.n, self.n:] = A.T
        K[self.n:, :self.n] = A
        rhs = np.concatenate([self.g / hs, b])
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:
            raise WaypointError("the trajectory problem is singular (repeated waypoint times?)") from None
        if not np.all(np.isfinite(sol)):
            raise WaypointError("the trajectory problem has no finite solution")
        return sol[:self.n].reshape(self.P, NC)

    def cost(self, c: np.ndarray) -> float:
        """int snap^2 dt of the coefficients c (P, 8) (the H built by add_snap alone)."""
        v = c.reshape(-1)
        return float(v @ self.H @ v)


def _to_local(c: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Normalised coefficients (P, 8) -> the commander's ascending coefficients in local time t = tau D."""
    return c / D[:, None] ** np.arange(NC)[None, :]


def min_snap_axis(durations, values, start=None, end=None) -> np.ndarray:
    """One axis: the minimum-snap degree-7 pieces (P, 8; local-time coefficients) through values (P+1,) at the
    knots, derivatives 1..4 continuous at the interior knots, velocity, acceleration and jerk at both ends given
    by start/end (3,) (default: rest)."""
    D = np.asarray(durations, dtype=float)
    v = np.asarray(values, dtype=float)
    pr = _Problem(D)
    for p in range(pr.P):
        pr.fix(p, 0, 0.0, v[p])
        pr.fix(p, 0, 1.0, v[p + 1])
    for p in range(pr.P - 1):
        for k in range(1, CONT + 1):
            pr.continuous(p, k)
    s = np.zeros(3) if start is None else np.asarray(start, dtype=float)
    e = np.zeros(3) if end is None else np.asarray(end, dtype=float)
    for k in range(1, 4):
        pr.fix(0, k, 0.0, s[k - 1])
        pr.fix(pr.P - 1, k, 1.0, e[k - 1])
    pr.add_snap()
    return _to_local(pr.solve(), D)


def min_snap(times, pos, yaw=None, name: str = "min_snap") -> Poly7Trajectory:
    """Waypoints pos (N, 3) in m at times (N,) in s (yaw (N,) rad, default 0) -> N-1 minimum-snap pieces."""
    t = np.asarray(times, dtype=float)
    D = np.diff(t)
    if D.size < 1 or np.any(D <= 0) or not np.all(np.isfinite(D)):
        raise WaypointError("waypoint times must be finite and strictly increasing")
    pos = np.asarray(pos, dtype=float)
    yaw = np.zeros(t.size) if yaw is None else np.asarray(yaw, dtype=float)
    coef = np.stack([min_snap_axis(D, pos[:, 0]), min_snap_axis(D, pos[:, 1]), min_snap_axis(D, pos[:, 2]),
                     min_snap_axis(D, yaw)], axis=1)
    return Poly7Trajectory(D, coef, name=name)


def fit_pieces(traj: Trajectory, pieces: int, samples: int = 24, name: str | None = None) -> Poly7Trajectory:
    """`traj` as `pieces` equal degree-7 pieces, continuous through snap: least squares on `samples` points per
    piece, the source's position, velocity, acceleration and jerk at both ends (and yaw, its rate, its
    acceleration), plus a vanishing snap term (1e-9 of the fit per piece) that keeps the problem unique."""
    P = int(pieces)
    if P < 1:
        raise WaypointError(f"pieces must be >= 1, not {pieces}")
    T = float(traj.duration)
    D = np.full(P, T / P)
    edges = np.concatenate([[0.0], np.cumsum(D)])
    taus = (np.arange(samples) + 0.5) / samples
    ts = (edges[:-1, None] + taus[None, :] * D[:, None])               # (P, S)
    ref = traj.sample(ts.reshape(-1))
    ends = traj.sample(np.array([0.0, T]))
    coef = np.zeros((P, 4, NC))
    for ax in range(4):
        pr = _Problem(D)
        if ax < 3:
            vals = ref.pos[:, ax].reshape(P, samples)
            bc = [ends.pos[:, ax], ends.vel[:, ax], ends.acc[:, ax], ends.jerk[:, ax]]
        else:
            vals = ref.yaw[:, 0].reshape(P, samples)
            bc = [ends.yaw[:, 0], ends.yaw[:, 1], ends.yaw[:, 2]]
        for p in range(P):
            pr.add_fit(p, taus, vals[p], weight=1.0 / samples)
        pr.add_snap(weight=1e-9 * D[0] ** (2 * SNAP - 1))  # 1e-9 of the fit term per piece: uniqueness only
        for k, (v0, v1) in enumerate(bc):
            pr.fix(0, k, 0.0, v0)
            pr.fix(P - 1, k, 1.0, v1)
        for p in range(P - 1):
            for k in range(CONT + 1):
                pr.continuous(p, k)
        coef[:, ax, :] = _to_local(pr.solve(), D)
    return Poly7Trajectory(D, coef, name=name or f"{traj.name}_poly7")


def fit_error(source: Trajectory, pieces: Trajectory, dt: float = 0.001) -> float:
    """Largest position distance (m) between two trajectories over the source's duration."""
    t = np.arange(0.0, source.duration + 0.5 * dt, dt)
    return float(np.max(np.linalg.norm(source.sample(t).pos - pieces.sample(t).pos, axis=1)))


def knot_jumps(p7: Poly7Trajectory) -> np.ndarray:
    """(P-1, 7, 3): derivative k = 0..6 of x, y, z after each interior knot minus before it."""
    out = np.zeros((p7.durations.size - 1, DEG, 3))
    for p in range(p7.durations.size - 1):
        D = p7.durations[p]
        for k in range(DEG):
            end = _row(k, D) @ p7.coef[p, :3, :].T
            beg = _row(k, 0.0) @ p7.coef[p + 1, :3, :].T
            out[p, k] = beg - end
    return out


def snap_cost(p7: Poly7Trajectory) -> float:
    """int ||snap||^2 dt over the pieces (x, y, z), in m^2/s^7."""
    G = _snap_gram()
    tot = 0.0
    for D, c in zip(p7.durations, p7.coef):
        for ax in range(3):
            cn = c[ax] * D ** np.arange(NC)          # back to normalised coefficients
            tot += float(cn @ G @ cn) / D ** (2 * SNAP - 1)
    return tot


# ----------------------------------------------------------------------------------------------------------------
# limits and time allocation
# ----------------------------------------------------------------------------------------------------------------
V_GUESS = 1.0    # m/s: speed of the first guess of untimed waypoints (uav_trajectories' README example)
A_GUESS = 2.0    # m/s^2: acceleration of the same


@dataclass
class Limits:
    """What the time allocation keeps the reference inside. v_max, a_max are the user's (as uav_trajectories'
    --v_max/--a_max; None: not checked, and the first guess of untimed waypoints takes V_GUESS, A_GUESS); the
    motor headroom, the tilt and the rate limits are the vehicle's."""
    v_max: float | None = None         # m/s
    a_max: float | None = None         # m/s^2, of the reference acceleration (gravity not included)
    motor_frac: float = 0.85           # largest motor thrust / THRUST_MAX (the rest is the controller's margin)
    tilt_max: float | None = None      # rad; default the controller's domain guard, flatquat.vehicles.design.TILT_MAX
    rate_max: float = 6.0              # rad/s, largest body rate of the exact reference attitude
    min_piece: float = 0.2             # s, shortest segment the allocation gives

    def resolved_tilt(self) -> float:
        if self.tilt_max is not None:
            return self.tilt_max
        from flatquat.vehicles.design import TILT_MAX
        return TILT_MAX


def check_limits(traj: Trajectory, plant, limits: Limits, dt: float = 0.005, **vehicle_effects) -> dict:
    """The feasibility report (metrics.feasibility, with the vehicle's `vehicle_effects`: cg_offset, motor_gain,
    motor_fault) plus the reference's largest speed and acceleration, each compared with its limit:
    {"report": ..., "violations": [text, ...], "ratio": largest demand / limit (2 when a motor leaves
    [0, THRUST_MAX])}."""
    from flatquat.sim.metrics import feasibility
    rep = feasibility(traj, plant, dt=dt, **vehicle_effects)
    t = np.arange(0.0, traj.duration + 0.5 * dt, dt)
    r = traj.sample(t)
    vmax = float(np.max(np.linalg.norm(r.vel, axis=1)))
    amax = float(np.max(np.linalg.norm(r.acc, axis=1)))
    rep["max_speed_m_s"], rep["max_acc_m_s2"] = vmax, amax
    checks = [("speed", vmax, limits.v_max, "m/s"), ("acceleration", amax, limits.a_max, "m/s^2")]
    checks = [c for c in checks if c[2] is not None] + [
              ("tilt", math.radians(rep["max_tilt_deg"]), limits.resolved_tilt(), "rad"),
              ("body rate", rep["max_body_rate_rad_s"], limits.rate_max, "rad/s")]
    if plant.motors:
        checks.append(("motor thrust", rep["max_motor_thrust_N"], limits.motor_frac * plant.thrust_max, "N"))
    viol = [f"{what} {val:.3g} {unit} > {lim:.3g} {unit}" for what, val, lim, unit in checks if val > lim]
    ratio = max([val / lim for _, val, lim, _ in checks] + [1.0])
    if rep["time_saturated_s"] > 0:
        viol.append(f"motors outside [0, THRUST_MAX] for {rep['time_saturated_s']:.3g} s")
        ratio = max(ratio, 2.0)
    if plant.motors and rep["min_motor_thrust_N"] < 0:
        viol.append(f"a motor needs {rep['min_motor_thrust_N']:.3g} N < 0")
        ratio = max(ratio, 2.0)
    rep["limits"] = {"v_max_m_s": limits.v_max, "a_max_m_s2": limits.a_max, "tilt_max_rad": limits.resolved_tilt(),
                     "rate_max_rad_s": limits.rate_max,
                     "motor_max_N": limits.motor_frac * plant.thrust_max if plant.motors else None}
    return {"report": rep, "violations": viol, "ratio": ratio}


def first_guess(pos: np.ndarray, limits: Limits) -> np.ndarray:
    """Segment durations (s) from the speed and acceleration limits (or V_GUESS, A_GUESS): the longer of
    distance / v_max and the rest-to-rest time sqrt(6 d / a_max) of a cubic move (peak acceleration 6 d / T^2),
    at least min_piece."""
    d = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    return np.maximum.reduce([d / (limits.v_max or V_GUESS), np.sqrt(6.0 * d / (limits.a_max or A_GUESS)),
                              np.full(d.size, limits.min_piece)])


@dataclass
class Allocation:
    traj: Poly7Trajectory
    times: np.ndarray                 # s, knot times of the min-snap trajectory
    stretch: float                    # the factor every duration got beyond the first guess / the given times
    check: dict = field(default_factory=dict)
    steps: int = 0


# the longest allocation tried: checking the limits costs about 0.1 s per second of trajectory (measured:
# `flatquat trajectory` of 3 waypoints 1 m apart with --v-max 0.1, 30 s of pieces, 4.5 s wall), so 300 s of
# trajectory is about half a minute of checks
MAX_DURATION_S = 300.0


def allocate(wp: Waypoints, plant, limits: Limits, keep_times: bool = False, grow: float = 1.1,
             max_steps: int = 60) -> Allocation:
    """Minimum-snap pieces through the waypoints with times that keep every limit: the given times (or the first
    guess), stretched step by step until `check_limits` finds no violation (never, with keep_times). A step is
    ratio^(1/3) (a demand falls at least as 1/s with the stretch s: speed 1/s, acceleration and tilt ~1/s^2,
    body rate ~1/s^3, so this never stretches past what is needed by more than one step), within [grow, 2].
    A stretch past MAX_DURATION_S is refused, a runtime guard no range of the options can replace: some limits no
    time keeps (--motor-frac below what hover needs, which depends on the profile; a tilt limit of almost 0), and
    checking a trajectory of up to 2^60 times its length never ends (measured: `flatquat trajectory` with
    --motor-frac 0.5 or --tilt-max 1e-300 ran over 60 s before this guard)."""
    hover = plant.mass * plant.g / 4.0
    if plant.motors and not keep_times and hover > limits.motor_frac * plant.thrust_max:
        raise WaypointError(f"--motor-frac: hovering alone needs {hover / plant.thrust_max:.3g} of THRUST_MAX per "
                            f"motor, more than {limits.motor_frac:g}: no time allocation keeps it")
    if wp.t is not None:
        D0 = np.diff(wp.t)
    else:
        D0 = first_guess(wp.pos, limits)
    s = 1.0
    for step in range(max_steps + 1):
        if s > 1.0 and float(np.sum(D0)) * s > MAX_DURATION_S:
            break
        t = np.concatenate([[0.0], np.cumsum(D0 * s)])
        tr = min_snap(t, wp.pos, wp.yaw, name=wp.source)
        chk = check_limits(tr, plant, limits)
        if keep_times or not chk["violations"]:
            return Allocation(tr, t, s, chk, step)
        s *= min(2.0, max(grow, chk["ratio"] ** (1.0 / 3.0)))
    raise WaypointError(f"{wp.source}: no time allocation up to x{s:.3g} (at most {MAX_DURATION_S:g} s) keeps the "
                        f"limits ({'; '.join(chk['violations'])})")


def resolve_pieces(duration: float, pieces: int | None, piece_duration: float | None,
                   max_pieces: int = CF_MAX_PIECES, default_piece: float = 0.5) -> int:
    """The piece count from --pieces or --piece-duration (default: 0.5 s pieces, at most max_pieces)."""
    if pieces is not None and piece_duration is not None:
        raise WaypointError("--pieces and --piece-duration: give one of them")
    if pieces is not None:
        n = int(pieces)
    elif piece_duration is not None:
        n = max(1, math.ceil(duration / piece_duration - 1e-9))
    else:
        n = min(max_pieces, max(1, math.ceil(duration / default_piece - 1e-9)))
    if n < 1:
        raise WaypointError(f"--pieces {n}: need at least one piece")
    if n > max_pieces:
        raise WaypointError(f"{n} pieces: more than the {max_pieces} the Crazyflie's trajectory memory holds "
                            f"(--max-pieces raises the limit)")
    return n
