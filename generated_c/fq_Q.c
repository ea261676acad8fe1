/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (4)-(6) from symbolic.quaternion.Q. Operations: 33.
 */

#include "flatquat.h"

/* Q(qv) with omega = Q qv_dot, q0 = sqrt(1 - |qv|^2) (radicand floored at FQ_Q0_MIN_SQ). */
void fq_Q(const fq_real qv[3], fq_real Q[9])
{
  const fq_real t0 = qv[0];
  const fq_real t1 = (t0 * t0);
  const fq_real t2 = (FQ_C(1.0) - t1);
  const fq_real t3 = qv[1];
  const fq_real t4 = (t3 * t3);
  const fq_real t5 = (t2 - t4);
  const fq_real t6 = qv[2];
  const fq_real t7 = (t6 * t6);
  const fq_real t8 = (t5 - t7);
  const fq_real t9 = ((FQ_C(1e-06) > t8) ? FQ_C(1e-06) : t8);
  const fq_real t10 = FQ_SQRT(t9);
  const fq_real t11 = (t10 + t10);
  const fq_real r_t10 = FQ_C(1.0) / t10;
  const fq_real t12 = (FQ_C(2.0) * r_t10);
  const fq_real t13 = (t1 * t12);
  const fq_real t14 = (t11 + t13);
  const fq_real t15 = (t3 + t3);
  const fq_real t16 = (t0 * r_t10);
  const fq_real t17 = (t15 * t16);
  const fq_real t18 = (t6 + t6);
  const fq_real t19 = (t17 + t18);
  const fq_real t20 = (t18 * t16);
  const fq_real t21 = (t20 - t15);
  const fq_real t22 = (t17 - t18);
  const fq_real t23 = (t4 * t12);
  const fq_real t24 = (t11 + t23);
  const fq_real t25 = (t0 + t0);
  const fq_real t26 = (t18 * r_t10);
  const fq_real t27 = (t26 * t3);
  const fq_real t28 = (t25 + t27);
  const fq_real t29 = (t20 + t15);
  const fq_real t30 = (t3 * r_t10);
  const fq_real t31 = (t30 * t6);
  const fq_real t32 = (t31 + t31);
  const fq_real t33 = (t32 - t25);
  const fq_real t34 = (t7 * t12);
  const fq_real t35 = (t11 + t34);
  Q[0] = t14;
  Q[1] = t19;
  Q[2] = t21;
  Q[3] = t22;
  Q[4] = t24;
  Q[5] = t28;
  Q[6] = t29;
  Q[7] = t33;
  Q[8] = t35;
}
