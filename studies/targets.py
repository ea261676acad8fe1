"""The robust crazyflie profile's targets (cases(), each with its limits): each case flown on the firmware path
(the app in the loop on the realistic Crazyflie 2.1), once on the fixed seed SEED with its command, and
as a Monte Carlo over the vehicle's realism draws (MC_FLIGHTS flights: motor spread, biases, noise, the CG offset's
direction, mass and inertia +-20 %, initial errors; sim.montecarlo), reported as mean and 95th percentile. The
figures are measured, printed by `flatquat figures` into docs/figures/results.md, and never asserted here: the
tests check behaviour.

Fault and step figures from the logged run (the fixed seed): the altitude loss is the largest z_ref - z after the
fault starts, the lateral excursion the largest horizontal error norm after it, the recovery time the time from
the fault's start until the error norm stays below RECOVER_BAND_M for the rest of the flight.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flatquat.sim.run import Run
from flatquat.sim.simulation import SimOptions, simulate

SEED = 1
MC_FLIGHTS = 200
BASE = dict(profile="crazyflie", motor_lag=0.02, seed=SEED, vehicle="crazyflie21")
CLI = "flatquat simulate --profile crazyflie --seed 1 --vehicle crazyflie21"   # + --set motor_lag=, the case
RECOVER_BAND_M = 0.020    # m: "back within 20 mm"
SETTLE_BAND_M = 0.005     # m: "hover within 5 mm"

CG5 = {"cg_offset": (0.005, 0.0, 0.0)}
WEAK = {"motor_fault": (0, 0.85, 0.0, 1e9)}
FAULT = {"motor_fault": (0, 0.5, 4.0, 0.5)}
NOISY = {"acc_noise": 1.0, "acc_bias": 0.5}
F4 = dict(scenario="figure8", period=4.0)
HOVER = dict(scenario="hover")


@dataclass(frozen=True)
class Case:
    name: str
    target: str
    kw: dict                      # SimOptions fields beyond BASE
    cli: str                      # the command-line options beyond CLI
    limits: dict = field(default_factory=dict)   # figure -> upper bound (see LIMIT_KEYS); the row says met / missed
    mc: bool = True               # also flown as a Monte Carlo over the draws
    extra: tuple = field(default=())   # names of the figures beyond RMS / attitude error (see _extra)
    compare_off: bool = False     # also fly it with the disturbance estimate off (rms_off_m; not_worse_than_off)


# The figures a Case's limits may bound (row keys, SI units) and how the report names them. "rms_ratio_of" bounds
# the row's RMS norm by the multiple of another case's (limits["rms_ratio_of"] = (case name, factor)).
LIMIT_KEYS = {"rms_pos_err_norm_m": "RMS", "rms_att_err_deg": "attitude RMS", "altitude_loss_m": "altitude loss",
              "lateral_m": "lateral", "recover_s": "recovery", "settle_s": "settle", "undershoot_m": "undershoot",
              "step_settle_s": "settle to 20 mm", "min_z_m": "lowest altitude",
              "not_worse_than_off": "RMS against the estimate off", "rms_tilt_deg": "tilt jitter RMS"}
# "not_worse_than_off": the row's RMS against the same flight with the disturbance estimate off (the app's PARAM
# dobBw = 0), with a slack of 1 % + 0.05 mm (the same seed, the same noise; tests/test_dob_noise.py uses it too).
OFF_SLACK = (1.01, 5e-5)


def cases() -> list[Case]:
    f4, hv = "--scenario figure8 --period 4", "--scenario hover"
    return [
        Case("figure-8 T=4 s, 20 ms lag", "<= 10 mm RMS", dict(**F4), f4, limits={"rms_pos_err_norm_m": 0.010}),
        Case("figure-8 T=4 s, 50 ms lag", "<= 15 mm RMS", dict(**F4, motor_lag=0.05), f4,
             limits={"rms_pos_err_norm_m": 0.015}),
        Case("hover", "<= 2 mm RMS, <= 0.5 deg RMS attitude jitter", dict(**HOVER), hv, extra=("jitter", "settle"),
             limits={"rms_pos_err_norm_m": 0.002, "rms_tilt_deg": 0.5}),
        Case("hover, CG 5 mm + m1 at 85 %", "attitude RMS <= 1 deg (no limit cycle); <= 3 mm",
             dict(**HOVER, vehicle_overrides={**CG5, **WEAK}), f"{hv} --set cg_offset=5,0,0 --motor-fault 1 0.85 0 1e9",
             limits={"rms_pos_err_norm_m": 0.003, "rms_att_err_deg": 1.0}),
        Case("figure-8 T=4 s, CG 5 mm + m1 at 85 %", "attitude RMS <= 1 deg; <= 20 mm",
             dict(**F4, vehicle_overrides={**CG5, **WEAK}), f"{f4} --set cg_offset=5,0,0 --motor-fault 1 0.85 0 1e9",
             limits={"rms_pos_err_norm_m": 0.020, "rms_att_err_deg": 1.0}),
        Case("figure-8 T=4 s, accelerometer noise 1.0, bias 0.5 m/s^2", "<= 20 mm; never worse than estimate off",
             dict(**F4, vehicle_overrides=NOISY), f"{f4} --set acc_noise=1.0 --set acc_bias=0.5", compare_off=True,
             limits={"rms_pos_err_norm_m": 0.020, "not_worse_than_off": True}),
        Case("hover, accelerometer noise 1.0, bias 0.5 m/s^2", "never worse than estimate off",
             dict(**HOVER, vehicle_overrides=NOISY), f"{hv} --set acc_noise=1.0 --set acc_bias=0.5", compare_off=True,
             limits={"not_worse_than_off": True}),
        Case("hover at 1 m, m1 at 50 % for 0.5 s from 4 s", "altitude loss <= 0.15 m, lateral <= 0.3 m, "
             "back within 20 mm in <= 2 s", dict(**HOVER, vehicle_overrides=FAULT),
             f"{hv} --motor-fault 1 0.5 4 0.5", extra=("fault",),
             limits={"altitude_loss_m": 0.15, "lateral_m": 0.3, "recover_s": 2.0}),
        Case("figure-8 T=4 s, mass +25 %", "<= 20 mm", dict(**F4, mass_scale=1.25), f"{f4} --set mass_scale=1.25",
             mc=False, limits={"rms_pos_err_norm_m": 0.020}),
        Case("figure-8 T=4 s, mass -25 %", "<= 20 mm", dict(**F4, mass_scale=0.75), f"{f4} --set mass_scale=0.75",
             mc=False, limits={"rms_pos_err_norm_m": 0.020}),
        Case("hover, mass +25 %", "within 5 mm in <= 1 s", dict(**HOVER, mass_scale=1.25),
             f"{hv} --set mass_scale=1.25", mc=False, extra=("settle",),
             limits={"settle_s": 1.0}),
        Case("hover, mass -25 %", "within 5 mm in <= 1 s", dict(**HOVER, mass_scale=0.75),
             f"{hv} --set mass_scale=0.75", mc=False, extra=("settle",),
             limits={"settle_s": 1.0}),
        Case("2 m raw step down (no feed-forward)", "undershoot <= 50 mm, no ground contact, settle to 20 mm in <= 3 s",
             dict(scenario="step"), "--scenario step", mc=False, extra=("step",),
             limits={"undershoot_m": 0.050, "min_z_m": None, "step_settle_s": 3.0}),
        Case("figure-8 T=3 s", "<= 2x the T=4 s error", dict(scenario="figure8", period=3.0),
             "--scenario figure8 --period 3",
             limits={"rms_ratio_of": ("figure-8 T=4 s, 20 ms lag", 2.0)}),
    ]


def time_in_band(run: Run, t0: float, band: float) -> float | None:
    """Seconds from t0 until the position error norm stays below band to the end of the run (None: never)."""
    err = np.linalg.norm(run.pos_err, axis=1)
    sel = run.t >= t0 - 1e-9
    ts, es = run.t[sel], err[sel]
    above = np.nonzero(es >= band)[0]
    if above.size == 0:
        return 0.0
    if above[-1] == es.size - 1:
        return None
    return float(ts[above[-1] + 1] - t0)


def fault_figures(run: Run, t_fault: float) -> dict:
    """Altitude loss (m), lateral excursion (m) and recovery time (s) after a fault starting at t_fault."""
    sel = run.t >= t_fault - 1e-9
    e = run.pos_err[sel]                       # reference minus position (m)
    z_loss = float(np.max(run.ref.pos[sel, 2] - run.pos[sel, 2]))
    return {"altitude_loss_m": max(z_loss, 0.0), "lateral_m": float(np.max(np.hypot(e[:, 0], e[:, 1]))),
            "recover_s": time_in_band(run, t_fault, RECOVER_BAND_M)}


def _extra(case: Case, run: Run) -> dict:
    out = {}
    if "fault" in case.extra:
        out.update(fault_figures(run, case.kw["vehicle_overrides"]["motor_fault"][2]))
    if "settle" in case.extra:
        out["settle_s"] = time_in_band(run, 0.0, SETTLE_BAND_M)
    if "step" in case.extra:
        out.update(step_figures(run, STEP_T))
    if "jitter" in case.extra:
        out["rms_tilt_deg"] = tilt_jitter_deg(run, HOVER_SCORED_FROM)
    return out


HOVER_SCORED_FROM = 2.0   # s: sim.trajectory.Hover's scored window starts here


def tilt_jitter_deg(run: Run, t0: float) -> float:
    """RMS of the vehicle's tilt (the angle of its thrust axis from +z, deg) from t0: the attitude jitter of a
    hover (its reference is level). The attitude error RMS beside it also holds the jitter of the reference, which
    the position law's inputs (the state estimate's noise) shake."""
    q = run.q[run.t >= t0 - 1e-9]
    c = np.clip(1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2) / np.sum(q * q, axis=1), -1.0, 1.0)
    return float(np.degrees(np.sqrt(np.mean(np.arccos(c) ** 2))))


STEP_T = 3.0   # s: when RawStep's default steps


def step_figures(run: Run, t_step: float) -> dict:
    """After a raw step at t_step: the undershoot (m) below the new target (in the step's direction, 0 when none),
    the lowest altitude (m; <= 0 is ground contact) and the time (s) from the step until the error stays within
    RECOVER_BAND_M (20 mm)."""
    sel = run.t >= t_step - 1e-9
    past = run.ref.pos[sel, 2] - run.pos[sel, 2]          # > 0: below the target
    return {"undershoot_m": max(float(np.max(past)), 0.0), "min_z_m": float(np.min(run.pos[:, 2])),
            "step_settle_s": time_in_band(run, t_step, RECOVER_BAND_M)}


def _mc(case: Case, n: int) -> dict:
    from flatquat.studies.montecarlo import MCConfig, run_montecarlo
    kw = case.kw
    cfg = MCConfig(n=n, seed=SEED, vehicle=BASE["vehicle"], scenario=kw["scenario"],
                   period=kw.get("period", 6.0), motor_lag=kw.get("motor_lag", BASE["motor_lag"]),
                   vehicle_overrides=kw.get("vehicle_overrides", {}))
    res = run_montecarlo(cfg)
    fl = res["flights"]

    def st(key):
        x = np.array([f[key] for f in fl], dtype=float)
        return {"mean": float(x.mean()), "p95": float(np.percentile(x, 95)), "max": float(x.max())}
    return {"n": n, "rms_pos_err_norm_m": st("rms_pos_err_norm_m"), "max_pos_err_m": st("max_pos_err_m"),
            "rms_att_err_deg": st("rms_att_err_deg"), "all_finite": bool(all(f["finite"] for f in fl))}


def targets(mc_flights: int = MC_FLIGHTS) -> dict:
    """Every case of cases(): the seed-SEED flight's figures and command, and its Monte Carlo (0: none)."""
    rows = {}
    for c in cases():
        run, m = simulate(SimOptions(**{**BASE, **c.kw}))
        lag = c.kw.get("motor_lag", BASE["motor_lag"])
        row = {"target": c.target, "command": f"{CLI} --set motor_lag={lag:g} {c.cli}",
               "rms_pos_err_norm_m": m["rms_pos_err_norm_m"], "max_pos_err_m": float(max(m["max_pos_err_m"])),
               "rms_att_err_deg": m["rms_att_err_deg"], "max_tilt_deg": m["max_tilt_deg"],
               "finite": m["finite"], **_extra(c, run)}
        if c.compare_off:
            off = simulate(SimOptions(**{**BASE, **c.kw, "app_params": (("dobBw", 0.0),)}))[1]
            row["rms_off_m"] = off["rms_pos_err_norm_m"]
        if c.mc and mc_flights:
            row["montecarlo"] = _mc(c, mc_flights)
        rows[c.name] = row
    for c in cases():
        rows[c.name]["missed"] = missed(c, rows)
    return rows


def missed(case: Case, rows: dict) -> list[str]:
    """The case's limits that its seed-SEED row misses, each as '<figure> <value> > <limit>' (SI units, with the
    unit); [] when every limit is met. A figure that never happened (recovery or settling: None) misses."""
    r, out = rows[case.name], []
    unit = lambda k: "deg" if k.endswith("_deg") else "s" if k.endswith("_s") else "m"   # noqa: E731
    for key, lim in case.limits.items():
        if key == "rms_ratio_of":
            other, factor = lim
            bound = factor * rows[other]["rms_pos_err_norm_m"]
            if not r["rms_pos_err_norm_m"] <= bound:
                out.append(f"RMS {r['rms_pos_err_norm_m']:.4g} m > {factor:g} x {other}'s = {bound:.4g} m")
            continue
        if key == "not_worse_than_off":
            bound = OFF_SLACK[0] * r["rms_off_m"] + OFF_SLACK[1]
            if not r["rms_pos_err_norm_m"] <= bound:
                out.append(f"RMS {r['rms_pos_err_norm_m']:.4g} m > estimate off {r['rms_off_m']:.4g} m")
            continue
        if key == "min_z_m":
            if not r["min_z_m"] > 0.0:
                out.append(f"ground contact (lowest altitude {r['min_z_m']:.3g} m)")
            continue
        v = r[key]
        if v is None:
            out.append(f"{LIMIT_KEYS[key]} never (limit {lim:g} {unit(key)})")
        elif not v <= lim:
            out.append(f"{LIMIT_KEYS[key]} {v:.4g} {unit(key)} > {lim:g} {unit(key)}")
    return out


def report(rows: dict) -> list[str]:
    """The results.md section."""
    if not rows:
        return []
    mm = lambda x: f"{1e3 * x:.3g}"   # noqa: E731
    out = ["## The robust profile's targets", "",
           "Firmware path, crazyflie21; the flight of seed 1 with its command, and the Monte Carlo over the "
           "vehicle's draws (" + f"{MC_FLIGHTS}" + " flights each: motor spread, biases, noise, CG direction, mass "
           "and inertia +-20 %, initial errors; mean / 95th percentile). Fault figures: altitude loss = max z_ref - z "
           "after the fault starts, lateral = max horizontal error after it, recovery = from the fault's start until "
           "the error stays below 20 mm. Settle: from t = 0 until the error stays below 5 mm.", "",
           "| case | target | met | RMS (mm) | max (mm) | att. RMS (deg) | other | MC RMS mean / p95 (mm) | command |",
           "|---|---|---|---|---|---|---|---|---|"]
    for name, r in rows.items():
        other = []
        if "altitude_loss_m" in r:
            rec = r["recover_s"]
            other.append(f"alt. loss {mm(r['altitude_loss_m'])} mm, lateral {mm(r['lateral_m'])} mm, recovery "
                         + (f"{rec:.2f} s" if rec is not None else "never"))
        if "settle_s" in r:
            fmt = lambda s: f"{s:.2f} s" if s is not None else "never"   # noqa: E731
            nominal = rows.get("hover", {})
            other.append("settle " + fmt(r["settle_s"]) + (f" (the nominal-mass hover: {fmt(nominal['settle_s'])}, "
                                                           "the estimate's own error)"
                                                           if name != "hover" and "settle_s" in nominal else ""))
        if "undershoot_m" in r:
            st = r["step_settle_s"]
            other.append(f"undershoot {mm(r['undershoot_m'])} mm, lowest {r['min_z_m']:.3f} m, settle "
                         + (f"{st:.2f} s" if st is not None else "never"))
        if "rms_tilt_deg" in r:
            other.append(f"tilt jitter RMS {r['rms_tilt_deg']:.2f} deg")
        if "rms_off_m" in r:
            other.append(f"estimate off {mm(r['rms_off_m'])} mm")
        mc = r.get("montecarlo")
        mct = (f"{mm(mc['rms_pos_err_norm_m']['mean'])} / {mm(mc['rms_pos_err_norm_m']['p95'])}"
               + ("" if mc["all_finite"] else " (non-finite flights)")) if mc else "-"
        met = "yes" if not r["missed"] else "MISSED: " + "; ".join(r["missed"])
        out.append(f"| {name} | {r['target']} | {met} | {mm(r['rms_pos_err_norm_m'])} | {mm(r['max_pos_err_m'])} | "
                   f"{r['rms_att_err_deg']:.2f} | {'; '.join(other) or '-'} | {mct} | `{r['command']}` |")
    return out + [""]
