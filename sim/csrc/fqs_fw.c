/* flatquat firmware-path loop (see fqs_fw.h). Host only: the app's controllerOutOfTree compiled against the
 * stand-in headers (firmware_shim/standin), linked into the same module. */
#include "fqs_fw.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "autoconf.h"
#include "platform_defaults.h"

#ifdef FQ_STANDIN_RUNTIME_PLATFORM
/* The platform the app is built for, chosen per flight (sim/firmware.py set_platform, from the vehicle file):
 * crazyflie21 until then. */
fq_standin_platform_t fq_standin_platform = {
    FQ_VEHICLE_CRAZYFLIE21,        FQ_VEHICLE_CRAZYFLIE21_CF_MASS,       FQ_VEHICLE_CRAZYFLIE21_ARM_LENGTH,
    FQ_VEHICLE_CRAZYFLIE21_THRUST_MIN, FQ_VEHICLE_CRAZYFLIE21_THRUST_MAX, FQ_VEHICLE_CRAZYFLIE21_THRUST2TORQUE,
    FQ_VEHICLE_CRAZYFLIE21_THRUST_RESERVE};
#endif

#define FQS_G_MPS2 9.81    /* m/s^2 per G: the firmware's GRAVITY_MAGNITUDE */
#define FQS_RAD2DEG 57.29577951308232
#define FQS_PWM_MAX 65535  /* UINT16_MAX */

/* lpf2p of the firmware's filter.c: Butterworth, bilinear transform with pre-warping, direct form II. */
void fqs_lpf2p_init(fqs_lpf2p_t *f, double sample_hz, double cutoff_hz)
{
    memset(f, 0, sizeof(*f));
    if (cutoff_hz <= 0.0) {
        f->b0 = 1.0;   /* pass-through */
        return;
    }
    const double ohm = tan(M_PI * cutoff_hz / sample_hz);
    const double k = 2.0 * cos(M_PI / 4.0) * ohm;
    const double c = 1.0 + k + ohm * ohm;
    f->b0 = ohm * ohm / c;
    f->b1 = 2.0 * f->b0;
    f->b2 = f->b0;
    f->a1 = 2.0 * (ohm * ohm - 1.0) / c;
    f->a2 = (1.0 - k + ohm * ohm) / c;
}

double fqs_lpf2p_apply(fqs_lpf2p_t *f, double x)
{
    double d0 = x - f->d1 * f->a1 - f->d2 * f->a2;
    if (!isfinite(d0)) d0 = x;   /* as filter.c: a bad value does not stay in the filter */
    const double y = d0 * f->b0 + f->d1 * f->b1 + f->d2 * f->b2;
    f->d2 = f->d1;
    f->d1 = d0;
    return y;
}

void fqs_ar2(const double *w, double *y, int n, int cols, int col, double a, double b, double last[2])
{
    double y1 = last[0], y2 = last[1];
    for (int k = 0; k < n; k++) {
        const double yk = 2.0 * a * y1 - a * a * y2 + b * w[(size_t)k * cols + col];
        y[(size_t)k * cols + col] = yk;
        y2 = y1;
        y1 = yk;
    }
    last[0] = y1;
    last[1] = y2;
}

/* The filter's state at rest under a constant input x (the vehicle has been sensing x for a long time). */
static void lpf2p_settle(fqs_lpf2p_t *f, double x)
{
    const double d = x / (1.0 + f->a1 + f->a2);
    f->d1 = f->d2 = d;
}

int fqs_fw_motors(const fqs_vehicle_t *v, double thrust, const double tau[3], double motor[4])
{
    /* power_distribution_quadrotor.c, powerDistributionForceTorque and powerDistributionCap, in float and
     * int32 as the firmware computes them (idle thrust 0) */
    const float arm = 0.707106781f * (float)v->arm_length;
    const float r = 0.25f / arm * (float)tau[0];
    const float p = 0.25f / arm * (float)tau[1];
    const float t = 0.25f * (float)thrust;
    const float y = 0.25f * (float)tau[2] / (float)v->thrust2torque;
    const float f[4] = {t - r - p - y, t - r + p + y, t + r + p - y, t + r - p + y};
    int32_t pwm[4];
    int32_t hi = 0;
    int sat = 0;
    for (int i = 0; i < 4; i++) {
        float fi = f[i];
        if (fi < 0.0f) {
            fi = 0.0f;
            sat = 1;
        }
        pwm[i] = (int32_t)(fi / (float)v->thrust_max * (float)FQS_PWM_MAX);
        if (pwm[i] > hi) hi = pwm[i];
    }
    const int32_t red = hi > FQS_PWM_MAX ? hi - FQS_PWM_MAX : 0;
    if (red > 0) sat = 1;
    for (int i = 0; i < 4; i++) {
        int32_t c = pwm[i] - red;
        if (c < 0) c = 0;
        motor[i] = (double)c / FQS_PWM_MAX * v->thrust_max;
    }
    return sat;
}

/* The fault windows [t0, t0 + duration) on the tick grid t = k dt: a 1e-9 s guard on both ends (as the plant's
 * pushes, sim/params.py Push.active), so that a window of n dt holds exactly n ticks whatever the rounding of k dt
 * and t0 + n dt (without it, e.g. bad_q (0.035 s, 2 ticks) took 3 ticks). */
static int in_window(double t, double t0, double duration)
{
    return t >= t0 - 1e-9 && t < t0 + duration - 1e-9;
}

/* The vehicle between the PWM and the body: battery, rotor speed (optional), motor gains, CG offset -> wrench
 * (T, tau) for the plant. rotor: the rotor-speed state (advanced by dt when v->rotor_tau > 0). */
/* The most thrust a motor gives at time t (N): thrust_max, lowered by the battery's sag. */
static double thrust_top(const fqs_vehicle_t *v, double t)
{
    return v->sag_time > 0.0 ? v->thrust_max * (1.0 - v->sag_frac * fmin(t / v->sag_time, 1.0)) : v->thrust_max;
}

static void vehicle_wrench(const fqs_vehicle_t *v, double t, double dt, double motor[4], double rotor[4], double w[4])
{
    const double top = thrust_top(v, t);
    for (int i = 0; i < 4; i++) {
        double m = fmin(motor[i], top);
        if (v->rotor_tau > 0.0) {
            /* speed s (fraction of full speed) with thrust = thrust_max s^2: s follows sqrt(m / thrust_max) */
            const double target = sqrt(m / v->thrust_max);
            const double a = dt / (v->rotor_tau + dt);   /* backward Euler of s' = (target - s) / rotor_tau */
            rotor[i] += a * (target - rotor[i]);
            m = v->thrust_max * rotor[i] * rotor[i];
        }
        m *= v->motor_gain[i];
        if (i == v->fault_motor && in_window(t, v->fault_t0, v->fault_dur)) m *= v->fault_gain;
        motor[i] = m;
    }
    const double arm = 0.707106781 * v->arm_length;
    const double T = motor[0] + motor[1] + motor[2] + motor[3];
    w[0] = T;
    w[1] = arm * (-motor[0] - motor[1] + motor[2] + motor[3]) - T * v->cg_offset[1];   /* - c x (T e_z) */
    w[2] = arm * (-motor[0] + motor[1] + motor[2] - motor[3]) + T * v->cg_offset[0];
    w[3] = v->thrust2torque * (-motor[0] + motor[1] - motor[2] + motor[3]);
}

static void rotate(const double q[4], const double a[3], double out[3])   /* R(q) a, (2) */
{
    const double q0 = q[0], q1 = q[1], q2 = q[2], q3 = q[3];
    out[0] = (1 - 2 * (q2 * q2 + q3 * q3)) * a[0] + 2 * (q1 * q2 - q0 * q3) * a[1] + 2 * (q0 * q2 + q1 * q3) * a[2];
    out[1] = 2 * (q1 * q2 + q0 * q3) * a[0] + (1 - 2 * (q1 * q1 + q3 * q3)) * a[1] + 2 * (q2 * q3 - q0 * q1) * a[2];
    out[2] = 2 * (q1 * q3 - q0 * q2) * a[0] + 2 * (q0 * q1 + q2 * q3) * a[1] + (1 - 2 * (q1 * q1 + q2 * q2)) * a[2];
}

static void rotate_t(const double q[4], const double a[3], double out[3])   /* R(q)^T a */
{
    const double qc[4] = {q[0], -q[1], -q[2], -q[3]};
    rotate(qc, a, out);
}

static double clamp1(double x) { return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }

/* A NaN or inf in what the controller wrote, in the fields of its control mode. */
static int control_bad(const control_t *u)
{
    switch (u->controlMode) {
    case controlModeLegacy:
        return !isfinite(u->thrust);
    case controlModeForceTorque:
        return !(isfinite(u->thrustSi) && isfinite(u->torqueX) && isfinite(u->torqueY) && isfinite(u->torqueZ));
    default:
        for (int i = 0; i < STABILIZER_NR_OF_MOTORS; i++) {
            if (!isfinite(u->normalizedForces[i])) return 1;
        }
        return 0;
    }
}

/* The firmware's own power distribution and cap (c->controller's), PWM -> thrust (THRUST_MAX at full scale).
 * Saturated: capped, or a motor at zero PWM while another runs. */
static int firmware_motors(const fqs_controller_t *k, const fqs_vehicle_t *v, const control_t *u, double motor[4])
{
    motors_thrust_uncapped_t unc;
    motors_thrust_pwm_t pwm;
    memset(&unc, 0, sizeof(unc));
    memset(&pwm, 0, sizeof(pwm));
    k->distribute(u, &unc);
    int sat = k->cap(&unc, &pwm) ? 1 : 0;
    uint16_t lo = UINT16_MAX, hi = 0;
    for (int i = 0; i < 4; i++) {
        motor[i] = (double)pwm.list[i] / FQS_PWM_MAX * v->thrust_max;
        if (pwm.list[i] < lo) lo = pwm.list[i];
        if (pwm.list[i] > hi) hi = pwm.list[i];
    }
    if (lo == 0 && hi > 0) sat = 1;
    return sat;
}

/* The estimate the controller read (state_t) against the true state s of the same tick: accumulated on the
 * scored ticks; a non-finite estimate clears e->finite. */
static void estimate_error(fqs_estimator_t *e, const state_t *st, const fqs_state_t *s, int scored)
{
    const double pe[3] = {st->position.x, st->position.y, st->position.z};
    const double ve[3] = {st->velocity.x, st->velocity.y, st->velocity.z};
    const double qe[4] = {st->attitudeQuaternion.w, st->attitudeQuaternion.x, st->attitudeQuaternion.y,
                          st->attitudeQuaternion.z};
    int ok = 1;
    for (int j = 0; j < 3; j++) ok &= isfinite(pe[j]) && isfinite(ve[j]);
    for (int j = 0; j < 4; j++) ok &= isfinite(qe[j]);
    if (!ok) e->finite = 0;
    if (!scored) return;
    double n2 = 0.0, d = 0.0, nq = 0.0;
    for (int j = 0; j < 3; j++) {
        const double ep = pe[j] - s->z[j], ev = ve[j] - s->z[3 + j];
        e->sq_pos[j] += ep * ep;
        e->sq_vel[j] += ev * ev;
        n2 += ep * ep;
    }
    for (int j = 0; j < 4; j++) {
        d += qe[j] * s->q[j];
        nq += qe[j] * qe[j];
    }
    /* angle between the estimated and the true attitude (q and -q are one rotation) */
    const double ang = 2.0 * acos(fmin(1.0, fabs(d) / sqrt(nq))) * FQS_RAD2DEG;
    e->sq_att_deg += ang * ang;
    if (sqrt(n2) > e->max_pos_err) e->max_pos_err = sqrt(n2);
    e->n_scored++;
}

int fqs_fw_run(const fqs_plant_t *plant, const fqs_vehicle_t *v, fqs_state_t *s, fqs_fw_ctx_t *c, fqs_fw_run_t *run)
{
    enum { NH = FQS_FW_MAX_DELAY + 1 };
    const int delay = v->est_delay < 0 ? 0 : (v->est_delay > FQS_FW_MAX_DELAY ? FQS_FW_MAX_DELAY : v->est_delay);
    const fqs_controller_t *k_ctrl = &c->controller;
    fqs_estimator_t *est = c->estimator;
    const float *qr = k_ctrl->q_ref;
    const uint32_t *status_word = k_ctrl->status;
    if (!k_ctrl->step && !k_ctrl->step_self) return -2;
    const double dt = run->dt;
    control_t control = c->control;
    setpoint_t sp;
    sensorData_t sensors;
    state_t state;
    memset(&sp, 0, sizeof(sp));
    memset(&sensors, 0, sizeof(sensors));
    memset(&state, 0, sizeof(state));
    sp.mode.x = sp.mode.y = sp.mode.z = sp.mode.yaw = modeAbs;   /* the high-level commander's full state */
    if (run->setpoint) sp = *run->setpoint;                      /* or a held setpoint (sim-server) */
    if (!c->started) {
        /* the sensors at rest under the initial state (the filters run since boot) */
        c->t_bad_control = c->t_diverged = -1.0;
        for (int i = 0; i < 4; i++) c->w_cmd[i] = s->z[9 + i];   /* the actuators' state until a first command */
        for (int i = 0; i < 4; i++) c->rotor[i] = sqrt(fmax(0.0, 0.25 * s->z[9]) / v->thrust_max);   /* hover */
        double a[3], f[3], fb[3];
        fqs_acceleration(plant, 0.0, s, c->w_cmd, a);
        f[0] = a[0]; f[1] = a[1]; f[2] = a[2] + plant->g;
        rotate_t(s->q, f, fb);
        for (int i = 0; i < 3; i++) {
            fqs_lpf2p_init(&c->f_acc[i], 1.0 / dt, v->acc_lpf_hz);
            fqs_lpf2p_init(&c->f_gyro[i], 1.0 / dt, v->gyro_lpf_hz);
            lpf2p_settle(&c->f_acc[i], (fb[i] + v->acc_bias[i]) / FQS_G_MPS2);
            lpf2p_settle(&c->f_gyro[i], (s->z[6 + i] + v->gyro_bias[i]) * FQS_RAD2DEG);
        }
        if (est && !est->started) {   /* the filter at rest under the same sensors, at the flight's first ms */
            float acc_g[3], gyro_dps[3];
            for (int i = 0; i < 3; i++) {
                acc_g[i] = (float)((fb[i] + v->acc_bias[i]) / FQS_G_MPS2);
                gyro_dps[i] = (float)((s->z[6 + i] + v->gyro_bias[i]) * FQS_RAD2DEG);
            }
            fqs_estimator_init(est, (uint32_t)run->k0, acc_g, gyro_dps);
        }
        c->started = 1;
    }
    run->n_log = 0;
    run->finite = 1;
    for (int i = 0; i < run->n_ticks; i++) {
        const int k = run->k0 + i;
        const double t = k * dt;
        const double *r = run->ref ? run->ref + (size_t)i * FQS_FW_REF_COLS : NULL;
        const double *nz = run->noise ? run->noise + (size_t)i * FQS_FW_NOISE_COLS : NULL;
        /* the true state into the estimate's history */
        double *h = c->hist[k % NH];
        for (int j = 0; j < 3; j++) { h[j] = s->z[j]; h[3 + j] = s->z[3 + j]; }
        for (int j = 0; j < 4; j++) h[6 + j] = s->q[j];
        const double *e = c->hist[(k >= delay ? k - delay : 0) % NH];
        /* sensors: accelerometer (specific force, body, G) and gyro (deg/s), filtered as the firmware does */
        double a[3], fw[3], fb[3], acc_f[3];
        fqs_acceleration(plant, t, s, c->w_cmd, a);
        fw[0] = a[0]; fw[1] = a[1]; fw[2] = a[2] + plant->g;
        rotate_t(s->q, fw, fb);
        for (int j = 0; j < 3; j++) {
            acc_f[j] = fqs_lpf2p_apply(&c->f_acc[j], (fb[j] + v->acc_bias[j] + (nz ? nz[j] : 0.0)) / FQS_G_MPS2);
            const double g = (s->z[6 + j] + v->gyro_bias[j] + (nz ? nz[3 + j] : 0.0)) * FQS_RAD2DEG;
            sensors.gyro.axis[j] = (float)fqs_lpf2p_apply(&c->f_gyro[j], g);
            sensors.acc.axis[j] = (float)acc_f[j];
        }
        if (est) {
            /* estimatorKalman: the state the estimator task externalized on its last run */
            state = est->task_state;
        } else {
            /* the estimate: the delayed true state plus noise (and the faults) */
            double qe[4] = {e[6], e[7], e[8], e[9]};
            if (nz) {
                double dq[4];
                fqs_quat_exp(nz + 12, dq);
                fqs_quat_mul(e + 6, dq, qe);
            }
            double pe[3], ve[3], aw[3];
            for (int j = 0; j < 3; j++) {
                pe[j] = e[j] + (nz ? nz[6 + j] : 0.0) +
                        (v->jump_t >= 0.0 && t >= v->jump_t ? v->jump_dpos[j] : 0.0);
                ve[j] = e[3 + j] + (nz ? nz[9 + j] : 0.0);
                if (run->ext_pos) pe[j] = run->ext_pos[j];      /* what an external positioning system says */
            }
            if (run->ext_quat) {
                for (int j = 0; j < 4; j++) qe[j] = run->ext_quat[j];
            }
            rotate(qe, acc_f, aw);   /* kalman externalize: R (filtered accelerometer) - 1 G on z, in G */
            state.acc.x = (float)aw[0];
            state.acc.y = (float)aw[1];
            state.acc.z = (float)(aw[2] - 1.0);
            if (v->badq_t >= 0.0 && in_window(t, v->badq_t, v->badq_n * dt)) {
                for (int j = 0; j < 4; j++) qe[j] = v->badq_kind == 0 ? (double)NAN : 2.0 * qe[j];
            }
            state.attitudeQuaternion.w = (float)qe[0];   /* x, y, z, w: the scalar last */
            state.attitudeQuaternion.x = (float)qe[1];
            state.attitudeQuaternion.y = (float)qe[2];
            state.attitudeQuaternion.z = (float)qe[3];
            /* legacy Euler angles (11) in degrees, pitch inverted (the app does not read them) */
            state.attitude.roll = (float)(FQS_RAD2DEG * atan2(2 * (qe[0] * qe[1] + qe[2] * qe[3]),
                                                              1 - 2 * (qe[1] * qe[1] + qe[2] * qe[2])));
            state.attitude.pitch = (float)(-FQS_RAD2DEG * asin(clamp1(2 * (qe[0] * qe[2] - qe[1] * qe[3]))));
            state.attitude.yaw = (float)(FQS_RAD2DEG * atan2(2 * (qe[0] * qe[3] + qe[1] * qe[2]),
                                                             1 - 2 * (qe[2] * qe[2] + qe[3] * qe[3])));
            state.position.x = (float)pe[0]; state.position.y = (float)pe[1]; state.position.z = (float)pe[2];
            state.velocity.x = (float)ve[0]; state.velocity.y = (float)ve[1]; state.velocity.z = (float)ve[2];
        }
        /* the setpoint: no snap, yaw in degrees */
        sp.timestamp = (uint32_t)(k + 1);
        if (!run->setpoint) {
            sp.position.x = (float)r[0]; sp.position.y = (float)r[1]; sp.position.z = (float)r[2];
            sp.velocity.x = (float)r[3]; sp.velocity.y = (float)r[4]; sp.velocity.z = (float)r[5];
            sp.acceleration.x = (float)r[6]; sp.acceleration.y = (float)r[7]; sp.acceleration.z = (float)r[8];
            sp.jerk.x = (float)r[9]; sp.jerk.y = (float)r[10]; sp.jerk.z = (float)r[11];
            sp.attitude.yaw = (float)(FQS_RAD2DEG * r[12]);
            sp.attitudeRate.yaw = (float)(FQS_RAD2DEG * r[13]);
            sp.attitudeRate.roll = (float)(FQS_RAD2DEG * r[14]);
            sp.attitudeRate.pitch = (float)(FQS_RAD2DEG * r[15]);
        }
        const stabilizerStep_t tick = (stabilizerStep_t)(k + 1);
        if (k_ctrl->step) k_ctrl->step(&control, &sp, &sensors, &state, tick);
        else k_ctrl->step_self(k_ctrl->self, &control, &sp, &sensors, &state, tick);
        if (control_bad(&control)) {
            if (c->n_bad_control++ == 0) c->t_bad_control = t;
        }
        /* the firmware's motor path, then the vehicle */
        int sat = 0;
        if (k_ctrl->distribute && k_ctrl->cap) {
            sat = firmware_motors(k_ctrl, v, &control, c->motor);
        } else if (control.controlMode == controlModeForceTorque) {
            const double tau[3] = {control.torqueX, control.torqueY, control.torqueZ};
            sat = fqs_fw_motors(v, control.thrustSi, tau, c->motor);
        } else {
            for (int j = 0; j < 4; j++) c->motor[j] = 0.0;   /* before the app's first attitude tick */
        }
        {   /* at the cap: full PWM, or the most the sagging battery gives (counted as saturation too) */
            const double top = thrust_top(v, t) * (1.0 - 1e-6);
            int capped = 0;
            for (int j = 0; j < 4; j++) {
                c->n_motor_cap[j] += c->motor[j] >= top;
                capped |= c->motor[j] >= top;
            }
            sat |= capped;
        }
        vehicle_wrench(v, t, dt, c->motor, c->rotor, c->w_cmd);
        c->n_sat += sat;
        if (est) {
            /* the estimator task's run of this tick (nowMs = the stabilizer's tick), then what the estimate the
             * controller read errs by */
            fqs_estimator_task(est, k, (uint32_t)(k + 1), &sensors, s->z, s->q,
                               run->est_noise ? run->est_noise + (size_t)i * FQS_EST_NOISE_COLS : NULL);
            estimate_error(est, &state, s, r != NULL && k >= c->score_from);
            if (run->est_log && run->log && k % run->log_every == 0) {
                double *E = run->est_log + (size_t)run->n_log * FQS_EST_LOG_COLS;
                E[0] = state.position.x; E[1] = state.position.y; E[2] = state.position.z;
                E[3] = state.velocity.x; E[4] = state.velocity.y; E[5] = state.velocity.z;
                E[6] = state.attitudeQuaternion.w; E[7] = state.attitudeQuaternion.x;
                E[8] = state.attitudeQuaternion.y; E[9] = state.attitudeQuaternion.z;
            }
        }
        const uint32_t st = status_word ? *status_word : 0u;
        for (int b = 0; b < 16; b++) c->status_ticks[b] += (st >> b) & 1u;
        c->n_ticks++;
        const double cz = 1.0 - 2.0 * (s->q[1] * s->q[1] + s->q[2] * s->q[2]);   /* R_33 */
        const double tilt = acos(clamp1(cz)) * FQS_RAD2DEG;
        double err_norm = 0.0;
        if (r) {
            for (int j = 0; j < 3; j++) err_norm += (r[j] - s->z[j]) * (r[j] - s->z[j]);
            err_norm = sqrt(err_norm);
        }
        if (c->t_diverged < 0.0) {
            if (c->diverged_m > 0.0 && err_norm > c->diverged_m) {
                c->t_diverged = t;
                c->diverged_kind = 1;
            } else if (c->flipped_deg > 0.0 && tilt > c->flipped_deg) {
                c->t_diverged = t;
                c->diverged_kind = 2;
            }
        }
        if (r && k >= c->score_from) {
            for (int j = 0; j < 3; j++) {
                const double err = r[j] - s->z[j];
                c->sq_err[j] += err * err;
                if (fabs(err) > c->max_err[j]) c->max_err[j] = fabs(err);
            }
            if (err_norm > c->max_err_norm) c->max_err_norm = err_norm;
            if (qr) {   /* angle between the attitude and the app's reference: q and -q are one rotation */
                double d = 0.0;
                for (int j = 0; j < 4; j++) d += s->q[j] * (double)qr[j];
                const double ang = 2.0 * acos(fmin(1.0, fabs(d))) * FQS_RAD2DEG;
                c->sq_att_deg += ang * ang;
                if (ang > c->max_att_deg) c->max_att_deg = ang;
            }
            if (tilt > c->max_tilt_deg) c->max_tilt_deg = tilt;
            c->n_scored++;
        }
        if (run->log && k % run->log_every == 0) {
            double *L = run->log + (size_t)run->n_log * FQS_FW_LOG_COLS;
            double w_app[4];
            fqs_applied_wrench(plant, s, c->w_cmd, w_app);
            const double sgn = s->q[0] < 0.0 ? -1.0 : 1.0;   /* logged in the hemisphere q0 >= 0 */
            L[0] = t;
            for (int j = 0; j < 3; j++) { L[1 + j] = s->z[j]; L[4 + j] = s->z[3 + j]; L[11 + j] = s->z[6 + j]; }
            for (int j = 0; j < 4; j++) {
                L[7 + j] = sgn * s->q[j];
                L[14 + j] = qr ? (double)qr[j] : (double)0;
                L[18 + j] = c->w_cmd[j];
                L[22 + j] = w_app[j];
                L[28 + j] = c->motor[j];
            }
            L[26] = sat;
            L[27] = (double)st;
            run->n_log++;
        }
        fqs_plant_step(plant, t, s, c->w_cmd, dt);
        if (!(isfinite(s->z[0]) && isfinite(s->z[1]) && isfinite(s->z[2]) && isfinite(s->q[0]))) {
            run->finite = 0;
            break;
        }
    }
    c->state = state;
    c->sensors = sensors;
    c->control = control;
    return run->finite ? 0 : -1;
}
