/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * The controller's steps: the arithmetic of the core's position and attitude steps.
 */

#ifndef FQ_STEPS_H
#define FQ_STEPS_H

#include "flatquat.h"

/* FQ_STEP_LINKAGE: the steps' linkage, external unless a unity build defines it static first (the
 * Crazyflie app's fq_core_unity.c: then the compiler may inline a step into the core's one call). */
#ifndef FQ_STEP_LINKAGE
#define FQ_STEP_LINKAGE
#endif

/* A step takes its inputs, its state and its outputs as the small structs below, each by pointer; the
 * state it reads and the state it returns are two structs, never the same pointer (the core copies the
 * next state into place). */

#ifdef __cplusplus
extern "C" {
#endif

/* CDEF-BEGIN */

/* The structs the generated steps read (codegen/types.py; the controller core names them fqc_*). */
/* Parameters of the controller. Gains are the diagonals of the paper's gain matrices, named after its symbols. */
typedef struct fq_params_s {
  fq_real mass;           /* m [kg], (7) */
  fq_real g;              /* g [m/s^2], > 0, (7) */
  fq_real J[3];           /* diag(Jx, Jy, Jz) [kg m^2], (8) */
  fq_real kp_xi[3];       /* K_p,xi [1/s^2], (20) */
  fq_real kd_xi[3];       /* K_d,xi [1/s], (20) */
  fq_real ki_xi[3];       /* K_i,xi [1/s^3], (20) */
  fq_real kp_q[3];        /* K_p,q [1/s^2], (27) */
  fq_real kd_q[3];        /* K_d,q [1/s], (27) */
  fq_real ki_q[3];        /* K_i,q [1/s^3], (27) */
  fq_real k_drag;         /* rho C_D A / (2 m) [1/m]: drag feed-forward of (29)-(30); 0 = off */
  fq_real dob_bw;         /* [rad/s] bandwidth of the disturbance estimate from the measured acceleration; 0 = off */
  fq_real dob_max;        /* [m/s^2] clamp of each component of that estimate */
  fq_real dob_k;          /* [-] the estimate acts only beyond dob_k standard deviations of its own noise (a soft threshold on the noise measured in flight); 0 = it acts whole */
  fq_real dob_var0;       /* [(m/s^2)^2] the innovation variance assumed before any is measured, and its bound */
  fq_real dob_var_tau;    /* [s] time constant of the innovation variance measured in flight, > 0 */
  fq_real dob_washout;    /* [rad/s] the estimate's slow part (below this) is left to the integral term of (20); 0 = none */
  fq_real lead_tau;       /* [s] motor time constant the attitude feedback's lead compensates (fq_controller.c, design note 'Attitude layer'); 0 = off */
  fq_real mass_tau;       /* [s] the mass estimate's slowest time constant, once it has learnt (fq_controller.c, design note 'Mass estimate'); 0 = off (m + payload is flown) */
  fq_real payload;        /* [kg] mass beyond m the mass estimate starts from (a deck, a bigger battery), >= 0 */
  fq_real thrust_max;     /* [N] largest total thrust the position loop may command */
  fq_real acc_z_min;      /* [m/s^2] smallest vertical specific thrust zdd + g the guard allows, > 0 */
  fq_real tilt_max;       /* [rad] largest tilt of the thrust axis from +z, in (0, 1.5] */
  fq_real h_reserve;      /* [-] share of the largest specific thrust the guard keeps for the horizontal command before the altitude takes the rest (the sine of a tilt), in [0, 0.5]; 0 = altitude first */
  fq_real torque_max[3];  /* [N m] per-axis torque limit */
  fq_real int_xi_max[3];  /* [m s] clamp of the position integrator */
  fq_real int_xi_band;    /* [m] the position integrator integrates eps clamped to +-int_xi_band */
  fq_real int_q_max[3];   /* [s] clamp of the attitude integrator (its torque is at most 2 J K_i,q int_q_max) */
  fq_real pos_err_max;    /* [m] clamp of each position error component */
  fq_real vel_err_max;    /* [m/s] clamp of each velocity error component */
  fq_real vel_ref_max;    /* [m/s] clamp of the reference velocity used by the drag feed-forward */
  fq_real acc_ref_max;    /* [m/s^2] clamp of each reference acceleration component */
  fq_real jerk_ref_max;   /* [m/s^3] clamp of each reference jerk component */
  fq_real snap_ref_max;   /* [m/s^4] clamp of each reference snap component */
  fq_real omega_max;      /* [rad/s] clamp of each measured body rate and of the reference yaw rate */
  fq_real yaw_acc_max;    /* [rad/s^2] clamp of the reference yaw acceleration */
  fq_real thrust_ground;  /* [N] commanded vertical thrust below this means "on the ground": integrators reset */
  fq_real chart_band;     /* [rad] the chart yaw is re-centred when the target leaves +-chart_band */
  fq_real dt_pos;         /* [s] position step period (0.01) */
  fq_real dt_att;         /* [s] attitude step period (0.002) */
  fq_real att_phase;      /* [s] time from a position step to the next attitude step (extrapolation) */
  uint8_t rate_source;    /* FQC_RATES_* */
  uint8_t q3_source;      /* FQC_Q3_* */
  uint8_t extrapolate;    /* 1: extrapolate q_ref between position steps (second order), 0: hold */
  uint8_t int_q_frame;    /* FQC_INT_Q_*: the frame of the attitude integrator */
} fq_params_t;

/* The reference (setpoint) of the position step, world frame. */
typedef struct fq_reference_s {
  fq_real pos[3];    /* xi_r [m] */
  fq_real vel[3];    /* xi_r_dot [m/s] */
  fq_real acc[3];    /* xi_r_ddot [m/s^2], gravity not included */
  fq_real jerk[3];   /* [m/s^3] */
  fq_real snap[3];   /* [m/s^4] */
  fq_real yaw;       /* [rad] heading: twist angle about world z (FQC_Q3_FROM_YAW) */
  fq_real yaw_rate;  /* [rad/s] */
  fq_real yaw_acc;   /* [rad/s^2] */
  fq_real q3;        /* flat output q3_r (15) for FQC_Q3_DIRECT [1] */
  fq_real q3_dot;    /* [1/s] */
  fq_real q3_ddot;   /* [1/s^2] */
  uint8_t mode;      /* caller's setpoint-mode tag; a change resets the integrators */
} fq_reference_t;

/* The measurement (state estimate and gyro). */
typedef struct fq_measurement_s {
  fq_real pos[3];    /* xi [m], world */
  fq_real vel[3];    /* xi_dot [m/s], world */
  fq_real q[4];      /* attitude, body to world, scalar first, any hemisphere, unit norm */
  fq_real omega[3];  /* body rate [rad/s] */
  fq_real acc[3];    /* xi_ddot [m/s^2], world, gravity not included (read only when dob_bw > 0) */
} fq_measurement_t;

/* Constants of the steps, derived from the parameters once (fq_step_constants, when the core takes a parameter set). */
typedef struct fq_step_constants_s {
  fq_real inv_mass;     /* 1 / m [1/kg] */
  fq_real dob_alpha;    /* b dt / (1 + b dt): the estimate's filter gain per position step, b = dob_bw [-] */
  fq_real dob_thr2;     /* dob_k^2 alpha / (2 - alpha): the squared threshold per unit of innovation variance [-] */
  fq_real dob_beta;     /* dt / (dt + dob_var_tau): the variance's filter gain [-] */
  fq_real dob_gamma;    /* w dt / (1 + w dt), w = dob_washout: the slow part's filter gain [-] */
  fq_real inv_dt_pos;   /* 1 / dt_pos [1/s] */
  fq_real mass_gain;    /* dt_pos / (dt_pos + mass_tau): the mass estimate's smallest gain per position step [-] */
  fq_real mass_k0;      /* m / (m + payload): the thrust scale the mass estimate starts from [-] */
  fq_real lead_a;       /* dt_att / (0.3 lead_tau + dt_att): the lead's low-pass gain per attitude step [-] */
  fq_real two_j[3];     /* 2 J [kg m^2] */
  fq_real two_j_ki[3];  /* 2 J K_i,q: the body-frame integrator's torque per unit of its state [kg m^2 / s^3] */
} fq_step_constants_t;

/* The disturbance estimate's state (fq_controller.c, design note 'Disturbance estimate'). */
typedef struct fq_estimate_s {
  fq_real dist[3];       /* [m/s^2] the estimate (measured minus explained acceleration), world */
  fq_real dist_var[3];   /* [(m/s^2)^2] variance of its innovation raw - dist, measured in flight */
  fq_real dist_slow[3];  /* [m/s^2] dist low-passed at dob_washout (left to the integral term; 0 without it) */
  fq_real dist_used[3];  /* [m/s^2] the part of dist - dist_slow the command subtracts (beyond dob_k of its noise) */
  fq_real dist_rate[3];  /* [m/s^3] its rate in the last step (0 while the estimate holds) */
  fq_real dist_n;        /* samples since the reset while dist_var and dist_slow are running means */
} fq_estimate_t;

/* The disturbance estimate's inputs besides the measurement (fq_controller.c, design note 'Disturbance estimate'). */
typedef struct fq_estimate_in_s {
  fq_real drag[3];    /* [m/s^2] the drag acceleration the feed-forward compensates (0 without it) */
  fq_real thrust;     /* T [N] of the last command */
  fq_real slow_hold;  /* 1: the slow part holds (the guard held the last command), 0: it steps */
  fq_real shift;      /* [m/s^2] what the mass estimate's step took over of the explained acceleration (T/m) dk, per unit of R(q) e_z: moved out of dist and dist_slow alike */
} fq_estimate_in_t;

/* The mass estimate's state (fq_controller.c, design note 'Mass estimate'). */
typedef struct fq_mass_s {
  fq_real k;         /* [-] thrust scale: the measured vertical specific force per the model's, m / m_hat, in [0.5, 2] */
  fq_real inv_k;     /* [-] 1 / k = m_hat / m: the thrust the flat map's T = m |a| is multiplied by */
  fq_real n;         /* samples since the seed while the estimate is a running mean (learning) */
  fq_real learning;  /* 1 while it is a running mean: the vertical integrator of (20) holds, 0 after */
  fq_real vz_prev;   /* [m/s] the measured vertical velocity of the last position step */
  fq_real primed;    /* 1 once vz_prev holds a measurement of the step before */
} fq_mass_t;

/* The position step's errors and its one-test input check (fq_controller.c, design note 'Cost'). */
typedef struct fq_position_check_s {
  fq_real e[3];   /* eps = xi_r - xi [m], (20) */
  fq_real ed[3];  /* eps_dot = xi_r_dot - xi_dot [m/s], (20) */
  fq_real sum;    /* the sum of (value / limit)^2 over the clamped inputs: inside the clamps when <= 0.99, NaN when an input is not finite */
} fq_position_check_t;

/* The position errors the law reads, each clamped to its limit. */
typedef struct fq_position_err_s {
  fq_real e[3];   /* eps = xi_r - xi [m], (20) */
  fq_real ed[3];  /* eps_dot = xi_r_dot - xi_dot [m/s], (20) */
} fq_position_err_t;

/* The position law's state. */
typedef struct fq_position_state_s {
  fq_real int_xi[3];  /* int eps dt [m s], world frame, the integrator of (20) */
} fq_position_state_t;

/* The commanded acceleration of the position law and its time derivatives, world frame: what the flat step turns into q_r and T. */
typedef struct fq_command_s {
  fq_real acc[3];       /* xi_ddot* [m/s^2] of (20), gravity not included (after the domain guard) */
  fq_real acc_dot[3];   /* d/dt xi_ddot* [m/s^3] (fq_controller.c, design note 'Reference rates') */
  fq_real acc_ddot[3];  /* d2/dt2 xi_ddot* [m/s^4] */
} fq_command_t;

/* The chart and the heading relative to it, for the flat step (fq_controller.c, design notes 'Chart frame', 'Yaw to q3'). */
typedef struct fq_heading_s {
  fq_real chart_c;   /* chart_q[0] = cos(chart_yaw / 2) */
  fq_real chart_s;   /* chart_q[3] = -sin(chart_yaw / 2) */
  fq_real sh;        /* sin(psi / 2), psi the reference heading relative to the chart */
  fq_real ch;        /* cos(psi / 2) */
  fq_real psi_dot;   /* [rad/s] the reference yaw rate */
  fq_real psi_ddot;  /* [rad/s^2] the reference yaw acceleration */
} fq_heading_t;

/* The flat maps' reference attitude, thrust and rates. */
typedef struct fq_flat_out_s {
  fq_real q[4];        /* q_r (chart frame), q0_r >= 0, (16) */
  fq_real thrust;      /* T [N], (17) */
  fq_real qv_dot[3];   /* qv_r_dot [1/s], d/dt of (16) */
  fq_real qv_ddot[3];  /* qv_r_ddot [1/s^2] */
} fq_flat_out_t;

/* The attitude step's inputs of this instant besides the measurement: |q|^2 of the measured attitude, the chart and the time since the reference. */
typedef struct fq_attitude_in_s {
  fq_real n2;       /* |q|^2 of the measured attitude (the core's input check has it) */
  fq_real chart_c;  /* chart_q[0] = cos(chart_yaw / 2) (fq_controller.c, design note 'Chart frame') */
  fq_real chart_s;  /* chart_q[3] = -sin(chart_yaw / 2) */
  fq_real t_since;  /* [s] time since the position step that computed the reference */
  fq_real t_max;    /* [s] extrapolation horizon (design note 'Reference extrapolation'); 0: the reference is held */
} fq_attitude_in_t;

/* The reference attitude and its rates in the chart frame: what the position step hands to the attitude step. */
typedef struct fq_attitude_ref_s {
  fq_real q[4];        /* q_r = [q0_r, q1_r, q2_r, q3_r], q0_r >= 0, (16), (19a) */
  fq_real qv_dot[3];   /* qv_r_dot [1/s], (27) */
  fq_real qv_ddot[3];  /* qv_r_ddot [1/s^2], (27) */
} fq_attitude_ref_t;

/* The attitude step's state: what it reads from the last step and replaces. */
typedef struct fq_attitude_state_s {
  fq_real int_q[3];   /* [s] the integrator of (27), int (qv_r - qv) dt, chart frame; FQC_INT_Q_BODY: int Q(qv) (qv_r - qv) / 2 dt, body frame (fq_controller.c, design note 'Attitude layer') */
  fq_real lead_y[3];  /* [N m] the lead's low-passed feedback torque, body frame (design note 'Attitude layer') */
} fq_attitude_state_t;

/* What the attitude step computes besides its next state. */
typedef struct fq_attitude_out_s {
  fq_real torque[3];  /* tau [N m], body frame, (26), limited to torque_max */
  fq_real qv_err[3];  /* eps_q = qv_r - qv, chart frame, (27) */
  fq_real sat;        /* the number of axes at their torque limit */
  fq_real e_int[3];   /* the integrand of the integrator (fq_controller.c, design note 'Attitude layer': the body-frame one, Q(qv) (qv_r - qv) / 2) */
} fq_attitude_out_t;

/* The velocity correction's settings (the app's design note 'Velocity from the position'). */
typedef struct fq_velocity_set_s {
  fq_real dt;        /* [s] time between two of its steps (dt_pos), > 0 */
  fq_real bw;        /* [rad/s] bandwidth of the correction's low-pass, > 0 */
  fq_real k;         /* [-] the threshold in standard deviations of the correction's own noise */
  fq_real var_tau;   /* [s] time constant of the innovation variance, >= 0 */
  fq_real corr_max;  /* [m/s] clamp of the inconsistency of one step (a larger one is a jump of the position) */
} fq_velocity_set_t;

/* The velocity correction's state (the app's design note 'Velocity from the position'). */
typedef struct fq_velocity_s {
  fq_real corr[3];      /* [m/s] the estimate's inconsistency (p - p_prev) / dt - (v - a dt / 2), low-passed, world */
  fq_real var;          /* [(m/s)^2] variance of its innovation (the mean over the axes), measured in flight */
  fq_real pos_prev[3];  /* [m] the estimate's position of the last position step */
} fq_velocity_t;

/* fq_step_constants: The constants of the steps, from a parameter set (once, not per step).
 *   Paper: fq_controller.c, design notes 'Disturbance estimate', 'Attitude layer'. Source: symbolic.steps.step_constants. Operations: 27.
 *   in  p: the parameter set
 *   out k: the step constants
 */
FQ_STEP_LINKAGE void fq_step_constants(const fq_params_t *p, fq_step_constants_t *k);

/* fq_position_check: The position errors and the one-test input check: the sum of (value / limit)^2 over the clamped inputs (NaN when any input is not finite).
 *   Paper: fq_controller.c, design note 'Cost'. Source: symbolic.steps.position_check. Operations: 57.
 *   in  ref: the reference
 *   in  m: the measurement: pos and vel are read
 *   in  klim: 1 / limit^2: pos_err, vel_err, vel_ref, acc_ref, jerk_ref, snap_ref, omega, yaw_acc
 *   out out: the errors and the test's value
 */
FQ_STEP_LINKAGE void fq_position_check(const fq_reference_t *ref, const fq_measurement_t *m, const fq_real klim[8], fq_position_check_t *out);

/* fq_estimate_step: One step of the disturbance estimate from the measured acceleration: the estimate, its noise, its slow part, the part the command subtracts and that part's rate.
 *   Paper: (2), (9); fq_controller.c, design note 'Disturbance estimate'. Source: symbolic.steps.disturbance_update. Operations: 143.
 *   in  p: the parameter set
 *   in  k: the step constants (fq_step_constants)
 *   in  m: measurement: q and acc are read
 *   in  in: the drag compensated, the last thrust, whether the slow part holds
 *   in  est: the estimate before the step
 *   out est_next: the estimate after the step
 */
FQ_STEP_LINKAGE void fq_estimate_step(const fq_params_t *p, const fq_step_constants_t *k, const fq_measurement_t *m, const fq_estimate_in_t *in, const fq_estimate_t *est, fq_estimate_t *est_next);

/* fq_mass_step: One step of the mass estimate from the vertical channel: the thrust scale m / m_hat, a running mean from the seed while it learns, then a first-order filter; what it took over of the explained acceleration.
 *   Paper: (2), (9); fq_controller.c, design note 'Mass estimate'. Source: symbolic.steps.mass_update. Operations: 52.
 *   in  p: the parameter set
 *   in  k: the step constants (fq_step_constants)
 *   in  m: measurement: q and vel are read
 *   in  thrust: T [N] of the last command
 *   in  on: 1: the estimate steps (a thrust commanded, off the ground, the motors not limited)
 *   in  mass: the estimate before the step
 *   out mass_next: the estimate after the step
 *   out shift: [m/s^2] (T / m) (k_next - k): for the disturbance estimate (fq_estimate_in_t.shift)
 */
FQ_STEP_LINKAGE void fq_mass_step(const fq_params_t *p, const fq_step_constants_t *k, const fq_measurement_t *m, fq_real thrust, fq_real on, const fq_mass_t *mass, fq_mass_t *mass_next, fq_real *shift);

/* fq_position_law_step: The position step from the errors up to the domain guard: (20) minus the disturbance estimate's used part, the derivatives of the command (analytic; the core takes the reference's jerk and snap itself for FQC_RATES_REFERENCE), the integrator's candidate (the core keeps it unless the guard acted or the vehicle is on the ground).
 *   Paper: (20), (23); fq_controller.c, design notes 'Reference rates', 'Integrators'. Source: symbolic.steps.position_law_step. Operations: 106.
 *   in  p: the parameter set
 *   in  ref: the reference (clamped): vel, acc, jerk and snap are read
 *   in  err: the errors (clamped)
 *   in  x: the state: the integrator of (20)
 *   in  est: the disturbance estimate: dist_used and dist_rate are read
 *   out cmd: xi_ddot* of (20) (before the guard) and its derivatives
 *   out x_next: the integrator's candidate (the core keeps it unless the guard acted or the vehicle is on the ground)
 */
FQ_STEP_LINKAGE void fq_position_law_step(const fq_params_t *p, const fq_reference_t *ref, const fq_position_err_t *err, const fq_position_state_t *x, const fq_estimate_t *est, fq_command_t *cmd, fq_position_state_t *x_next);

/* fq_position_law_step_drag: The position step from the errors up to the domain guard: (20) with the drag feed-forward minus the disturbance estimate's used part, the derivatives of the command (analytic or the reference's), the integrator's candidate (the core keeps it unless the guard acted or the vehicle is on the ground).
 *   Paper: (20), (23), (30); fq_controller.c, design notes 'Reference rates', 'Integrators', 'Drag feed-forward'. Source: symbolic.steps.position_law_step. Operations: 210.
 *   in  p: the parameter set
 *   in  ref: the reference (clamped): vel, acc, jerk and snap are read
 *   in  err: the errors (clamped)
 *   in  x: the state: the integrator of (20)
 *   in  est: the disturbance estimate: dist_used and dist_rate are read
 *   in  analytic: 1: FQC_RATES_ANALYTIC, 0: the reference's jerk and snap
 *   out cmd: xi_ddot* of (20) (before the guard) and its derivatives
 *   out x_next: the integrator's candidate (the core keeps it unless the guard acted or the vehicle is on the ground)
 */
FQ_STEP_LINKAGE void fq_position_law_step_drag(const fq_params_t *p, const fq_reference_t *ref, const fq_position_err_t *err, const fq_position_state_t *x, const fq_estimate_t *est, fq_real analytic, fq_command_t *cmd, fq_position_state_t *x_next);

/* fq_velocity_update: The velocity correction's next state: the state estimate's inconsistency with its own position's rate, low-passed, and the variance of its innovation.
 *   Paper: fq_app_velocity.c, design note 'Velocity from the position'. Source: symbolic.steps.velocity_update. Operations: 58.
 *   in  m: the measurement (the state estimate): pos, vel and acc are read
 *   in  c: the settings
 *   in  n: samples since the reset while var is a running mean
 *   in  x: the correction's state before the step
 *   out x_next: the correction's state after the step
 *   out n_next: n after the step
 */
FQ_STEP_LINKAGE void fq_velocity_update(const fq_measurement_t *m, const fq_velocity_set_t *c, fq_real n, const fq_velocity_t *x, fq_velocity_t *x_next, fq_real *n_next);

/* fq_motor_gain_step: One step of each motor's effectiveness estimate from the torque the body-frame attitude integrator holds, through the firmware's motor mixing; normalised to a mean of 1.
 *   Paper: (27); fq_app_motors.c, design note 'Motor effectiveness'. Source: symbolic.steps.motor_gain_update. Operations: 86.
 *   in  p: the parameter set: J, ki_q, dt_pos and thrust_ground are read
 *   in  int_q: the body-frame integrator of (27) (fqc_state_t int_q)
 *   in  thrust: T [N] of the last command
 *   in  eta: the estimate before the step, motors M1..M4
 *   in  on: 1: the estimate steps
 *   in  arm: [m] the firmware's ARM_LENGTH (motor to centre)
 *   in  t2t: [m] the firmware's THRUST2TORQUE (yaw torque per thrust)
 *   in  tau: [s] the estimate's time constant (> 0)
 *   out eta_next: the estimate after the step
 */
FQ_STEP_LINKAGE void fq_motor_gain_step(const fq_params_t *p, const fq_real int_q[3], fq_real thrust, const fq_real eta[4], fq_real on, fq_real arm, fq_real t2t, fq_real tau, fq_real eta_next[4]);

/* fq_velocity_used: The velocity the position law reads: the state estimate's plus the part of its inconsistency that stands out of its noise.
 *   Paper: (19)-(20) read it; fq_app_velocity.c, design note 'Velocity from the position'. Source: symbolic.steps.velocity_used. Operations: 42.
 *   in  c: the settings
 *   in  x: the correction's state
 *   in  vel: [m/s] the estimate's velocity, world
 *   out vel_used: [m/s] the velocity the position law reads, world
 */
FQ_STEP_LINKAGE void fq_velocity_used(const fq_velocity_set_t *c, const fq_velocity_t *x, const fq_real vel[3], fq_real vel_used[3]);

/* fq_position_flat_step: Chart rotation, yaw -> q3 (swing-twist) and the flat map with its exact rates, one program of jets.
 *   Paper: (16)-(17), (A.3)-(A.8) and their time derivatives; fq_controller.c, design notes 'Chart frame', 'Yaw to q3'. Source: symbolic.steps.position_flat_step. Operations: 245.
 *   in  p: the parameter set: mass and g are read
 *   in  cmd: the guarded command and its derivatives, world frame
 *   in  heading: the chart and the heading relative to it, with its rates
 *   out out: q_r, T and the rates of qv_r, chart frame
 *   Returns 0 or FQ_FLAG_FREEFALL, FQ_FLAG_DOWNWARD, FQ_FLAG_Q3 (q0_r^2 < FQ_Q0_MIN_SQ), FQ_FLAG_NONFINITE; then outputs: out: q=1,0,0,0, thrust=0, qv_dot=0, qv_ddot=0.
 */
FQ_STEP_LINKAGE int fq_position_flat_step(const fq_params_t *p, const fq_command_t *cmd, const fq_heading_t *heading, fq_flat_out_t *out);

/* fq_attitude_step_body: The attitude step, integrator in the body frame: measurement in the chart, the reference extrapolated, (26)-(27), the integral and the lead (always on: lead_tau = 0 makes it the identity to rounding), the torque limit and the integrator update.
 *   Paper: (1), (6), (26)-(27); fq_controller.c, design notes 'Chart frame', 'Integrators', 'Reference extrapolation', 'Attitude layer'. Source: symbolic.steps.attitude_step. Operations: 324.
 *   in  p: the parameter set
 *   in  k: the step constants (fq_step_constants)
 *   in  m: the measurement, checked (omega clamped): q (any hemisphere) and omega are read
 *   in  in: |q|^2, the chart, the time since the reference
 *   in  ref: q_r and its rates from the last position step (chart frame)
 *   in  x: the state: the integrator of (27), the lead
 *   out x_next: the state after the step (the integrator steps on every axis not at its torque limit; on the ground the core resets it)
 *   out out: the torque, qv_r - qv, the number of saturated axes, the integrand
 *   Returns 0 or FQ_FLAG_QV_NORM (the measurement upside down: q0^2 < FQ_Q0_MIN_SQ in the chart), FQ_FLAG_NONFINITE; then outputs: x_next = x (unchanged); out: torque=0, qv_err=0, sat=0, e_int=0.
 */
FQ_STEP_LINKAGE int fq_attitude_step_body(const fq_params_t *p, const fq_step_constants_t *k, const fq_measurement_t *m, const fq_attitude_in_t *in, const fq_attitude_ref_t *ref, const fq_attitude_state_t *x, fq_attitude_state_t *x_next, fq_attitude_out_t *out);

/* fq_attitude_step_chart: fq_attitude_step_body with the integrator of (27) in the chart frame's qv coordinates (the paper's).
 *   Paper: (1), (6), (26)-(27); fq_controller.c, design notes 'Chart frame', 'Integrators', 'Reference extrapolation', 'Attitude layer'. Source: symbolic.steps.attitude_step. Operations: 317.
 *   in  p: the parameter set
 *   in  k: the step constants (fq_step_constants)
 *   in  m: the measurement, checked (omega clamped): q (any hemisphere) and omega are read
 *   in  in: |q|^2, the chart, the time since the reference
 *   in  ref: q_r and its rates from the last position step (chart frame)
 *   in  x: the state: the integrator of (27), the lead
 *   out x_next: the state after the step (the integrator steps on every axis not at its torque limit; on the ground the core resets it)
 *   out out: the torque, qv_r - qv, the number of saturated axes, the integrand
 *   Returns 0 or FQ_FLAG_QV_NORM (the measurement upside down: q0^2 < FQ_Q0_MIN_SQ in the chart), FQ_FLAG_NONFINITE; then outputs: x_next = x (unchanged); out: torque=0, qv_err=0, sat=0, e_int=0.
 */
FQ_STEP_LINKAGE int fq_attitude_step_chart(const fq_params_t *p, const fq_step_constants_t *k, const fq_measurement_t *m, const fq_attitude_in_t *in, const fq_attitude_ref_t *ref, const fq_attitude_state_t *x, fq_attitude_state_t *x_next, fq_attitude_out_t *out);

/* CDEF-END */

#ifdef __cplusplus
}
#endif

#endif /* FQ_STEPS_H */
