/* flatquat simulation plant in C (host only, double precision): the rigid body of Section 4.1 and its integrator,
 * the one plant of every simulated loop (fqs_loop.h, fqs_fw.h). tests/test_sim_plant.py checks it step by step
 * against an independent Python transcription (tests/plant_reference.py).
 *
 *   m xi_dd   = m g + R(q) e_z T + F_D + F_ext      (29), R from (2), g = [0, 0, -g]
 *   F_D       = -1/2 rho C_D A |xi_d| xi_d           (30)   (drag_k = 1/2 rho C_D A in kg/m)
 *   q_dot     = 1/2 q (x) [0, omega]                 (3)
 *   omega_dot = J^-1 (tau - omega x J omega)         (10)
 * Optional: per-motor limits through the Crazyflie force-torque allocation, first-order motor lag, pushes.
 * RK4 in Runge-Kutta-Munthe-Kaas form: the quaternion moves only by q (x) exp(u), so |q| = 1 to rounding.
 */
#ifndef FQS_PLANT_H
#define FQS_PLANT_H

/* CDEF-BEGIN */
#define FQS_MAX_PUSHES 8

typedef struct {
    double mass;            /* kg */
    double J[3];            /* kg m^2, diagonal */
    double g;               /* m/s^2 */
    double drag_k;          /* kg/m: F_D = -drag_k |v| v (30); 0 = no drag */
    int motors;             /* 1: per-motor limits through the allocation */
    double arm_length;      /* m */
    double thrust_max;      /* N per motor */
    double thrust2torque;   /* m */
    double motor_lag;       /* s, first-order time constant; 0 = none */
    int n_push;
    double push_t0[FQS_MAX_PUSHES];      /* s */
    double push_dur[FQS_MAX_PUSHES];     /* s */
    double push_f[FQS_MAX_PUSHES][3];    /* N, world frame */
} fqs_plant_t;

/* z = [p (m), v (m/s), omega (rad/s), applied wrench (N, N m): the lag state]; q unit, scalar first */
typedef struct {
    double z[13];
    double q[4];
} fqs_state_t;

/* The wrench the motors produce for the command w (identity without motors); returns 1 when a motor left
 * [0, thrust_max] before clipping. */
int fqs_saturate(const fqs_plant_t *p, const double w[4], double out[4]);

/* z_dot (13: the units of z per second) of (29), (30), (10) and the motor lag at t (s, for the pushes) under the
 * command w_cmd (T N, tau N m); the body rate omega = z[6..8] moves q by (3). */
void fqs_plant_deriv(const fqs_plant_t *p, double t, const double z[13], const double q[4], const double w_cmd[4],
                     double zd[13]);

/* One RK4 step of h seconds with the command w_cmd (N, N m) held. */
void fqs_plant_step(const fqs_plant_t *p, double t, fqs_state_t *s, const double w_cmd[4], double h);

/* The wrench acting on the body now (lag state, or the saturated command without lag). */
void fqs_applied_wrench(const fqs_plant_t *p, const fqs_state_t *s, const double w_cmd[4], double out[4]);

/* xi_ddot (m/s^2, world) of (29) at this state under the command w_cmd: what an ideal accelerometer with the
 * gravity removed (the Crazyflie's state->acc) measures. */
void fqs_acceleration(const fqs_plant_t *p, double t, const fqs_state_t *s, const double w_cmd[4], double acc[3]);

void fqs_quat_mul(const double a[4], const double b[4], double out[4]);
void fqs_quat_exp(const double u[3], double out[4]);
/* CDEF-END */

/* One RK4 step (Runge-Kutta-Munthe-Kaas) of h seconds of an extended state: z[0..n-1] (n <= FQS_RKMK4_MAX) whose
 * first 13 entries are the plant's (omega = z[6..8] moves q by (3)), the rest anything integrated with it (the
 * continuous loop's integrators). f(ctx, stage, t, z, q, zd) writes z_dot at stage 0..3 (times t, t + h/2,
 * t + h/2, t + h): stage 0 is the step's start, where a loop evaluates its controller for good. z and q are
 * replaced by the step's end; q moves only by q (x) exp(u), u_dot = omega + 1/2 u x omega + 1/12 u x (u x omega). */
#define FQS_RKMK4_MAX 19
typedef void (*fqs_deriv_fn)(void *ctx, int stage, double t, const double *z, const double q[4], double *zd);
void fqs_rkmk4(int n, double t, double *z, double q[4], double h, fqs_deriv_fn f, void *ctx);

#endif
