/* flatquat's closed loops in C: the continuous and the firmware-rate (core) loop (see fqs_loop.h). Host only. */
#include "fqs_loop.h"

#include <math.h>
#include <stddef.h>

static void measure(const fqs_plant_t *p, double t, const fqs_state_t *s, const double w_cmd[4], int with_acc,
                    const double *nz, fqc_measurement_t *m)
{
    double q[4] = {s->q[0], s->q[1], s->q[2], s->q[3]};
    if (nz) {
        double e[4];
        fqs_quat_exp(nz + 6, e);
        fqs_quat_mul(s->q, e, q);
    }
    for (int i = 0; i < 3; i++) {
        m->pos[i] = (fq_real)(s->z[i] + (nz ? nz[i] : 0.0));
        m->vel[i] = (fq_real)(s->z[3 + i] + (nz ? nz[3 + i] : 0.0));
        m->omega[i] = (fq_real)(s->z[6 + i] + (nz ? nz[9 + i] : 0.0));
    }
    for (int i = 0; i < 4; i++) m->q[i] = (fq_real)q[i];
    if (with_acc) { /* the core reads it in the position step (acceleration feedback) */
        double a[3];
        fqs_acceleration(p, t, s, w_cmd, a);
        for (int i = 0; i < 3; i++) m->acc[i] = (fq_real)(a[i] + (nz ? nz[12 + i] : 0.0));
    } else {
        for (int i = 0; i < 3; i++) m->acc[i] = (fq_real)0.0;
    }
}

static void reference(const double *r, fqc_reference_t *ref)
{
    for (int i = 0; i < 3; i++) {
        ref->pos[i] = (fq_real)r[i];
        ref->vel[i] = (fq_real)r[3 + i];
        ref->acc[i] = (fq_real)r[6 + i];
        ref->jerk[i] = (fq_real)r[9 + i];
        ref->snap[i] = (fq_real)r[12 + i];
    }
    ref->yaw = (fq_real)r[15];
    ref->yaw_rate = (fq_real)r[16];
    ref->yaw_acc = (fq_real)r[17];
    /* q3_r for the profiles that take it directly: sin(yaw/2), exact for a level vehicle (sim/reference.py) */
    double sh = sin(0.5 * r[15]), ch = cos(0.5 * r[15]);
    ref->q3 = (fq_real)sh;
    ref->q3_dot = (fq_real)(0.5 * ch * r[16]);
    ref->q3_ddot = (fq_real)(-0.25 * sh * r[16] * r[16] + 0.5 * ch * r[17]);
    ref->mode = 1;
}

/* One row of the log (FQS_LOG_COLS): t, p, v, q (hemisphere q0 >= 0), omega, q_ref, w_cmd, w_applied, sat,
 * status. */
static void log_row(double *L, double t, const fqs_state_t *s, const fq_real qw[4], const double w_cmd[4],
                    const double w_app[4], int sat, uint32_t status)
{
    double sgn = s->q[0] < 0.0 ? -1.0 : 1.0;
    L[0] = t;
    for (int i = 0; i < 3; i++) { L[1 + i] = s->z[i]; L[4 + i] = s->z[3 + i]; L[11 + i] = s->z[6 + i]; }
    for (int i = 0; i < 4; i++) {
        L[7 + i] = sgn * s->q[i];
        L[14 + i] = qw[i];
        L[18 + i] = w_cmd[i];
        L[22 + i] = w_app[i];
    }
    L[26] = sat;
    L[27] = (double)status;
}

static int state_finite(const fqs_state_t *s)
{
    return isfinite(s->z[0]) && isfinite(s->z[1]) && isfinite(s->z[2]) && isfinite(s->q[0]);
}

int fqs_run_firmware(const fqs_plant_t *plant, fqc_state_t *ctrl, fqs_state_t *s, fqs_run_t *run)
{
    fqc_measurement_t m;
    fqc_reference_t ref;
    fqc_output_t out;
    double w_cmd[4] = {s->z[9], s->z[10], s->z[11], s->z[12]};   /* the actuators' state until a first command */
    uint32_t status = 0;
    run->n_log = 0;
    run->n_scored = 0;
    run->n_sat = 0;
    run->finite = 1;
    for (int i = 0; i < 3; i++) { run->sq_err[i] = 0.0; run->max_err[i] = 0.0; }
    for (int k = 0; k <= run->n_ticks; k++) {
        double t = k * run->dt;
        const double *r = run->ref + (size_t)k * FQS_REF_COLS;
        int do_pos = (k % run->pos_div) == run->pos_offset;
        measure(plant, t, s, w_cmd, do_pos && ctrl->p.dob_bw > 0,
                run->noise ? run->noise + (size_t)k * FQS_NOISE_COLS : NULL, &m);
        int do_att = (k % run->att_div) == run->att_offset;
        if (do_pos) {
            reference(r, &ref);
            status = fqc_position_step(ctrl, &ref, &m);
        }
        if (do_att) {
            status = fqc_attitude_step(ctrl, &m, &out);
            w_cmd[0] = out.thrust;
            for (int i = 0; i < 3; i++) w_cmd[1 + i] = out.torque[i];
            status = out.status;
        }
        double w_app[4];
        int sat = fqs_saturate(plant, w_cmd, w_app);
        run->n_sat += sat;
        if (k >= run->score_from) {
            for (int i = 0; i < 3; i++) {
                double e = r[i] - s->z[i];
                run->sq_err[i] += e * e;
                if (fabs(e) > run->max_err[i]) run->max_err[i] = fabs(e);
            }
            run->n_scored++;
        }
        if (run->log && k % run->log_every == 0) {
            fq_real qw[4];
            fqc_reference_world(ctrl, qw);
            fqs_applied_wrench(plant, s, w_cmd, w_app);
            log_row(run->log + (size_t)run->n_log * FQS_LOG_COLS, t, s, qw, w_cmd, w_app, sat, status);
            run->n_log++;
        }
        if (k == run->n_ticks) break;
        fqs_plant_step(plant, t, s, w_cmd, run->dt);
        if (!state_finite(s)) {
            run->finite = 0;
            return -1;
        }
    }
    return 0;
}

/* The continuous loop's right-hand side: the core evaluated at a stage of the ode4 step, the integrators'
 * derivatives, the plant's (29)-(30), (10). */
typedef struct {
    const fqs_plant_t *p;
    fqc_state_t *ctrl;
    const double *ref;      /* the reference row of the step's start; stage s reads row 2k + {0, 1, 1, 2}[s] */
    int with_acc;           /* the core reads the measured acceleration (dob_bw > 0) */
    double w_last[4];       /* the command of the last step's start: the acceleration's (no algebraic loop) */
    fqc_output_t out;       /* kept between evaluations, as the core's caller keeps its output */
    /* the step start's evaluation (stage 0), logged */
    double w[4];
    fq_real q_ref[4];
    uint32_t status;
    int sat;
} continuous_t;

static void continuous_deriv(void *ctx, int stage, double t, const double *Z, const double q[4], double *Zd)
{
    static const int row[4] = {0, 1, 1, 2};
    continuous_t *c = ctx;
    fqc_state_t *s = c->ctrl;
    const fqc_params_t *P = &s->p;
    fqc_state_t saved;
    fqs_state_t st;
    fqc_measurement_t m;
    fqc_reference_t ref;
    double w[4], ws[4];
    int commit = stage == 0;
    for (int i = 0; i < 13; i++) st.z[i] = Z[i];
    for (int i = 0; i < 4; i++) st.q[i] = q[i];
    measure(c->p, t, &st, c->w_last, c->with_acc, NULL, &m);
    reference(c->ref + (size_t)row[stage] * FQS_REF_COLS, &ref);
    if (!commit) saved = *s;
    for (int i = 0; i < 3; i++) {       /* the integrators are ODE states: the core uses the stage's values */
        s->int_xi[i] = (fq_real)Z[13 + i];
        s->int_q[i] = (fq_real)Z[16 + i];
    }
    uint32_t st_p = fqc_position_step(s, &ref, &m);
    fqc_attitude_step(s, &m, &c->out);
    w[0] = c->out.thrust;
    for (int i = 0; i < 3; i++) w[1 + i] = c->out.torque[i];
    /* d/dt int(eps_xi) (20): the clamped error, 0 while the guard limits the command or the integrators reset;
     * d/dt int(eps_q) (27): the attitude step's integrand, 0 on an axis at its torque limit, on the ground or
     * when the computed-torque law fell back (the core's anti-windup) */
    int pos_free = !(st_p & (FQC_ST_ACC_LIMITED | FQC_ST_INT_RESET));
    double band = P->int_xi_band;
    int ground = c->out.thrust < P->thrust_ground;
    for (int i = 0; i < 3; i++) {
        double e = s->pos_err[i];
        Zd[13 + i] = pos_free ? (e < -band ? -band : (e > band ? band : e)) : 0.0;
        int tau_free = fabs((double)c->out.torque[i]) < P->torque_max[i] && !ground;
        Zd[16 + i] = (tau_free && s->flags_ctc == 0) ? (double)s->w.att.e_int[i] : 0.0;
    }
    fqs_plant_deriv(c->p, t, Z, q, w, Zd);
    if (commit) {
        /* the first stage is the command at the step's start: kept (the numerical-rate history advances once per
         * step, as a Simulink derivative block does at major steps) and logged */
        for (int i = 0; i < 4; i++) c->w[i] = c->w_last[i] = w[i];
        c->sat = fqs_saturate(c->p, w, ws);
        fqc_reference_world(s, c->q_ref);
        c->status = c->out.status;
    } else {
        *s = saved;
    }
}

int fqs_run_continuous(const fqs_plant_t *plant, fqc_state_t *ctrl, fqs_state_t *s, fqs_cont_run_t *run)
{
    continuous_t c;
    double Z[FQS_CONT_STATES], Zn[FQS_CONT_STATES], qn[4], Zd[FQS_CONT_STATES], w_app[4];
    c.p = plant;
    c.ctrl = ctrl;
    c.with_acc = ctrl->p.dob_bw > 0;
    c.out.thrust = (fq_real)((double)ctrl->p.mass * (double)ctrl->p.g);
    for (int i = 0; i < 3; i++) c.out.torque[i] = (fq_real)0.0;
    c.out.status = 0;
    for (int i = 0; i < 4; i++) c.w_last[i] = s->z[9 + i];    /* the actuators' state before a first command */
    for (int i = 0; i < 13; i++) Z[i] = s->z[i];
    for (int i = 0; i < 3; i++) { Z[13 + i] = ctrl->int_xi[i]; Z[16 + i] = ctrl->int_q[i]; }
    run->n_log = 0;
    run->finite = 1;
    for (int k = 0; k <= run->n_steps; k++) {
        double t = k * run->h;
        c.ref = run->ref + (size_t)(2 * k) * FQS_REF_COLS;
        for (int i = 0; i < FQS_CONT_STATES; i++) Zn[i] = Z[i];
        for (int i = 0; i < 4; i++) qn[i] = s->q[i];
        if (k < run->n_steps)
            fqs_rkmk4(FQS_CONT_STATES, t, Zn, qn, run->h, continuous_deriv, &c);
        else
            continuous_deriv(&c, 0, t, Z, s->q, Zd);          /* the last point: its command, no step */
        if (run->log) {
            fqs_applied_wrench(plant, s, c.w, w_app);
            log_row(run->log + (size_t)run->n_log * FQS_LOG_COLS, t, s, c.q_ref, c.w, w_app, c.sat, c.status);
            run->n_log++;
        }
        if (k == run->n_steps) break;
        for (int i = 0; i < 13; i++) s->z[i] = Zn[i];
        for (int i = 0; i < 4; i++) s->q[i] = qn[i];
        for (int i = 0; i < FQS_CONT_STATES; i++) Z[i] = Zn[i];
        if (!state_finite(s)) {
            run->finite = 0;
            return -1;
        }
    }
    return 0;
}
