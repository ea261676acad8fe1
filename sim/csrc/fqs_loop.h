/* flatquat's closed loops in C (host only): the controller core (firmware_shim/core/fq_controller.h) on the plant
 * (fqs_plant.h: (29), (30), (3), (10)), no Python per step. Both log FQS_LOG_COLS columns per logged step.
 *
 * fqs_run_firmware, the core loop at the Crazyflie's rates. Per 1 kHz tick k (t = k dt): measurement = plant
 * state (+ noise row k); the position step when k % pos_div == pos_offset, the attitude step when
 * k % att_div == att_offset; the command is held (zero-order hold) through one RK4 plant step. With pos_offset 0,
 * att_offset 1 this is the app's RATE_DO_EXECUTE gating (firmware_shim/app/src/fq_oot_controller.c) with
 * k = stabilizer tick - 1.
 *
 * fqs_run_continuous, the paper's Simulink set-up (ode4, fixed step h = 0.01 s): the core evaluated inside every
 * RK4 stage, its integrators int(eps_xi) (20) and int(eps_q) (27) ODE states integrated with the plant
 * (19 states: the plant's 13, then int(eps_xi) m s, int(eps_q) s). A stage copies the core's struct, writes the
 * stage's integrator values, runs the position and the attitude step on the stage's state and reference, reads
 * the command, and restores the copy; the first stage (t = k h) keeps its struct instead (the numerical-rate
 * history advances once per step) and is the command logged at t. The integrators' derivatives are the errors
 * the core would integrate, zero where its anti-windup holds them. With the core's dob_bw > 0 the measured
 * acceleration is (29)'s under the command of the previous step's start (no algebraic loop).
 *
 * tests/test_sim_loop.py holds both to a Python transcription kept in tests/ (tests/loop_reference.py).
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

#define FQS_CONT_STATES 19   /* z[13] of fqs_state_t, int(eps_xi)[3] m s, int(eps_q)[3] s */

typedef struct {
    int n_steps;          /* ode4 steps; the loop logs t = k h for k = 0..n_steps */
    double h;             /* s, the fixed step (0.01: the paper's Simulink step) */
    const double *ref;    /* (2 n_steps + 1) x 18 at the stage times t = i h / 2, see FQS_REF_COLS */
    double *log;          /* (n_steps + 1) x 28 or NULL */
    int n_log;            /* out: rows written */
    int finite;           /* out: 1 when every state stayed finite (the loop stops at the first that is not) */
} fqs_cont_run_t;

/* The continuous loop from state (and the integrators in ctrl->int_xi, int_q); returns 0, or -1 when the state
 * left the finite numbers. state is the last step's end. */
int fqs_run_continuous(const fqs_plant_t *plant, fqc_state_t *ctrl, fqs_state_t *state, fqs_cont_run_t *run);
/* CDEF-END */

#endif
