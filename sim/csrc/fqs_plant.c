/* flatquat simulation plant (see fqs_plant.h). Host only, double precision. */
#include "fqs_plant.h"

#include <math.h>

#define SQRT1_2_FW 0.707106781   /* the firmware's constant in the allocation arm */

void fqs_quat_mul(const double a[4], const double b[4], double o[4])
{
    double r0 = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double r1 = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double r2 = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double r3 = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    o[0] = r0; o[1] = r1; o[2] = r2; o[3] = r3;
}

void fqs_quat_exp(const double u[3], double o[4])
{
    double th2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    double c, s;
    if (th2 < 1e-12) {
        c = 1.0 - th2 / 8.0 + th2 * th2 / 384.0;
        s = 0.5 - th2 / 48.0 + th2 * th2 / 3840.0;   /* sin(th/2)/th */
    } else {
        double th = sqrt(th2);
        c = cos(0.5 * th);
        s = sin(0.5 * th) / th;
    }
    o[0] = c; o[1] = s * u[0]; o[2] = s * u[1]; o[3] = s * u[2];
}

static void cross(const double a[3], const double b[3], double o[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    o[0] = x; o[1] = y; o[2] = z;
}

/* u_dot = w + 1/2 u x w + 1/12 u x (u x w): inverse derivative of exp, truncated for order 4 */
static void dexpinv(const double u[3], const double w[3], double o[3])
{
    double c1[3], c2[3];
    cross(u, w, c1);
    cross(u, c1, c2);
    for (int i = 0; i < 3; i++) o[i] = w[i] + 0.5 * c1[i] + c2[i] / 12.0;
}

int fqs_saturate(const fqs_plant_t *p, const double w[4], double out[4])
{
    if (!p->motors) {
        for (int i = 0; i < 4; i++) out[i] = w[i];
        return 0;
    }
    /* force-torque allocation of power_distribution_quadrotor.c */
    double arm = SQRT1_2_FW * p->arm_length;
    double t4 = 0.25 * w[0], r = 0.25 / arm * w[1], pp = 0.25 / arm * w[2], y = 0.25 * w[3] / p->thrust2torque;
    double m[4] = {t4 - r - pp - y, t4 - r + pp + y, t4 + r + pp - y, t4 + r - pp + y};
    int sat = 0;
    double top = 0.0;
    for (int i = 0; i < 4; i++) {
        if (m[i] < 0.0) { m[i] = 0.0; sat = 1; }
        if (m[i] > top) top = m[i];
    }
    if (top > p->thrust_max) {      /* lower all motors together (attitude over altitude) */
        double red = top - p->thrust_max;
        sat = 1;
        for (int i = 0; i < 4; i++) m[i] = m[i] > red ? m[i] - red : 0.0;
    }
    out[0] = m[0] + m[1] + m[2] + m[3];
    out[1] = arm * (-m[0] - m[1] + m[2] + m[3]);
    out[2] = arm * (-m[0] + m[1] + m[2] - m[3]);
    out[3] = p->thrust2torque * (-m[0] + m[1] - m[2] + m[3]);
    return sat;
}

void fqs_plant_deriv(const fqs_plant_t *p, double t, const double z[13], const double q[4], const double w_cmd[4],
                     double zd[13])
{
    double ws[4], T, tau[3];
    fqs_saturate(p, w_cmd, ws);
    if (p->motor_lag > 0.0) {
        double il = 1.0 / p->motor_lag;
        T = z[9]; tau[0] = z[10]; tau[1] = z[11]; tau[2] = z[12];
        for (int i = 0; i < 4; i++) zd[9 + i] = (ws[i] - z[9 + i]) * il;
    } else {
        T = ws[0]; tau[0] = ws[1]; tau[1] = ws[2]; tau[2] = ws[3];
        for (int i = 0; i < 4; i++) zd[9 + i] = 0.0;
    }
    double im = 1.0 / p->mass;
    double f[3] = {0.0, 0.0, 0.0};
    if (p->drag_k > 0.0) {
        double sp = sqrt(z[3] * z[3] + z[4] * z[4] + z[5] * z[5]);
        for (int i = 0; i < 3; i++) f[i] = -p->drag_k * sp * z[3 + i];            /* (30) */
    }
    for (int k = 0; k < p->n_push; k++) {
        if (p->push_t0[k] - 1e-9 <= t && t < p->push_t0[k] + p->push_dur[k] - 1e-9)
            for (int i = 0; i < 3; i++) f[i] += p->push_f[k][i];
    }
    double Tm = T * im;
    zd[0] = z[3]; zd[1] = z[4]; zd[2] = z[5];
    zd[3] = Tm * 2.0 * (q[0] * q[2] + q[1] * q[3]) + f[0] * im;                       /* (29), (9) */
    zd[4] = Tm * 2.0 * (q[2] * q[3] - q[0] * q[1]) + f[1] * im;
    zd[5] = Tm * (q[0] * q[0] - q[1] * q[1] - q[2] * q[2] + q[3] * q[3]) - p->g + f[2] * im;
    const double *w = z + 6, *J = p->J;
    zd[6] = (J[1] - J[2]) / J[0] * w[1] * w[2] + tau[0] / J[0];                      /* (10) */
    zd[7] = (J[2] - J[0]) / J[1] * w[2] * w[0] + tau[1] / J[1];
    zd[8] = (J[0] - J[1]) / J[2] * w[0] * w[1] + tau[2] / J[2];
}

void fqs_rkmk4(int n, double t, double *z, double q[4], double h, fqs_deriv_fn f, void *ctx)
{
    double k1[FQS_RKMK4_MAX], k2[FQS_RKMK4_MAX], k3[FQS_RKMK4_MAX], k4[FQS_RKMK4_MAX], zs[FQS_RKMK4_MAX];
    double u[3], d2[3], d3[3], d4[3], e[4], qs[4];
    f(ctx, 0, t, z, q, k1);                                               /* stage 1: omega = z[6..8] */
    for (int i = 0; i < 3; i++) u[i] = 0.5 * h * z[6 + i];
    for (int i = 0; i < n; i++) zs[i] = z[i] + 0.5 * h * k1[i];
    fqs_quat_exp(u, e); fqs_quat_mul(q, e, qs);
    f(ctx, 1, t + 0.5 * h, zs, qs, k2);
    dexpinv(u, zs + 6, d2);
    for (int i = 0; i < 3; i++) u[i] = 0.5 * h * d2[i];
    for (int i = 0; i < n; i++) zs[i] = z[i] + 0.5 * h * k2[i];
    fqs_quat_exp(u, e); fqs_quat_mul(q, e, qs);
    f(ctx, 2, t + 0.5 * h, zs, qs, k3);
    dexpinv(u, zs + 6, d3);
    for (int i = 0; i < 3; i++) u[i] = h * d3[i];
    for (int i = 0; i < n; i++) zs[i] = z[i] + h * k3[i];
    fqs_quat_exp(u, e); fqs_quat_mul(q, e, qs);
    f(ctx, 3, t + h, zs, qs, k4);
    dexpinv(u, zs + 6, d4);
    double h6 = h / 6.0;
    for (int i = 0; i < 3; i++) u[i] = h6 * (z[6 + i] + 2.0 * d2[i] + 2.0 * d3[i] + d4[i]);
    for (int i = 0; i < n; i++) z[i] = z[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    fqs_quat_exp(u, e);
    fqs_quat_mul(q, e, qs);
    for (int i = 0; i < 4; i++) q[i] = qs[i];
}

typedef struct {
    const fqs_plant_t *p;
    const double *w_cmd;
} held_command_t;

/* the plant under the command held through the step (zero-order hold) */
static void held_deriv(void *ctx, int stage, double t, const double *z, const double q[4], double *zd)
{
    const held_command_t *c = ctx;
    (void)stage;
    fqs_plant_deriv(c->p, t, z, q, c->w_cmd, zd);
}

void fqs_plant_step(const fqs_plant_t *p, double t, fqs_state_t *s, const double w_cmd[4], double h)
{
    held_command_t c = {p, w_cmd};
    fqs_rkmk4(13, t, s->z, s->q, h, held_deriv, &c);
}

void fqs_acceleration(const fqs_plant_t *p, double t, const fqs_state_t *s, const double w_cmd[4], double acc[3])
{
    double zd[13];
    fqs_plant_deriv(p, t, s->z, s->q, w_cmd, zd);
    for (int i = 0; i < 3; i++) acc[i] = zd[3 + i];
}

void fqs_applied_wrench(const fqs_plant_t *p, const fqs_state_t *s, const double w_cmd[4], double out[4])
{
    if (p->motor_lag > 0.0) {
        for (int i = 0; i < 4; i++) out[i] = s->z[9 + i];
    } else {
        fqs_saturate(p, w_cmd, out);
    }
}
