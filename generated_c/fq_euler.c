/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (11) from symbolic.quaternion.euler. Operations: 26.
 */

#include "flatquat.h"

/* Roll, pitch, yaw in rad (atan2 form; arcsin argument clipped to [-1, 1]). */
void fq_euler(const fq_real q[4], fq_real rpy[3])
{
  const fq_real t0 = q[1];
  const fq_real t1 = (t0 + t0);
  const fq_real t2 = q[0];
  const fq_real t3 = (t1 * t2);
  const fq_real t4 = q[2];
  const fq_real t5 = (t4 + t4);
  const fq_real t6 = q[3];
  const fq_real t7 = (t5 * t6);
  const fq_real t8 = (t3 + t7);
  const fq_real t9 = (t0 * t0);
  const fq_real t10 = ((-FQ_C(2.0)) * t9);
  const fq_real t11 = (t4 * t4);
  const fq_real t12 = (t11 + t11);
  const fq_real t13 = ((-FQ_C(1.0)) + t12);
  const fq_real t14 = (t10 - t13);
  const fq_real t15 = FQ_ATAN2(t8, t14);
  const fq_real t16 = (t5 * t2);
  const fq_real t17 = (t1 * t6);
  const fq_real t18 = (t16 - t17);
  const fq_real t19 = ((FQ_C(1.0) < t18) ? FQ_C(1.0) : t18);
  const fq_real t20 = (((-FQ_C(1.0)) > t19) ? (-FQ_C(1.0)) : t19);
  const fq_real t21 = FQ_ASIN(t20);
  const fq_real t22 = (t1 * t4);
  const fq_real t23 = (t2 * t6);
  const fq_real t24 = (t23 + t23);
  const fq_real t25 = (t22 + t24);
  const fq_real t26 = (t6 * t6);
  const fq_real t27 = ((-FQ_C(2.0)) * t26);
  const fq_real t28 = (t27 - t13);
  const fq_real t29 = FQ_ATAN2(t25, t28);
  rpy[0] = t15;
  rpy[1] = t21;
  rpy[2] = t29;
}
