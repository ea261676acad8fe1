"""The text of docs/figures/results.md: its sections and tables, written from the results of studies/results.py
(`report`), every number from a run made there."""
from __future__ import annotations

import numpy as np

from flatquat.sim.metrics import format_table
from flatquat.studies.settings import (CORE_LEVEL, HEADLINE, PUSH_NOTE, SEED, SEEDS, paper_k_drag)


def dob_noise_report(rows: list[dict]) -> list[str]:
    if not rows:
        return []
    out = ["## The disturbance estimate against accelerometer noise", "",
           "Firmware path, crazyflie21, 20 ms lag, seed 1; on = the profile (the estimate acts beyond "
           "dob_k standard deviations of its own noise), off = `--app-param dobBw=0`. Command: `flatquat simulate "
           "--profile crazyflie --vehicle crazyflie21 --seed 1 --set motor_lag=0.02 --scenario S [--period 4] "
           "--set acc_noise=N --set acc_bias=B [--app-param dobBw=0]`.", "",
           "| scenario | acc. noise (m/s^2) | bias (m/s^2) | RMS on (mm) | RMS off (mm) | on / off | att. on / off (deg) |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scenario']} | {r['acc_noise']:g} | {r['acc_bias']:g} | {1e3 * r['rms_on_m']:.3g} | "
                   f"{1e3 * r['rms_off_m']:.3g} | {r['rms_on_m'] / r['rms_off_m']:.3f} | "
                   f"{r['att_on_deg']:.2f} / {r['att_off_deg']:.2f} |")
    return out + [""]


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


def firmware_path_report(res: dict) -> list[str]:
    """The results.md section of firmware_path() (the firmware path's table)."""
    F = res.get("firmware_path")
    if not F:
        return []
    from flatquat.sim.params import vehicle
    v = vehicle("crazyflie21")
    dr = F[HEADLINE]["draws"]
    s = ["## The Crazyflie on the firmware path (the Crazyflie figures)", "",
         "The app itself (firmware_shim/app: controllerOutOfTree with its PARAM defaults) in the loop at 1 kHz, fed "
         "only what the firmware gives it (the high-level commander's setpoint, which has no snap: the app derives "
         "it from successive jerks; state_t and sensorData_t as the firmware fills them), its control_t through "
         "the firmware's force-torque power distribution and cap, PWM to thrust, then the vehicle "
         "(sim/params.py VehicleParams, sim/csrc/fqs_fw.c; seed "
         f"{SEED}). crazyflie21, the realistic Crazyflie 2.1: accelerometer noise {v.acc_noise:g} m/s^2 RMS after "
         f"the firmware's {v.acc_lpf_hz:g} Hz low-pass and bias {v.acc_bias:g} m/s^2 per axis; gyro noise and bias "
         f"{np.degrees(v.gyro_noise):g} deg/s ({v.gyro_lpf_hz:g} Hz low-pass); the state estimate: the error of "
         f"the firmware's own filter fed by {v.estimate}, fitted to flights with the filter in the loop "
         f"(sim/estimate_model.py, vehicles/estimates/crazyflie21-{v.estimate}.json: per axis a bias, a coloured "
         "error and a part that grows with the reference's acceleration); CG offset "
         + "/".join(f"{1e3 * c:g}" for c in v.cg_offset) + " mm; motor "
         f"thrust spread +-{100 * v.motor_spread:g} % drawn per seed; battery sag {100 * v.sag_frac:g} % over "
         f"{v.sag_time:g} s; {1e3 * v.motor_lag:g} ms motor lag; the paper's drag, which the controller is not "
         "told. crazyflie21-white: the same vehicle with the estimate these figures had before the filter was in "
         "the loop, the truth 5 ms late plus white noise (1 mm, 10 mm/s, 0.5 deg per tick): comparison rows. "
         "ideal: the same path without any of these (the motors' limits and lag stay): comparison rows. "
         "The stress rows change one knob of crazyflie21 (the CG offset replaces the preset's; a motor fault "
         "multiplies that motor's drawn gain; the accelerometer figures replace the preset's 0.3 / 0.1 m/s^2, the "
         "noise being its RMS after the 30 Hz filter). Scored over the full-speed laps (figure-8), from 2 s "
         "(hover: 10 s at (0, 0, 1) m), over the whole flight (paper scenario); saturated: time with a motor at its "
         "cap or floored, over the whole flight (firmware path) or the scored window (core-level row). The last "
         f"row is the previous headline ({CORE_LEVEL}).", "",
         f"Seed {SEED}'s draws (crazyflie21): motor gains " + "/".join(f"{g:.3f}" for g in dr["motor_gain"])
         + " (m1-m4), accelerometer bias " + "/".join(f"{b:+g}" for b in dr["acc_bias"]) + " m/s^2, gyro bias "
         + "/".join(f"{np.degrees(b):+.2g}" for b in dr["gyro_bias"]) + " deg/s (body x/y/z).", "",
         "| run | RMS x/y/z (mm) | RMS norm (mm) | max (mm) | attitude error RMS (deg) | max tilt (deg) | saturated "
         "(s) | finite | RMS norm over seeds " + f"{SEEDS[0]}-{SEEDS[-1]}" + ": median (min-max) (mm) | "
         "command |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name, m in F.items():
        sd = m.get("seeds")
        if sd:
            x = 1e3 * np.asarray(sd["rms_pos_err_norm_m"])
            spread = f"{np.median(x):.3g} ({x.min():.3g}-{x.max():.3g})"
        else:
            # the ideal vehicles and the core-level row draw nothing; the others were flown on one seed only
            spread = ("no random draws" if m.get("vehicle") is None or m["vehicle"].endswith("ideal")
                      else f"seed {SEED} only")
        s.append(f"| {name} | " + "/".join(f"{1e3 * e:.3g}" for e in m["rms_pos_err_m"])
                 + f" | {1e3 * m['rms_pos_err_norm_m']:.3g} | {1e3 * max(m['max_pos_err_m']):.3g} "
                 f"| {m['rms_att_err_deg']:.3g} | {m['max_tilt_deg']:.3g} | {m['time_saturated_s']:.3g} "
                 f"| {'yes' if m['finite'] else 'NO'} | {spread} | `{m['command']}` |")
    h = F[HEADLINE]
    x = 1e3 * np.asarray(h["seeds"]["rms_pos_err_norm_m"])
    rank = int(np.sum(x < 1e3 * h["rms_pos_err_norm_m"] - 1e-9)) + 1
    tq = res.get("firmware_path_seed_torques")
    s += ["", f"The seed matters on crazyflie21: on the figure-eight T = 4 s, seed {SEED} gives "
          f"{1e3 * h['rms_pos_err_norm_m']:.3g} mm, rank {rank} of the {len(x)} seeds {SEEDS[0]}-{SEEDS[-1]} "
          f"(median {np.median(x):.3g} mm, {x.min():.3g}-{x.max():.3g} mm); the Monte Carlo below gives the spread "
          "over the draws."]
    if tq:
        s[-1] += (" The constant body torques at hover show why: seed "
                  f"{SEED}'s motor gains give roll/pitch " + "/".join(f"{1e3 * t:+.2g}" for t in
                                                                     tq["motors_roll_pitch_Nm"])
                  + " mN m against the CG offset's " + "/".join(f"{1e3 * t:+.2g}" for t in tq["cg_roll_pitch_Nm"])
                  + " mN m (roll/pitch). The app's attitude integrator holds at most 2 J K_i int_q_max = "
                  + "/".join(f"{1e3 * t:.2g}" for t in tq["integrator_max_roll_pitch_Nm"])
                  + " mN m (K_i = " + "/".join(f"{k:g}" for k in tq["ki_q_roll_pitch"]) + " 1/s^3); the rest "
                  "takes a steady attitude error of 2 asin((tau - 2 J K_i int_q_max) / (2 J K_p)) = "
                  + "/".join(f"{e:.2g}" for e in tq["att_err_needed_roll_pitch_deg"]) + " deg for seed "
                  f"{SEED}'s sum.")
    s.append("")
    return s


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
          "(the q_r it sends moves at 100 Hz) raises the limit further.", ""]
    s += firmware_path_report(res)
    from flatquat.studies.targets import report as targets_report
    s += targets_report(res.get("targets", {}))
    s += [f"## The Crazyflie benchmark on the core-level loop ({CORE_LEVEL})", "",
          "The benchmark's studies on the core-level loop: the controller core fed directly (the reference snap "
          "included, no sensor filter, bias, delay, CG offset or motor spread; crazyflie profile, motor limits, lag, "
          "drag; scored over the full-speed laps). They stay here because they override the core's parameters, "
          "rate source or feed-forward per flight, which the firmware path (the app's own PARAM defaults) does not "
          "do. The Crazyflie figures are the firmware path's, above.", "",
          "'accel fb': the crazyflie profile as it ships, with the core's acceleration feedback (a 20 rad/s "
          "estimate of the disturbance acceleration from the measured acceleration, subtracted from (20); "
          "fq_controller.c, design note 'Disturbance estimate'); 'PID alone': the paper's laws only (dob_bw = 0); "
          "'drag ff': the drag "
          "feed-forward with the paper's coefficient (matched to the plant unless a factor is given). Sensor noise: "
          "position 1 mm, velocity 5 mm/s, attitude 2 mrad, gyro 5 mrad/s, acceleration 0.1 m/s^2 (1 sigma per "
          "1 kHz tick).", "", format_table(res["crazyflie_core_level"]), "",
          f"The estimate's bandwidth ({CORE_LEVEL}; figure-8 T = 4 s, drag, no feed-forward; RMS of the error "
          "norm over the "
          "full-speed laps; the linear prediction of vehicles/design.py; the disturbed start of the closed-loop tests "
          "with 50 ms of lag, largest error over its last 0.5 s). The profile uses 20 rad/s: the vertical loop "
          "the estimate closes around the motor lag keeps damping >= 0.25 at 50 ms up to ~30 rad/s "
          "(vehicles/design.py), and the accelerometer noise reaches the torque in proportion to the bandwidth.", "",
          "| dob_bw (rad/s) | RMS, 20 ms lag (mm) | RMS, 50 ms lag (mm) | RMS, 20 ms, noise (mm) | predicted, 20 ms "
          "(mm) | disturbed start, 50 ms: final error (mm) |", "|---|---|---|---|---|---|"]
    for r in res.get("dob_sweep", []):
        s.append(f"| {r['dob_bw_rad_s']:g} | {1e3 * r['rms_20ms_m']:.3g} | {1e3 * r['rms_50ms_m']:.3g} "
                 f"| {1e3 * r['rms_20ms_noise_m']:.3g} | {1e3 * r['predicted_20ms_m']:.3g} "
                 f"| {1e3 * r['disturbed_50ms_final_err_m']:.3g} |")
    s += [""] + dob_noise_report(res.get("dob_noise_sweep", []))
    s += ["",
          f"How far gains alone go ({CORE_LEVEL}; acceleration feedback off) without the drag feed-forward "
          "(one column with it, "
          "for comparison), in the pole "
          "family of vehicles/design.py: position (s^2 + 2 zeta w_p s + w_p^2)(s + p), attitude "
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
          "identified for the Crazyflie; `--core drag_feedforward=on` sets the paper's model (30) on the Crazyflie's "
          f"mass, rho C_D A / (2 m) = {paper_k_drag():.4f} 1/m, which is also the simulated plant's drag (so the "
          "'drag ff' rows are a matched model); the 'drag ff xS' rows show what a coefficient off by the factor S "
          "costs.",
          "", "## Robustness: plant/controller mismatch", "",
          "Paper scenario, no pushes. Paper profile: the paper's loop (continuous mode). Crazyflie: the firmware "
          f"path, the app on crazyflie21 (seed {SEED}) and on the ideal vehicle (comparison). Plant mass and inertia "
          "scaled; the controller keeps its model.", "", format_table(res["mismatch"]), ""]
    if res.get("mass_absorption"):
        s += ["Mass mismatch (paper scenario, crazyflie profile, 20 ms lag): largest altitude error, and the time "
              "after which it stays within 5 mm (the run's end if it never does). 'firmware path': the app with its "
              f"defaults on the vehicle (seed {SEED}); 'core-level': {CORE_LEVEL} (the PID-alone and former-gains "
              "rows override the core's parameters, which only the core-level loop can).", "",
              "| run | max altitude error (mm) | within 5 mm after (s) | RMS error norm (mm) |", "|---|---|---|---|"]
        for name, r in res["mass_absorption"].items():
            after = (f"{r['within_5mm_after_s']:.2f}" if r["within_5mm_after_s"] < r["end_s"] - 0.05
                     else "never (run ends at %.0f s)" % r["end_s"])
            s.append(f"| {name} | {1e3 * r['max_alt_err_m']:.3g} | {after} | {1e3 * r['rms_pos_err_norm_m']:.3g} |")
        s.append("")
    if "montecarlo_text" in res:
        mc = res["montecarlo"]
        s += ["## Monte Carlo", "",
              f"On the firmware path (the Crazyflie figure): the app on {mc['vehicle']}, {mc['scenario']} T = "
              f"{mc['period']:g} s, {1e3 * mc['motor_lag_s']:g} ms motor lag, {mc['n']} flights, seed {mc['seed']}. "
              "Per flight (seeded by (seed, flight)): plant mass and inertia x(1 +- 0.2), initial position (5 cm) and "
              "attitude (0.05 rad) errors, the vehicle's draws (accelerometer and gyro bias signs, motor spread, "
              "noise) and the CG offset's direction (its distance the preset's); scored from 2 s (the ramp-in "
              "included).", "", "```", res["montecarlo_text"], "```", ""]
        if "rms_att_err_deg" in mc:
            a, t = mc["rms_att_err_deg"], mc["max_tilt_deg"]
            s += [f"Attitude error RMS per flight: mean {a['mean']:.3g} deg, 95th percentile {a['p95']:.3g} deg, max "
                  f"{a['max']:.3g} deg; max tilt per flight: mean {t['mean']:.3g} deg, 95th percentile "
                  f"{t['p95']:.3g} deg, max {t['max']:.3g} deg; finite: {mc['n_finite']} of {mc['n']}.", ""]
        if "montecarlo_core_level_text" in res:
            s += [f"The earlier Monte Carlo ({CORE_LEVEL}): the core-level loop on the paper scenario, crazyflie "
                  "profile, no motor lag, the core-level sensor noise (position 1 mm, velocity 5 mm/s, attitude 2 "
                  "mrad, gyro 5 mrad/s, acceleration 0.1 m/s^2), the same mass, inertia and initial-error draws.", "",
                  "```", res["montecarlo_core_level_text"], "```", ""]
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
