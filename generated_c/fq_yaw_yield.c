/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements issue 11 items 3, 4 (power_distribution_quadrotor.c) from symbolic.steps.yaw_yield. Operations: 58.
 */

#include "fq_steps.h"

/* Altitude first at the motors (the Crazyflie app's): the yaw torque moved into the range where no motor leaves [0, fmax] with the thrust and the roll and pitch torques kept, up to a yaw rate; limited = 1 when the firmware's thrust cap will act. */
void fq_yaw_yield(fq_real thrust, fq_real tau_x, fq_real tau_y, fq_real tau_z, fq_real wz, fq_real arm, fq_real fmax, fq_real t2t, fq_real wmax, fq_real *tau_z_out, fq_real *limited)
{
  const fq_real t0 = FQ_FABS(wz);
  const int t1 = (wmax < t0);
  const fq_real t2 = (FQ_C(0.25) * thrust);
  const fq_real t3 = (FQ_C(1.4142135623730951) * tau_x);
  const fq_real r_arm = FQ_C(1.0) / arm;
  const fq_real t4 = (t3 * r_arm);
  const fq_real t5 = (FQ_C(0.25) * t4);
  const fq_real t6 = (t2 - t5);
  const fq_real t7 = (FQ_C(1.4142135623730951) * tau_y);
  const fq_real t8 = (t7 * r_arm);
  const fq_real t9 = (FQ_C(0.25) * t8);
  const fq_real t10 = (t6 - t9);
  const fq_real t11 = (t5 + t9);
  const fq_real t12 = (t11 + t2);
  const fq_real t13 = ((t10 < t12) ? t10 : t12);
  const fq_real t14 = (t9 + t2);
  const fq_real t15 = (t14 - t5);
  const fq_real t16 = (fmax - t15);
  const fq_real t17 = ((t13 < t16) ? t13 : t16);
  const fq_real t18 = (t5 + t2);
  const fq_real t19 = (t18 - t9);
  const fq_real t20 = (fmax - t19);
  const fq_real t21 = ((t17 < t20) ? t17 : t20);
  const fq_real t22 = (-t15);
  const fq_real t23 = (-t19);
  const fq_real t24 = ((t22 > t23) ? t22 : t23);
  const fq_real t25 = (t10 - fmax);
  const fq_real t26 = ((t24 > t25) ? t24 : t25);
  const fq_real t27 = (t12 - fmax);
  const fq_real t28 = ((t26 > t27) ? t26 : t27);
  const int t29 = (t21 < t28);
  const fq_real t30 = (FQ_C(0.5) * t28);
  const fq_real t31 = (FQ_C(0.5) * t21);
  const fq_real t32 = (t30 + t31);
  const fq_real t33 = (tau_z / t2t);
  const fq_real t34 = (FQ_C(0.25) * t33);
  const fq_real t35 = ((t34 > t28) ? t34 : t28);
  const fq_real t36 = ((t21 < t35) ? t21 : t35);
  const fq_real t37 = (t29 ? t32 : t36);
  const int t38 = (t37 == t34);
  const int t39 = (t1 || t38);
  const fq_real t40 = (t37 * t2t);
  const fq_real t41 = (FQ_C(4.0) * t40);
  const fq_real t42 = (t39 ? tau_z : t41);
  const int t43 = (t28 <= t34);
  const int t44 = (t34 <= t21);
  const int t45 = (t43 && t44);
  const int t46 = (t28 <= t21);
  const int t47 = (t45 && t46);
  const int t48 = (!t47);
  const int t49 = (t1 && t48);
  const int t50 = (t29 || t49);
  const fq_real t51 = (t50 ? FQ_C(1.0) : FQ_C(0.0));
  *tau_z_out = t42;
  *limited = t51;
}
