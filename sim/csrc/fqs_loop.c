/* flatquat firmware-mode loop (see fqs_loop.h). Host only. */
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
            double *L = run->log + (size_t)run->n_log * FQS_LOG_COLS;
            fq_real qw[4];
            fqc_reference_world(ctrl, qw);
            fqs_applied_wrench(plant, s, w_cmd, w_app);
            double sgn = s->q[0] < 0.0 ? -1.0 : 1.0;      /* logged in the hemisphere q0 >= 0 */
            L[0] = t;
            /* layout: t, p, v, q, omega, q_ref, w_cmd, w_applied, sat, status */
            for (int i = 0; i < 3; i++) { L[1 + i] = s->z[i]; L[4 + i] = s->z[3 + i]; L[11 + i] = s->z[6 + i]; }
            for (int i = 0; i < 4; i++) {
                L[7 + i] = sgn * s->q[i];
                L[14 + i] = qw[i];
                L[18 + i] = w_cmd[i];
                L[22 + i] = w_app[i];
            }
            L[26] = sat;
            L[27] = (double)status;
            run->n_log++;
        }
        if (k == run->n_ticks) break;
        fqs_plant_step(plant, t, s, w_cmd, run->dt);
        if (!(isfinite(s->z[0]) && isfinite(s->z[1]) && isfinite(s->z[2]) && isfinite(s->q[0]))) {
            run->finite = 0;
            return -1;
        }
    }
    return 0;
}
