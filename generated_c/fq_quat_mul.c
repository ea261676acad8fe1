/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (3) from symbolic.quaternion.quat_mul. Operations: 28.
 */

#include "flatquat.h"

/* Quaternion product p (x) q, scalar first. */
void fq_quat_mul(const fq_real p[4], const fq_real q[4], fq_real pq[4])
{
  const fq_real t0 = p[0];
  const fq_real t1 = q[0];
  const fq_real t2 = (t0 * t1);
  const fq_real t3 = p[1];
  const fq_real t4 = q[1];
  const fq_real t5 = (t3 * t4);
  const fq_real t6 = (t2 - t5);
  const fq_real t7 = p[2];
  const fq_real t8 = q[2];
  const fq_real t9 = (t7 * t8);
  const fq_real t10 = (t6 - t9);
  const fq_real t11 = p[3];
  const fq_real t12 = q[3];
  const fq_real t13 = (t11 * t12);
  const fq_real t14 = (t10 - t13);
  const fq_real t15 = (t0 * t4);
  const fq_real t16 = (t3 * t1);
  const fq_real t17 = (t15 + t16);
  const fq_real t18 = (t7 * t12);
  const fq_real t19 = (t17 + t18);
  const fq_real t20 = (t11 * t8);
  const fq_real t21 = (t19 - t20);
  const fq_real t22 = (t0 * t8);
  const fq_real t23 = (t7 * t1);
  const fq_real t24 = (t22 + t23);
  const fq_real t25 = (t11 * t4);
  const fq_real t26 = (t24 + t25);
  const fq_real t27 = (t3 * t12);
  const fq_real t28 = (t26 - t27);
  const fq_real t29 = (t0 * t12);
  const fq_real t30 = (t3 * t8);
  const fq_real t31 = (t29 + t30);
  const fq_real t32 = (t11 * t1);
  const fq_real t33 = (t31 + t32);
  const fq_real t34 = (t7 * t4);
  const fq_real t35 = (t33 - t34);
  pq[0] = t14;
  pq[1] = t21;
  pq[2] = t28;
  pq[3] = t35;
}
