"""The paper reproduced and the Crazyflie benchmark's studies, flown and written as docs/figures/results.json, PNGs
and results.md (its text: studies/results_md.py; what the studies fly: studies/settings.py).

  flatquat figures [--out docs/figures] [--mc 1000]   (make figures; `run` here, its options in flatquat/cli.py)

Every number in results.md comes from a run made here; nothing is typed in. The controller is the C core (float
build) unless a row says otherwise.

Two kinds of Crazyflie rows (the honest-figures rule: a Crazyflie figure is flown with the app in the loop on the
realistic vehicle):
- the Crazyflie figures, `firmware_path()` and the rows marked "firmware path": the app itself (controllerOutOfTree,
  its PARAM defaults) in the loop, fed only what the firmware gives it, its control_t through the firmware's motor
  path, on the realistic vehicle `crazyflie21` (SimOptions.vehicle, sim/firmware.py); the `ideal` vehicle of the
  same path is a comparison row, never the headline;
- the core-level loop (SimOptions.vehicle None: the controller core fed directly, with the reference snap, on an
  idealised plant), kept for the studies that override the core's parameters per flight (the firmware path flies
  the app's own defaults): labelled in results.md as CORE_LEVEL, a comparison only, not a Crazyflie figure.
The paper reproduction (paper profile, continuous mode) reproduces the paper; it is not a Crazyflie figure.

results.json and results.md hold only what is the same on every run (the flights are seeded, the Monte Carlo's
flights come back in order): a rerun is byte-identical. Wall times (the whole run, the Monte Carlo's, the
simulation benchmarks of studies/walltime.py) depend on the machine: they are printed after the report, never written.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from flatquat import vehicles
from flatquat.sim.metrics import feasibility
from flatquat.sim.simulation import SimOptions, build_plant, build_trajectory, simulate
from flatquat.studies.results_md import report
from flatquat.studies.settings import (ALONE, DOB_BIASES, DOB_NOISES, DOB_SWEEP, FW_BASE, FW_CLI, FW_CLI_OWN_LAG,
                                       GAIN_SWEEP, HEADLINE, MC_CORE_LEVEL, MC_FIRMWARE, MC_TARGETS, PREVIOUS, SEED,
                                       SEEDS, paper_k_drag)


def _m(**kw):
    return simulate(SimOptions(**kw))


def paper_reproduction():
    rows = {}
    for label, kw in (("paper, no drag, no pushes", dict(drag=False, pushes=False)),
                      ("paper, no drag, no pushes (C double)", dict(drag=False, pushes=False, precision="double")),
                      ("paper, drag, no pushes", dict(pushes=False)),
                      ("paper, drag, pushes (Fig. 3)", dict()),
                      ("paper, drag, pushes, firmware mode", dict(mode="firmware")),
                      ("paper, drag feed-forward, no pushes", dict(pushes=False, drag_feedforward=True)),
                      ("paper, drag, numeric q_r rates (the paper's)", dict(pushes=False, rate_source="numeric"))):
        rows[label] = _m(**kw)[1]
    return rows


def rate_sources():
    from flatquat.sim.params import TYPICAL_NOISE
    rows = {}
    cases = [("continuous", {}, ""), ("firmware", {}, ""), ("continuous", {"pushes": True}, ", pushes"),
             ("firmware", {"noise": TYPICAL_NOISE, "seed": 3}, ", sensor noise")]
    for mode, extra, tag in cases:
        for src in ("analytic", "jerksnap", "numeric"):
            kw = dict(mode=mode, rate_source=src, pushes=False)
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
    from flatquat.trajectories.trajectory import Poly7Trajectory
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
            run, m = _m(mode="firmware", att_rate_hz=f, trajectory=path, drag=False,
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


def _fw(**kw):
    """One flight on the firmware path (the app on a vehicle): FW_BASE with kw."""
    return simulate(SimOptions(**{**FW_BASE, **kw}))


def _fw_cases() -> list[tuple[str, dict, str]]:
    """(row, SimOptions fields beyond FW_BASE, the CLI options beyond FW_CLI) of firmware_path()."""
    f4 = (dict(scenario="figure8", period=4.0), "--scenario figure8 --period 4")
    f6 = (dict(scenario="figure8", period=6.0), "--scenario figure8 --period 6")
    hv = (dict(scenario="hover"), "--scenario hover")
    pa = (dict(scenario="paper"), "--scenario paper")
    stress = (("CG offset 5 mm", {"cg_offset": (0.005, 0.0, 0.0)}, "--set cg_offset=5,0,0"),
              ("motor m1 at 85 %", {"motor_fault": (0, 0.85, 0.0, 1e9)}, "--motor-fault 1 0.85 0 1e9"),
              ("accelerometer noise 1.0 m/s^2, bias 0.5 m/s^2", {"acc_noise": 1.0, "acc_bias": 0.5},
               "--set acc_noise=1.0 --set acc_bias=0.5"))
    cases = []
    for name, (sc, cli) in (("figure-8 T=4 s", f4), ("figure-8 T=6 s", f6), ("hover", hv),
                            ("paper scenario, pushes", pa)):
        for veh in ("ideal", "crazyflie21-white", "crazyflie21"):
            cases.append((f"{name}, {veh}", dict(vehicle=veh, **sc), f"{cli} --vehicle {veh}"))
    for label, ov, cli_ov in stress:
        for name, (sc, cli) in (("figure-8 T=4 s", f4), ("hover", hv)):
            cases.append((f"{name}, crazyflie21, {label}", dict(vehicle="crazyflie21", vehicle_overrides=ov, **sc),
                          f"{cli} --vehicle crazyflie21 {cli_ov}"))
    cases.append(("hover, crazyflie21, motor m1 at 50 % for 0.5 s from 4 s",
                  dict(vehicle="crazyflie21", vehicle_overrides={"motor_fault": (0, 0.5, 4.0, 0.5)}, **hv[0]),
                  f"{hv[1]} --vehicle crazyflie21 --motor-fault 1 0.5 4 0.5"))
    # every other vehicle file beside crazyflie21, with its own motors' lag (vehicles/<name>.py), not FW_BASE's
    for veh in (n for n in vehicles.REGISTRY if n != vehicles.DEFAULT):
        for name, (sc, cli) in (("figure-8 T=4 s", f4), ("hover", hv), ("paper scenario, pushes", pa)):
            cases.append((f"{name}, {veh}", dict(vehicle=veh, motor_lag=None, **sc), f"{cli} --vehicle {veh}"))
        for label, ov, cli_ov in stress:
            for name, (sc, cli) in (("figure-8 T=4 s", f4), ("hover", hv)):
                cases.append((f"{name}, {veh}, {label}", dict(vehicle=veh, motor_lag=None, vehicle_overrides=ov,
                                                              **sc), f"{cli} --vehicle {veh} {cli_ov}"))
    cases.append((PREVIOUS, dict(vehicle=None, **f4[0]), f"{f4[1]} --loop core"))
    return cases


def firmware_path() -> dict:
    """The firmware path's table: the Crazyflie figures on the firmware path, ideal vs crazyflie21, figure-eight
    T = 4 and 6 s, hover (10 s at (0, 0, 1) m, scored from 2 s), the paper scenario with its pushes, and the stress
    cases on crazyflie21 (each replaces one knob of the preset: the CG offset (2, 1, 0) mm by (5, 0, 0) mm; the
    accelerometer's 0.3 / 0.1 m/s^2 by 1.0 / 0.5; a motor fault multiplies that motor's drawn gain), all on seed
    SEED; the crazyflie21 rows also over SEEDS (RMS error norm only: the spread of the vehicle's
    draws and noise). Then every other vehicle of vehicles/ with its own motors' lag: the figure-eight, hover, the
    paper scenario and the stress cases (its plain rows over SEEDS too). Last row: the previous headline, the
    core-level loop on the idealised plant (comparison)."""
    rows = {}
    for name, kw, cli in _fw_cases():
        if kw.get("vehicle") is None:
            kw = {k: v for k, v in kw.items() if k != "vehicle"}
            m = _m(profile="crazyflie", motor_lag=0.02, **kw)[1]
            m["path"] = "core-level loop (idealised plant)"
        else:
            m = _fw(**kw)[1]
            m["path"] = "firmware path (the app in the loop)"
            m["seed"] = FW_BASE["seed"]
            if kw["vehicle"] == "crazyflie21" or (kw["vehicle"] != "ideal" and not kw.get("vehicle_overrides")
                                                  and kw["vehicle"] in vehicles.REGISTRY):
                m["seeds"] = {"seeds": list(SEEDS), "rms_pos_err_norm_m": [
                    _fw(**{**kw, "seed": sd, "log_every": None})[1]["rms_pos_err_norm_m"] for sd in SEEDS]}
        m["command"] = f"{FW_CLI_OWN_LAG if kw.get('motor_lag', 0.0) is None else FW_CLI} {cli}"
        rows[name] = m
    return rows


def _seed_torques(draws: dict) -> dict:
    """The constant body torques (N m) of crazyflie21 at hover for a flight's draws: from its motor gains (the
    allocation's roll and pitch arms) and from the preset's CG offset, -c x (m g e_z); what the app's attitude law
    (its PARAM defaults) can hold with its integrator alone, 2 J K_i int_q_max (the torque of (26) is J Q(qv) times
    (27), Q = 2 I at hover), and the attitude error its proportional term needs for the rest,
    2 asin((tau - 2 J K_i int_q_max) / (2 J K_p)) (deg, roll/pitch)."""
    from flatquat.sim.firmware import app_params
    from flatquat.sim.params import plant_profile, vehicle
    p, v, ap = plant_profile("crazyflie"), vehicle("crazyflie21"), app_params()
    w = p.mass * p.g / 4.0 * np.asarray(draws["motor_gain"])             # N per motor
    arm = 0.707106781 * v.arm_length
    c = np.asarray(v.cg_offset)
    mot = np.array([arm * (-w[0] - w[1] + w[2] + w[3]), arm * (-w[0] + w[1] + w[2] - w[3])])
    cg = np.array([-p.mass * p.g * c[1], p.mass * p.g * c[0]])
    J = np.array([ap.J[0], ap.J[1]])
    held = 2.0 * J * np.array([ap.ki_q[0], ap.ki_q[1]]) * np.array([ap.int_q_max[0], ap.int_q_max[1]])
    rest = np.maximum(np.abs(mot + cg) - held, 0.0) / (2.0 * J * np.array([ap.kp_q[0], ap.kp_q[1]]))
    return {"motors_roll_pitch_Nm": mot.tolist(), "cg_roll_pitch_Nm": cg.tolist(),
            "integrator_max_roll_pitch_Nm": held.tolist(), "ki_q_roll_pitch": [float(ap.ki_q[0]), float(ap.ki_q[1])],
            "att_err_needed_roll_pitch_deg": np.degrees(2.0 * np.arcsin(np.minimum(rest, 1.0))).tolist()}


def crazyflie_benchmark():
    """The Crazyflie figure-eight benchmark and its variants. 'accel fb' is the crazyflie profile as it ships (the
    disturbance estimate from the measured acceleration, 20 rad/s); 'PID alone' switches it off (the paper's laws
    only)."""
    rows = {}
    for T in (4.0, 6.0):
        for ff in (False, True):
            for name, prm in (("accel fb", {}), ("PID alone", ALONE)):
                kw = dict(scenario="figure8", period=T, profile="crazyflie", motor_lag=0.02,
                          drag_feedforward=ff, params=prm)
                rows[f"figure-8 T={T:g} s, 20 ms lag, drag, {name}{', drag ff' if ff else ''}"] = _m(**kw)[1]
    for src in ("jerksnap", "numeric"):
        kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02, rate_source=src)
        rows[f"figure-8 T=4 s, 20 ms lag, drag, accel fb, rates {src}"] = _m(**kw)[1]
    for ff in (False, True):
        for name, prm in (("accel fb", {}), ("PID alone", ALONE)):
            kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.05,
                      drag_feedforward=ff, params=prm)
            rows[f"figure-8 T=4 s, 50 ms lag, drag, {name}{', drag ff' if ff else ''}"] = _m(**kw)[1]
    from flatquat.sim.params import TYPICAL_NOISE
    rows["figure-8 T=4 s, 20 ms lag, drag, accel fb, sensor noise"] = _m(
        scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02, noise=TYPICAL_NOISE)[1]
    # the feed-forward with a wrong coefficient (the plant keeps the paper's drag), with and without the estimate
    k = paper_k_drag()
    for scale in (0.5, 1.5, 2.0):
        for name, prm in (("accel fb", {}), ("PID alone", ALONE)):
            kw = dict(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=0.02,
                      params={"k_drag": scale * k, **prm})
            rows[f"figure-8 T=4 s, 20 ms lag, drag, {name}, drag ff x{scale:g} of the plant's"] = _m(**kw)[1]
    rows["paper, crazyflie, motors, pushes"] = _m(profile="crazyflie")[1]
    rows["paper, crazyflie, motors, 20 ms lag, pushes"] = _m(profile="crazyflie", motor_lag=0.02)[1]
    rows["paper, crazyflie, motors, 20 ms lag, pushes, PID alone"] = _m(profile="crazyflie",
                                                                        motor_lag=0.02, params=ALONE)[1]
    rows["paper, crazyflie, motors, 20 ms lag, drag ff, no pushes"] = _m(profile="crazyflie",
                                                                         motor_lag=0.02, drag_feedforward=True,
                                                                         pushes=False)[1]
    return rows


def dob_sweep():
    """The acceleration feedback's bandwidth dob_bw on the benchmark (figure-8 T = 4 s, no drag feed-forward):
    closed-loop RMS error norm at 20 and 50 ms of motor lag, with the typical sensor noise, the linear prediction
    of vehicles/design.py, and the disturbed start (0.2 m, 10 deg, spinning) with 50 ms of lag."""
    from flatquat.sim.params import TYPICAL_NOISE
    from flatquat.vehicles import design, loops
    pos, att = design.axis_gains()
    rows = []
    for bw in DOB_SWEEP:
        prm = {"dob_bw": bw}
        r = {"dob_bw_rad_s": bw}
        for key, lag, noise in (("rms_20ms_m", 0.02, None), ("rms_50ms_m", 0.05, None),
                                ("rms_20ms_noise_m", 0.02, TYPICAL_NOISE)):
            r[key] = _m(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=lag,
                        noise=noise, params=prm)[1]["rms_pos_err_norm_m"]
        r["predicted_20ms_m"] = loops.figure8_drag_rms(pos, att, 0.02, dob_bw=bw)
        run, m = _m(profile="crazyflie", motor_lag=0.05, init_pos_err=(0.2, -0.1, 0.1),
                    init_att_err=(0.1234, 0.1234, 0), init_rate=(3, -2, 5), params=prm, pushes=False, t_end=8.0,
                    drag=False)
        r["disturbed_50ms_final_err_m"] = float(np.abs(run.pos_err[-500:]).max())
        rows.append(r)
    return rows


def dob_noise_sweep() -> list[dict]:
    """The disturbance estimate on (the profile: dob_k standard deviations of its noise) against
    off (dobBw = 0, written as the app's PARAM), on the firmware path (crazyflie21, 20 ms lag, seed 1), over the
    accelerometer's noise and bias, hovering and on the figure-eight T = 4 s: RMS position error norm and attitude
    error. The same seed gives both rows the same noise."""
    rows = []
    for scen in ("hover", "figure8"):
        for noise in DOB_NOISES:
            for bias in DOB_BIASES:
                r = {"scenario": scen, "acc_noise": noise, "acc_bias": bias}
                for key, app in (("on", ()), ("off", (("dobBw", 0.0),))):
                    m = _fw(scenario=scen, period=4.0, vehicle="crazyflie21",
                            vehicle_overrides={"acc_noise": noise, "acc_bias": bias}, app_params=app)[1]
                    r[f"rms_{key}_m"] = m["rms_pos_err_norm_m"]
                    r[f"att_{key}_deg"] = m["rms_att_err_deg"]
                    r[f"finite_{key}"] = m["finite"]
                rows.append(r)
    return rows


def _pole_gains(wp: float, wa: float, zeta: float = 0.5, p: float = 1.0, zeta_a: float = 0.9) -> dict:
    """Gains of the family of vehicles/design.py: position (s^2 + 2 zeta wp s + wp^2)(s + p),
    attitude s^2 + 2 zeta_a wa s + wa^2 (yaw as the profile), integrator clamp 0.5 g / K_i."""
    from flatquat.vehicles import design
    kp, kd, ki = design.pid_from_poles(wp, zeta, p)
    kpq, kdq = design.pd_from_poles(wa, zeta_a)
    kpy, kdy = design.pd_from_poles(*design.YAW_POLES[:2])
    return {"kp_xi": (kp,) * 3, "kd_xi": (kd,) * 3, "ki_xi": (ki,) * 3, "kp_q": (kpq, kpq, kpy),
            "kd_q": (kdq, kdq, kdy), "int_xi_max": (design.A_INT_MAX / ki,) * 3}


def gain_sweep():
    """How low the figure-8 T=4 s benchmark can go by gains alone (no drag feed-forward): the pole family of
    vehicles/design.py at growing bandwidth (attitude at 2.5 times the position), with the linearised margins at 20
    and 50 ms of lag, the linear prediction, the closed-loop RMS, and the disturbed start of the closed-loop
    tests (0.2/-0.1/0.1 m, 10 deg, 3/-2/5 rad/s) with a 50 ms lag. The first row is the profile's former design
    ((s^2 + 4.5 s + 6.25)(s + 0.3), attitude 9 rad/s)."""
    from flatquat.vehicles import loops
    rows = []
    for wp, wa, zeta, p in GAIN_SWEEP:
        prm = {**_pole_gains(wp, wa, zeta, p), **ALONE}
        if (wp, wa) == (2.5, 9.0):                    # the former profile's limits too
            prm.update(int_xi_max=(2.0,) * 3, tilt_max=0.7, pos_err_max=1.0)
        pos = (prm["kp_xi"][0], prm["kd_xi"][0], prm["ki_xi"][0])
        att = (prm["kp_q"][0], prm["kd_q"][0], 1.0)
        r = {"wp_rad_s": wp, "wa_rad_s": wa, "zeta": zeta, "p_rad_s": p}
        for tau in (0.02, 0.05):
            z, re = loops.min_damping(pos, att, tau)
            r[f"modulus_margin_{int(tau * 1e3)}ms"] = loops.margins(loops.loop_gain(pos, att, tau))["modulus"] \
                if re < 0 else 0.0
            r[f"min_damping_{int(tau * 1e3)}ms"] = z
        r["predicted_20ms_m"] = loops.figure8_drag_rms(pos, att, 0.02) if r["min_damping_50ms"] > 0 else float("nan")
        for key, lag, ff in (("rms_20ms_m", 0.02, False), ("rms_20ms_ff_m", 0.02, True), ("rms_50ms_m", 0.05, False)):
            r[key] = _m(scenario="figure8", period=4.0, profile="crazyflie", motor_lag=lag,
                        drag_feedforward=ff, params=prm)[1]["rms_pos_err_norm_m"]
        run, m = _m(profile="crazyflie", motor_lag=0.05, init_pos_err=(0.2, -0.1, 0.1),
                    init_att_err=(0.1234, 0.1234, 0), init_rate=(3, -2, 5), params=prm, pushes=False, t_end=8.0,
                    drag=False)
        r["disturbed_50ms_final_err_m"] = float(np.abs(run.pos_err[-500:]).max())
        r["disturbed_50ms_saturated_s"] = m["time_saturated_s"]
        rows.append(r)
    return rows


def mass_absorption():
    """Paper scenario, crazyflie profile, 20 ms lag, plant mass x0.8 / x1.2 (the controller keeps 0.029 kg): the
    largest altitude error and the time after which it stays within 5 mm. The profile's defaults on the firmware
    path (crazyflie21, and the ideal vehicle for comparison); the core-level loop for comparison, and for the
    variants that need the core's parameters overridden (PID alone, the former gains), which the firmware path
    cannot fly."""
    out = {}
    old = {"kp_xi": (7.6,) * 3, "kd_xi": (4.8,) * 3, "ki_xi": (1.875,) * 3, "kp_q": (81.0, 81.0, 25.0),
           "kd_q": (16.2, 16.2, 9.0), "int_xi_max": (2.0,) * 3, "tilt_max": 0.7, "pos_err_max": 1.0}
    cases = [("firmware path, crazyflie21, app defaults", dict(vehicle="crazyflie21"), True),
             ("firmware path, ideal, app defaults", dict(vehicle="ideal"), True),
             ("core-level, profile (accel fb)", {}, False),
             ("core-level, profile, PID alone", {"params": ALONE}, False),
             ("core-level, former gains", {"params": {**old, **ALONE}}, False)]
    for name, kw, fw in cases:
        for ms in (0.8, 1.2):
            if fw:
                run, m = _fw(mass_scale=ms, pushes=False, **kw)
            else:
                run, m = _m(profile="crazyflie", motor_lag=0.02, mass_scale=ms, pushes=False, **kw)
            ez = np.abs(run.pos_err[:, 2])
            above = np.nonzero(ez > 5e-3)[0]
            settle = float(run.t[above[-1]]) if above.size else 0.0
            out[f"{name}, mass x{ms:g}"] = {"max_alt_err_m": float(ez.max()), "within_5mm_after_s": settle,
                                            "rms_pos_err_norm_m": m["rms_pos_err_norm_m"],
                                            "end_s": float(run.t[-1]), "firmware_path": fw}
    return out


def mismatch():
    """Plant/controller mismatch (mass and inertia x0.8 / x1.2; no pushes). Paper profile: the paper's loop
    (continuous mode). Crazyflie: the firmware path on crazyflie21 (seed SEED), and the ideal vehicle for
    comparison."""
    rows = {}
    for ms in (0.8, 1.2):
        for js in (0.8, 1.2):
            rows[f"paper, mass x{ms:g}, inertia x{js:g}"] = _m(mass_scale=ms, inertia_scale=js, pushes=False)[1]
            for veh in ("crazyflie21", "ideal"):
                rows[f"firmware path, {veh}, mass x{ms:g}, inertia x{js:g}, 20 ms lag"] = _fw(
                    vehicle=veh, mass_scale=ms, inertia_scale=js, pushes=False)[1]
    return rows


def feasibility_reports():
    out = []
    for kw in (dict(), dict(profile="crazyflie"), dict(profile="crazyflie", scenario="figure8", period=6.0),
               dict(profile="crazyflie", scenario="figure8", period=4.0)):
        o = SimOptions(**kw)
        out.append(feasibility(build_trajectory(o), build_plant(o)))
    return out


def figures(out: Path, mcs: dict | None = None) -> list[str]:
    """The PNGs. The paper profile's from the paper's loop (continuous mode); every crazyflie-profile figure from
    the firmware path on crazyflie21 (seed SEED); the Monte Carlo histograms (firmware path; core-level)."""
    from flatquat.sim.plots import all_figures, fig_3d, fig_error, histogram
    paths = []
    run, _ = simulate(SimOptions(profile="paper"))
    paths += all_figures(run, out, "paper_paper", pushes=run.info["pushes"], label="paper profile")
    run, _ = _fw(vehicle="crazyflie21")
    paths += all_figures(run, out, "paper_crazyflie", pushes=run.info["pushes"],
                         label=f"app on crazyflie21, seed {SEED}")
    run, _ = _fw(vehicle="crazyflie21", scenario="figure8", period=4.0)
    p = out / "figure8_T4_crazyflie_3d.png"
    fig_3d(run, p, title=f"Figure-8 T = 4 s, app on crazyflie21 (firmware path, seed {SEED})")
    paths.append(str(p))
    p = out / "figure8_T4_crazyflie_error.png"
    fig_error(run, p, title=f"Figure-8 T = 4 s, app on crazyflie21 (firmware path, seed {SEED})")
    paths.append(str(p))
    for key, what in (("firmware", "firmware path"), ("core_level", "comparison")):
        mc = (mcs or {}).get(key)
        if mc is None:
            continue
        sm = mc["summary"]
        path = out / f"montecarlo_{sm['scenario']}_{sm['profile']}.png"
        histogram(1e3 * np.array([f["rms_pos_err_norm_m"] for f in mc["flights"]]), path,
                  "RMS position error norm from 2 s (mm)",
                  f"Monte Carlo, {sm['n']} flights: {sm['scenario']}, {sm['vehicle']}, {what}")
        paths.append(str(path))
    return paths


def _stats(x) -> dict:
    x = np.asarray(x, dtype=float)
    return {"mean": float(x.mean()), "median": float(np.median(x)), "p95": float(np.percentile(x, 95)),
            "max": float(x.max())}


def _mc_results(mc: dict) -> dict:
    """The summary without the host's figures, the config's period and lag, and for the firmware path the
    attitude error and tilt over the flights."""
    cfg = mc["cfg"]
    out = {**_deterministic_mc_summary(mc["summary"]), "period": cfg.period, "motor_lag_s": cfg.motor_lag}
    fl = mc["flights"]
    if cfg.vehicle is not None:
        out["rms_att_err_deg"] = _stats([f["rms_att_err_deg"] for f in fl])
        out["max_tilt_deg"] = _stats([f["max_tilt_deg"] for f in fl])
        out["n_finite"] = int(sum(bool(f["finite"]) for f in fl))
    return out


# Keys of the Monte Carlo summary that describe the machine, not the flights (wall time, worker processes, where).
MC_HOST_KEYS = ("wall_s", "workers", "scheduler")


def _deterministic_mc_summary(summ: dict) -> dict:
    return {k: v for k, v in summ.items() if k not in MC_HOST_KEYS}


def _deterministic_mc_text(text: str, summ: dict) -> str:
    """summary_text without the wall time and the worker count (the flights do not depend on either)."""
    for part in (f" in {summ['wall_s']:.2f} s", f", {summ['workers']} workers"):
        assert part in text, (part, text)
        text = text.replace(part, "", 1)
    return text


def run(out=Path("docs/figures"), n_mc: int = 1000, with_figures: bool = True) -> int:
    """`flatquat figures` (its options: flatquat/cli.py): every study, results.json and results.md into `out`, the
    `n_mc`-flight Monte Carlo (0: none), the PNGs unless `with_figures` is False."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res = {}
    res["paper"] = paper_reproduction()
    res["rate_sources"] = rate_sources()
    import tempfile
    with tempfile.TemporaryDirectory() as td:
        res["attitude_rate_stability"] = attitude_rate_stability(Path(td))
    res["firmware_path"] = firmware_path()
    res["firmware_path_seed_torques"] = _seed_torques(res["firmware_path"][HEADLINE]["draws"])
    res["crazyflie_core_level"] = crazyflie_benchmark()
    res["dob_sweep"] = dob_sweep()
    res["dob_noise_sweep"] = dob_noise_sweep()
    res["gain_sweep"] = gain_sweep()
    res["mismatch"] = mismatch()
    res["mass_absorption"] = mass_absorption()
    res["feasibility"] = feasibility_reports()
    from flatquat.studies.targets import targets
    res["targets"] = targets(MC_TARGETS if n_mc else 0)
    mcs = {}
    if n_mc:
        from flatquat.studies.montecarlo import MCConfig, run_montecarlo, summary_text
        for key, kw, rkey in (("firmware", MC_FIRMWARE, "montecarlo"),
                              ("core_level", MC_CORE_LEVEL, "montecarlo_core_level")):
            mc = run_montecarlo(MCConfig(n=n_mc, seed=1, **kw))
            mcs[key] = mc
            res[rkey] = _mc_results(mc)
            res[rkey + "_text"] = _deterministic_mc_text(summary_text(mc), mc["summary"])
    if with_figures:
        res["figures"] = [Path(p).name for p in figures(out, mcs)]
    (out / "results.json").write_text(json.dumps(res, indent=1, default=str))
    (out / "results.md").write_text(report(res))
    print(report(res))
    # this machine's figures: printed, not written
    from flatquat.studies.walltime import run as bench_run, table as bench_table
    t1 = time.perf_counter()
    bench = bench_run(repeat=3, mc_flights=n_mc or 100)
    mc_txt = "".join(f"; the {n_mc}-flight Monte Carlo ({k}) {m['summary']['wall_s']:.2f} s on "
                     f"{m['summary']['workers']} workers" for k, m in mcs.items())
    lines = ["## This run (printed only; not in results.json or results.md)", "",
             f"- `flatquat figures`: {t1 - t0:.1f} s wall" + mc_txt + ".",
             "", "Simulation benchmarks (studies/walltime.py, wall time on this machine, "
             f"{time.perf_counter() - t1:.1f} s):", "", bench_table(bench), ""]
    print("\n".join(lines))
    return 0
