"""Seeded Monte Carlo: plant mass and inertia drawn around the controller's model, initial position and attitude
error, sensor noise. Flight i draws from numpy's Generator seeded with (seed, i), so any flight can be replayed
alone (`rerun`, `flatquat montecarlo --rerun K`) and the result depends neither on the number of workers nor on
where the flight runs: here (a process pool) or on a Dask distributed cluster (`scheduler`, the optional
dependency of the extra `distributed`), both through the one per-flight function `flight(cfg, i)`.

Firmware mode; the whole loop runs in C (sim.cloop, or sim.firmware on the firmware path)."""
from __future__ import annotations

import math
import multiprocessing as mp
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from flatquat.sim.params import TYPICAL_NOISE, Noise, noise_table


@dataclass
class MCConfig:
    n: int = 100
    seed: int = 1
    scenario: str = "paper"
    period: float = 6.0
    profile: str = "crazyflie"
    motor_lag: float | None = None
    precision: str = "float"
    mass_spread: float = 0.2        # uniform +-20 % of the mass
    inertia_spread: float = 0.2     # uniform +-20 % of each principal inertia (one factor)
    pos_err: float = 0.05           # m, std of the initial position error per axis
    att_err: float = 0.05           # rad, std of the initial rotation vector per axis
    noise: Noise = field(default_factory=lambda: TYPICAL_NOISE)
    workers: int = 2
    # The firmware path: the app on this vehicle (sim.params.VEHICLES), whose per-flight draws (biases, motor
    # spread) and sensor noise come from the flight's seed; None: the core-level loop with `noise`.
    vehicle: str | None = None
    # firmware path: VehicleParams fields every flight replaces (a stress case); a "cg_offset" given here sets the
    # offset's size and height, its horizontal direction is still drawn per flight
    vehicle_overrides: dict = field(default_factory=dict)
    # a Crazyflie 33-column CSV flown instead of `scenario` (a path every worker can read: this machine, or a
    # file system the cluster's workers share)
    trajectory: str | None = None
    # firmware path: the firmware's own filter in the loop (sim.positioning system, the folder of `make
    # sil-firmware`'s bindings; every worker loads them), else the vehicle's estimate model
    positioning: str | None = None
    bindings: str | None = None

    def name(self) -> str:
        """The input's name: the CSV's stem, or the scenario."""
        return Path(self.trajectory).stem if self.trajectory else self.scenario

    def as_json(self) -> dict:
        d = asdict(self)
        d["noise"] = asdict(self.noise) if self.noise is not None else None
        return d


def draw(cfg: MCConfig, i: int) -> dict:
    rng = np.random.default_rng([cfg.seed, i])
    return {
        "mass_scale": float(1.0 + cfg.mass_spread * rng.uniform(-1, 1)),
        "inertia_scale": float(1.0 + cfg.inertia_spread * rng.uniform(-1, 1)),
        "init_pos_err": tuple(float(x) for x in cfg.pos_err * rng.standard_normal(3)),
        "init_att_err": tuple(float(x) for x in cfg.att_err * rng.standard_normal(3)),
        "noise_seed": int(rng.integers(0, 2**31 - 1)),
        # firmware path: the centre of mass at the vehicle's offset distance, in a drawn horizontal direction
        "cg_direction_rad": float(rng.uniform(-np.pi, np.pi)),
    }


def _options(cfg: MCConfig, d: dict):
    from flatquat.sim.simulation import SimOptions
    return SimOptions(scenario=cfg.scenario, period=cfg.period, trajectory=cfg.trajectory, profile=cfg.profile,
                      mode="firmware",
                      precision=cfg.precision, motor_lag=cfg.motor_lag, pushes=False,
                      noise=cfg.noise, seed=d["noise_seed"], mass_scale=d["mass_scale"],
                      inertia_scale=d["inertia_scale"], init_pos_err=d["init_pos_err"],
                      init_att_err=d["init_att_err"])


SCORE_FROM_S = 2.0    # s: flights are scored after the initial transient


def preflight(cfg: MCConfig) -> list[str]:
    """The checks before the campaign, on the nominal flight (no draws) as `flatquat simulate` makes them
    (trajectories.checks.check_flight): its warning lines. ValueError when no flight would be scored (the
    trajectory ends before SCORE_FROM_S: an empty window would read as a perfect flight)."""
    from flatquat.sim.simulation import build_trajectory
    from flatquat.trajectories.checks import check_flight
    o = _options(cfg, {"noise_seed": cfg.seed, "mass_scale": 1.0, "inertia_scale": 1.0,
                       "init_pos_err": (0.0, 0.0, 0.0), "init_att_err": (0.0, 0.0, 0.0)})
    if cfg.vehicle is not None:
        o = _vehicle_options(o, cfg.vehicle, 0.0, cfg.vehicle_overrides)
    if cfg.positioning:        # the bindings load here, before any flight (every worker loads them again)
        from flatquat.crazyflie.compare import BindingsMissing, load_bindings
        try:
            load_bindings(cfg.bindings)
        except BindingsMissing as e:
            raise ValueError(f"--bindings: {e}") from None
    traj = build_trajectory(o)
    if traj.duration <= SCORE_FROM_S:
        where = cfg.trajectory or f"--scenario {cfg.scenario}"
        raise ValueError(f"{where}: the trajectory lasts {traj.duration:.3g} s and the flights are scored from "
                         f"{SCORE_FROM_S:g} s on: no flight would be scored")
    return check_flight(o, traj).warnings


@lru_cache(maxsize=4)
def _ref_table(scenario: str, period: float, trajectory: str | None, dt: float):
    from flatquat.sim.cloop import ref_table
    from flatquat.sim.simulation import SimOptions, build_trajectory
    traj = build_trajectory(SimOptions(scenario=scenario, period=period, trajectory=trajectory))
    n = int(round(traj.duration / dt))
    return ref_table(traj, n, dt), traj


def flight(cfg: MCConfig, i: int) -> dict:
    """One Monte Carlo flight: RMS and max position error norm (m) from SCORE_FROM_S on."""
    d = draw(cfg, i)
    o = _options(cfg, d)
    if cfg.vehicle is not None:
        return {"i": i, **d, **_flight_vehicle(o, cfg.vehicle, d["cg_direction_rad"], cfg.vehicle_overrides,
                                               cfg.positioning, cfg.bindings)}
    return {"i": i, **d, **_flight_c(o)}


def _vehicle_options(o, vehicle: str, cg_direction_rad: float, overrides: dict | None = None, log_every=None):
    """The options of a firmware-path flight: the app on the vehicle (with `overrides`), the centre of mass at
    the horizontal offset distance (the vehicle's, or the overrides') in the drawn direction."""
    from dataclasses import replace
    from flatquat.sim.params import vehicle as vehicle_params
    ov = dict(overrides or {})
    c = np.asarray(ov.get("cg_offset", vehicle_params(vehicle).cg_offset))
    r, th = float(np.hypot(c[0], c[1])), cg_direction_rad
    ov["cg_offset"] = (r * np.cos(th), r * np.sin(th), float(c[2]))
    return replace(o, vehicle=vehicle, noise=None, log_every=log_every, score_from_s=SCORE_FROM_S,
                   vehicle_overrides=ov)


def _flight_vehicle(o, vehicle: str, cg_direction_rad: float, overrides: dict | None = None,
                    positioning: str | None = None, bindings: str | None = None) -> dict:
    """The firmware path, figures streamed in C (no log); with `positioning`, the firmware's filter in the loop."""
    from dataclasses import replace

    from flatquat.sim.simulation import simulate
    o = _vehicle_options(o, vehicle, cg_direction_rad, overrides)
    estimator = None
    if positioning:
        from flatquat.crazyflie.compare import FirmwareEstimator, load_bindings
        o = replace(o, positioning=positioning, bindings=bindings)
        estimator = FirmwareEstimator(load_bindings(bindings), positioning)
    _, m = simulate(o, estimator)
    out = {"rms_pos_err_norm_m": m["rms_pos_err_norm_m"], "max_pos_err_m": float(max(m["max_pos_err_m"])),
           "rms_att_err_deg": m["rms_att_err_deg"], "max_tilt_deg": m["max_tilt_deg"],
           "time_saturated_s": m["time_saturated_s"], "finite": m["finite"], "draws": m["draws"]}
    if "estimate" in m:
        out["estimate_rms_pos_err_norm_m"] = m["estimate"]["rms_pos_err_norm_m"]
    return out


def _flight_c(o) -> dict:
    """The lean C path: reference table cached per process, noise from numpy, errors summed inside the C loop."""
    from flatquat.sim import cloop
    from flatquat.sim.simulation import build_plant, initial_state
    ffi, lib = cloop.load(o.precision)
    ref, traj = _ref_table(o.scenario, o.period, o.trajectory, o.dt)
    pp = build_plant(o)
    cs = cloop.core_state(ffi, lib, o, 1e-3)
    z0, q0 = initial_state(o, pp, traj)
    n = ref.shape[0] - 1
    nz = noise_table(o.noise, n, np.random.default_rng(o.seed))
    _, R, _ = cloop.run_c(ffi, lib, cloop.plant_struct(ffi, pp), cs, z0, q0, ref, nz, o.dt,
                          score_from=int(round(SCORE_FROM_S / o.dt)), log=False)
    ns = max(R.n_scored, 1)
    return {"rms_pos_err_norm_m": float(np.sqrt(sum(R.sq_err[k] for k in range(3)) / ns)),
            "max_pos_err_m": float(max(R.max_err[k] for k in range(3))),
            "time_saturated_s": float(R.n_sat * o.dt), "finite": bool(R.finite)}


def _worker(args):
    cfg, lo, hi = args
    return [flight(cfg, i) for i in range(lo, hi)]


def _chunks(cfg: MCConfig, parts: int) -> list[tuple]:
    """Flights 0..n-1 in `parts` contiguous chunks (at least one flight each)."""
    edges = np.linspace(0, cfg.n, max(1, min(parts, cfg.n)) + 1).astype(int)
    return [(cfg, int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


class Progress:
    """Flights done, on a stream (stderr): a bar redrawn in place on a terminal, else a line every 10 %."""

    def __init__(self, total: int, stream=None, every_frac: float = 0.1):
        self.total, self.done, self.stream = total, 0, stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.step = max(1, math.ceil(every_frac * total))
        self._next = self.step

    def line(self) -> str:
        el = time.perf_counter() - self.t0
        frac = self.done / self.total if self.total else 1.0
        left = f", about {el / frac - el:.0f} s left" if 0 < frac < 1 else ""
        bar = "#" * int(round(30 * frac))
        return f"flatquat montecarlo: [{bar:<30}] {self.done}/{self.total} flights ({100 * frac:.0f} %), {el:.1f} s{left}"

    def update(self, k: int) -> None:
        self.done += k
        if self.tty:
            print("\r" + self.line(), end="\n" if self.done >= self.total else "", file=self.stream, flush=True)
        elif self.done >= self._next or self.done >= self.total:
            print(self.line(), file=self.stream, flush=True)
            while self._next <= self.done:
                self._next += self.step


def _run_local(chunks, workers: int, progress) -> list[list[dict]]:
    if workers == 1:
        parts = []
        for c in chunks:
            parts.append(_worker(c))
            if progress:
                progress.update(c[2] - c[1])
        return parts
    with mp.get_context("fork").Pool(workers) as pool:
        parts = []
        for c, p in zip(chunks, pool.imap(_worker, chunks)):
            parts.append(p)
            if progress:
                progress.update(c[2] - c[1])
        return parts


class SchedulerError(RuntimeError):
    """The Dask scheduler cannot be used (dask.distributed missing, nothing at the address)."""


SCHEDULER_TIMEOUT_S = 10.0     # s: for the scheduler to answer, and for its first worker


def connect(address: str, timeout_s: float | None = None):
    """A dask.distributed Client of the scheduler at `address` (e.g. tcp://127.0.0.1:8786)."""
    try:
        from dask.distributed import Client
    except ImportError as e:
        raise SchedulerError("--scheduler needs dask.distributed: pip install 'flatquat[distributed]' "
                             f"({e})") from None
    timeout_s = SCHEDULER_TIMEOUT_S if timeout_s is None else timeout_s
    try:
        return Client(address, timeout=f"{timeout_s:g}s")
    except (OSError, TimeoutError) as e:
        raise SchedulerError(f"no Dask scheduler answers at {address!r} within {timeout_s:g} s ({e})") from None


def _run_dask(chunks, address: str, progress) -> tuple[list[list[dict]], int]:
    """The same chunks through `_worker` on the cluster; results in flight order."""
    client = connect(address)
    from dask.distributed import as_completed
    try:
        workers = len(client.scheduler_info().get("workers", {}))
        if not workers:
            try:
                client.wait_for_workers(1, timeout=SCHEDULER_TIMEOUT_S)
            except TimeoutError:
                raise SchedulerError(f"the Dask scheduler at {address!r} has no worker (waited "
                                     f"{SCHEDULER_TIMEOUT_S:g} s)") from None
            workers = len(client.scheduler_info().get("workers", {}))
        futs = client.map(_worker, chunks, pure=False)
        size = {f.key: c[2] - c[1] for f, c in zip(futs, chunks)}
        for f in as_completed(futs):
            if progress:
                progress.update(size[f.key])
        return client.gather(futs), workers
    finally:
        client.close()


def run_montecarlo(cfg: MCConfig, scheduler: str | None = None, progress: Progress | bool | None = None) -> dict:
    """Every flight of `cfg`: in a local process pool (cfg.workers) or, with `scheduler` (an address), on that
    Dask distributed cluster; the same `flight(cfg, i)` either way. `progress`: a Progress, or True for one on
    stderr."""
    if cfg.n < 1:
        raise ValueError(f"the Monte Carlo needs at least one flight, got n = {cfg.n}")
    if progress is True:
        progress = Progress(cfg.n)
    t0 = time.perf_counter()
    if scheduler:
        parts, workers = _run_dask(_chunks(cfg, 100), scheduler, progress or None)
    else:
        workers = max(1, min(cfg.workers, cfg.n, os.cpu_count() or 1))
        parts = _run_local(_chunks(cfg, cfg.n if workers == 1 else max(workers * 4, 100)), workers,
                           progress or None)
    flights = [f for p in parts for f in p]
    wall = time.perf_counter() - t0
    if [f["i"] for f in flights] != list(range(cfg.n)):
        raise RuntimeError("Monte Carlo: flights came back incomplete or out of order")
    return {"summary": summarise(cfg, flights, workers, wall, scheduler), "flights": flights, "cfg": cfg}


def summarise(cfg: MCConfig, flights: list[dict], workers: int, wall: float,
              scheduler: str | None = None) -> dict:
    """The statistics over the finite flights; the non-finite ones listed by index."""
    bad = [f["i"] for f in flights if not f["finite"] or not np.isfinite(f["rms_pos_err_norm_m"])]
    good = [f for f in flights if f["i"] not in set(bad)]
    rms = np.array([f["rms_pos_err_norm_m"] for f in good]) if good else np.array([np.nan])
    mx = np.array([f["max_pos_err_m"] for f in good]) if good else np.array([np.nan])
    return {
        "n": cfg.n, "seed": cfg.seed, "scenario": cfg.name(), "trajectory": cfg.trajectory,
        "profile": cfg.profile, "vehicle": cfg.vehicle or "core-level loop",
        "estimate": (f"the firmware's filter with {cfg.positioning}" if cfg.positioning else
                     _model_estimate(cfg)),
        "workers": workers, "scheduler": scheduler or "local", "wall_s": wall,
        "rms_pos_err_norm_m": {"mean": float(rms.mean()), "median": float(np.median(rms)),
                               "p95": float(np.percentile(rms, 95)), "max": float(rms.max())},
        "max_pos_err_m": {"mean": float(mx.mean()), "p95": float(np.percentile(mx, 95)), "max": float(mx.max())},
        "time_saturated_s_mean": float(np.mean([f["time_saturated_s"] for f in good])) if good else float("nan"),
        "n_finite": len(good), "non_finite_flights": bad, "all_finite": not bad,
        "worst_flight": int(good[int(np.argmax(rms))]["i"]) if good else None,
    }


def rerun(cfg: MCConfig, k: int) -> dict:
    """Flight k of `cfg` alone: the same draws and figures as in the whole run."""
    if not 0 <= k < cfg.n:
        raise ValueError(f"flight {k} is not one of the {cfg.n} flights (0 to {cfg.n - 1})")
    return flight(cfg, k)


def replay(cfg: MCConfig, k: int):
    """Flight k of `cfg` flown again with its log, for its figures: (Run, metrics), the same draws, options and
    loop as flight(cfg, k) (the C loop logging every tick)."""
    from flatquat.sim.simulation import simulate
    if not 0 <= k < cfg.n:
        raise ValueError(f"flight {k} is not one of the {cfg.n} flights (0 to {cfg.n - 1})")
    d = draw(cfg, k)
    o = _options(cfg, d)
    if cfg.vehicle is None:
        return simulate(o)
    o = _vehicle_options(o, cfg.vehicle, d["cg_direction_rad"], cfg.vehicle_overrides, log_every=1)
    if not cfg.positioning:
        return simulate(o)
    from dataclasses import replace

    from flatquat.crazyflie.compare import FirmwareEstimator, load_bindings
    return simulate(replace(o, positioning=cfg.positioning, bindings=cfg.bindings),
                    FirmwareEstimator(load_bindings(cfg.bindings), cfg.positioning))


def to_json(res: dict) -> dict:
    """The JSON of a run: its summary, its configuration, and every flight's draws and figures."""
    return {"summary": res["summary"], "config": res["cfg"].as_json(), "flights": res["flights"]}


def write_json(doc: dict, path) -> None:
    """`doc` as JSON with its "flights" one a line (10^5 flights stay a file a person can grep)."""
    import json
    head = {k: v for k, v in doc.items() if k != "flights"}
    text = json.dumps(head, indent=1)
    body = ",\n".join("  " + json.dumps(f) for f in doc.get("flights", []))
    text = (text[:-2] + ",\n" if head else "{\n") + f' "flights": [\n{body}\n ]\n}}\n'
    Path(path).write_text(text)


def _model_estimate(cfg: MCConfig) -> str:
    """What a flight's estimate is without the filter: the vehicle's model (its fitted filter error, or white)."""
    if cfg.vehicle is None:
        return "the core loop's noise"
    from flatquat.sim.params import vehicle
    est = cfg.vehicle_overrides.get("estimate", vehicle(cfg.vehicle).estimate)
    return "white noise" if est == "white" else f"the filter's fitted error with {est}"


def summary_text(res: dict) -> str:
    s = res["summary"]
    r, m = s["rms_pos_err_norm_m"], s["max_pos_err_m"]
    where = f"{s['workers']} workers" + ("" if s.get("scheduler", "local") == "local" else
                                         f" of the Dask scheduler {s['scheduler']}")
    over = "" if s.get("all_finite", True) else f" [over the {s['n_finite']} finite flights]"
    est = f", estimate: {s['estimate']}" if s.get("estimate") else ""
    return (f"Monte Carlo: {s['n']} flights ({s['scenario']}, {s['profile']} profile, {s['vehicle']}{est}, seed "
            f"{s['seed']}, {where}) in {s['wall_s']:.2f} s{over}\n"
            f"  RMS position error norm (from 2 s): mean {1e3 * r['mean']:.2f} mm, median {1e3 * r['median']:.2f} mm, "
            f"95th pct {1e3 * r['p95']:.2f} mm, max {1e3 * r['max']:.2f} mm (flight {s['worst_flight']})\n"
            f"  max position error per flight: mean {1e3 * m['mean']:.2f} mm, 95th pct {1e3 * m['p95']:.2f} mm, "
            f"max {1e3 * m['max']:.2f} mm\n"
            f"  time saturated: mean {s['time_saturated_s_mean']:.3f} s; all finite: {s['all_finite']}"
            + ("" if s["all_finite"] else f" (not finite: flights {', '.join(map(str, s['non_finite_flights']))})"))


def flight_text(f: dict) -> str:
    """One flight's draws and figures, one line."""
    return (f"flight {f['i']}: mass x{f['mass_scale']:.4f}, inertia x{f['inertia_scale']:.4f}, initial error "
            f"{1e3 * float(np.linalg.norm(f['init_pos_err'])):.1f} mm / "
            f"{np.degrees(float(np.linalg.norm(f['init_att_err']))):.2f} deg, noise seed {f['noise_seed']}: "
            f"RMS position error {1e3 * f['rms_pos_err_norm_m']:.3f} mm, max {1e3 * f['max_pos_err_m']:.3f} mm, "
            f"saturated {f['time_saturated_s']:.3f} s, finite {f['finite']}")


def plot_histogram(res: dict, outdir, fmt: str = "png") -> str:
    """montecarlo_<input stem>_<profile>.<fmt>: the histogram of the finite flights' RMS errors."""
    from flatquat.sim.plots import histogram
    Path(outdir).mkdir(parents=True, exist_ok=True)
    s = res["summary"]
    path = str(Path(outdir) / f"montecarlo_{s['scenario']}_{s['profile']}.{fmt}")
    rms = 1e3 * np.array([f["rms_pos_err_norm_m"] for f in res["flights"] if f["i"] not in
                          set(s["non_finite_flights"])])
    histogram(rms, path, "RMS position error from 2 s (mm)",
              f"Monte Carlo, {s['n']} flights, seed {s['seed']} ({s['profile']})")
    return path
