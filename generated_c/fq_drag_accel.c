/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (30) / m from symbolic.dynamics.drag_acceleration. Operations: 13.
 */

#include "flatquat.h"

/* Drag acceleration -k |v| v, k = rho C_D A / (2 m) (feed-forward, beyond the paper). */
void fq_drag_accel(const fq_real vel[3], fq_real k_drag, fq_real acc[3])
{
  const fq_real t0 = vel[0];
  const fq_real t1 = (t0 * t0);
  const fq_real t2 = vel[1];
  const fq_real t3 = (t2 * t2);
  const fq_real t4 = (t1 + t3);
  const fq_real t5 = vel[2];
  const fq_real t6 = (t5 * t5);
  const fq_real t7 = (t4 + t6);
  const fq_real t8 = FQ_SQRT(t7);
  const fq_real t9 = (k_drag * t8);
  const fq_real t10 = (t9 * t0);
  const fq_real t11 = (-t10);
  const fq_real t12 = (t9 * t2);
  const fq_real t13 = (-t12);
  const fq_real t14 = (t9 * t5);
  const fq_real t15 = (-t14);
  acc[0] = t11;
  acc[1] = t13;
  acc[2] = t15;
}
