/* fq_controller.h - the flatquat trajectory-tracking controller core (platform independent).
 *
 * Paper: "Trajectory Tracking for a Multicopter under a Quaternion Representation" (shared/paper/), Section 3:
 * the flatness-based feedback-linearising position law (19)-(20) at the high level and the computed-torque (CTC)
 * attitude law (26)-(27) at the low level. All the arithmetic of the steps is generated (generated_c/fq_steps.h,
 * from symbolic/steps.py); the core's files (fq_core_internal.h lists them) hold state, modes, validation and the
 * rare paths.
 *
 * Pattern (the Crazyflie's controller_lee.c): one fqc_state_t per controller instance holds parameters,
 * integrators and the reference; the step functions read and write only that struct (no globals, no heap), so
 * several instances can run side by side in a host simulation and parameters change without recompiling.
 *
 *   fqc_position_step()  100 Hz: input check (fq_position_check) -> disturbance estimate (fq_estimate_step) ->
 *                        (20) and its derivatives (fq_position_law_step) -> domain guard -> chart rotation, yaw to
 *                        q3, (16)-(17) and their time derivatives (fq_position_flat_step): q_ref, thrust and
 *                        q_ref_dot, q_ref_ddot from one of three rate sources (FQC_RATES_*). Also in three parts
 *                        for three ticks: fqc_position_begin, _law, _end (fq_controller.c, design note
 *                        'Schedule').
 *   fqc_attitude_step()  500 Hz: chart rotation, hemisphere (q0 >= 0), extrapolation, (26)-(27), body-frame
 *                        integrator, lead, torque limit (fq_attitude_step_body).
 *   fqc_set_attitude_reference()  manual attitude mode: q_ref given directly (no position law).
 *
 * Parameters are validated once, by fqc_init() and fqc_set_params(), which also precompute the constants the
 * steps use (limits squared, tan(tilt_max), ...). A caller that changes s->p in place must call
 * fqc_set_params(s, &s->p) before the next step (the Crazyflie adapter does so from its PARAM callback). An
 * invalid set makes every step return FQC_ST_BAD_PARAMS with zero thrust and torque until a valid one is set.
 *
 * Beyond the paper (each is a design note of fq_controller.c, under the name given here, with its reason):
 *   'Chart frame': the laws run in a world frame rotated about z by a piecewise-constant yaw (any heading);
 *   'Yaw to q3': yaw -> q3 by the swing-twist decomposition (q3 is not yaw);
 *   'Domain guard': tilt, thrust and vertical-thrust limits (keeps the flat maps' domain);
 *   'Reference rates': analytic, the exact derivatives of the flat maps (the paper differentiates numerically);
 *   'Drag feed-forward': (29)-(30) of the reference velocity (off in the paper profile);
 *   'Integrators', 'Bad input': anti-windup, integrator resets, input/parameter validation, torque saturation;
 *   'Reference extrapolation': q_ref extrapolated to second order between the 100 Hz position steps (crazyflie
 *      profile);
 *   'Disturbance estimate': acceleration feedback, an estimate from the measured acceleration subtracted from (20);
 *      the analytic rates keep the model's error acceleration (23) (the measured one was tried and dropped)
 *      (crazyflie profile; off in the paper profile);
 *   'Mass estimate': the thrust the flat map's T = m |a| (17) gives scaled by m_hat / m, m_hat estimated in flight
 *      from the vertical specific force (crazyflie profile; the paper's m in the paper profile);
 *   'Attitude layer': the attitude integrator of (27) in the body frame (a body-fixed torque bias: CG offset,
 *      unequal motors) and a lead on the attitude feedback torque that compensates the motors' lag (crazyflie
 *      profile; off in the paper profile).
 *
 * Frames and units: world frame z up (gravity -g e_z, (7)); quaternions scalar first [q0, q1, q2, q3], body to
 * world (2); body rates omega in rad/s; SI units everywhere (m, m/s, m/s^2, N, N m, rad, s, kg).
 */
#ifndef FQ_CONTROLLER_H
#define FQ_CONTROLLER_H

#include <stdint.h>

#include "fq_steps.h" /* generated: the steps and the structs they read (includes flatquat.h) */
#include "fq_vehicles.h" /* generated: the vehicles' profiles (vehicles/) */

#ifdef __cplusplus
extern "C" {
#endif

/* Compile-time options: the rarely used features. Every host build (the bindings, the tests, the simulation) has
 * them all; a firmware build defines FQC_LEAN and then the FQC_OPT_* it keeps (the Crazyflie app's choice and its
 * reasons: firmware_shim/app/src/fq_core_unity.c). A parameter set that asks for a feature not compiled in is
 * invalid (fqc_params_valid: FQC_ST_BAD_PARAMS from every step), never silently changed. */
#ifndef FQC_LEAN
#define FQC_OPT_DRAG      /* the drag feed-forward, k_drag > 0 (design note 'Drag feed-forward') */
#define FQC_OPT_NUMERICAL /* FQC_RATES_NUMERICAL, the paper's backward differences */
#define FQC_OPT_Q3_DIRECT /* FQC_Q3_DIRECT, q3_ref given directly (the paper's flat output) */
#define FQC_OPT_CHART_INT /* FQC_INT_Q_CHART, the integrator of (27) as printed */
#define FQC_OPT_MANUAL    /* fqc_set_attitude_reference, the manual attitude mode */
#endif

/* The cffi bindings read their declarations from here to CDEF-END (codegen/build_bindings.py). */
/* CDEF-BEGIN */

/* Sources of q_ref_dot and q_ref_ddot (the feed-forward terms of (27)). */
#define FQC_RATES_ANALYTIC 0  /* default: fq_flat_map_rates, acc derivatives include the feedback terms of (20) */
#define FQC_RATES_REFERENCE 1 /* fq_flat_map_rates with the reference's jerk and snap only */
#define FQC_RATES_NUMERICAL 2 /* backward differences of q_ref at the position rate (the paper's Section 4.2) */

/* Source of the flat output q3 (15). */
#define FQC_Q3_FROM_YAW 0 /* default: q3 from the reference yaw (swing-twist), laws run in the chart frame */
#define FQC_Q3_DIRECT 1   /* q3_ref given directly (the paper's flat output); chart fixed at yaw 0 */

/* Coordinates of the attitude integrator (fq_controller.c, design note 'Attitude layer'). */
#define FQC_INT_Q_CHART 0 /* (27): int(qv_r - qv) dt in the chart frame's qv coordinates, torque J Q(qv) K_i,q int */
#define FQC_INT_Q_BODY 1  /* int(Q(qv) (qv_r - qv) / 2) dt in the body frame, torque 2 J K_i,q int: body-fixed */

/* Status bits (an OR) returned by the step functions and reported in fqc_output_t.status. */
#define FQC_ST_BAD_INPUT 1       /* a non-finite input or a non-unit quaternion: step skipped, state intact */
#define FQC_ST_ACC_LIMITED 2     /* the domain guard changed the commanded acceleration (tilt/thrust limits) */
#define FQC_ST_DOMAIN 4          /* a generated function returned a flag; its finite fallback was used */
#define FQC_ST_TORQUE_SAT 8      /* at least one torque component hit torque_max */
#define FQC_ST_CLAMPED_INPUT 16  /* an error, reference or rate was clamped to its configured bound */
#define FQC_ST_RECENTRED 32      /* the chart yaw was re-centred in this step */
#define FQC_ST_INT_RESET 64      /* the integrators were reset in this step (mode change, ground, request) */
#define FQC_ST_NO_REFERENCE 128  /* attitude step before any valid reference: level attitude, hover thrust */
#define FQC_ST_BAD_PARAMS 256    /* the parameter set is invalid (fqc_params_valid): zero thrust and torque */
/* Set by the caller that fits the command to the motors (the Crazyflie app: its stages of degradation,
 * fq_app_motors.c fqa_yaw_yield), reported in the same word. */
#define FQC_ST_YAW_YIELD 512     /* the yaw torque was lowered to fit the motors (the heading gives way) */
#define FQC_ST_DESCENT 1024      /* the motors cannot give the thrust with the yaw rate held at its bound: the
                                  * thrust gives way (a descent) */

/* Parameters, reference and measurement: the structs the generated steps read, defined with their units in
 * generated_c/flatquat.h (codegen/types.py). */
typedef fq_params_t fqc_params_t;
typedef fq_reference_t fqc_reference_t;
typedef fq_measurement_t fqc_measurement_t;

/* The command, held between steps. */
typedef struct fqc_output_s {
  fq_real thrust;     /* T [N], in [0, thrust_max] */
  fq_real torque[3];  /* tau [N m], body frame, |tau_i| <= torque_max[i] */
  uint32_t status;    /* FQC_ST_* of this attitude step OR the last position step */
} fqc_output_t;

/* Scratch of the steps: kept in the state, not on the stack (the firmware's stabilizer task stack is small);
 * it carries no information from one step to the next, so the position-rate and the attitude parts share
 * their memory. */
typedef struct fqc_work_s {
  /* the position step's, carried from one of its parts to the next (over the ticks between them) */
  fq_real q3_dot, q3_ddot;                /* the yaw rate and acceleration (clamped) [rad/s, rad/s^2] (begin -> end;
                                           * FQC_Q3_DIRECT: q3's rates, within end) */
  fq_real mass_shift;                     /* [m/s^2] what the mass estimate took over (begin -> law; design note
                                           * 'Mass estimate') */
  union { /* what lives within one part, or one attitude step, only */
    struct { /* fqc_position_begin */
      fq_position_check_t check;          /* the errors and the input check (the state keeps the errors when it
                                           * passes) */
    };
    struct { /* fqc_position_law */
      fq_estimate_t est_next;             /* the estimate after its step (the core copies it into s->est) */
      fq_position_state_t pos_next;       /* the position integrator's candidate of the law step */
    };
    struct { /* fqc_position_end */
      fq_heading_t heading;               /* the chart and the heading relative to it */
      fq_flat_out_t flat;                 /* q_r, T and the rates of the flat step (chart frame) */
      fq_real q3;                         /* FQC_Q3_DIRECT: the flat output q3 */
    };
    struct { /* fqc_attitude_step */
      fq_attitude_out_t att;              /* what the generated step computed besides its next state (e_int is read
                                           * right after the step: the simulation's continuous mode) */
    };
  };
} fqc_work_t;

/* Indices of fqc_derived_t.k_lim: 1 / limit^2 of the input clamps, in the order of the limits in fqc_params_t. */
#define FQC_K_E 0  /* pos_err_max */
#define FQC_K_ED 1 /* vel_err_max */
#define FQC_K_V 2  /* vel_ref_max */
#define FQC_K_A 3  /* acc_ref_max */
#define FQC_K_J 4  /* jerk_ref_max */
#define FQC_K_S 5  /* snap_ref_max */
#define FQC_K_OM 6 /* omega_max */
#define FQC_K_YA 7 /* yaw_acc_max */

/* Constants derived from the parameters by fqc_init / fqc_set_params (never set them directly). */
typedef struct fqc_derived_s {
  fq_real a_max;          /* [m/s^2] thrust_max / mass */
  fq_real tan_tilt;       /* tan(tilt_max) */
  fq_real h_reserve2;     /* h_reserve^2 */
  /* 1 / limit^2 of the input clamps (one fast test), in the order of the limits in fqc_params_t:
   * pos_err_max, vel_err_max, vel_ref_max, acc_ref_max, jerk_ref_max, snap_ref_max, omega_max, yaw_acc_max */
  fq_real k_lim[8];       /* (indices FQC_K_*) */
  fq_real fast_max;       /* bound of that test (0.99), or -1 when some limit is 0 (the test is not used) */
  fq_real omega_max_sq;   /* [rad^2/s^2] */
  fq_step_constants_t k;  /* the generated steps' constants (fq_step_constants) */
  uint8_t rate_source;    /* the rate source the history of q_ref was kept for */
  uint8_t params_ok;      /* p passed fqc_params_valid: the steps run (else FQC_ST_BAD_PARAMS) */
} fqc_derived_t;

typedef struct fqc_state_s {
  fqc_params_t p;
  fqc_derived_t d;
  /* The steps' states, each whole (as its generated step reads it; the core replaces it with the step's next one)
   * and by field (the resets, the re-centring, the logs, and the simulation and the bench, which read and set
   * these names). */
  union {
    fq_position_state_t pos;
    struct {
      fq_real int_xi[3];   /* int (xi_r - xi) dt [m s], world frame, (20) */
    };
  };
  union {
    fq_attitude_state_t att;
    struct {
      fq_real int_q[3];    /* [s] int (qv_r - qv) dt, chart frame (27); FQC_INT_Q_BODY: int Q(qv) (qv_r - qv) / 2 dt,
                            * body frame */
      fq_real lead_y[3];   /* [N m] the lead's low-passed feedback torque, body frame (lead_tau > 0) */
    };
  };
  fq_estimate_t est;       /* the disturbance estimate (design note 'Disturbance estimate'): est.dist, .dist_var,
                            * .dist_slow, .dist_used, .dist_rate, .dist_n */
  fq_mass_t mass;          /* the mass estimate (design note 'Mass estimate'): mass.k = m / m_hat, .inv_k, .n,
                            * .learning; seeded by fqc_reset and a new payload, not by the integrators' reset */
  fq_real mass_est;        /* [kg] m_hat = m / k, of the last position step (logged) */
  /* chart: the laws run in the world frame rotated about z by chart_yaw */
  fq_real chart_yaw;       /* [rad] in (-pi, pi] */
  fq_real chart_q[4];      /* [cos(chart_yaw/2), 0, 0, -sin(chart_yaw/2)]: q_chart = chart_q (x) q_world */
  union { /* the reference attitude, from the last position step: whole (the attitude step's input) or by field */
    fq_attitude_ref_t att_ref;
    struct {
      fq_real q_ref[4];       /* q_r, chart frame, q0 >= 0 */
      fq_real qv_ref_dot[3];  /* [1/s] */
      fq_real qv_ref_ddot[3]; /* [1/s^2] */
    };
  };
  fq_real q_hist[2][4];    /* the two previous q_ref (chart frame), FQC_RATES_NUMERICAL */
  fq_real thrust;          /* [N] thrust of the last valid reference, in [0, thrust_max] */
  fq_real t_since_pos;     /* [s] time since the last position step, at the next attitude step */
  /* the position errors the law reads (clamped), whole or by field (logged; the simulation reads pos_err) */
  union {
    fq_position_err_t err;
    struct {
      fq_real pos_err[3];  /* [m] eps = xi_r - xi */
      fq_real vel_err[3];  /* [m/s] eps_dot */
    };
  };
  fq_command_t cmd;        /* the commanded acceleration (cmd.acc [m/s^2], world, after the guard; logged) and its
                            * derivatives, from the law part to the end part */
  /* for logging (last step) */
  fq_real qv_err[3];       /* eps_q = qv_r - qv, chart frame, of the last attitude step */
  uint32_t status_pos;     /* FQC_ST_* of the last position step */
  uint32_t status_att;     /* FQC_ST_* of the last attitude step */
  int8_t flags_flat;       /* FQ_FLAG_* of the flat map (16)-(17) in the last position step (all fit in 5 bits) */
  int8_t flags_rates;      /* FQ_FLAG_* of fq_flat_map_full (the flat map with its rates) in that step */
  int8_t flags_ctc;        /* FQ_FLAG_* of the last fq_ctc_torque */
  uint8_t n_hist;          /* valid entries of q_hist */
  uint8_t have_ref;        /* a valid reference exists */
  uint8_t mode;            /* last reference mode tag */
  uint8_t limited;         /* the guard was active in the last position step */
  uint8_t ref_clamped;     /* the law clamps its copy of the reference (begin found a value near or out of range) */
  uint8_t pos_phase;       /* the part of a split position step due next: 0 none (begin), 1 law, 2 end */
  uint8_t motors_limited;  /* set by the caller: the motors could not give the last command (a motor at its
                            * limit); the disturbance and mass estimates and the vertical integrator of (20) then
                            * hold (design notes 'Disturbance estimate', 'Integrators': no windup on the shortfall) */
  uint8_t yaw_limited;     /* set by the caller: the yaw torque of the last attitude step was lowered to fit the
                            * motors; the yaw integrator of (27) then holds ('Integrators') */
  fqc_work_t w;
} fqc_state_t;

/* Parameter profiles. */
void fqc_params_paper(fqc_params_t *p);      /* Section 4.1 parameters, Table 1 gains */
/* A vehicle of vehicles/ (generated_c/fq_vehicles.h: fq_vehicle_<name>, fq_vehicle_params[FQ_VEHICLE_*]): its
 * model, gains and limits (vehicles/design.py profile) with the options every vehicle profile flies. */
void fqc_params_vehicle(fqc_params_t *p, const fqc_params_t *vehicle);
void fqc_params_crazyflie(fqc_params_t *p);  /* fqc_params_vehicle of crazyflie21 */
int fqc_params_valid(const fqc_params_t *p); /* 1 when every parameter is finite and in range */

/* Lifecycle. */
void fqc_init(fqc_state_t *s, const fqc_params_t *p); /* fqc_set_params, then fqc_reset */
/* Copies p (may be &s->p), validates it and derives the step constants; keeps integrators and reference.
 * Returns 0, or FQC_ST_BAD_PARAMS for an invalid set (then every step returns FQC_ST_BAD_PARAMS). */
uint32_t fqc_set_params(fqc_state_t *s, const fqc_params_t *p);
void fqc_reset(fqc_state_t *s);                       /* integrators, rate history, reference, chart, and the mass
                                                       * estimate back to its seed m + payload */
void fqc_reset_integrators(fqc_state_t *s);           /* integrators only (on request) */

/* Steps. Both return the FQC_ST_* status of the step. */
uint32_t fqc_position_step(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m);
/* The position step in three parts, for a schedule that spreads it over three ticks (the Crazyflie app: the idle
 * ticks between attitude steps); the same ref and m (unchanged) to each, in this order; together they are
 * fqc_position_step. begin: the input check and the mode rule; law: the disturbance estimate's step, (20), the
 * guard, the integrator; end: the rate clamp, the chart, q_r, T and their rates. A part out of order does nothing
 * and returns the last position status; begin after a BAD_INPUT holds the reference, as fqc_position_step does. */
uint32_t fqc_position_begin(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m);
uint32_t fqc_position_law(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m);
uint32_t fqc_position_end(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m);
uint32_t fqc_attitude_step(fqc_state_t *s, const fqc_measurement_t *m, fqc_output_t *out);
uint32_t fqc_set_attitude_reference(fqc_state_t *s, const fq_real q_world[4], fq_real thrust,
                                    const fqc_measurement_t *m);

/* Helpers (also used by the tests). */
fq_real fqc_twist_yaw(const fq_real q[4]);            /* [rad] 2 atan2(q3, q0): the twist about z */
fq_real fqc_yaw_to_q3(fq_real yaw, const fq_real acc[3], fq_real g); /* q3 = sqrt((1+a_z/|a|)/2) sin(yaw/2) */
void fqc_reference_world(const fqc_state_t *s, fq_real q_world[4]);  /* q_ref rotated back to the world */
void fqc_sincos(fq_real x, fq_real *s, fq_real *c);   /* sin, cos of x wrapped into [-pi, pi] (no libm) */
void fqc_quat_from_rpy(fq_real roll, fq_real pitch, fq_real yaw, fq_real q[4]); /* ZYX Euler [rad] -> q */

/* CDEF-END */

#ifdef __cplusplus
}
#endif

#endif /* FQ_CONTROLLER_H */
