"""The paper's experiment (Section 4.3) simulated as it was flown: the Section 4.2 scenario with its three pushes,
on a Crazyflie 2.1 whose state comes from the firmware's own filter fed by Loco Positioning two-way ranging with
the paper's 6 anchors (sim/anchors/paper6.json), the app onboard; Fig. 3 (position) and Fig. 5 (3D) redrawn with
the reference (red dashed), the paper's own simulation (its loop, its vehicle: blue, as its Fig. 3) and the
simulated experiment (green, as the paper's experiment).

    python -m flatquat.studies.paper_experiment --bindings build/sil-firmware --out docs/figures

needs the firmware's bindings (`make sil-firmware CRAZYFLIE_BASE=<tree>`). Without --bindings the estimate is the
fitted model of the filter with Loco two-way ranging (vehicles/estimates/crazyflie21-lps-twr.json, fitted with
the default 8 anchors, not the paper's 6): the figures say which.

The paper gives no number for its experiment's altitude error, only the figures ("small tracking errors due to the
low precision of the LPS when measuring the height"); this prints the simulated one: the RMS per axis against the
reference over the scored window, and the estimate's own error where the filter is in the loop.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from flatquat.sim.simulation import SimOptions, simulate

PAPER_ANCHORS = "lps-twr:paper6"


def experiment(bindings: str | None, seed: int = 0, pushes: bool = True):
    """(label, (Run, metrics)) of the simulated experiment (without its pushes: the same flight, the same draws)."""
    if bindings:
        from flatquat.crazyflie.compare import FirmwareEstimator, load_bindings
        o = SimOptions(scenario="paper", profile="crazyflie", vehicle="crazyflie21", seed=seed, pushes=pushes,
                       positioning=PAPER_ANCHORS, bindings=bindings)
        return ("Crazyflie 2.1, the app onboard, the firmware's filter on LPS TWR, 6 anchors",
                simulate(o, FirmwareEstimator(load_bindings(bindings), PAPER_ANCHORS)))
    o = SimOptions(scenario="paper", profile="crazyflie", vehicle="crazyflie21", seed=seed, pushes=pushes,
                   vehicle_overrides={"estimate": "lps-twr"})
    return "Crazyflie 2.1, the app onboard, the filter's fitted model on LPS TWR (8 anchors)", simulate(o)


def flights(bindings: str | None, seed: int = 0) -> dict:
    """{label: (Run, metrics)}: the paper's simulation and the simulated experiment."""
    label, flown = experiment(bindings, seed)
    return {"the paper's simulation (Section 4.2)": simulate(SimOptions(profile="paper")), label: flown}


def push_recovery(pushed, calm, within_m: float = 0.01) -> list[dict]:
    """Per push of `pushed` (a Run): the largest position difference (m) from `calm` (the same flight without the
    pushes) before the next push, and the time (s) from the push until the difference stays within `within_m`
    (nan: not before the next push)."""
    pushes = list(pushed.info["pushes"])
    out = []
    d = np.linalg.norm(pushed.pos - calm.pos, axis=1)
    for i, p in enumerate(pushes):
        end = pushes[i + 1].t0 if i + 1 < len(pushes) else pushed.t[-1]
        keep = (pushed.t >= p.t0) & (pushed.t < end)
        t, di = pushed.t[keep], d[keep]
        out_of = np.nonzero(di > within_m)[0]
        back = float("nan") if len(out_of) and out_of[-1] == len(di) - 1 else \
            (float(t[out_of[-1] + 1] - p.t0) if len(out_of) else 0.0)
        out.append({"t0_s": p.t0, "peak_m": float(di.max()), "back_within_s": back})
    return out


def error_rms(run, t0: float, t1: float) -> float:
    """RMS of the position error norm (m) of `run` over [t0, t1) s."""
    keep = (run.t >= t0) & (run.t < t1)
    return float(np.sqrt(np.mean(np.sum(run.pos_err[keep] ** 2, axis=1))))


def push_report(pushed, calm) -> list[str]:
    """Per push: how far it took the flight from the same flight without the pushes, and the tracking error in
    the second after it against the error before the first push (from 5 s, the reference still)."""
    first = pushed.info["pushes"][0].t0
    lines = [f"error RMS before the pushes (5 s to {first:.2f} s): {1e3 * error_rms(pushed, 5.0, first):.1f} mm"]
    for r in push_recovery(pushed, calm):
        back = (f"within 10 mm of it again after {r['back_within_s']:.2f} s" if np.isfinite(r["back_within_s"])
                else "not within 10 mm of it again before the next push (the flights part)")
        lines.append(f"push at {r['t0_s']:.2f} s: {1e3 * r['peak_m']:.1f} mm at most off the flight without the "
                     f"pushes, {back}; error RMS in the second after: "
                     f"{1e3 * error_rms(pushed, r['t0_s'], r['t0_s'] + 1.0):.1f} mm")
    return lines


def _axes_rms(run, window) -> np.ndarray:
    keep = (run.t >= window[0] - 1e-9) & (run.t <= window[1] + 1e-9)
    return np.sqrt(np.mean(run.pos_err[keep] ** 2, axis=0))


def report(runs: dict) -> list[str]:
    lines = []
    for label, (run, m) in runs.items():
        traj = run.info["traj"]
        rms = _axes_rms(run, traj.score_window)
        est = m.get("estimate")
        tail = ""
        if est:
            tail = (f"; the estimate's own error {1e3 * est['rms_pos_err_norm_m']:.1f} mm RMS (z "
                    f"{1e3 * est['rms_pos_err_m'][2]:.1f} mm)")
        lines.append(f"{label}: RMS x/y/z {'/'.join(f'{1e3 * r:.1f}' for r in rms)} mm (norm "
                     f"{1e3 * np.linalg.norm(rms):.1f}), max tilt {m.get('max_tilt_deg', float('nan')):.1f} deg, "
                     f"{'finite' if m.get('finite', True) else 'NOT FINITE'}{tail}")
    return lines


def draw(runs: dict, out: Path, fmt: str = "png") -> list[str]:
    """Fig. 3 (x, y, z against t, pushes marked) and Fig. 5 (3D), every run on one figure."""
    from flatquat.sim import plots
    plt = plots._plt()
    colours = ("tab:blue", "tab:green", "tab:orange")
    first = next(iter(runs.values()))[0]
    pushes = first.info.get("pushes") or ()
    fig, axs = plt.subplots(3, 1, sharex=True, figsize=plots.FIGSIZE_IN)
    for j, name in enumerate(("x", "y", "z")):
        ax = axs[j]
        ax.plot(first.t, first.ref.pos[:, j], "r--", label="reference")
        for (label, (run, _)), c in zip(runs.items(), colours):
            ax.plot(run.t, run.pos[:, j], color=c, label=label)
        ax.set_ylabel(f"{name} [m]")
        plots._pushlines(ax, pushes)
    axs[-1].set_xlabel("t [s]")
    axs[0].legend(fontsize="small", loc="best")
    fig.suptitle("Fig. 3 redrawn: position with disturbances (pushes at 8.11, 8.57, 14.19 s)")
    paths = [plots.save(fig, out / f"paper_experiment_position.{fmt}")]
    fig = plt.figure(figsize=plots.FIGSIZE_IN)
    ax = fig.add_subplot(projection="3d")
    ax.plot(*first.ref.pos.T, "r--", label="reference")
    for (label, (run, _)), c in zip(runs.items(), colours):
        ax.plot(*run.pos.T, color=c, label=label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize="small", loc="best")
    fig.suptitle("Fig. 5 redrawn: 3D trajectory with disturbances")
    paths.append(plots.save(fig, out / f"paper_experiment_3d.{fmt}"))
    return paths


def main(argv=None) -> int:
    from flatquat.validate import integer, output_dir
    ap = argparse.ArgumentParser(prog="python -m flatquat.studies.paper_experiment",
                                 description="the paper's experiment on Loco Positioning, Fig. 3 and Fig. 5 redrawn")
    ap.add_argument("--bindings", metavar="DIR", help="the build folder of `make sil-firmware` (the filter in the "
                                                      "loop; without: the filter's fitted model)")
    ap.add_argument("--out", type=output_dir, default=None, metavar="DIR", help="where to write the figures")
    ap.add_argument("--seed", type=integer(0, 2**32 - 1), default=0,
                    help="the vehicle's draws, 0 to 2**32-1 (default 0)")
    a = ap.parse_args(argv)
    from flatquat.crazyflie.compare import BindingsMissing
    try:
        runs = flights(a.bindings, a.seed)
        calm = experiment(a.bindings, a.seed, pushes=False)[1][0]
    except BindingsMissing as e:
        print(f"paper_experiment: --bindings: {e}", file=sys.stderr)
        return 2
    for line in report(runs):
        print(line)
    pushed = list(runs.values())[-1][0]
    for line in push_report(pushed, calm):
        print(line)
    if a.out:
        Path(a.out).mkdir(parents=True, exist_ok=True)
        for p in draw(runs, Path(a.out)):
            print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
