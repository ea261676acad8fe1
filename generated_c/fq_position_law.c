/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (20) from symbolic.control.position_law. Operations: 18.
 */

#include "flatquat.h"

/* Commanded acceleration of the PID position law; err = ref - actual. */
void fq_position_law(const fq_real pos_err[3], const fq_real vel_err[3], const fq_real int_err[3], const fq_real acc_ref[3], const fq_real kp[3], const fq_real kd[3], const fq_real ki[3], fq_real acc_cmd[3])
{
  const fq_real t0 = acc_ref[0];
  const fq_real t1 = int_err[0];
  const fq_real t2 = ki[0];
  const fq_real t3 = (t1 * t2);
  const fq_real t4 = (t0 + t3);
  const fq_real t5 = kd[0];
  const fq_real t6 = vel_err[0];
  const fq_real t7 = (t5 * t6);
  const fq_real t8 = (t4 + t7);
  const fq_real t9 = kp[0];
  const fq_real t10 = pos_err[0];
  const fq_real t11 = (t9 * t10);
  const fq_real t12 = (t8 + t11);
  const fq_real t13 = acc_ref[1];
  const fq_real t14 = int_err[1];
  const fq_real t15 = ki[1];
  const fq_real t16 = (t14 * t15);
  const fq_real t17 = (t13 + t16);
  const fq_real t18 = kd[1];
  const fq_real t19 = vel_err[1];
  const fq_real t20 = (t18 * t19);
  const fq_real t21 = (t17 + t20);
  const fq_real t22 = kp[1];
  const fq_real t23 = pos_err[1];
  const fq_real t24 = (t22 * t23);
  const fq_real t25 = (t21 + t24);
  const fq_real t26 = acc_ref[2];
  const fq_real t27 = int_err[2];
  const fq_real t28 = ki[2];
  const fq_real t29 = (t27 * t28);
  const fq_real t30 = (t26 + t29);
  const fq_real t31 = kd[2];
  const fq_real t32 = vel_err[2];
  const fq_real t33 = (t31 * t32);
  const fq_real t34 = (t30 + t33);
  const fq_real t35 = kp[2];
  const fq_real t36 = pos_err[2];
  const fq_real t37 = (t35 * t36);
  const fq_real t38 = (t34 + t37);
  acc_cmd[0] = t12;
  acc_cmd[1] = t25;
  acc_cmd[2] = t38;
}
