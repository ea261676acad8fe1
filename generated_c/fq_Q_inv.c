/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (3)-(6) from symbolic.quaternion.Q_inv. Operations: 15.
 */

#include "flatquat.h"

/* Closed-form Q(qv)^-1 = 1/2 (q0 I + [qv]x): qv_dot = Qinv omega. */
void fq_Q_inv(const fq_real qv[3], fq_real Qinv[9])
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
  const fq_real t11 = (FQ_C(0.5) * t10);
  const fq_real t12 = (FQ_C(0.5) * t6);
  const fq_real t13 = (-t12);
  const fq_real t14 = (FQ_C(0.5) * t3);
  const fq_real t15 = (FQ_C(0.5) * t0);
  const fq_real t16 = (-t15);
  const fq_real t17 = (-t14);
  Qinv[0] = t11;
  Qinv[1] = t13;
  Qinv[2] = t14;
  Qinv[3] = t12;
  Qinv[4] = t11;
  Qinv[5] = t16;
  Qinv[6] = t17;
  Qinv[7] = t15;
  Qinv[8] = t11;
}
