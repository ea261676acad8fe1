"""The profile of a vehicle: every real parameter of the core's fqc_params_t for a vehicle file (vehicles/), by the
rules vehicles/design.py made for the crazyflie21, its bandwidths scaled to the vehicle's motors by the margins of
vehicles/loops.py. `flatquat codegen` writes each vehicle's into generated_c/fq_vehicles.c.
"""
from __future__ import annotations

import math
from functools import lru_cache

from flatquat.vehicles.design import (ATT_POLES, A_INT_MAX, DOB_BW, DOB_K, DOB_MAX, DOB_VAR0, DOB_VAR_TAU,
    DOB_WASHOUT, G, INT_XI_BAND, MASS_TAU, POS_ERR_MAX, POS_POLES, TORQUE_SHARE, YAW_POLES, design,
    pid_from_poles, torque_limits, worst_torque)
from flatquat.vehicles.loops import (dob_of, horizontal_damping, horizontal_margins, vertical_margins,
    vertical_min_damping)
from flatquat.vehicles.model import Vehicle

# The crazyflie21 choices of vehicles/design.py, made a rule for any vehicle file. The bandwidths: the pole families
# POS_POLES and ATT_POLES / YAW_POLES scaled by the largest factors of POLE_SCALES (position first, then attitude)
# that keep criteria (i) at the vehicle's nominal motor lag and (ii) at its motor_lag_worst; the position
# integrator's pole stays at POS_POLES' (criterion (iii)), the disturbance estimate's bandwidth scales with the
# position loop. For crazyflie21 (20 / 50 ms) that is 1 and 1: design()'s gains.
POLE_SCALES = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3)
CRITERIA = ((0.5, 0.45), (0.35, 0.25))   # (modulus margin, smallest damping) at the nominal and the worst lag
# The attitude integrator's authority over the worst steady torque at hover (1.31 roll and pitch, 2.1 yaw: the
# crazyflie21 choice of INT_Q_TORQUE), rounded to 0.1 mN m.
INT_Q_MARGIN = (1.31, 1.31, 2.1)
# What no vehicle file changes: the clamps of the reference and the measurement (fqc_params_t), chosen for the
# Crazyflie's flight envelope; omega_max is the BMI088 gyro's range (2000 deg/s = 34.9 rad/s).
ENVELOPE = {"acc_z_min": 2.0, "vel_err_max": 2.0, "vel_ref_max": 5.0, "acc_ref_max": 20.0, "jerk_ref_max": 200.0,
            "snap_ref_max": 2000.0, "omega_max": 35.0, "yaw_acc_max": 100.0,
            "thrust_ground": 0.01,                     # N: below this commanded thrust "on the ground" (as Lee's)
            "chart_band": math.pi / 6.0}               # rad: the chart yaw is re-centred 30 deg off
RATES = {"dt_pos": 0.01, "dt_att": 0.002, "att_phase": 0.0}   # s: POSITION_RATE 100 Hz, ATTITUDE_RATE 500 Hz


def gains_at(sp: float, sa: float) -> dict:
    """design() with the position bandwidth scaled by sp (integrator pole kept) and the attitude one by sa."""
    w, z, p = POS_POLES
    kp, kd, ki = pid_from_poles(w * sp, z, p)
    att = [pid_from_poles(ATT_POLES[0] * sa, ATT_POLES[1], ATT_POLES[2] * sa)] * 2
    att.append(pid_from_poles(YAW_POLES[0] * sa, YAW_POLES[1], YAW_POLES[2] * sa))
    return {**design(), "kp_xi": [kp] * 3, "kd_xi": [kd] * 3, "ki_xi": [ki] * 3,
            "kp_q": [a[0] for a in att], "kd_q": [a[1] for a in att], "ki_q": [a[2] for a in att],
            "dob_bw": DOB_BW * sp}


def meets_criteria(d: dict, tau: float, tau_worst: float) -> bool:
    """Criteria (i) at tau and (ii) at tau_worst, horizontally and vertically (the cascade at the motor input)."""
    for lag, (mod, damp) in zip((tau, tau_worst), CRITERIA):
        zpos = (d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2])
        if (horizontal_margins(lag, d)["modulus"] < mod or horizontal_damping(lag, d)[0] < damp
                or vertical_margins(lag, d)["modulus"] < mod or vertical_min_damping(zpos, lag, dob_of(d))[0] < damp):
            return False
    return True


@lru_cache(maxsize=None)
def pole_scales(tau: float, tau_worst: float) -> tuple[float, float]:
    """(position, attitude) bandwidth scales of POLE_SCALES for motors of lag tau and tau_worst [s]."""
    for sp in POLE_SCALES:
        for sa in POLE_SCALES:
            if meets_criteria({**gains_at(sp, sa), "lead_tau": tau}, tau, tau_worst):
                return sp, sa
    raise ValueError(f"no gains of POLE_SCALES meet the criteria with motors of {tau} / {tau_worst} s")


@lru_cache(maxsize=None)
def thrust_reserve_frac(v: Vehicle) -> float:
    """The share of THRUST_MAX each motor keeps for the attitude loop: the worst steady roll torque at hover
    (worst_torque) over the four motors' arms."""
    return worst_torque(v=v)[0] / (4.0 * v.arm_xy) / v.thrust_max


def h_reserve(v: Vehicle, kp_q) -> float:
    """The guard's horizontal reserve (fq_controller.c, design note 'Domain guard'): the sine of the tilt the worst
    steady roll or pitch torque at hover (worst_torque) leaves on the attitude loop's stiffness 2 J K_p,q before the
    attitude integrator has learnt it, qv = tau / (2 J K_p,q), tilt = 2 asin(qv) (crazyflie21: 0.121, 7.0 deg). The
    position loop needs that much horizontal acceleration to hold its place meanwhile; with the altitude first and
    nothing kept, a vehicle 35 % heavier than its model (94 % of thrust_max to hover) drifted 55 mm sideways
    while it climbed back (`flatquat simulate --profile crazyflie --scenario hover --set motor_lag=0.02 --set
    mass_scale=1.35 --seed 7`: 13 mm with the reserve). Rounded to two digits."""
    wt = worst_torque(v=v)
    qv = max(wt[i] / (2.0 * v.J[i] * kp_q[i]) for i in range(2))
    return float(f"{math.sin(2.0 * math.asin(qv)):.2g}")


def profile(v: Vehicle) -> dict:
    """Every real parameter of the core's fqc_params_t for vehicle v, in SI units: the model, the gains
    (pole_scales), the disturbance estimate, the attitude layer, the limits from the motors (thrust_reserve_frac:
    the share of THRUST_MAX each motor keeps for the worst steady torque at hover), the envelope and the rates.
    `flatquat codegen` writes it into generated_c/fq_vehicles.c."""
    sp, sa = pole_scales(v.motor_lag, v.motor_lag_worst)
    g = gains_at(sp, sa)
    wt = worst_torque(v=v)
    int_q_torque = [round(INT_Q_MARGIN[i] * wt[i], 4) for i in range(3)]          # N m
    reserve = thrust_reserve_frac(v) * v.thrust_max                                # N per motor
    thrust_limit = 4.0 * (v.thrust_max - reserve)                                  # N
    out = {
        "mass": v.mass, "g": G, "J": list(v.J),
        **{k: g[k] for k in ("kp_xi", "kd_xi", "ki_xi", "kp_q", "kd_q", "ki_q")},
        "k_drag": 0.0,                       # no drag coefficient identified: the feed-forward is off
        "dob_bw": g["dob_bw"], "dob_max": DOB_MAX, "dob_k": DOB_K, "dob_var0": DOB_VAR0,
        "dob_var_tau": DOB_VAR_TAU, "dob_washout": DOB_WASHOUT,
        "lead_tau": v.motor_lag,
        "mass_tau": MASS_TAU, "payload": 0.0,
        "thrust_max": thrust_limit, "acc_z_min": ENVELOPE["acc_z_min"],
        "tilt_max": math.acos(v.mass * G / thrust_limit),
        "h_reserve": h_reserve(v, g["kp_q"]),
        "torque_max": list(torque_limits(v)),
        "int_xi_max": [A_INT_MAX / k for k in g["ki_xi"]], "int_xi_band": INT_XI_BAND,
        "int_q_max": [int_q_torque[i] / (2.0 * v.J[i] * g["ki_q"][i]) for i in range(3)],
        "pos_err_max": POS_ERR_MAX,
        **{k: ENVELOPE[k] for k in ("vel_err_max", "vel_ref_max", "acc_ref_max", "jerk_ref_max", "snap_ref_max",
                                    "omega_max", "yaw_acc_max", "thrust_ground", "chart_band")},
        **RATES,
    }
    return {"params": out, "thrust_reserve_frac": thrust_reserve_frac(v), "torque_share": TORQUE_SHARE,
            "pole_scales": (sp, sa)}
