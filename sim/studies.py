"""The paper reproduced and the studies of issue 4, written as docs/figures/results.md (+ results.json) and PNGs.

  flatquat figures [--out docs/figures] [--mc 1000]   (make figures)

Every number in results.md comes from a run made here; nothing is typed in. The controller is the C core (float
build) unless a row says otherwise.

results.json and results.md hold only what is the same on every run (the flights are seeded, the Monte Carlo's
flights come back in order): a rerun is byte-identical. Wall times (the whole run, the Monte Carlo's, the
simulation benchmarks of sim/bench.py) depend on the machine: they are printed after the report, never written.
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


ALONE = {"dob_bw": 0.0}   # the paper's laws alone: the core's acceleration feedback (item 10) off


def crazyflie_benchmark():
    """Issue 4's benchmark and its variants. 'accel fb' is the crazyflie profile as it ships (the disturbance
    estimate from the measured acceleration, 20 rad/s); 'PID alone' switches it off (the paper's laws only)."""
    rows = {}
    for T in (4.0, 6.0):
        for ff in (False, True):
            for name, prm in (("accel fb", {}), ("PID alone", ALONE)):
                kw = dict(scenario="figure8", period=T, profile="crazyflie", motor_lag=0.02, engine="c",
                          drag_feedforward=ff, params=prm)
                rows[f"figure-8 T={T:g} s, 20 ms lag, drag, {name}{', drag ff' if ff else ''}"] = _m(**kw)[1]
    for src in ("jerksnap", "numeric"):
        kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02, engine="c", rate_source=src)
        rows[f"figure-8 T=4 s, 20 ms lag, drag, accel fb, rates {src}"] = _m(**kw)[1]
    for ff in (False, True):
        for name, prm in (("accel fb", {}), ("PID alone", ALONE)):
            kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.05, engine="c",
                      drag_feedforward=ff, params=prm)
            rows[f"figure-8 T=4 s, 50 ms lag, drag, {name}{', drag ff' if ff else ''}"] = _m(**kw)[1]
    from .params import TYPICAL_NOISE
    rows["figure-8 T=4 s, 20 ms lag, drag, accel fb, sensor noise"] = _m(
        scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02, engine="c", noise=TYPICAL_NOISE)[1]
    # the feed-forward with a wrong coefficient (the plant keeps the paper's drag), with and without the estimate
    k = _paper_k_drag()
    for scale in (0.5, 1.5, 2.0):
        for name, prm in (("accel fb", {}), ("PID alone", ALONE)):
            kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02, engine="c",
                      params={"k_drag": scale * k, **prm})
            rows[f"figure-8 T=4 s, 20 ms lag, drag, {name}, drag ff x{scale:g} of the plant's"] = _m(**kw)[1]
    rows["paper, crazyflie, motors, pushes"] = _m(profile="crazyflie", engine="c")[1]
    rows["paper, crazyflie, motors, 20 ms lag, pushes"] = _m(profile="crazyflie", engine="c", motor_lag=0.02)[1]
    rows["paper, crazyflie, motors, 20 ms lag, pushes, PID alone"] = _m(profile="crazyflie", engine="c",
                                                                        motor_lag=0.02, params=ALONE)[1]
    rows["paper, crazyflie, motors, 20 ms lag, drag ff, no pushes"] = _m(profile="crazyflie", engine="c",
                                                                         motor_lag=0.02, drag_feedforward=True,
                                                                         pushes=False)[1]
    return rows


DOB_SWEEP = (0.0, 5.0, 10.0, 20.0, 30.0, 40.0)   # rad/s


def dob_sweep():
    """The acceleration feedback's bandwidth dob_bw on the benchmark (figure-8 T = 4 s, no drag feed-forward):
    closed-loop RMS error norm at 20 and 50 ms of motor lag, with the typical sensor noise, the linear prediction
    of flatquat/design.py, and the disturbed start (0.2 m, 10 deg, spinning) with 50 ms of lag."""
    from .params import TYPICAL_NOISE
    gd = gain_design()
    pos, att = gd.axis_gains()
    rows = []
    for bw in DOB_SWEEP:
        prm = {"dob_bw": bw}
        r = {"dob_bw_rad_s": bw}
        for key, lag, noise in (("rms_20ms_m", 0.02, None), ("rms_50ms_m", 0.05, None),
                                ("rms_20ms_noise_m", 0.02, TYPICAL_NOISE)):
            r[key] = _m(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=lag, engine="c",
                        noise=noise, params=prm)[1]["rms_pos_err_norm_m"]
        r["predicted_20ms_m"] = gd.figure8_drag_rms(pos, att, 0.02, dob_bw=bw)
        run, m = _m(profile="crazyflie", motor_lag=0.05, engine="c", init_pos_err=(0.2, -0.1, 0.1),
                    init_att_err=(0.1234, 0.1234, 0), init_rate=(3, -2, 5), params=prm, pushes=False, t_end=8.0,
                    drag=False)
        r["disturbed_50ms_final_err_m"] = float(np.abs(run.pos_err[-500:]).max())
        rows.append(r)
    return rows


def gain_design():
    """flatquat.design (how the crazyflie profile's gains were chosen)."""
    from .. import design
    return design


def _paper_k_drag() -> float:
    """rho C_D A / (2 m) of the paper's drag (30) on the crazyflie plant's mass [1/m] (the --drag-feedforward
    value)."""
    from .params import plant_profile
    p = plant_profile("crazyflie")
    return p.drag_k / p.mass


def _pole_gains(wp: float, wa: float, zeta: float = 0.5, p: float = 1.0, zeta_a: float = 0.9) -> dict:
    """Gains of the family of flatquat/design.py: position (s^2 + 2 zeta wp s + wp^2)(s + p),
    attitude s^2 + 2 zeta_a wa s + wa^2 (yaw as the profile), integrator clamp 0.5 g / K_i."""
    gd = gain_design()
    kp, kd, ki = gd.pid_from_poles(wp, zeta, p)
    kpq, kdq = gd.pd_from_poles(wa, zeta_a)
    kpy, kdy = gd.pd_from_poles(*gd.YAW_POLES)
    return {"kp_xi": (kp,) * 3, "kd_xi": (kd,) * 3, "ki_xi": (ki,) * 3, "kp_q": (kpq, kpq, kpy),
            "kd_q": (kdq, kdq, kdy), "int_xi_max": (gd.A_INT_MAX / ki,) * 3}


GAIN_SWEEP = ((2.5, 9.0, 0.9, 0.3), (4.0, 10.0, 0.5, 1.0), (5.0, 12.5, 0.5, 1.0), (6.0, 15.0, 0.5, 1.0),
              (7.0, 17.5, 0.5, 1.0), (8.0, 20.0, 0.5, 1.0), (10.0, 25.0, 0.5, 1.0))


def gain_sweep():
    """How low the figure-8 T=4 s benchmark can go by gains alone (no drag feed-forward): the pole family of
    flatquat/design.py at growing bandwidth (attitude at 2.5 times the position), with the linearised margins at 20
    and 50 ms of lag, the linear prediction, the closed-loop RMS, and the disturbed start of the closed-loop
    tests (0.2/-0.1/0.1 m, 10 deg, 3/-2/5 rad/s) with a 50 ms lag. The first row is the profile's former design
    ((s^2 + 4.5 s + 6.25)(s + 0.3), attitude 9 rad/s)."""
    gd = gain_design()
    rows = []
    for wp, wa, zeta, p in GAIN_SWEEP:
        prm = {**_pole_gains(wp, wa, zeta, p), **ALONE}
        if (wp, wa) == (2.5, 9.0):                    # the former profile's limits too
            prm.update(int_xi_max=(2.0,) * 3, tilt_max=0.7, pos_err_max=1.0)
        pos = (prm["kp_xi"][0], prm["kd_xi"][0], prm["ki_xi"][0])
        att = (prm["kp_q"][0], prm["kd_q"][0], 1.0)
        r = {"wp_rad_s": wp, "wa_rad_s": wa, "zeta": zeta, "p_rad_s": p}
        for tau in (0.02, 0.05):
            z, re = gd.min_damping(pos, att, tau)
            r[f"modulus_margin_{int(tau * 1e3)}ms"] = gd.margins(gd.loop_gain(pos, att, tau))["modulus"] \
                if re < 0 else 0.0
            r[f"min_damping_{int(tau * 1e3)}ms"] = z
        r["predicted_20ms_m"] = gd.figure8_drag_rms(pos, att, 0.02) if r["min_damping_50ms"] > 0 else float("nan")
        for key, lag, ff in (("rms_20ms_m", 0.02, False), ("rms_20ms_ff_m", 0.02, True), ("rms_50ms_m", 0.05, False)):
            r[key] = _m(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=lag, engine="c",
                        drag_feedforward=ff, params=prm)[1]["rms_pos_err_norm_m"]
        run, m = _m(profile="crazyflie", motor_lag=0.05, engine="c", init_pos_err=(0.2, -0.1, 0.1),
                    init_att_err=(0.1234, 0.1234, 0), init_rate=(3, -2, 5), params=prm, pushes=False, t_end=8.0,
                    drag=False)
        r["disturbed_50ms_final_err_m"] = float(np.abs(run.pos_err[-500:]).max())
        r["disturbed_50ms_saturated_s"] = m["time_saturated_s"]
        rows.append(r)
    return rows


def mass_absorption():
    """Paper scenario, crazyflie profile, 20 ms lag, plant mass x0.8 / x1.2 (the controller keeps 0.029 kg): the
    largest altitude error and the time after which it stays within 5 mm; and the same with the former gains."""
    out = {}
    old = {"kp_xi": (7.6,) * 3, "kd_xi": (4.8,) * 3, "ki_xi": (1.875,) * 3, "kp_q": (81.0, 81.0, 25.0),
           "kd_q": (16.2, 16.2, 9.0), "int_xi_max": (2.0,) * 3, "tilt_max": 0.7, "pos_err_max": 1.0}
    for name, prm in (("profile (accel fb)", {}), ("profile, PID alone", ALONE), ("former gains", {**old, **ALONE})):
        for ms in (0.8, 1.2):
            run, m = _m(profile="crazyflie", engine="c", motor_lag=0.02, mass_scale=ms, pushes=False, params=prm)
            ez = np.abs(run.pos_err[:, 2])
            above = np.nonzero(ez > 5e-3)[0]
            settle = float(run.t[above[-1]]) if above.size else 0.0
            out[f"{name}, mass x{ms:g}"] = {"max_alt_err_m": float(ez.max()), "within_5mm_after_s": settle,
                                            "rms_pos_err_norm_m": m["rms_pos_err_norm_m"],
                                            "end_s": float(run.t[-1])}
    return out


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
        o = SimOptions(profile=prof, engine="c" if prof == "crazyflie" else None)   # C loop: firmware mode only
        run, _ = simulate(o)
        paths += all_figures(run, out, f"paper_{prof}", pushes=run.info["pushes"],
                             label=f"{prof} profile" + (", motor limits, firmware mode" if prof != "paper" else ""))
    run, _ = simulate(SimOptions(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02, engine="c"))
    p = out / "figure8_T4_crazyflie_3d.png"
    fig_3d(run, p, title="Figure-8 T = 4 s, crazyflie, 20 ms lag, paper drag, no drag coefficient known")
    paths.append(str(p))
    p = out / "figure8_T4_crazyflie_error.png"
    fig_error(run, p, title="Figure-8 T = 4 s: position error (acceleration feedback, no drag feed-forward)")
    paths.append(str(p))
    if mc_res is not None:
        from .montecarlo import plot_histogram
        paths.append(plot_histogram(mc_res, out))
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="flatquat figures")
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
    res["dob_sweep"] = dob_sweep()
    res["gain_sweep"] = gain_sweep()
    res["mismatch"] = mismatch()
    res["mass_absorption"] = mass_absorption()
    res["feasibility"] = feasibility_reports()
    mc = None
    if a.mc:
        from .montecarlo import MCConfig, run_montecarlo, summary_text
        mc = run_montecarlo(MCConfig(n=a.mc, seed=1))
        res["montecarlo"] = _deterministic_mc_summary(mc["summary"])
        res["montecarlo_text"] = _deterministic_mc_text(summary_text(mc), mc["summary"])
    if not a.no_figures:
        res["figures"] = [Path(p).name for p in figures(out, mc)]
    (out / "results.json").write_text(json.dumps(res, indent=1, default=str))
    (out / "results.md").write_text(report(res))
    print(report(res))
    # this machine's figures: printed, not written
    from .bench import run as bench_run, table as bench_table
    t1 = time.perf_counter()
    bench = bench_run(repeat=3, mc_flights=a.mc or 100)
    lines = ["## This run (printed only; not in results.json or results.md)", "",
             f"- `flatquat figures`: {t1 - t0:.1f} s wall"
             + (f"; the {a.mc}-flight Monte Carlo {mc['summary']['wall_s']:.2f} s on {mc['summary']['workers']} "
                f"workers" if mc is not None else "") + ".",
             "", "Simulation benchmarks (sim/bench.py, wall time on this machine, "
             f"{time.perf_counter() - t1:.1f} s):", "", bench_table(bench), ""]
    print("\n".join(lines))
    return 0


# Keys of the Monte Carlo summary that describe the machine, not the flights (wall time, worker processes).
MC_HOST_KEYS = ("wall_s", "workers")


def _deterministic_mc_summary(summ: dict) -> dict:
    return {k: v for k, v in summ.items() if k not in MC_HOST_KEYS}


def _deterministic_mc_text(text: str, summ: dict) -> str:
    """summary_text without the wall time and the worker count (the flights do not depend on either)."""
    for part in (f" in {summ['wall_s']:.2f} s", f", {summ['workers']} workers"):
        assert part in text, (part, text)
        text = text.replace(part, "", 1)
    return text


def report(res: dict) -> str:
    keys = [("rms_pos_err_m", "RMS x/y/z (mm)"), ("max_pos_err_m", "max x/y/z (mm)"),
            ("max_thrust_N", "max T (N)"), ("time_saturated_s", "saturated (s)"), ("recovery_s", "recovery (s)")]
    P = res["paper"]
    nd = P["paper, no drag, no pushes"]
    dr = P["paper, drag, no pushes"]
    s = ["# flatquat simulation results", "",
         "Generated by `flatquat figures` (`make figures`); every number below is measured by that run. "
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
          "", "'accel fb': the crazyflie profile as it ships, with the core's acceleration feedback (a 20 rad/s "
          "estimate of the disturbance acceleration from the measured acceleration, subtracted from (20); "
          "fq_controller.c item 10); 'PID alone': the paper's laws only (dob_bw = 0); 'drag ff': the drag "
          "feed-forward with the paper's coefficient (matched to the plant unless a factor is given). Sensor noise: "
          "position 1 mm, velocity 5 mm/s, attitude 2 mrad, gyro 5 mrad/s, acceleration 0.1 m/s^2 (1 sigma per "
          "1 kHz tick).", "", format_table(res["crazyflie"]), "",
          "The estimate's bandwidth (figure-8 T = 4 s, drag, no feed-forward; RMS of the error norm over the "
          "full-speed laps; the linear prediction of flatquat/design.py; the disturbed start of the closed-loop tests "
          "with 50 ms of lag, largest error over its last 0.5 s). The profile uses 20 rad/s: the vertical loop "
          "the estimate closes around the motor lag keeps damping >= 0.25 at 50 ms up to ~30 rad/s "
          "(flatquat/design.py), and the accelerometer noise reaches the torque in proportion to the bandwidth.", "",
          "| dob_bw (rad/s) | RMS, 20 ms lag (mm) | RMS, 50 ms lag (mm) | RMS, 20 ms, noise (mm) | predicted, 20 ms "
          "(mm) | disturbed start, 50 ms: final error (mm) |", "|---|---|---|---|---|---|"]
    for r in res.get("dob_sweep", []):
        s.append(f"| {r['dob_bw_rad_s']:g} | {1e3 * r['rms_20ms_m']:.3g} | {1e3 * r['rms_50ms_m']:.3g} "
                 f"| {1e3 * r['rms_20ms_noise_m']:.3g} | {1e3 * r['predicted_20ms_m']:.3g} "
                 f"| {1e3 * r['disturbed_50ms_final_err_m']:.3g} |")
    s += ["",
          "How far gains alone go (acceleration feedback off) without the drag feed-forward (one column with it, "
          "for comparison), in the pole "
          "family of flatquat/design.py: position (s^2 + 2 zeta w_p s + w_p^2)(s + p), attitude "
          "w_a = 2.5 w_p (damping 0.9); the first row is the profile's former design. Margins of the linearised "
          "cascade at the motor input (modulus margin min |1 + L|, smallest damping ratio of the poles; the design "
          "asks >= 0.5 / 0.45 at 20 ms and >= 0.35 / 0.25 at 50 ms); the linear prediction and the closed-loop "
          "RMS of the error norm over the three full-speed laps of the T = 4 s figure-8; last columns: largest "
          "error over the last 0.5 s of an 8 s hover from the closed-loop tests' disturbed start (0.2 m, 10 deg, "
          "3/-2/5 rad/s) with a 50 ms lag, and the time the motors saturated in it. The profile is the w_p = 6 row "
          "(with its tilt and error clamps).", "",
          "| w_p (rad/s) | zeta | p (rad/s) | w_a (rad/s) | modulus margin 20 / 50 ms | min damping 20 / 50 ms "
          "| predicted RMS, 20 ms (mm) | RMS, 20 ms lag (mm) | RMS, 20 ms lag, drag ff (mm) | RMS, 50 ms lag (mm) "
          "| disturbed start, 50 ms: final error (mm) | saturated (s) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res.get("gain_sweep", []):
        s.append(f"| {r['wp_rad_s']:g} | {r['zeta']:g} | {r['p_rad_s']:g} | {r['wa_rad_s']:g} "
                 f"| {r['modulus_margin_20ms']:.2f} / {r['modulus_margin_50ms']:.2f} "
                 f"| {r['min_damping_20ms']:.2f} / {r['min_damping_50ms']:.2f} | {1e3 * r['predicted_20ms_m']:.3g} "
                 f"| {1e3 * r['rms_20ms_m']:.3g} | {1e3 * r['rms_20ms_ff_m']:.3g} | {1e3 * r['rms_50ms_m']:.3g} | "
                 f"{1e3 * r['disturbed_50ms_final_err_m']:.3g} | {r['disturbed_50ms_saturated_s']:.3g} |")
    s += ["", "Drag feed-forward: off by default in the crazyflie profile, because no drag coefficient has been "
          "identified for the Crazyflie; `--drag-feedforward` sets the paper's model (30) on the Crazyflie's mass, "
          f"rho C_D A / (2 m) = {_paper_k_drag():.4f} 1/m, which is also the simulated plant's drag (so the 'drag "
          "ff' rows are a matched model); the 'drag ff xS' rows show what a coefficient off by the factor S costs.",
          "", "## Robustness: plant/controller mismatch", "", format_table(res["mismatch"]), ""]
    if res.get("mass_absorption"):
        s += ["Mass mismatch (paper scenario, crazyflie profile, 20 ms lag): largest altitude error, and the time "
              "after which it stays within 5 mm (the run's end if it never does).", "",
              "| run | max altitude error (mm) | within 5 mm after (s) | RMS error norm (mm) |", "|---|---|---|---|"]
        for name, r in res["mass_absorption"].items():
            after = (f"{r['within_5mm_after_s']:.2f}" if r["within_5mm_after_s"] < r["end_s"] - 0.05
                     else "never (run ends at %.0f s)" % r["end_s"])
            s.append(f"| {name} | {1e3 * r['max_alt_err_m']:.3g} | {after} | {1e3 * r['rms_pos_err_norm_m']:.3g} |")
        s.append("")
    if "montecarlo_text" in res:
        s += ["## Monte Carlo", "", "```", res["montecarlo_text"], "```", ""]
    s += ["## Feasibility of the references", "", "| trajectory | profile | max T (N) | max motor (N) | limit (N) "
          "| max tilt (deg) | max rate (rad/s) | saturated (s) |", "|---|---|---|---|---|---|---|---|"]
    for f in res["feasibility"]:
        s.append(f"| {f['trajectory']} | {f['profile']} | {f['max_thrust_N']:.4g} | {f['max_motor_thrust_N']:.4g} "
                 f"| {f['motor_limit_N']} | {f['max_tilt_deg']:.3g} | {f['max_body_rate_rad_s']:.3g} "
                 f"| {f['time_saturated_s']:.3g} |")
    s.append("")
    if res.get("figures"):
        s += ["## Figures", ""] + [f"![{f}]({f})" for f in res["figures"]] + [""]
    return "\n".join(s)


if __name__ == "__main__":
    raise SystemExit(main())
