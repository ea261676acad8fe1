"""What `flatquat fly` records and how it is scored (the flight itself: crazyflie/groundstation.py): the options of
a flight and its errors, the vehicle's log stream (`Recorder`: rows by the vehicle's timestamps, the vehicle's
clock, the link watchdog, the geofence), the log blocks asked of the vehicle, the CSV and the tracking metrics
(`FlyResult`), and the flight as `flatquat simulate`'s figures (`flight_run`, `plot_flight`), drawn against
`flatquat simulate` of the same reference (`simulate_reference`).
"""
from __future__ import annotations

import contextlib
import csv
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flatquat import vehicles

# N: the THRUST_MAX the offboard thrust is scaled by, the default vehicle file's (its firmware's platform_defaults;
# 0.18 with the thrust-upgrade kit: fly --thrust-max)
THRUST_MAX_PER_MOTOR = vehicles.get(vehicles.DEFAULT).thrust_max


class FlyError(Exception):
    """A refusal before or during the flight: one line `flatquat: error: ...`, exit 2."""


class LinkLost(Exception):
    """The state stopped arriving."""


class FenceBreach(Exception):
    pass


# ---------------------------------------------------------------------------------------------------------------
# The vehicle's log stream: rows by timestamp, the vehicle's clock, the link watchdog
# ---------------------------------------------------------------------------------------------------------------
class Recorder:
    def __init__(self, state_timeout: float, fence=None):
        self.rows: dict = {}
        self.latest: dict = {}
        self.last_ms = None
        self.last_wall = time.monotonic()
        self.cond = threading.Condition()
        self.interrupted = threading.Event()  # a Ctrl-C in flight (set by the signal handler of interrupts_to)
        self.state_timeout = state_timeout
        self.fence = fence
        self.breach = None
        self.fence_active = False          # in the air (not on the ground, taking off or landing)
        self.n_state = 0

    def on_data(self, ts, data, conf):
        with self.cond:
            self.rows.setdefault(ts, {}).update(data)
            self.latest.update(data)
            if conf.name == "state":
                self.last_ms = ts if self.last_ms is None else max(self.last_ms, ts)
                self.last_wall = time.monotonic()
                self.n_state += 1
                if self.fence is not None and self.fence_active and self.breach is None:
                    p = [data.get(f"stateEstimate.{c}") for c in "xyz"]
                    if None not in p and not self.fence.inside(p):
                        self.breach = p
            self.cond.notify_all()

    def wait_ms(self, until_ms: int, check_fence: bool = True) -> None:
        """Until the vehicle's clock reaches until_ms; LinkLost when the state stops arriving."""
        with self.cond:
            while self.last_ms is None or self.last_ms < until_ms:
                self._check(check_fence)
                self.cond.wait(0.02)
            self._check(check_fence)

    def next_state(self, after: int, check_fence: bool = True) -> int:
        with self.cond:
            while self.last_ms is None or self.last_ms <= after:
                self._check(check_fence)
                self.cond.wait(0.02)
            self._check(check_fence)
            return self.last_ms

    def start(self) -> None:
        """The log blocks were just started: the first state may take FIRST_STATE_S to come."""
        self.last_wall = time.monotonic() + max(0.0, self.FIRST_STATE_S - self.state_timeout)

    FIRST_STATE_S = 5.0

    def _check(self, check_fence: bool) -> None:
        if self.interrupted.is_set():       # Ctrl-C, raised here, between two waits (`interrupts_to`)
            self.interrupted.clear()
            raise KeyboardInterrupt
        if time.monotonic() - self.last_wall > self.state_timeout:
            raise LinkLost(f"no state for {self.state_timeout:g} s" if self.last_ms is not None else
                           f"no state within {self.FIRST_STATE_S:g} s of starting the logs")
        if check_fence and self.breach is not None:
            raise FenceBreach(f"the estimate {np.round(self.breach, 3).tolist()} left the geofence")

    def fresh(self) -> bool:
        return time.monotonic() - self.last_wall <= self.state_timeout


@dataclass
class Geofence:
    lo: tuple
    hi: tuple

    def inside(self, p) -> bool:
        return all(self.lo[i] <= p[i] <= self.hi[i] for i in range(3))


@contextlib.contextmanager
def interrupts_to(rec: "Recorder"):
    """In flight, Ctrl-C sets rec.interrupted and the recorder raises KeyboardInterrupt at its next check, outside
    its lock: raised by Python's default handler, it may arrive inside the condition's own locking while the main
    thread waits for the state, and leave the lock that cflib's callback thread needs held (the link then hung at
    its close). Only in the main thread (where signals are delivered)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: rec.interrupted.set())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@dataclass
class FlyOptions:
    uri: str = "udp://127.0.0.1:19850"
    onboard: bool = True
    trajectory: str | None = None        # CSV (onboard: uploaded; offboard: flown by the PC)
    scenario: str = "figure8"            # offboard without --trajectory: paper | figure8 | hover
    period: float = 4.0
    time_scale: float = 1.0
    relative: bool = True
    takeoff_height: float | None = None  # m (default: the trajectory's start height)
    takeoff_time: float = 2.0
    hover_time: float = 1.0
    land_time: float = 2.0
    min_vbat: float = 3.6
    geofence: tuple | None = None        # (xmin, ymin, zmin, xmax, ymax, zmax)
    csv_path: str | None = None
    plot: str | None = None
    rate_hz: float = 100.0               # the state log's rate (offboard: the loop's)
    state_timeout: float = 0.5           # s of wall clock
    thrust_max_per_motor: float = THRUST_MAX_PER_MOTOR
    cache: str | None = None             # cflib TOC cache folder
    arm: bool = True
    deadman: bool = True                 # onboard: feed the supervisor's emergency-stop watchdog while the state
                                         # arrives (the vehicle stops within 1 s of a vanished client, and locks
                                         # after the flight: restart it before the next)
    connect_timeout: float = 10.0        # s
    app_params: tuple = ()               # ((name, value), ...) of the app's group ctrlFq, set before the flight
    force: bool = False                  # fly a trajectory the pre-flight checks call infeasible or discontinuous
    setpoint: str = "attitude"           # offboard: "attitude" (the paper's: the position law here, roll, pitch, yaw
                                         # rate and thrust sent) or "full-state" (the reference streamed as
                                         # crazyswarm does, cmdFullState: the app onboard flies it)


@dataclass
class FlyResult:
    mode: str
    rms_pos_err_m: list
    rms_pos_err_norm_m: float
    max_pos_err_m: list
    source: str                           # "simulator truth" | "estimate"
    window_ms: tuple
    rows: list = field(default_factory=list)
    ref_of: object = None                 # row -> the reference position it was scored against

    def stage_shares(self) -> tuple[float, float] | None:
        """(yaw, descent): the shares of the logged samples in the window at each stage above nominal (LOG
        ctrlFq.stage 1: the yaw gave way, 2: the thrust did), or None when the vehicle does not log it."""
        s = [r["ctrlFq.stage"] for r in self.rows
             if self.window_ms[0] <= r["t_ms"] < self.window_ms[1] and r.get("ctrlFq.stage") is not None]
        if not s:
            return None
        s = np.asarray(s)
        return float(np.mean(s == 1)), float(np.mean(s == 2))

    def estimates(self) -> dict | None:
        """What the app had learnt of the vehicle when the log ended (LOG ctrlFq.mass, eta1..eta4: the mass estimate,
        kg, and each motor's effectiveness M1..M4), or None when the vehicle does not log them."""
        keys = ["ctrlFq.mass"] + [f"ctrlFq.eta{i}" for i in range(1, 5)]
        last = next((r for r in reversed(self.rows) if all(r.get(k) is not None for k in keys)), None)
        if last is None:
            return None
        return {"mass_kg": float(last["ctrlFq.mass"]), "motor_effectiveness": [float(last[k]) for k in keys[1:]]}

    def attitude(self) -> dict:
        """flatquat simulate's attitude figures of the flight over the window: the angle between the vehicle's
        estimated attitude and the app's reference attitude (ctrlFq.qr, RMS and max, deg), the largest tilt."""
        from flatquat.sim.metrics import attitude_error_deg, tilt_deg
        run = flight_run(self)
        ok = np.all(np.isfinite(run.q_ref), axis=1)
        out = {"max_tilt_deg": float(np.max(tilt_deg(run.q))) if len(run.t) else float("nan")}
        if ok.any():
            e = attitude_error_deg(run.q[ok], run.q_ref[ok])
            out.update(rms_att_err_deg=float(np.sqrt(np.mean(e ** 2))), max_att_err_deg=float(np.max(e)))
        return out


# ---------------------------------------------------------------------------------------------------------------
# cflib's LogConfig sends its period in 10 ms units, 1 to 254 (cflib/crazyflie/log.py): the slower blocks of a slow
# --rate are kept at the longest period it can send
LOG_PERIOD_MAX_MS = 2540


def _log_config(name, period_ms, variables):
    from cflib.crazyflie.log import LogConfig
    lc = LogConfig(name=name, period_in_ms=min(period_ms, LOG_PERIOD_MAX_MS))
    for v, t in variables:
        lc.add_variable(v, t)
    return lc


def _log_blocks(cf, period_ms: int, offboard: bool) -> list:
    toc = cf.log.toc.toc
    have = lambda g, n: g in toc and n in toc[g]   # noqa: E731
    state = [(f"stateEstimate.{c}", "float") for c in "xyz"]
    if offboard:
        state += [(f"stateEstimate.v{c}", "float") for c in "xyz"] + [("stateEstimate.yaw", "FP16")]
    else:
        state += [(f"ctrltarget.{c}", "float") for c in "xyz"]
    blocks = [_log_config("state", period_ms, state)]
    att = [(f"stateEstimate.q{c}", "float") for c in "xyzw"]
    if have("ctrlFq", "thrust"):
        att += [("ctrlFq.thrust", "float"), ("ctrlFq.status", "uint32_t")]
    if have("ctrlFq", "stage"):   # the stage at the motors (25 of a block's 26 bytes)
        att += [("ctrlFq.stage", "uint8_t")]
    blocks.append(_log_config("attitude", 2 * period_ms, att))
    if have("ctrlFq", "qr0"):
        blocks.append(_log_config("reference", 2 * period_ms, [(f"ctrlFq.qr{i}", "float") for i in range(4)]))
    if have("ctrlFq", "errX"):
        blocks.append(_log_config("app", 2 * period_ms, [(f"ctrlFq.err{c}", "float") for c in "XYZ"] +
                                  [(f"ctrlFq.dist{c}", "float") for c in "XYZ"]))
    if have("ctrlFq", "eta1"):   # what the app learns of the vehicle: slow, a block at a tenth of the state's rate
        blocks.append(_log_config("estimates", 10 * period_ms, [("ctrlFq.mass", "float")] +
                                  [(f"ctrlFq.eta{i}", "float") for i in range(1, 5)]))
    if have("sim", "x"):
        blocks.append(_log_config("truth", period_ms, [(f"sim.{c}", "float") for c in "xyz"]))
    return blocks


def _start_logs(cf, rec, period_ms, offboard):
    rec.start()
    blocks = _log_blocks(cf, period_ms, offboard)
    for b in blocks:
        cf.log.add_config(b)
        b.data_received_cb.add_callback(rec.on_data)
        b.start()
    return blocks


# ---------------------------------------------------------------------------------------------------------------
def _rows_csv(rec: Recorder, path) -> list:
    keys = sorted({k for r in rec.rows.values() for k in r})
    rows = [dict(t_ms=ts, **rec.rows[ts]) for ts in sorted(rec.rows)]
    if path:
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=["t_ms"] + keys)
            w.writeheader()
            for r in rows:
                w.writerow(r)
    return rows


def _metrics(rows, window, ref_of, mode) -> FlyResult:
    """RMS / max position error over the window [start, end) (ms) of the truth (sim.*), or else of the estimate,
    against ref_of(row)."""
    truth = any("sim.x" in r for r in rows)
    src = "sim" if truth else "stateEstimate"
    E = []
    for r in rows:
        if not (window[0] <= r["t_ms"] < window[1]):
            continue
        p = [r.get(f"{src}.{c}") for c in "xyz"]
        ref = ref_of(r)
        if None in p or ref is None:
            continue
        E.append(np.asarray(ref) - np.asarray(p))
    if not E:
        raise FlyError("no state logged over the trajectory")
    E = np.array(E)
    return FlyResult(mode, np.sqrt(np.mean(E ** 2, axis=0)).tolist(), float(np.sqrt(np.mean(np.sum(E ** 2, 1)))),
                     np.max(np.abs(E), axis=0).tolist(), "simulator truth" if truth else "estimate",
                     tuple(window), rows, ref_of)


def flight_run(r: FlyResult):
    """The flight as a sim.run.Run over the trajectory's window (the logged state, the reference it was scored
    against, the logged attitude and the app's reference attitude held between their samples), for the figures of
    `flatquat simulate` (sim.plots)."""
    from flatquat.sim.run import Run
    from flatquat.trajectories.trajectory import RefSample
    src = "sim" if r.source == "simulator truth" else "stateEstimate"
    held = {}
    t, pos, ref, q, qr = [], [], [], [], []
    for row in r.rows:
        held.update({k: v for k, v in row.items() if v is not None})
        if not (r.window_ms[0] <= row["t_ms"] < r.window_ms[1]) or f"{src}.x" not in row:
            continue
        rp = r.ref_of(row) if r.ref_of else None
        if rp is None:
            continue
        t.append((row["t_ms"] - r.window_ms[0]) / 1000.0)
        pos.append([row[f"{src}.{c}"] for c in "xyz"])
        ref.append(list(rp))
        q.append([held.get("stateEstimate.qw", 1.0)] + [held.get(f"stateEstimate.q{c}", 0.0) for c in "xyz"])
        qr.append([held.get(f"ctrlFq.qr{i}", np.nan) for i in range(4)])
    t, pos, ref = np.array(t), np.array(pos), np.array(ref)
    q = np.array(q) * np.where(np.array(q)[:, :1] < 0, -1.0, 1.0)
    z3, z4 = np.zeros((len(t), 3)), np.zeros((len(t), 4))
    rs = RefSample(t, ref, z3, z3, z3, z3, z3)
    return Run(t=t, pos=pos, vel=z3, q=q, omega=z3, ref=rs, q_ref=np.array(qr), wrench_cmd=z4, wrench=z4,
               saturated=np.zeros(len(t), bool), flags=np.zeros(len(t), int), info={"mode": r.mode})


def simulate_reference(o: FlyOptions):
    """`flatquat simulate` of the flight's reference on the realistic vehicle (crazyflie21, seed 0): the
    simulation the flight is drawn against (the app onboard; the trajectory CSV, or the offboard scenario without
    its pushes)."""
    from flatquat.sim.simulation import SimOptions, simulate
    so = SimOptions(trajectory=o.trajectory, scenario=o.scenario, period=o.period, profile="crazyflie",
                    vehicle="crazyflie21", seed=0, pushes=False)
    return simulate(so)


def reference_frame_shift(run, sim_run) -> np.ndarray:
    """(3,) m to add to the flight's positions to draw it in the simulation's frame: a relative flight's reference
    starts where the vehicle took off, the simulation's at its own hover point; the two references' first points
    are made one, so that the flight's error against its reference is what the figure shows."""
    if len(run.t) == 0 or len(sim_run.t) == 0:
        return np.zeros(3)
    return np.asarray(sim_run.ref.pos[0]) - np.asarray(run.ref.pos[0])


def fig_flight_vs_simulation(r: FlyResult, sim_run, sim_m, path) -> None:
    """x, y, z against time: the reference, `flatquat simulate` and the flight (cf. the paper's Fig. 3, simulation
    and experiment) in the reference's frame (`reference_frame_shift`), with both RMS errors in the legend, which
    sits outside the curves."""
    from flatquat.sim.plots import _plt, _save
    run = flight_run(r)
    shift = reference_frame_shift(run, sim_run)
    plt = _plt()
    fig, axs = plt.subplots(3, 1, figsize=(6, 5.4), sharex=True)
    for i, (ax, lab) in enumerate(zip(axs, "xyz")):
        ax.plot(sim_run.t, sim_run.ref.pos[:, i], "r--", lw=1.2, label="reference")
        ax.plot(sim_run.t, sim_run.pos[:, i], "b-", lw=0.8,
                label=f"flatquat simulate ({1e3 * sim_m['rms_pos_err_norm_m']:.1f} mm RMS)")
        ax.plot(run.t, run.pos[:, i] + shift[i], "g-", lw=0.8,
                label=f"flown {r.mode}, {r.source} ({1e3 * r.rms_pos_err_norm_m:.1f} mm RMS)")
        ax.set_ylabel(f"{lab} (m)")
        ax.grid(alpha=0.3)
    handles, labels = axs[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=6, frameon=False, bbox_to_anchor=(0.5, 0.95))
    axs[-1].set_xlabel("t (s), from the trajectory's start")
    fig.suptitle(f"Simulation and flight ({r.mode}), cf. Fig. 3", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.92))            # room for the legend above the curves
    _save(fig, path)
    plt.close(fig)


def plot_flight(r: FlyResult, outdir, o: FlyOptions | None = None) -> list:
    """flatquat simulate's figures of the flight, and (with its options o) the flight drawn against
    `flatquat simulate` of the same reference."""
    from flatquat.sim.plots import all_figures
    paths = all_figures(flight_run(r), outdir, f"fly_{r.mode}",
                        label=f"{r.mode}; position: {r.source}, attitude: the estimate")
    if o is not None:
        sim_run, sim_m = simulate_reference(o)
        p = Path(outdir) / f"fly_{r.mode}_vs_simulate.png"
        fig_flight_vs_simulation(r, sim_run, sim_m, p)
        paths.append(str(p))
    return paths
