/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (2) from symbolic.quaternion.rotation. Operations: 32.
 */

#include "flatquat.h"

/* Rotation matrix R(q), body to world, row-major. */
void fq_rotation(const fq_real q[4], fq_real R[9])
{
  const fq_real t0 = q[2];
  const fq_real t1 = (t0 * t0);
  const fq_real t2 = (t1 + t1);
  const fq_real t3 = q[3];
  const fq_real t4 = (t3 * t3);
  const fq_real t5 = (t4 + t4);
  const fq_real t6 = ((-FQ_C(1.0)) + t5);
  const fq_real t7 = (t2 + t6);
  const fq_real t8 = (-t7);
  const fq_real t9 = q[1];
  const fq_real t10 = (t9 * t0);
  const fq_real t11 = (t10 + t10);
  const fq_real t12 = q[0];
  const fq_real t13 = (t12 + t12);
  const fq_real t14 = (t13 * t3);
  const fq_real t15 = (t11 - t14);
  const fq_real t16 = (t13 * t0);
  const fq_real t17 = (t9 + t9);
  const fq_real t18 = (t17 * t3);
  const fq_real t19 = (t16 + t18);
  const fq_real t20 = (t17 * t0);
  const fq_real t21 = (t14 + t20);
  const fq_real t22 = (t9 * t9);
  const fq_real t23 = (t22 + t22);
  const fq_real t24 = (t6 + t23);
  const fq_real t25 = (-t24);
  const fq_real t26 = (t0 * t3);
  const fq_real t27 = (t26 + t26);
  const fq_real t28 = (t13 * t9);
  const fq_real t29 = (t27 - t28);
  const fq_real t30 = (t9 * t3);
  const fq_real t31 = (t30 + t30);
  const fq_real t32 = (t31 - t16);
  const fq_real t33 = (t28 + t27);
  const fq_real t34 = (FQ_C(1.0) - t2);
  const fq_real t35 = (t34 - t23);
  R[0] = t8;
  R[1] = t15;
  R[2] = t19;
  R[3] = t21;
  R[4] = t25;
  R[5] = t29;
  R[6] = t32;
  R[7] = t33;
  R[8] = t35;
}
