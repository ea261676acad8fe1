/* flatquat firmware-path loop in C (host only), the simulator's one engine of the firmware path: a stabilizer
 * controller in the loop, fed only what the firmware gives it, its control_t through the firmware's motor path, on
 * a vehicle with the effects a real Crazyflie has. The controller is the Crazyflie out-of-tree app itself
 * (controllerOutOfTree of firmware_shim/app/src, compiled against firmware_shim/standin into the same module), or
 * any controller with the firmware's interface (fqs_controller_t: the firmware's own PID, Mellinger, Brescianini,
 * Lee from its bindings, with its own powerDistribution; a controller written in Python through a cffi callback).
 *
 * Per 1 kHz stabilizer tick (tick = k + 1 at t = k dt), the firmware's order:
 *   sensors   accelerometer: specific force in the body frame (G) + bias + white noise, through the firmware's
 *             2nd-order Butterworth low-pass at 1 kHz (sensors_bmi088_bmp3xx.c: lpf2pInit, 30 Hz);
 *             gyro: body rate (deg/s) + bias + white noise, low-pass 80 Hz;
 *   state     the estimator's output (kalman_core.c, externalize): position, velocity, attitude of the true state
 *             est_delay ticks ago plus white noise; attitudeQuaternion x,y,z,w; attitude in degrees with the
 *             legacy pitch sign; acc = R(q_est) (filtered accelerometer) - 1 G on z, in G, world frame;
 *             or, with an estimator (fqs_fw_ctx_t.estimator), the firmware's own filter's state_t, fed the
 *             filtered sensors of the tick and a positioning system's measurements (fqs_estimator.h);
 *   setpoint  the high-level commander's full-state setpoint: position, velocity, acceleration, jerk (no snap),
 *             attitude.yaw (deg), attitudeRate.yaw (deg/s) and, as pptraj.c computes them from the flat outputs,
 *             attitudeRate.roll / .pitch (deg/s; Mellinger flies them, the app reads only the yaw rate); modes x,
 *             y, z, yaw = modeAbs;
 *   control   controllerOutOfTree(&control, &setpoint, &sensors, &state, tick) (or the given controller); control
 *             is static (kept on the ticks the controller does not write), as in the stabilizer;
 *   motors    power_distribution_quadrotor.c force-torque mode: m1 = T - R - P - Y ... floored at 0, scaled by
 *             65535 / THRUST_MAX, the cap that lowers all motors together (powerDistributionCap) (or the given
 *             powerDistribution and powerDistributionCap, every control mode), PWM -> thrust
 *             (THRUST_MAX at full scale); then the vehicle: each motor's gain (spread, faults), the battery's
 *             falling maximum thrust, and the centre-of-gravity offset's torque; the plant (fqs_plant.h, its own
 *             motor model off) applies the motor lag to the resulting wrench (linear, so the same as per motor).
 */
#ifndef FQS_FW_H
#define FQS_FW_H

#include "fqs_estimator.h"
#include "fqs_plant.h"
#include "stabilizer_types.h"

/* CDEF-BEGIN */
#define FQS_FW_NOISE_COLS 15 /* acc[3] m/s^2 (body, before the filter), gyro[3] rad/s, pos[3] m, vel[3] m/s,
                                attitude rotation vector[3] rad */
#define FQS_FW_REF_COLS 16   /* pos[3] m, vel[3] m/s, acc[3] m/s^2, jerk[3] m/s^3, yaw rad, yaw rate rad/s,
                                body-rate feed-forward roll, pitch rad/s (pptraj.c omega.x, omega.y) */
#define FQS_FW_LOG_COLS 32   /* t, p[3], v[3], q[4], omega[3], q_ref (world)[4], w_cmd[4], w_applied[4], sat,
                                status, motor thrust[4] N */
#define FQS_FW_MAX_DELAY 64

typedef struct {
    double acc_lpf_hz;       /* Hz, 30 (ACCEL_LPF_CUTOFF_FREQ); 0 = no filter */
    double gyro_lpf_hz;      /* Hz, 80 (GYRO_LPF_CUTOFF_FREQ); 0 = no filter */
    double acc_bias[3];      /* m/s^2, body frame, added to the specific force */
    double gyro_bias[3];     /* rad/s, body frame */
    int est_delay;           /* ticks (ms) of estimate delay, 0..FQS_FW_MAX_DELAY */
    double cg_offset[3];     /* m, body frame: the thrust acts at -cg_offset from the centre of mass */
    double motor_gain[4];    /* per-motor thrust factor (spread), 1 = nominal */
    double thrust_max;       /* N per motor at full PWM (THRUST_MAX, 0.12) */
    double arm_length;       /* m (ARM_LENGTH) */
    double thrust2torque;    /* m (THRUST2TORQUE) */
    double sag_frac;         /* fraction of thrust_max lost over sag_time (battery) */
    double sag_time;         /* s */
    int fault_motor;         /* -1: none; else motor index 0..3 whose gain is fault_gain in the window */
    double fault_gain;
    double fault_t0;         /* s */
    double fault_dur;        /* s */
    double jump_t;           /* s: the position estimate jumps by jump_dpos from then on (re-acquisition); <0 none */
    double jump_dpos[3];     /* m */
    double badq_t;           /* s: from then on, badq_n ticks of a bad attitude estimate; <0 none */
    int badq_n;
    int badq_kind;           /* 0: NaN quaternion, 1: quaternion of norm 2 */
    double rotor_tau;        /* s: > 0 selects the rotor-speed motor model: each rotor's speed follows the speed
                                its thrust command needs with this time constant, thrust ~ speed^2 (then the plant
                                has no lag of its own); 0: the plant's first-order lag of the wrench */
} fqs_vehicle_t;

/* A stabilizer controller as the firmware calls one (controller.h: controllerPid, controllerBrescianini,
 * controllerOutOfTree), or one on its own state, the self first (controllerMellinger, controllerLee). */
typedef void (*fqs_controller_fn)(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                                  const state_t *state, stabilizerStep_t tick);
typedef void (*fqs_controller_self_fn)(void *self, control_t *control, const setpoint_t *setpoint,
                                       const sensorData_t *sensors, const state_t *state, stabilizerStep_t tick);
/* power_distribution.h: powerDistribution, powerDistributionCap (true when the cap lowered the motors) */
typedef void (*fqs_distribute_fn)(const control_t *control, motors_thrust_uncapped_t *uncapped);
typedef bool (*fqs_cap_fn)(const motors_thrust_uncapped_t *uncapped, motors_thrust_pwm_t *pwm);

/* The controller in the loop (its init run by the caller before the first tick: sim/firmware.py `fly`) and what
 * the loop records of it. The app of this module: step = controllerOutOfTree, status and q_ref its LOG variables
 * status and qr0..qr3, through the transcribed force-torque path (distribute, cap NULL: fqs_fw_motors). */
typedef struct {
    fqs_controller_fn step;            /* called every tick, or */
    fqs_controller_self_fn step_self;  /* this one on self */
    void *self;
    const uint32_t *status;            /* its FQC_ST_* status word after a tick, or NULL (recorded as 0) */
    const float *q_ref;                /* its world-frame reference attitude [q0, q1, q2, q3], or NULL (the
                                          attitude error is then not scored) */
    fqs_distribute_fn distribute;      /* the firmware's motor path (both or neither), or NULL: fqs_fw_motors */
    fqs_cap_fn cap;
} fqs_controller_t;

/* The firmware's 2nd-order Butterworth low-pass (filter.c lpf2p). */
typedef struct {
    double b0, b1, b2, a1, a2, d1, d2;
} fqs_lpf2p_t;

typedef struct {
    int k0;               /* first tick of this call (0, or where the previous chunk stopped: long flights run in
                             chunks with the same fqs_fw_ctx_t, so the reference and noise tables stay small) */
    int n_ticks;          /* ticks of this call: k0 .. k0 + n_ticks - 1; the plant steps after each */
    double dt;            /* s (0.001) */
    const double *ref;    /* n_ticks x FQS_FW_REF_COLS, row i for tick k0 + i */
    const double *noise;  /* n_ticks x FQS_FW_NOISE_COLS or NULL */
    const setpoint_t *setpoint;  /* NULL: the high-level commander's setpoint from ref (above); else this setpoint
                             held over the call, as the commander holds a setpoint received over the radio (ref
                             may then be NULL, and the call scores nothing) */
    const double *ext_pos;   /* NULL, or an external position (m, world: a motion-capture system's, as cflib's
                             extpos sends it) that the estimate's position is over this call: the firmware fuses it
                             in its filter; this loop, which models the filter's output, takes it as the output */
    const double *ext_quat;  /* NULL, or an external attitude [q0..q3] (an external pose) taken the same way */
    const double *est_noise;  /* with an estimator: n_ticks x FQS_EST_NOISE_COLS (the positioning system's
                             noise draws) or NULL (no noise) */
    double *est_log;      /* with an estimator: room for the logged ticks x FQS_EST_LOG_COLS, or NULL */
    int log_every;        /* log the ticks k % log_every == 0 (>= 1) */
    double *log;          /* room for the logged ticks of this call x FQS_FW_LOG_COLS, or NULL */
    int n_log;            /* out: rows written by this call */
    int finite;           /* out: 1 while every state stayed finite */
} fqs_fw_run_t;

/* What persists between the chunks of one flight: the firmware's filters, the estimate's history, the held
 * control and motor commands, and the streamed figures (accumulated over all chunks). */
typedef struct {
    fqs_lpf2p_t f_acc[3], f_gyro[3];
    double hist[FQS_FW_MAX_DELAY + 1][10];   /* p[3], v[3], q[4] of the last ticks */
    double w_cmd[4];       /* N, N m: the wrench the vehicle makes of the last PWM */
    double motor[4];       /* N per motor after the vehicle's effects */
    double rotor[4];       /* rotor speed / full speed (rotor-speed model), 0..1 */
    fqs_controller_t controller;   /* in: the controller */
    double diverged_m;     /* in: a position error (norm) beyond this counts as divergence (0: not checked) */
    double flipped_deg;    /* in: a tilt beyond this counts as divergence (0: not checked) */
    control_t control;     /* the controller's control_t (held between its writes, as the stabilizer holds it) */
    int started;           /* 0 until the first call (which initialises the app and the filters) */
    int score_from;        /* in: first scored tick */
    double sq_err[3];      /* out: sum of squared position errors over the scored ticks, per axis */
    double max_err[3];     /* out: max |position error| per axis */
    double max_err_norm;   /* out: max position error (norm) */
    double sq_att_deg;     /* out: sum of squared attitude errors (angle between q and q_ref, deg) */
    double max_att_deg;    /* out */
    double max_tilt_deg;   /* out: largest tilt of the body z axis from the vertical */
    long n_scored;         /* out: scored ticks */
    long n_sat;            /* out: ticks with a motor at the cap (full PWM or the battery's limit) or floored */
    long n_motor_cap[4];   /* out: ticks each motor sat at the cap (full PWM or the battery's limit; all ticks) */
    long status_ticks[16]; /* out: ticks with status bit i set (all ticks) */
    long n_ticks;          /* out: ticks run */
    long n_bad_control;    /* out: ticks whose control_t held a NaN or inf (all ticks; the power distribution
                              turns it into 0 PWM, so such a flight may stay up and still be wrong) */
    double t_bad_control;  /* out: s, the first of them (-1: none) */
    double t_diverged;     /* out: s, the first tick past diverged_m or flipped_deg (-1: none; all ticks) */
    int diverged_kind;     /* out: 1 position error, 2 tilt (0: none) */
    state_t state;         /* out: the estimate the app read on the last tick run */
    sensorData_t sensors;  /* out: the filtered sensors of that tick */
    fqs_estimator_t *estimator;   /* in: NULL: the estimate is the model above (the truth delayed, plus noise);
                              else the firmware's own filter (fqs_estimator.h) makes the state_t the controller
                              reads, from the tick's IMU and the positioning system (est_delay, the estimate's
                              noise and its faults, ext_pos and ext_quat are then not used) */
} fqs_fw_ctx_t;

void fqs_lpf2p_init(fqs_lpf2p_t *f, double sample_hz, double cutoff_hz);
double fqs_lpf2p_apply(fqs_lpf2p_t *f, double x);

/* The sampled critically damped second-order Gauss-Markov process of the estimate model (sim/estimate_model.py):
 * y[k] = 2 a y[k-1] - a^2 y[k-2] + b w[k], k = 0..n-1, down column `col` of the row-major n x `cols` tables w (unit
 * white noise) and y; last[0], last[1] hold y[-1], y[-2] and are left holding y[n-1], y[n-2]. */
void fqs_ar2(const double *w, double *y, int n, int cols, int col, double a, double b, double last[2]);

/* The firmware's force-torque power distribution and cap: per-motor thrust (N) for control T (N), tau (N m).
 * Returns 1 when a motor was capped or floored. */
int fqs_fw_motors(const fqs_vehicle_t *v, double thrust, const double tau[3], double motor[4]);

/* Runs run->n_ticks ticks from the plant state s. The first call of a ctx (zeroed but for its inputs) sets the
 * filters at rest under s. The plant's own motor model must be off (motors = 0). Returns 0; -1 when the state
 * left the finite numbers (then run->finite = 0); -2 when c->controller has no step function. */
int fqs_fw_run(const fqs_plant_t *plant, const fqs_vehicle_t *v, fqs_state_t *s, fqs_fw_ctx_t *c, fqs_fw_run_t *run);
/* CDEF-END */

#endif
