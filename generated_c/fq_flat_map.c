/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (16)-(17), (A.3), (A.5), (A.7), (A.8a) from symbolic.flat.flat_map, symbolic.flat.domain_flags. Operations: 28.
 */

#include "flatquat.h"

/* Reference quaternion and thrust from the commanded acceleration (gravity not included) and q3. */
int fq_flat_map(const fq_real acc[3], fq_real q3, fq_real mass, fq_real g, fq_real q[4], fq_real *thrust)
{
  const fq_real t0 = (q3 * q3);
  const fq_real t1 = ((-FQ_C(2.0)) * t0);
  const fq_real t2 = (FQ_C(1.0) + t1);
  const fq_real t3 = acc[2];
  const fq_real t4 = (t3 + g);
  const fq_real t5 = (t4 * t4);
  const fq_real t6 = acc[0];
  const fq_real t7 = (t6 * t6);
  const fq_real t8 = (t5 + t7);
  const fq_real t9 = acc[1];
  const fq_real t10 = (t9 * t9);
  const fq_real t11 = (t8 + t10);
  const fq_real t12 = FQ_SQRT(t11);
  const fq_real t13 = (t4 / t12);
  const fq_real t14 = (t2 + t13);
  const fq_real t15 = FQ_SQRT(t14);
  const fq_real t16 = (FQ_C(0.7071067811865476) * t15);
  const fq_real t17 = (t6 * q3);
  const fq_real t18 = (t16 * t9);
  const fq_real t19 = (t17 - t18);
  const fq_real t20 = (t4 + t12);
  const fq_real r_t20 = FQ_C(1.0) / t20;
  const fq_real t21 = (t19 * r_t20);
  const fq_real t22 = (t16 * t6);
  const fq_real t23 = (t9 * q3);
  const fq_real t24 = (t22 + t23);
  const fq_real t25 = (t24 * r_t20);
  const fq_real t26 = (t12 * mass);
  const fq_real t27 = (FQ_C(1e-06) * t12);
  const fq_real t28 = (FQ_C(1e-06) + t0);
  const fq_real t29 = (t12 * t28);
  const fq_real t30 = (t29 + t29);
  /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
     inside the domain that can only come from a non-finite input. */
  const fq_real finite_probe = (t16 + t21 + t25 + q3 + t26) * FQ_C(0.0);
  if (!((t11 + finite_probe) >= FQ_C(1e-06)) || !(t20 >= t27) || !(t20 >= t30)) {
    int flag = 0;
    if (t11 < FQ_C(1e-06)) {
      flag |= FQ_FLAG_FREEFALL;
    }
    if (t20 < t27) {
      flag |= FQ_FLAG_DOWNWARD;
    }
    if (t20 < t30) {
      flag |= FQ_FLAG_Q3;
    }
    if (flag == 0) {
      flag = FQ_FLAG_NONFINITE;
    }
    q[0] = FQ_C(1.0);
    q[1] = FQ_C(0.0);
    q[2] = FQ_C(0.0);
    q[3] = FQ_C(0.0);
    *thrust = FQ_C(0.0);
    return flag;
  }
  q[0] = t16;
  q[1] = t21;
  q[2] = t25;
  q[3] = q3;
  *thrust = t26;
  return FQ_OK;
}
