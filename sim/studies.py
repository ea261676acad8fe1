"""The paper reproduced and the studies of issue 4, written as docs/figures/results.md (+ results.json) and PNGs.

  python -m sim.studies [--out docs/figures] [--mc 1000]

Every number in results.md comes from a run made here; nothing is typed in. The controller is the C core (float
build) unless a row says otherwise.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from .metrics import feasibility, format_table
from .run import SimOptions, build_plant, build_trajectory, simulate

PUSH_NOTE = ("pushes: 0.1 s rectangular horizontal forces at 8.11, 8.57, 14.19 s giving velocity changes of "
             "0.1 m/s (+x), 0.3 m/s (-y), 0.3 m/s (-x+y): 25, 75, 75 mN on the 25 g paper vehicle")


def _m(**kw):
    return simulate(SimOptions(**kw))


def paper_reproduction():
    rows = {}
    for label, kw in (("paper, no drag, no pushes", dict(drag=False, pushes=False)),
                      ("paper, no drag, no pushes (C double)", dict(drag=False, pushes=False, precision="double")),
                      ("paper, drag, no pushes", dict(pushes=False)),
                      ("paper, drag, pushes (Fig. 3)", dict()),
                      ("paper, drag, pushes, firmware mode", dict(mode="firmware", engine="c")),
                      ("paper, drag feed-forward, no pushes", dict(pushes=False, drag_feedforward=True)),
                      ("paper, drag, numeric q_r rates (the paper's)", dict(pushes=False, rate_source="numeric"))):
        rows[label] = _m(**kw)[1]
    return rows


def rate_sources():
    from .params import TYPICAL_NOISE
    rows = {}
    cases = [("continuous", {}, ""), ("firmware", {}, ""), ("continuous", {"pushes": True}, ", pushes"),
             ("firmware", {"noise": TYPICAL_NOISE, "seed": 3}, ", sensor noise")]
    for mode, extra, tag in cases:
        for src in ("analytic", "jerksnap", "numeric"):
            kw = dict(mode=mode, rate_source=src, pushes=False, engine="c" if mode == "firmware" else "python")
            kw.update(extra)
            run, m = _m(**kw)
            # chatter: second difference of q_r sampled at the position period (0.01 s) / 0.01^2
            step = max(1, int(round(0.01 / (run.t[1] - run.t[0]))))
            off = 1 if mode == "firmware" else 0      # firmware logs q_r one tick after the position step
            qs = run.q_ref[off::step, 1:4]
            m["max_qref_ddot_1_s2"] = float(np.abs(np.diff(qs, n=2, axis=0)).max() / 0.01**2)
            m["rms_torque_Nm"] = np.sqrt(np.mean(run.wrench_cmd[:, 1:4] ** 2, axis=0)).tolist()
            rows[f"paper, {mode}{tag}, rates {src}"] = m
    return rows


def _hover_csv(tmpdir: Path) -> str:
    from .trajectory import Poly7Trajectory
    c = np.zeros((1, 4, 8))
    c[0, 2, 0] = 1.0
    p = Poly7Trajectory([6.0], c, name="hover")
    path = tmpdir / "hover.csv"
    p.write_csv(path)
    return str(path)


def attitude_rate_stability(tmpdir: Path):
    """Paper gains, firmware mode, hover at 1 m with a 0.02/0.01/0.01 rad initial attitude error, no drag: the
    attitude error's peak over 5-6 s divided by its peak over 0.5-1.5 s (< 1: decays, stable). Attitude rates
    1000/k Hz (the 1 kHz tick), position at 100 Hz. Also the attitude loop alone (position gains zero)."""
    path = _hover_csv(tmpdir)
    out = {}
    cases = [(src, {}) for src in ("analytic", "jerksnap", "numeric")]
    cases.append(("attitude loop alone", {"kp_xi": (0.0,) * 3, "kd_xi": (0.0,) * 3, "ki_xi": (0.0,) * 3}))
    for name, prm in cases:
        res = []
        for div in range(2, 13):
            f = 1000.0 / div
            run, m = _m(mode="firmware", engine="c", att_rate_hz=f, trajectory=path, drag=False,
                        rate_source="jerksnap" if name == "attitude loop alone" else name,
                        init_att_err=(0.02, -0.01, 0.01), params=prm)
            a = np.abs(run.q[:, 1:] - run.q_ref[:, 1:]).max(axis=1)
            first = a[(run.t > 0.5) & (run.t < 1.5)].max()
            last = a[(run.t > 5.0) & (run.t <= 6.0)].max()
            ratio = float(last / first) if m["finite"] else float("inf")
            # stable: the error decays (ratio < 1/2) and stays small (< 0.01); a diverged run can show a
            # ratio below one once it has saturated, hence the second condition
            res.append({"att_rate_hz": f, "decay_ratio": ratio, "late_err": float(last),
                        "stable": bool(ratio < 0.5 and last < 0.01)})
        # the stable range from 500 Hz down to the first unstable rate
        first_bad = next((i for i, r in enumerate(res) if not r["stable"]), len(res))
        out[name] = {"runs": res,
                     "lowest_stable_hz": res[first_bad - 1]["att_rate_hz"] if first_bad > 0 else None,
                     "highest_unstable_hz": res[first_bad]["att_rate_hz"] if first_bad < len(res) else None}
    return out


def crazyflie_benchmark():
    rows = {}
    for T in (4.0, 6.0):
        for ff in (False, True):
            kw = dict(scenario="figure8", period=T, profile="crazyflie", motor_lag=0.02, engine="c",
                      drag_feedforward=ff)
            rows[f"figure-8 T={T:g} s, crazyflie, 20 ms lag, drag{', drag ff' if ff else ''}"] = _m(**kw)[1]
    for src in ("jerksnap", "numeric"):
        kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02, engine="c",
                  drag_feedforward=True, rate_source=src)
        rows[f"figure-8 T=4 s, crazyflie, 20 ms lag, drag ff, rates {src}"] = _m(**kw)[1]
    kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.05, engine="c", drag_feedforward=True)
    rows["figure-8 T=4 s, crazyflie, 50 ms lag, drag ff"] = _m(**kw)[1]
    rows["paper, crazyflie, motors, pushes"] = _m(profile="crazyflie", engine="c")[1]
    rows["paper, crazyflie, motors, 20 ms lag, pushes"] = _m(profile="crazyflie", engine="c", motor_lag=0.02)[1]
    rows["paper, crazyflie, motors, 20 ms lag, drag ff, no pushes"] = _m(profile="crazyflie", engine="c",
                                                                         motor_lag=0.02, drag_feedforward=True,
                                                                         pushes=False)[1]
    return rows


def _pole_gains(wp: float, wa: float, zeta: float = 0.9) -> dict:
    """Gains in the style of firmware_shim/core/gain_design.py: position (s^2 + 2 zeta wp s + wp^2)(s + a),
    a = 0.12 wp; attitude s^2 + 2 zeta wa s + wa^2 (yaw at 5/9 of wa)."""
    a = 0.12 * wp
    kd, kp, ki = 2 * zeta * wp + a, wp**2 + 2 * zeta * wp * a, wp**2 * a
    wy = wa * 5.0 / 9.0
    return {"kp_xi": (kp,) * 3, "kd_xi": (kd,) * 3, "ki_xi": (ki,) * 3,
            "kp_q": (wa**2, wa**2, wy**2), "kd_q": (2 * zeta * wa, 2 * zeta * wa, 2 * zeta * wy)}


def gain_sweep():
    """How low the figure-8 T=4 s benchmark can go by gains alone (no drag feed-forward), and whether the gains
    survive a 50 ms lag from a disturbed start (0.2 m, 10 deg, 2 rad/s per axis)."""
    rows = []
    for wp, wa in ((2.5, 9), (4, 15), (5, 20), (6, 25), (7, 30), (8, 35), (10, 40)):
        prm = _pole_gains(wp, wa)
        r = {"wp_rad_s": wp, "wa_rad_s": wa}
        for key, lag, ff in (("rms_20ms_m", 0.02, False), ("rms_20ms_ff_m", 0.02, True), ("rms_50ms_m", 0.05, False)):
            r[key] = _m(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=lag, engine="c",
                        drag_feedforward=ff, params=prm)[1]["rms_pos_err_norm_m"]
        run, m = _m(profile="crazyflie", motor_lag=0.05, engine="c", init_pos_err=(0.2, 0, 0),
                    init_att_err=(0.17, 0, 0), init_rate=(2, 2, 2), params=prm, pushes=False, t_end=5.0)
        r["disturbed_50ms_final_err_m"] = float(np.abs(run.pos_err[-500:]).max())
        rows.append(r)
    return rows


def mismatch():
    rows = {}
    for ms in (0.8, 1.2):
        for js in (0.8, 1.2):
            rows[f"paper, mass x{ms:g}, inertia x{js:g}"] = _m(mass_scale=ms, inertia_scale=js, pushes=False)[1]
            rows[f"crazyflie, mass x{ms:g}, inertia x{js:g}, 20 ms lag"] = _m(
                profile="crazyflie", engine="c", motor_lag=0.02, mass_scale=ms, inertia_scale=js, pushes=False)[1]
    return rows


def feasibility_reports():
    out = []
    for kw in (dict(), dict(profile="crazyflie"), dict(profile="crazyflie", scenario="figure8", period=6.0),
               dict(profile="crazyflie", scenario="figure8", period=4.0)):
        o = SimOptions(**kw)
        out.append(feasibility(build_trajectory(o), build_plant(o)))
    return out


def _md_table(rows: dict, keys: list[tuple[str, str]]) -> str:
    lines = ["| run | " + " | ".join(k[1] for k in keys) + " |", "|---|" + "---|" * len(keys)]
    for name, m in rows.items():
        cells = []
        for k, _ in keys:
            v = m.get(k)
            if isinstance(v, list):
                scale = 1e3 if k.endswith("_m") else 1.0
                cells.append("/".join(f"{scale * x:.3g}" for x in v))
            elif isinstance(v, float):
                cells.append(f"{1e3 * v:.3g}" if k.endswith("_m") else f"{v:.4g}")
            else:
                cells.append(str(v))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def figures(out: Path, mc_res=None) -> list[str]:
    from .plots import all_figures, fig_3d, fig_error
    paths = []
    for prof in ("paper", "crazyflie"):
        o = SimOptions(profile=prof, engine="c")
        run, _ = simulate(o)
        paths += all_figures(run, out, f"paper_{prof}", pushes=run.info["pushes"],
                             label=f"{prof} profile" + (", motor limits, firmware mode" if prof != "paper" else ""))
    run, _ = simulate(SimOptions(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02,
                                 drag_feedforward=True, engine="c"))
    p = out / "figure8_T4_crazyflie_3d.png"
    fig_3d(run, p, title="Figure-8 T = 4 s, crazyflie, 20 ms lag, drag ff")
    paths.append(str(p))
    p = out / "figure8_T4_crazyflie_error.png"
    fig_error(run, p, title="Figure-8 T = 4 s: position error (drag feed-forward)")
    paths.append(str(p))
    if mc_res is not None:
        from .montecarlo import plot_histogram
        paths.append(plot_histogram(mc_res, out))
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim.studies")
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--mc", type=int, default=1000, help="Monte Carlo flights (0: skip)")
    ap.add_argument("--no-figures", action="store_true")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res = {}
    res["paper"] = paper_reproduction()
    res["rate_sources"] = rate_sources()
    import tempfile
    with tempfile.TemporaryDirectory() as td:
        res["attitude_rate_stability"] = attitude_rate_stability(Path(td))
    res["crazyflie"] = crazyflie_benchmark()
    res["gain_sweep"] = gain_sweep()
    res["mismatch"] = mismatch()
    res["feasibility"] = feasibility_reports()
    mc = None
    if a.mc:
        from .montecarlo import MCConfig, run_montecarlo, summary_text
        mc = run_montecarlo(MCConfig(n=a.mc, seed=1))
        res["montecarlo"] = mc["summary"]
        res["montecarlo_text"] = summary_text(mc)
    from .bench import run as bench_run
    res["bench"] = bench_run(repeat=3, mc_flights=a.mc or 100)
    if not a.no_figures:
        res["figures"] = [Path(p).name for p in figures(out, mc)]
    res["wall_s"] = time.perf_counter() - t0
    (out / "results.json").write_text(json.dumps(res, indent=1, default=str))
    (out / "results.md").write_text(report(res))
    print(report(res))
    return 0


def report(res: dict) -> str:
    from .bench import table as bench_table
    keys = [("rms_pos_err_m", "RMS x/y/z (mm)"), ("max_pos_err_m", "max x/y/z (mm)"),
            ("max_thrust_N", "max T (N)"), ("time_saturated_s", "saturated (s)"), ("recovery_s", "recovery (s)")]
    P = res["paper"]
    nd = P["paper, no drag, no pushes"]
    dr = P["paper, drag, no pushes"]
    s = ["# flatquat simulation results", "",
         "Generated by `python -m sim.studies` (`make figures`); every number below is measured by that run. "
         "Controller: the C core of firmware_shim/core, float build, unless stated. Plant: (29)-(30), (10) with "
         "RKMK4 integration of the unit quaternion.", "",
         "## The paper reproduced (Section 4, paper profile, Table 1 gains, continuous mode: RK4 0.01 s)", "",
         PUSH_NOTE + ".", "",
         format_table(P), "",
         f"Without drag the loop tracks the paper scenario to {max(nd['max_pos_err_m']):.2g} m (float core; "
         f"{max(P['paper, no drag, no pushes (C double)']['max_pos_err_m']):.2g} m with the double build). "
         f"The drag (30), which the paper's controller does not model, costs RMS "
         + "/".join(f"{1e3 * x:.2f}" for x in dr["rms_pos_err_m"]) + " mm and max "
         + "/".join(f"{1e3 * x:.2f}" for x in dr["max_pos_err_m"]) + " mm (x/y/z); the drag feed-forward takes "
         "the max down to " + "/".join(f"{1e3 * x:.2g}" for x in
                                      P["paper, drag feed-forward, no pushes"]["max_pos_err_m"]) + " mm.", "",
         "## Rate sources of q_r (paper profile, drag)", "",
         "analytic: exact rates through fq_flat_map_rates with the feedback terms' derivatives; jerksnap: the same "
         "with the reference's jerk and snap only; numeric: backward differences of q_r at 0.01 s (the paper's "
         "method). Noise: position 1 mm, velocity 5 mm/s, attitude 2 mrad, gyro 5 mrad/s (1 sigma, per tick).", "",
         _md_table(res["rate_sources"], keys[:2] + [("max_q_err", "max abs(q - q_r)"),
                                                    ("max_qref_ddot_1_s2", "max 2nd diff of q_r (1/s^2)"),
                                                    ("rms_torque_Nm", "RMS torque (N m)")]), "",
         "## Attitude rate: where Table 1's gains lose stability (firmware mode)", "",
         "Hover with a 0.02/0.01/0.01 rad initial attitude error, position at 100 Hz, attitude at 1000/k Hz; "
         "stable = the peak attitude error over 5-6 s is below half that over 0.5-1.5 s and below 0.01.", "",
         "| rate source | lowest stable attitude rate (Hz) | highest unstable (Hz) |", "|---|---|---|"]
    for name, r in res["attitude_rate_stability"].items():
        lo, hi = r["lowest_stable_hz"], r["highest_unstable_hz"]
        s.append(f"| {name} | {'-' if lo is None else f'{lo:.1f}'} | {'-' if hi is None else f'{hi:.1f}'} |")
    s += ["", "The attitude loop alone (ZOH double integrator after the CTC cancellation, u = -K_p e - K_d e_dot) "
          "is stable for T < 2 K_d / K_p = 10 ms, i.e. above 100 Hz; closing Table 1's position loop around it "
          "(the q_r it sends moves at 100 Hz) raises the limit further.", "",
          "## The Crazyflie benchmark (crazyflie profile, motor limits, lag, drag; scored over the full-speed laps)",
          "", format_table(res["crazyflie"]), "",
          "How far gains alone go without the drag feed-forward (one column with it, for comparison); pole placement as in gain_design.py: position double pole at w_p "
          "(damping 0.9) plus an integrator pole, attitude w_a (damping 0.9); RMS of the error norm over the "
          "three full-speed laps of the T = 4 s figure-8; last column: largest error over the last 0.5 s of a "
          "5 s hover from a disturbed start (0.2 m, 10 deg, 2 rad/s per axis) with a 50 ms lag.", "",
          "| w_p (rad/s) | w_a (rad/s) | RMS, 20 ms lag (mm) | RMS, 20 ms lag, drag ff (mm) | RMS, 50 ms lag (mm) "
          "| disturbed start, 50 ms: final error (mm) |", "|---|---|---|---|---|---|"]
    for r in res.get("gain_sweep", []):
        s.append(f"| {r['wp_rad_s']:g} | {r['wa_rad_s']:g} | {1e3 * r['rms_20ms_m']:.3g} | "
                 f"{1e3 * r['rms_20ms_ff_m']:.3g} | {1e3 * r['rms_50ms_m']:.3g} | "
                 f"{1e3 * r['disturbed_50ms_final_err_m']:.3g} |")
    s += ["",
          "## Robustness: plant/controller mismatch", "", format_table(res["mismatch"]), ""]
    if "montecarlo_text" in res:
        s += ["## Monte Carlo", "", "```", res["montecarlo_text"], "```", ""]
    s += ["## Feasibility of the references", "", "| trajectory | profile | max T (N) | max motor (N) | limit (N) "
          "| max tilt (deg) | max rate (rad/s) | saturated (s) |", "|---|---|---|---|---|---|---|---|"]
    for f in res["feasibility"]:
        s.append(f"| {f['trajectory']} | {f['profile']} | {f['max_thrust_N']:.4g} | {f['max_motor_thrust_N']:.4g} "
                 f"| {f['motor_limit_N']} | {f['max_tilt_deg']:.3g} | {f['max_body_rate_rad_s']:.3g} "
                 f"| {f['time_saturated_s']:.3g} |")
    s += ["", "## Simulation benchmarks (this machine)", "", bench_table(res["bench"]), ""]
    if res.get("figures"):
        s += ["## Figures", ""] + [f"![{f}]({f})" for f in res["figures"]] + [""]
    return "\n".join(s)


if __name__ == "__main__":
    raise SystemExit(main())
