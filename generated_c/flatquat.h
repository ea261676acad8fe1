/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * The flatquat C API: the paper's equations for any fq_real precision.
 */

#ifndef FLATQUAT_H
#define FLATQUAT_H

/* Conventions: quaternions [q0, q1, q2, q3], scalar first, q0 >= 0; qv = [q1, q2, q3];
 * 3x3 matrices row-major; SI units (m, s, kg, N, N m, rad). Compile with -DFQ_DOUBLE for double;
 * the float build uses only single-precision arithmetic and float libm functions.
 * Outputs may alias inputs: every input is read before any output is written.
 * No heap, no static state, no stdio. */

#include <math.h>
#include <stdint.h>

#ifdef FQ_DOUBLE
typedef double fq_real;
#define FQ_C(x) x
#define FQ_SQRT sqrt
#define FQ_FABS fabs
#define FQ_ATAN2 atan2
#define FQ_ASIN asin
#else
typedef float fq_real;
#define FQ_C(x) x##f
#define FQ_SQRT sqrtf
#define FQ_FABS fabsf
#define FQ_ATAN2 atan2f
#define FQ_ASIN asinf
#endif

/* Flag bits returned by the int functions (a bitwise OR; 0 inside the domain). When nonzero, the
 * outputs hold the documented finite fallback, never NaN or Inf. */
/* CDEF-BEGIN */
#define FQ_OK 0  /* inside the domain */
#define FQ_FLAG_FREEFALL 1  /* |acc + g e_z|^2 < FQ_A_MIN_SQ: no thrust direction */
#define FQ_FLAG_DOWNWARD 2  /* acc + g e_z points (within 0.08 deg of) straight down */
#define FQ_FLAG_Q3 4  /* q3 infeasible: q0_r^2 = (1 + (zdd+g)/|a|)/2 - q3^2 < FQ_Q0_MIN_SQ */
#define FQ_FLAG_QV_NORM 8  /* 1 - |qv|^2 < FQ_Q0_MIN_SQ (|qv| -> 1, q0 -> 0) */
#define FQ_FLAG_NONFINITE 16  /* an output was NaN or Inf (non-finite input) */
/* CDEF-END */

#define FQ_A_MIN_SQ FQ_C(1e-06)  /* (m/s^2)^2 */
#define FQ_DOWN_EPS FQ_C(1e-06)  /* 1 + cos(angle of a from +z) below this is straight down */
#define FQ_Q0_MIN_SQ FQ_C(1e-06)  /* smallest q0^2 inside the domain (q0 >= 1e-3) */

#ifdef __cplusplus
extern "C" {
#endif

/* CDEF-BEGIN */
/* fq_rotation: Rotation matrix R(q), body to world, row-major.
 *   Paper: (2). Source: symbolic.quaternion.rotation. Operations: 32.
 *   in  q: unit quaternion [q0, q1, q2, q3]
 *   out R: 3x3 row-major
 */
void fq_rotation(const fq_real q[4], fq_real R[9]);

/* fq_Q: Q(qv) with omega = Q qv_dot, q0 = sqrt(1 - |qv|^2) (radicand floored at FQ_Q0_MIN_SQ).
 *   Paper: (4)-(6). Source: symbolic.quaternion.Q. Operations: 33.
 *   in  qv: quaternion vector part [q1, q2, q3]
 *   out Q: 3x3 row-major, 1
 */
void fq_Q(const fq_real qv[3], fq_real Q[9]);

/* fq_Q_inv: Closed-form Q(qv)^-1 = 1/2 (q0 I + [qv]x): qv_dot = Qinv omega.
 *   Paper: (3)-(6). Source: symbolic.quaternion.Q_inv. Operations: 15.
 *   in  qv: quaternion vector part
 *   out Qinv: 3x3 row-major, 1
 */
void fq_Q_inv(const fq_real qv[3], fq_real Qinv[9]);

/* fq_dq_term: D_q[Q(qv) qv_dot] qv_dot, the Jacobian of Q(qv) qv_dot w.r.t. qv times qv_dot.
 *   Paper: (18), (26). Source: symbolic.quaternion.dq_term. Operations: 110.
 *   in  qv: quaternion vector part
 *   in  qv_dot: d/dt qv in 1/s
 *   out out: rad/s^2
 */
void fq_dq_term(const fq_real qv[3], const fq_real qv_dot[3], fq_real out[3]);

/* fq_euler: Roll, pitch, yaw in rad (atan2 form; arcsin argument clipped to [-1, 1]).
 *   Paper: (11). Source: symbolic.quaternion.euler. Operations: 26.
 *   in  q: unit quaternion
 *   out rpy: rad
 */
void fq_euler(const fq_real q[4], fq_real rpy[3]);

/* fq_quat_mul: Quaternion product p (x) q, scalar first.
 *   Paper: (3). Source: symbolic.quaternion.quat_mul. Operations: 28.
 *   in  p: quaternion
 *   in  q: quaternion
 *   out pq: p (x) q
 */
void fq_quat_mul(const fq_real p[4], const fq_real q[4], fq_real pq[4]);

/* fq_flat_map: Reference quaternion and thrust from the commanded acceleration (gravity not included) and q3.
 *   Paper: (16)-(17), (A.3), (A.5), (A.7), (A.8a). Source: symbolic.flat.flat_map, symbolic.flat.domain_flags. Operations: 28.
 *   in  acc: commanded acceleration [xdd, ydd, zdd] in m/s^2
 *   in  q3: flat output q3
 *   in  mass: kg
 *   in  g: gravity in m/s^2, > 0
 *   out q: reference quaternion [q0, q1, q2, q3], q0 >= 0
 *   out thrust: N
 *   Returns 0 or FQ_FLAG_FREEFALL, FQ_FLAG_DOWNWARD, FQ_FLAG_Q3 (q0_r^2 < FQ_Q0_MIN_SQ), FQ_FLAG_NONFINITE; then outputs: q = [1, 0, 0, 0]; thrust = [0].
 */
int fq_flat_map(const fq_real acc[3], fq_real q3, fq_real mass, fq_real g, fq_real q[4], fq_real *thrust);

/* fq_flat_map_rates: Exact first and second time derivatives of the reference vector part qv_r = [q1, q2, q3] of (16).
 *   Paper: d/dt of (A.5)-(A.8). Source: symbolic.flat.flat_map_rates (second-order jets through the flat maps). Operations: 162.
 *   in  acc: m/s^2
 *   in  acc_dot: m/s^3
 *   in  acc_ddot: m/s^4
 *   in  q3: dimensionless
 *   in  q3_dot: 1/s
 *   in  q3_ddot: 1/s^2
 *   in  g: m/s^2
 *   out qv_dot: 1/s
 *   out qv_ddot: 1/s^2
 *   Returns 0 or FQ_FLAG_FREEFALL, FQ_FLAG_DOWNWARD, FQ_FLAG_Q3 (q0_r^2 < FQ_Q0_MIN_SQ), FQ_FLAG_NONFINITE; then outputs: qv_dot = [0, 0, 0]; qv_ddot = [0, 0, 0].
 */
int fq_flat_map_rates(const fq_real acc[3], const fq_real acc_dot[3], const fq_real acc_ddot[3], fq_real q3, fq_real q3_dot, fq_real q3_ddot, fq_real g, fq_real qv_dot[3], fq_real qv_ddot[3]);

/* fq_flat_map_full: fq_flat_map and fq_flat_map_rates in one call, sharing every intermediate (what the core runs).
 *   Paper: (16)-(17), (A.3)-(A.8) and their time derivatives. Source: symbolic.flat.flat_map, symbolic.flat.flat_map_rates. Operations: 165.
 *   in  acc: m/s^2
 *   in  acc_dot: m/s^3
 *   in  acc_ddot: m/s^4
 *   in  q3: dimensionless
 *   in  q3_dot: 1/s
 *   in  q3_ddot: 1/s^2
 *   in  mass: kg
 *   in  g: m/s^2
 *   out q: reference quaternion, q0 >= 0
 *   out thrust: N
 *   out qv_dot: 1/s
 *   out qv_ddot: 1/s^2
 *   Returns 0 or FQ_FLAG_FREEFALL, FQ_FLAG_DOWNWARD, FQ_FLAG_Q3 (q0_r^2 < FQ_Q0_MIN_SQ), FQ_FLAG_NONFINITE; then outputs: q = [1, 0, 0, 0]; thrust = [0]; qv_dot = [0, 0, 0]; qv_ddot = [0, 0, 0].
 */
int fq_flat_map_full(const fq_real acc[3], const fq_real acc_dot[3], const fq_real acc_ddot[3], fq_real q3, fq_real q3_dot, fq_real q3_ddot, fq_real mass, fq_real g, fq_real q[4], fq_real *thrust, fq_real qv_dot[3], fq_real qv_ddot[3]);

/* fq_position_law: Commanded acceleration of the PID position law; err = ref - actual.
 *   Paper: (20). Source: symbolic.control.position_law. Operations: 18.
 *   in  pos_err: m
 *   in  vel_err: m/s
 *   in  int_err: m s
 *   in  acc_ref: m/s^2
 *   in  kp: 1/s^2
 *   in  kd: 1/s
 *   in  ki: 1/s^3
 *   out acc_cmd: m/s^2
 */
void fq_position_law(const fq_real pos_err[3], const fq_real vel_err[3], const fq_real int_err[3], const fq_real acc_ref[3], const fq_real kp[3], const fq_real kd[3], const fq_real ki[3], fq_real acc_cmd[3]);

/* fq_drag_accel: Drag acceleration -k |v| v, k = rho C_D A / (2 m) (feed-forward, beyond the paper).
 *   Paper: (30) / m. Source: symbolic.dynamics.drag_acceleration. Operations: 13.
 *   in  vel: m/s
 *   in  k_drag: 1/m
 *   out acc: m/s^2
 */
void fq_drag_accel(const fq_real vel[3], fq_real k_drag, fq_real acc[3]);

/* fq_ctc_torque: Computed-torque attitude law; qv_dot = Q^-1 omega from the measured body rate.
 *   Paper: (26)-(27). Source: symbolic.control.ctc_torque (= ctc_torque_literal, proven). Operations: 104.
 *   in  qv: measured vector part, hemisphere q0 >= 0
 *   in  omega: body rate in rad/s
 *   in  qv_ref: dimensionless
 *   in  qv_ref_dot: 1/s
 *   in  qv_ref_ddot: 1/s^2
 *   in  int_err: integral of qv_ref - qv in s
 *   in  kp: 1/s^2
 *   in  kd: 1/s
 *   in  ki: 1/s^3
 *   in  J: diagonal inertia in kg m^2
 *   out tau: body torque in N m
 *   Returns 0 or FQ_FLAG_QV_NORM (1 - |qv|^2 < FQ_Q0_MIN_SQ), FQ_FLAG_NONFINITE; then outputs: tau = [0, 0, 0].
 */
int fq_ctc_torque(const fq_real qv[3], const fq_real omega[3], const fq_real qv_ref[3], const fq_real qv_ref_dot[3], const fq_real qv_ref_ddot[3], const fq_real int_err[3], const fq_real kp[3], const fq_real kd[3], const fq_real ki[3], const fq_real J[3], fq_real tau[3]);

/* CDEF-END */

#ifdef __cplusplus
}
#endif

#endif /* FLATQUAT_H */
