/* flatquat firmware-mode loop in C (host only): the Crazyflie schedule with the controller core
 * (firmware_shim/core/fq_controller.h) and the plant (fqs_plant.h), no Python per tick.
 *
 * Per 1 kHz tick k (t = k dt): measurement = plant state (+ noise row k); the position step when
 * k % pos_div == pos_offset, the attitude step when k % att_div == att_offset; the command is held (zero-order
 * hold) through one RK4 plant step. With pos_offset 0, att_offset 1 this is the app's RATE_DO_EXECUTE gating
 * (firmware_shim/app/src/fq_oot_controller.c) with k = stabilizer tick - 1.
 * sim/loop.py simulate_firmware is the same loop in Python; tests/test_sim_loop.py compares them.
 */
#ifndef FQS_LOOP_H
#define FQS_LOOP_H

#include "fq_controller.h"
#include "fqs_plant.h"

/* CDEF-BEGIN */
#define FQS_REF_COLS 18   /* pos[3] m, vel[3] m/s, acc[3] m/s^2, jerk[3] m/s^3, snap[3] m/s^4, yaw rad, rad/s, rad/s^2 */
#define FQS_NOISE_COLS 15 /* pos[3] m, vel[3] m/s, attitude rotation vector[3] rad, gyro[3] rad/s, acc[3] m/s^2 */
#define FQS_LOG_COLS 28   /* t, p[3], v[3], q[4], omega[3], q_ref (world)[4], w_cmd[4], w_applied[4], sat, status */

typedef struct {
    int n_ticks;          /* plant steps; the loop visits ticks 0..n_ticks */
    double dt;            /* s, plant step and tick period (0.001) */
    int pos_div;          /* ticks per position step (10 = 100 Hz) */
    int pos_offset;       /* position step on ticks k % pos_div == pos_offset */
    int att_div;          /* ticks per attitude step (2 = 500 Hz) */
    int att_offset;       /* attitude step on ticks k % att_div == att_offset */
    const double *ref;    /* (n_ticks + 1) x 18, see FQS_REF_COLS */
    const double *noise;  /* (n_ticks + 1) x 15 or NULL */
    int log_every;        /* log every this many ticks (>= 1) */
    double *log;          /* (n_ticks / log_every + 1) x 28 or NULL */
    int n_log;            /* out: rows written */
    double sq_err[3];     /* out: sum of squared position errors per axis over the ticks >= score_from */
    double max_err[3];    /* out: max |position error| per axis over the same ticks */
    int n_scored;         /* out: ticks scored */
    int score_from;       /* first scored tick */
    int n_sat;            /* out: ticks with a saturated motor */
    int finite;           /* out: 1 when every state stayed finite */
} fqs_run_t;

int fqs_run_firmware(const fqs_plant_t *plant, fqc_state_t *ctrl, fqs_state_t *state, fqs_run_t *run);
/* CDEF-END */

#endif
