"""The controller's steps as symbolic programs: everything arithmetic between a step's inputs and its outputs.

The controller core (firmware_shim/core) keeps what is not arithmetic: state, modes and resets, input validation,
the rare paths (bad input, clamps of out-of-range inputs, the domain guard, chart re-centring, manual mode). Each
function here is one straight-line program (branches are selects), so that codegen shares every common
subexpression across all of it, and is the exact transcription of what the former hand-written core
computed (tests/test_core_equivalence.py replays that core's recorded steps; tests/test_steps.py checks the
generated C against these expressions). Paper numbering; err = reference - actual; SI units.

The core's design notes (fq_controller.c) are cited by name:
  position_law_step   the disturbance estimate ('Disturbance estimate'), (20) with the drag feed-forward ('Drag
                      feed-forward'), the analytic time derivatives of the command ('Reference rates'), the
                      candidate integrator update of (20) ('Integrators')
  position_flat_step  the rotation into the chart frame ('Chart frame'), yaw -> q3 with its rates ('Yaw to q3'),
                      the flat map (16)-(17), (A.3)-(A.8) with its exact rates, as second-order jets through one
                      program
  attitude_step       chart frame and hemisphere of the measurement (1), (6), the second-order extrapolation of
                      the reference ('Reference extrapolation'), (26)-(27), the body-frame integrator and the lead
                      ('Attitude layer'), the torque limit and the integrator update of (27) ('Integrators')

Selects: a 0/1 input `on` is used as `Piecewise((new, on > 1/2), (old, True))`, never as a product with a
possibly non-finite operand, so a value not selected (a NaN acceleration while the estimate is off) cannot leak.
"""
from __future__ import annotations

import sympy as sp

from flatquat.symbolic import control, dynamics, flat
from flatquat.symbolic.flat import Jet
from flatquat.symbolic.program import let

HALF = sp.Rational(1, 2)
LEAD_ALPHA = sp.Rational(3, 10)     # the lead's pole at lead_tau * 0.3 ('Attitude layer': FQC_LEAD_ALPHA)
QV_EXTRAP_MAX = sp.Rational(9999, 10000)   # |qv_r|^2 above which the extrapolation is not used (the core's design
                                           # note 'Reference extrapolation')
C0_FLOOR = sp.Rational(1, 10)       # q0 floor of Q(qv)/2 in the body-frame integrator and the lead ('Attitude
                                    # layer')
DRAG_SPEED_MIN = sp.Rational(1, 10**6)     # [m/s] below this speed the drag's derivatives are taken as zero
# The mass estimate (the core's design note 'Mass estimate'): its thrust scale k = m / m_hat kept in
# [MASS_K_MIN, MASS_K_MAX] (the mass estimate within 0.5-2 times the model's plus the payload's), and the seed's
# weight as MASS_PRIOR_N samples of the running mean over its first MASS_LEARN_N samples (learning), each step's
# innovation clamped to +-MASS_INNOV_MAX (symmetric: no bias from the clamp under noise; one jump of the velocity
# estimate moves it at most that far): vehicles/design.py (MASS_TAU) says why these.
MASS_K_MIN = sp.Rational(1, 2)
MASS_K_MAX = sp.Integer(2)
MASS_PRIOR_N = sp.Integer(1)
MASS_LEARN_N = sp.Integer(50)
MASS_INNOV_MAX = HALF


def select(on, new, old):
    """new where `on` holds (a condition, or a 0/1 input that is 1), else old (a select, not a product)."""
    return sp.Piecewise((new, on if isinstance(on, sp.core.relational.Relational) else on > HALF), (old, True))


def clamp(x, lim):
    """x clamped to [-lim, lim] (lim >= 0)."""
    return sp.Max(-lim, sp.Min(lim, x))


def _v(x):
    return sp.Matrix(x)


def position_check(ref, m, klim) -> dict:
    """The errors eps = xi_r - xi, eps_dot = xi_r_dot - xi_dot and the one-test input check of the position step
    (the core's design note 'Cost'): the sum of (value / limit)^2 over the clamped inputs (klim: 1 / limit^2 in the
    order pos_err, vel_err, vel_ref, acc_ref, jerk_ref, snap_ref, omega (yaw rate, q3_dot), yaw_acc (yaw_acc,
    q3_ddot)); NaN or Inf in any of them makes it NaN (the core compares it with 0.99 and tests the two inputs it
    does not weigh, yaw and q3, for finiteness itself: position_inputs_in_range)."""
    e = [let(ref.pos[i] - m.pos[i]) for i in range(3)]
    ed = [let(ref.vel[i] - m.vel[i]) for i in range(3)]
    sq = lambda v: sum(x * x for x in v)   # noqa: E731
    chk = (klim[0] * sq(e) + klim[1] * sq(ed) + klim[3] * sq(ref.acc) + klim[4] * sq(ref.jerk) +
           klim[5] * sq(ref.snap) + klim[2] * sq(ref.vel) + klim[6] * (ref.yaw_rate ** 2 + ref.q3_dot ** 2) +
           klim[7] * (ref.yaw_acc ** 2 + ref.q3_ddot ** 2))
    return {"e": e, "ed": ed, "chk": [chk]}


def step_constants(p) -> dict:
    """The constants of the steps (codegen/types.py fq_step_constants_t), from the parameters once."""
    bdt = p.dob_bw * p.dt_pos
    alpha = bdt / (1 + bdt)
    wdt = p.dob_washout * p.dt_pos
    return {"inv_mass": [1 / p.mass], "dob_alpha": [alpha], "dob_thr2": [p.dob_k ** 2 * (alpha / (2 - alpha))],
            "dob_beta": [p.dt_pos / (p.dt_pos + p.dob_var_tau)], "dob_gamma": [wdt / (1 + wdt)],
            "inv_dt_pos": [1 / p.dt_pos], "mass_gain": [p.dt_pos / (p.dt_pos + p.mass_tau)],
            "mass_k0": [p.mass / (p.mass + p.payload)], "lead_a": [p.dt_att / (LEAD_ALPHA * p.lead_tau + p.dt_att)],
            "two_j": [2 * p.J[i] for i in range(3)], "two_j_ki": [2 * p.J[i] * p.ki_q[i] for i in range(3)]}


def mass_update(p, k, q, vel_meas, thrust, on, mass_k, mass_n, vz_prev, primed):
    """The core's design note 'Mass estimate': one step of the thrust scale k = m / m_hat from the vertical channel.
    Returns (k, inv_k, n, learning, vz_prev, primed) after the step and shift, the explained acceleration it took
    over per unit of R(q) e_z [m/s^2] (what the disturbance estimate moves out of its state, so that the two do not
    count it twice). Steps only with on = 1 (a thrust commanded, off the ground, the motors not limited) and a
    velocity of the step before (primed); vz_prev follows the measurement always.

    phi = (T / m) (R(q) e_z)_z                    the vertical specific force the model explains at k = 1, (2), (9)
    raw = ((vz - vz_prev) / dt + g) / phi       (skipped while phi < acc_z_min)
    k  <- clamp(k + gain clamp(raw - k, +-MASS_INNOV_MAX), k_min, k_max),
    gain = 1 / (n + 1 + n_0) while n < MASS_LEARN_N, then mass_gain
    a running mean from the seed (weight n_0 samples) over the first MASS_LEARN_N samples (learning), then a
    first-order filter of time constant mass_tau. The measured velocity's differences telescope in the running mean:
    its error falls as 1 / n (the velocity's noise over the whole window), not 1 / sqrt(n).
    """
    n2 = let(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    cz = q[0] ** 2 - q[1] ** 2 - q[2] ** 2 + q[3] ** 2                 # |q|^2 (R(q) e_z)_z
    tm = let(thrust * k.inv_mass / n2)                                  # T / (m |q|^2) [m/s^2]
    phi = let(tm * cz)
    ok = sp.And(on > HALF, primed > HALF, phi > p.acc_z_min)
    acc = (vel_meas[2] - vz_prev) * k.inv_dt_pos + p.g
    innov = let(clamp(acc / phi - mass_k, MASS_INNOV_MAX))    # symmetric: no bias from the clamp under noise
    w = let(1 / (mass_n + 1 + MASS_PRIOR_N))
    learning = mass_n < MASS_LEARN_N
    gain = let(select(learning, w, k.mass_gain))
    k_new = let(sp.Piecewise((sp.Max(MASS_K_MIN, sp.Min(MASS_K_MAX, mass_k + gain * innov)), ok), (mass_k, True)))
    n_new = sp.Piecewise((mass_n + 1, sp.And(ok, learning)), (mass_n, True))
    return {"k": k_new, "inv_k": 1 / k_new, "n": n_new, "learning": sp.Piecewise((1, learning), (0, True)),
            "vz_prev": vel_meas[2], "primed": sp.Integer(1),
            "shift": (k_new - mass_k) * thrust * k.inv_mass}


def disturbance_update(p, k, q, acc_meas, drag, thrust, dist, dist_var, dist_slow, dist_used, dist_n, slow_hold,
                       shift=0):
    """The core's design note 'Disturbance estimate': one step of the disturbance estimate. Returns (dist,
    dist_var, dist_slow, dist_used, dist_n, rate) after the step; everything but `rate` is unchanged (and rate = 0)
    unless on = 1.

    raw = xi_dd_meas - ((T/m) R(q) e_z - g e_z + drag)      (9), R(q) e_z of (2) scaled by |q|^2 = n2
    d  <- d + alpha (clamp(raw) - d),  alpha = b dt / (1 + b dt)   (backward Euler of d' = b (raw - d))
    v  <- min(v + beta ((raw - d_before)^2 - v), var0)       (the innovation variance)
    s  <- s + gamma (d - s)                                  (the slow part, left to the integral term)
    u  =  h - clamp(h, +-dob_k sqrt(alpha / (2 - alpha) v)),  h = d - s
    rate = (u - u_before) / dt
    beta = max(dt / (dt + var_tau), 1 / (n + 1)), gamma = max(w dt / (1 + w dt), 1 / (n + 1)) (running means over
    the first samples; n counts them while one of those is the larger), gamma = 0 while slow_hold.
    T is the thrust the model explains, T / m_hat (the core passes T k); shift (the mass estimate's step) is first
    moved out of d and s alike: d - s, what the command subtracts, is not changed by it (the core's design note
    'Mass estimate').
    """
    n2 = let(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    kt = let(thrust * k.inv_mass / n2)                                # T / (m |q|^2) [m/s^2]
    alpha = k.dob_alpha
    axis = [2 * (q[0] * q[2] + q[1] * q[3]), 2 * (q[2] * q[3] - q[0] * q[1]),
            q[0] ** 2 - q[1] ** 2 - q[2] ** 2 + q[3] ** 2]           # |q|^2 R(q) e_z
    beta0, gamma0 = k.dob_beta, k.dob_gamma
    n1 = let(dist_n + 1)
    w1 = let(1 / n1)
    beta = let(sp.Max(w1, beta0))
    gamma = let(select(slow_hold, 0, sp.Max(w1, gamma0)))
    n_new = sp.Piecewise((n1, sp.Or(w1 > beta0, w1 > gamma0)), (dist_n, True))
    out = {"dist": [], "dist_var": [], "dist_slow": [], "dist_used": [], "rate": []}
    ks = let(shift / n2)
    for i in range(3):
        raw = acc_meas[i] - kt * axis[i] - drag[i] + (p.g if i == 2 else 0)
        x = let(clamp(let(raw), p.dob_max))
        d0 = let(dist[i] - ks * axis[i])
        s0 = let(dist_slow[i] - ks * axis[i])
        r = let(x - d0)
        d = let(d0 + alpha * r)
        v = let(sp.Min(let(dist_var[i] + beta * (r * r - dist_var[i])), p.dob_var0))
        s = let(s0 + gamma * (d - s0))
        h = let(d - s)
        t2 = let(k.dob_thr2 * v)
        thr = let(sp.sqrt(t2))
        u = let(sp.Piecewise((sp.Piecewise((h - thr, h > 0), (h + thr, True)), h * h > t2), (0, True)))
        out["dist"].append(d)
        out["dist_var"].append(v)
        out["dist_slow"].append(s)
        out["dist_used"].append(u)
        out["rate"].append(let((u - dist_used[i]) * k.inv_dt_pos))
    out["dist_n"] = [n_new]
    return out


def velocity_update(m, c, n, x):
    """One step of the velocity correction's state (the adapter's design note 'Velocity from the position'): the
    state estimate's inconsistency, low-passed, and its noise. Per axis, with the estimate's position p, velocity v
    and acceleration a of this step and p_prev of the last (c: the settings):

    raw = clamp((p - p_prev) / dt - (v - a dt / 2), corr_max)   the estimate's own inconsistency [m/s]
    corr <- corr + alpha (raw - corr),  alpha = bw dt / (1 + bw dt)   (backward Euler of corr' = bw (raw - corr))
    var  <- var + beta (mean over the axes of (raw - corr_before)^2 - var)   (the innovation variance)

    beta = max(dt / (dt + var_tau), 1 / (n + 1)) (a running mean over the first samples; n counts them while that is
    the larger). The position's backward difference is held against the velocity half a step back, v - a dt / 2
    (exact for a constant acceleration), so that an estimate that agrees with itself shows no inconsistency however
    it accelerates (against v itself the difference's half-step lag reads as one). One variance for the three axes:
    the noise of a position difference is alike on each (the positioning system's and the filter's are isotropic to
    a factor of two), and the state stays small. Returns (corr, var, pos_prev = p) and the next n."""
    alpha = let(c.bw * c.dt / (1 + c.bw * c.dt))
    beta0 = let(c.dt / (c.dt + c.var_tau))
    inv_dt = let(1 / c.dt)
    n1 = let(n + 1)
    w1 = let(1 / n1)
    beta = let(sp.Max(w1, beta0))
    cs, r2 = [], 0
    for i in range(3):
        raw = let(clamp(let((m.pos[i] - x.pos_prev[i]) * inv_dt - m.vel[i] + HALF * c.dt * m.acc[i]), c.corr_max))
        r = let(raw - x.corr[i])
        cs.append(let(x.corr[i] + alpha * r))
        r2 = r2 + r * r
    v = let(x.var + beta * (r2 / 3 - x.var))
    return {"corr": cs, "var": [v], "pos_prev": list(m.pos)}, sp.Piecewise((n1, w1 > beta0), (n, True))


def velocity_used(c, x, vel):
    """The velocity the position law reads (the adapter's design note 'Velocity from the position'): the estimate's
    v plus the part of its inconsistency corr that stands out of its own noise (soft threshold),

    v_used = v + corr - clamp(corr, +-k sqrt(alpha / (2 - alpha) var)),  alpha = bw dt / (1 + bw dt)

    the disturbance estimate's rule ('Disturbance estimate'): a first-order filter's output variance for white input
    is alpha / (2 - alpha) times the input's."""
    alpha = let(c.bw * c.dt / (1 + c.bw * c.dt))
    t2 = let(c.k ** 2 * alpha / (2 - alpha) * x.var)
    thr = let(sp.sqrt(t2))
    out = []
    for i in range(3):
        h = x.corr[i]
        used = sp.Piecewise((sp.Piecewise((h - thr, h > 0), (h + thr, True)), h * h > t2), (0, True))
        out.append(let(vel[i] + used))
    return out



# The firmware's motor mixing (crazyflie-firmware src/modules/src/power_distribution_quadrotor.c,
# powerDistributionForceTorque): f_i = T/4 + s_x,i tau_x / (4 a) + s_y,i tau_y / (4 a) + s_z,i tau_z / (4 c), with
# a = ARM_LENGTH / sqrt(2) and c = THRUST2TORQUE; motors 1-4 (M1..M4) in this order.
MOTOR_MIX = ((-1, -1, -1), (-1, 1, 1), (1, 1, -1), (1, -1, 1))
# Each motor's effectiveness estimate is kept in [ETA_MIN, ETA_MAX], the step's target per motor within
# 1 / (1 +- ETA_SHARE_MAX) (a held torque that would need more than half a motor's hover share is no sample of a
# motor's gain: the motors are at their limits, or the integrator is still winding up).
ETA_MIN = HALF
ETA_MAX = sp.Rational(3, 2)
ETA_SHARE_MAX = HALF


def motor_gain_update(p, int_q, thrust, eta, on, arm, t2t, tau):
    """The adapter's design note 'Motor effectiveness': one step of each motor's effectiveness estimate from the
    torque the attitude integrator holds (the body-frame integrator of (27), 'Attitude layer': 2 J K_i,q int_q).

    That torque is what the commands need beyond the model to hold the attitude. Through the firmware's mixing it
    is a change df_i of each motor's thrust with no change of the total; the motors then give eta_i (T/4 + df_i),
    and these balance (no torque) only when they are equal: eta_i is proportional to 1 / (1 + 4 df_i / T). The
    common factor is the thrust scale, the mass estimate's ('Mass estimate'); the estimate is normalised to a mean
    of 1. A CG offset needs a held torque too, proportional to the thrust like a motor's loss: the estimate shows it
    as the pattern of effectiveness that would need the same torque (two motors on one side lower; no yaw), a worn
    motor as that motor lower and its yaw torque (the yaw torque is the motors' alone).

    tau_h = 2 J K_i,q int_q                          [N m], body frame
    df_i  = (s_x,i tau_h,x / a + s_y,i tau_h,y / a + s_z,i tau_h,z / c) / 4      [N], a = arm / sqrt(2)
    r_i   = 1 / (1 + clamp(4 df_i / T, +-ETA_SHARE_MAX)),  target_i = r_i / mean(r)
    eta_i <- clamp(eta_i + gain (target_i - eta_i), ETA_MIN, ETA_MAX),  gain = dt_pos / (dt_pos + tau)
    (only with on = 1: a thrust commanded, off the ground, no motor at its limit, no torque at its limit, the yaw
    not lowered)."""
    a = let(arm * sp.sqrt(2) / 2)
    held = [let(2 * p.J[i] * p.ki_q[i] * int_q[i]) for i in range(3)]
    inv_t = let(1 / sp.Max(thrust, p.thrust_ground))
    r = []
    for sx, sy, sz in MOTOR_MIX:
        df = (sx * held[0] / a + sy * held[1] / a + sz * held[2] / t2t) / 4
        r.append(let(1 / (1 + clamp(4 * df * inv_t, ETA_SHARE_MAX))))
    inv_mean = let(4 / (r[0] + r[1] + r[2] + r[3]))
    gain = let(p.dt_pos / (p.dt_pos + tau))
    return [select(on, sp.Max(ETA_MIN, sp.Min(ETA_MAX, eta[i] + gain * (r[i] * inv_mean - eta[i]))), eta[i])
            for i in range(4)]

def drag_rates(k, v, a, j):
    """d/dt and d2/dt2 of the drag feed-forward k |v| v (v = v_r, a = a_r, j = j_r; the core's design note 'Drag
    feed-forward'), zero below DRAG_SPEED_MIN or with k = 0."""
    sp_ = let(sp.sqrt(let(v.dot(v))))
    isp = let(1 / sp_)
    va = let(v.dot(a) * isp)
    cv = let((a.dot(a) + v.dot(j)) * isp - va * va * isp)
    on = sp.And(k > 0, sp_ > DRAG_SPEED_MIN)
    ad = [sp.Piecewise((k * (sp_ * a[i] + va * v[i]), on), (0, True)) for i in range(3)]
    add = [sp.Piecewise((k * (sp_ * j[i] + 2 * va * a[i] + cv * v[i]), on), (0, True)) for i in range(3)]
    return ad, add


def position_law_step(p, e, ed, a_r, j_r, s_r, v_r, int_xi, dist_used, dist_rate, analytic, drag: bool):
    """The position step from the errors up to the domain guard ((20) and the core's design notes 'Drag
    feed-forward', 'Reference rates', 'Integrators'): the command (before the guard) minus the drag (drag: the
    feed-forward -(30)/m at the reference velocity v_r) and the disturbance estimate's used part, its time
    derivatives (analytic: a 0/1 input choosing FQC_RATES_ANALYTIC or the reference's jerk and snap, or None for
    the analytic ones only; dist_rate: the rate of dist_used), and the integrator's candidate value (the core keeps
    it unless the guard acted or the vehicle is on the ground)."""
    e, ed, a_r, j_r, s_r, int_xi = map(_v, (e, ed, a_r, j_r, s_r, int_xi))
    zero = sp.Matrix([0, 0, 0])
    v_r = _v(v_r) if drag else None
    dr = dynamics.drag_acceleration(v_r, p.k_drag) if drag else zero        # -(30)/m at the reference velocity
    dr = _v([let(x) for x in dr])
    acc = control.position_law(e, ed, int_xi, a_r, p.kp_xi, p.kd_xi, p.ki_xi)   # (20)
    acc_cmd = [let(acc[i] - dr[i] - dist_used[i]) for i in range(3)]   # minus drag and the estimate
    # derivatives of the command, the error's from the linearised model (23): eps_dd = -(Kp e + Kd ed + Ki int)
    ad, add = [], []
    d_ad, d_add = drag_rates(p.k_drag, v_r, a_r, j_r) if drag else ([0] * 3, [0] * 3)
    for i in range(3):
        kp, kd, ki = p.kp_xi[i], p.kd_xi[i], p.ki_xi[i]
        edd = let(-(kp * e[i] + kd * ed[i] + ki * int_xi[i]))
        ad_fb = let(kp * ed[i] + kd * edd + ki * e[i])                     # d/dt of the feedback part of (20)
        fb_ad = j_r[i] + ad_fb - dist_rate[i]
        fb_add = s_r[i] + kp * edd - kd * ad_fb + ki * ed[i]
        ad.append(let((fb_ad if analytic is None else select(analytic, fb_ad, j_r[i])) + d_ad[i]))
        add.append(let((fb_add if analytic is None else select(analytic, fb_add, s_r[i])) + d_add[i]))
    # the integrator of (20): not on an axis whose error is at its clamp, the error clamped to the band, the
    # value clamped to int_xi_max
    int_new = []
    for i in range(3):
        v = clamp(int_xi[i] + clamp(e[i], p.int_xi_band) * p.dt_pos, p.int_xi_max[i])
        int_new.append(sp.Piecewise((v, sp.Abs(e[i]) < p.pos_err_max), (int_xi[i], True)))
    return {"acc_cmd": acc_cmd, "acc_dot": ad, "acc_ddot": add, "int_new": int_new}


def position_flat_step(acc, acc_dot, acc_ddot, chart_c, chart_s, sh, ch, psi_dot, psi_ddot, mass, g):
    """The chart rotation (the core's design note 'Chart frame': v_c = Rz(-chart_yaw) v_w, chart_q =
    [chart_c, 0, 0, chart_s] = qz(-chart_yaw)), q3 = sqrt((1 + a_z/|a|) / 2) sin(psi/2) ('Yaw to q3'; sh, ch = sin,
    cos(psi/2), psi the chart-relative heading) with its rates, and the flat map (16)-(17), (A.3)-(A.8) with its
    exact rates: all second-order jets of one program. Returns the FlatMap and qv_dot, qv_ddot."""
    c = let(chart_c * chart_c - chart_s * chart_s)          # cos(chart_yaw)
    s = let(-2 * chart_s * chart_c)                          # sin(chart_yaw)

    def rot(v):
        return [let(c * v[0] + s * v[1]), let(c * v[1] - s * v[0]), v[2]]

    a, ad, add = rot(acc), rot(acc_dot), rot(acc_ddot)
    jets = [Jet(a[i], ad[i], add[i]) for i in range(3)]
    w = jets[2] + g
    n = (jets[0] * jets[0] + jets[1] * jets[1] + w * w).sqrt()
    cq = ((1 + w / n) * HALF).sqrt()                         # sqrt(q0_r^2 + q3_r^2), (A.4)
    twist = Jet(sh, HALF * ch * psi_dot, HALF * ch * psi_ddot - sp.Rational(1, 4) * sh * psi_dot ** 2)
    jq3 = cq * twist
    core = flat._flat_core(jets[0], jets[1], jets[2], jq3, g, flat.jet_sqrt)
    fm = flat.FlatMap(q0=core["q0"].v, q1=core["q1"].v, q2=core["q2"].v, q3=jq3.v, thrust=let(mass * core["n"].v),
                      norm_a=core["n"].v, conditions=flat._conditions(core))
    return fm, [core["q1"].d, core["q2"].d, jq3.d], [core["q1"].dd, core["q2"].dd, jq3.dd]


def half_q(c0, inv_c0, qv, v):
    """Q(qv) v / 2 = c0 v - qv x v + qv (qv . v) / c0, the closed form of (4)-(6) for a unit quaternion with
    q0 = c0 (the core's design note 'Attitude layer'): a rate of qv as the body rate it is, halved."""
    v = _v(v)
    k = let(qv.dot(v) * inv_c0)
    cr = qv.cross(v)
    return [let(c0 * v[i] - cr[i] + k * qv[i]) for i in range(3)]


def attitude_step(p, k, q, n2, omega, chart_c, chart_s, q_ref, qv_ref_dot, qv_ref_ddot, t_since, t_max, int_q,
                  lead_y, lead_on, body: bool):
    """The attitude step (the core's design notes 'Chart frame', 'Reference extrapolation', 'Attitude layer',
    'Integrators' around (26)-(27)). body: the integrator of (27) in the body frame (crazyflie profile) or in the
    chart frame's qv coordinates (the paper's). n2 = |q|^2. lead_on: a condition, or None for the lead always on
    (the body variant: with lead_tau = 0 its gain is 1 and it is the identity to rounding). Returns the torque
    after the limit, the number of saturated axes, the integrator and lead states after the step (the integrator
    steps on every axis not at its torque limit; on the ground the core resets it), qv_r - qv and the integrand
    (the body-frame one, or qv_r - qv), and the torque before the limit (before_limit)."""
    # the measurement in the chart frame, chart_q (x) q / |q|, hemisphere q0 >= 0, (1), (6)
    kq = let(1 / sp.sqrt(n2))                                # n2 = |q|^2 (the core's input check has it)
    cc, cs = let(chart_c * kq), let(chart_s * kq)
    r = [cc * q[0] - cs * q[3], cc * q[1] - cs * q[2], cc * q[2] + cs * q[1], cc * q[3] + cs * q[0]]
    r0 = let(r[0])
    sgn = let(sp.Piecewise((-1, r0 < 0), (1, True)))
    qc0 = let(sgn * r0)
    qv = sp.Matrix([let(sgn * r[i]) for i in (1, 2, 3)])
    # the reference at this instant: extrapolated to second order since the position step, or held ('Reference
    # extrapolation')
    t = let(sp.Min(t_since, t_max))
    h = let(t * t * HALF)
    ex = [let(q_ref[i + 1] + t * qv_ref_dot[i] + h * qv_ref_ddot[i]) for i in range(3)]
    exd = [let(qv_ref_dot[i] + t * qv_ref_ddot[i]) for i in range(3)]
    ok = sum(x * x for x in ex) < QV_EXTRAP_MAX
    qv_r = sp.Matrix([let(sp.Piecewise((ex[i], ok), (q_ref[i + 1], True))) for i in range(3)])
    qv_r_dot = sp.Matrix([let(sp.Piecewise((exd[i], ok), (qv_ref_dot[i], True))) for i in range(3)])
    # (26)-(27); the body-frame integrator's term is added as a body torque instead ('Attitude layer')
    zero = sp.Matrix([0, 0, 0])
    # q0 of (6) is the measurement's own (normalised, hemisphere): sqrt(1 - |qv|^2) without the square root
    tau = control.ctc_torque(qv, omega, qv_r, qv_r_dot, _v(qv_ref_ddot), zero if body else _v(int_q),
                             p.kp_q, p.kd_q, p.ki_q, p.J, q0=qc0)
    tau = [let(x) for x in tau]
    c0 = let(sp.Max(qc0, C0_FLOOR))
    inv_c0 = let(1 / c0)
    qv_err = [let(qv_r[i] - qv[i]) for i in range(3)]
    if body:
        tau = [let(tau[i] + k.two_j_ki[i] * int_q[i]) for i in range(3)]
        e_int = half_q(c0, inv_c0, qv, qv_err)
    else:
        e_int = qv_err
    # the lead on the feedback torque: the reference part J Q(qv) (qv_r'' + Kp qv_r + Kd qv_r_dot) is not led
    tref = half_q(c0, inv_c0, qv, [qv_ref_ddot[i] + p.kp_q[i] * qv_r[i] + p.kd_q[i] * qv_r_dot[i] for i in range(3)])
    a = k.lead_a
    torque, lead_new, int_new, sat, before_limit = [], [], [], [], []
    for i in range(3):
        ref = let(k.two_j[i] * tref[i])
        fb = let(tau[i] - ref)
        y = let(lead_y[i] + a * (fb - lead_y[i]))
        led = ref + y + (fb - y) * (1 / LEAD_ALPHA)
        v = let(led if lead_on is None else select(lead_on, led, tau[i]))
        before_limit.append(v)
        lead_new.append(y if lead_on is None else select(lead_on, y, lead_y[i]))
        lim = p.torque_max[i]
        over = sp.Abs(v) > lim
        sat.append(sp.Piecewise((1, over), (0, True)))
        # clamp(v, lim) as the limit test already made decides it: one more comparison (the sign), not two
        torque.append(sp.Piecewise((sp.Piecewise((lim, v > 0), (-lim, True)), over), (v, True)))
        nv = clamp(int_q[i] + e_int[i] * p.dt_att, p.int_q_max[i])
        int_new.append(sp.Piecewise((int_q[i], over), (nv, True)))
    return {"torque": torque, "sat": [sum(sat)], "int_q": int_new, "lead_y": lead_new, "qv_err": qv_err,
            "e_int": list(e_int), "qv": list(qv), "q0": qc0, "before_limit": before_limit}
