"""Seeded Monte Carlo: plant mass and inertia drawn around the controller's model, initial position and attitude
error, sensor noise. Flight i draws from numpy's Generator seeded with (seed, i), so any flight can be replayed
alone and the result does not depend on the number of workers.

Firmware mode; the whole loop runs in C (sim.cloop) by default, in Python with engine='python' (slow)."""
from __future__ import annotations

import multiprocessing as mp
import os
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from .params import TYPICAL_NOISE, Noise, noise_table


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
    engine: str = "c"               # c (the compiled loop) | python
    # The firmware path: the app on this vehicle (sim.params.VEHICLES), whose per-flight draws (biases, motor
    # spread) and sensor noise come from the flight's seed; None: the core-level loop with `noise`.
    vehicle: str | None = None
    # firmware path: VehicleParams fields every flight replaces (a stress case); a "cg_offset" given here sets the
    # offset's size and height, its horizontal direction is still drawn per flight
    vehicle_overrides: dict = field(default_factory=dict)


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


def _engine(cfg: MCConfig) -> str:
    if cfg.engine not in ("c", "python"):
        raise ValueError(f"engine must be 'c' or 'python', not {cfg.engine!r}")
    return cfg.engine


def _options(cfg: MCConfig, d: dict, engine: str):
    from .run import SimOptions
    return SimOptions(scenario=cfg.scenario, period=cfg.period, profile=cfg.profile, mode="firmware",
                      precision=cfg.precision, engine=engine, motor_lag=cfg.motor_lag, pushes=False,
                      noise=cfg.noise, seed=d["noise_seed"], mass_scale=d["mass_scale"],
                      inertia_scale=d["inertia_scale"], init_pos_err=d["init_pos_err"],
                      init_att_err=d["init_att_err"])


SCORE_FROM_S = 2.0    # s: flights are scored after the initial transient


@lru_cache(maxsize=4)
def _ref_table(scenario: str, period: float, dt: float):
    from .cloop import ref_table
    from .run import SimOptions, build_trajectory
    traj = build_trajectory(SimOptions(scenario=scenario, period=period))
    n = int(round(traj.duration / dt))
    return ref_table(traj, n, dt), traj


def flight(cfg: MCConfig, i: int, engine: str | None = None) -> dict:
    """One Monte Carlo flight: RMS and max position error norm (m) from SCORE_FROM_S on."""
    d = draw(cfg, i)
    engine = engine or _engine(cfg)
    o = _options(cfg, d, engine)
    if cfg.vehicle is not None:
        return {"i": i, **d, **_flight_vehicle(o, cfg.vehicle, d["cg_direction_rad"], cfg.vehicle_overrides)}
    if engine == "c":
        return {"i": i, **d, **_flight_c(o)}
    from .metrics import metrics
    from .run import simulate
    run, m = simulate(o)
    m2 = metrics(run, window=(SCORE_FROM_S, run.t[-1]))
    return {"i": i, **d, "rms_pos_err_norm_m": m2["rms_pos_err_norm_m"], "max_pos_err_m": max(m2["max_pos_err_m"]),
            "time_saturated_s": m["time_saturated_s"], "finite": m["finite"]}


def _flight_vehicle(o, vehicle: str, cg_direction_rad: float, overrides: dict | None = None) -> dict:
    """The firmware path: the app on the vehicle (with `overrides`), figures streamed in C (no log); the centre
    of mass at the horizontal offset distance (the vehicle's, or the overrides') in the drawn direction."""
    from dataclasses import replace
    from .run import simulate
    from .params import vehicle as vehicle_params
    ov = dict(overrides or {})
    c = np.asarray(ov.get("cg_offset", vehicle_params(vehicle).cg_offset))
    r, th = float(np.hypot(c[0], c[1])), cg_direction_rad
    ov["cg_offset"] = (r * np.cos(th), r * np.sin(th), float(c[2]))
    o = replace(o, vehicle=vehicle, noise=None, log_every=None, engine="c", score_from_s=SCORE_FROM_S,
                vehicle_overrides=ov)
    _, m = simulate(o)
    return {"rms_pos_err_norm_m": m["rms_pos_err_norm_m"], "max_pos_err_m": float(max(m["max_pos_err_m"])),
            "rms_att_err_deg": m["rms_att_err_deg"], "max_tilt_deg": m["max_tilt_deg"],
            "time_saturated_s": m["time_saturated_s"], "finite": m["finite"], "draws": m["draws"]}


def _flight_c(o) -> dict:
    """The lean C path: reference table cached per process, noise from numpy, errors summed inside the C loop."""
    from . import cloop, core
    from .run import build_plant, initial_state
    from .plant import Plant
    ffi, lib = cloop.load(o.precision)
    ref, traj = _ref_table(o.scenario, o.period, o.dt)
    pp = build_plant(o)
    p = core.make_params(ffi, lib, o.profile, o.rate_source, 0.0, o.att_rate_hz, o.pos_rate_hz, 1e-3, o.params)
    cs = ffi.new("fqc_state_t *")
    lib.fqc_init(cs, p)
    cs.mode = 1
    z0, q0 = initial_state(o, Plant(pp), traj)
    n = ref.shape[0] - 1
    nz = noise_table(o.noise, n, np.random.default_rng(o.seed))
    _, R, _ = cloop.run_c(ffi, lib, cloop.plant_struct(ffi, pp), cs, z0, q0, ref, nz, o.dt,
                          score_from=int(round(SCORE_FROM_S / o.dt)), log=False)
    ns = max(R.n_scored, 1)
    return {"rms_pos_err_norm_m": float(np.sqrt(sum(R.sq_err[k] for k in range(3)) / ns)),
            "max_pos_err_m": float(max(R.max_err[k] for k in range(3))),
            "time_saturated_s": float(R.n_sat * o.dt), "finite": bool(R.finite)}


def _worker(args):
    cfg, lo, hi, engine = args
    return [flight(cfg, i, engine) for i in range(lo, hi)]


def run_montecarlo(cfg: MCConfig) -> dict:
    engine = _engine(cfg)
    t0 = time.perf_counter()
    workers = max(1, min(cfg.workers, cfg.n, os.cpu_count() or 1))
    edges = np.linspace(0, cfg.n, workers * 4 + 1).astype(int) if cfg.n >= workers * 4 else \
        np.linspace(0, cfg.n, workers + 1).astype(int)
    chunks = [(cfg, int(a), int(b), engine) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    if workers == 1:
        parts = [_worker(c) for c in chunks]
    else:
        with mp.get_context("fork").Pool(workers) as pool:
            parts = pool.map(_worker, chunks)
    flights = [f for p in parts for f in p]
    wall = time.perf_counter() - t0
    rms = np.array([f["rms_pos_err_norm_m"] for f in flights])
    mx = np.array([f["max_pos_err_m"] for f in flights])
    summ = {
        "n": cfg.n, "seed": cfg.seed, "scenario": cfg.scenario, "profile": cfg.profile, "engine": engine,
        "vehicle": cfg.vehicle or "core-level loop",
        "workers": workers, "wall_s": wall,
        "rms_pos_err_norm_m": {"mean": float(rms.mean()), "median": float(np.median(rms)),
                               "p95": float(np.percentile(rms, 95)), "max": float(rms.max())},
        "max_pos_err_m": {"mean": float(mx.mean()), "p95": float(np.percentile(mx, 95)), "max": float(mx.max())},
        "time_saturated_s_mean": float(np.mean([f["time_saturated_s"] for f in flights])),
        "all_finite": bool(all(f["finite"] for f in flights)),
        "worst_flight": int(flights[int(np.argmax(rms))]["i"]),
    }
    return {"summary": summ, "flights": flights, "cfg": cfg}


def summary_text(res: dict) -> str:
    s = res["summary"]
    r, m = s["rms_pos_err_norm_m"], s["max_pos_err_m"]
    return (f"Monte Carlo: {s['n']} flights ({s['scenario']}, {s['profile']} profile, {s['vehicle']}, seed {s['seed']}, "
            f"{s['engine']} engine, {s['workers']} workers) in {s['wall_s']:.2f} s\n"
            f"  RMS position error norm (from 2 s): mean {1e3 * r['mean']:.2f} mm, median {1e3 * r['median']:.2f} mm, "
            f"95th pct {1e3 * r['p95']:.2f} mm, max {1e3 * r['max']:.2f} mm (flight {s['worst_flight']})\n"
            f"  max position error per flight: mean {1e3 * m['mean']:.2f} mm, 95th pct {1e3 * m['p95']:.2f} mm, "
            f"max {1e3 * m['max']:.2f} mm\n"
            f"  time saturated: mean {s['time_saturated_s_mean']:.3f} s; all finite: {s['all_finite']}")


def plot_histogram(res: dict, outdir) -> str:
    from .plots import histogram
    Path(outdir).mkdir(parents=True, exist_ok=True)
    s = res["summary"]
    path = str(Path(outdir) / f"montecarlo_{s['scenario']}_{s['profile']}.png")
    rms = 1e3 * np.array([f["rms_pos_err_norm_m"] for f in res["flights"]])
    histogram(rms, path, "RMS position error from 2 s (mm)",
              f"Monte Carlo, {s['n']} flights, seed {s['seed']} ({s['profile']})")
    return path
