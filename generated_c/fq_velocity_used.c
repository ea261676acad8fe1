/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (19)-(20) read it; fq_app_velocity.c, design note 'Velocity from the position' from symbolic.steps.velocity_used. Operations: 42.
 */

#include "fq_steps.h"

/* The velocity the position law reads: the state estimate's plus the part of its inconsistency that stands out of its noise. */
FQ_STEP_LINKAGE void fq_velocity_used(const fq_velocity_set_t *c, const fq_velocity_t *x, const fq_real vel[3], fq_real vel_used[3])
{
  const fq_real t0 = vel[0];
  const fq_real t1 = c->bw;
  const fq_real t2 = c->dt;
  const fq_real t3 = (t1 * t2);
  const fq_real t4 = (FQ_C(1.0) + t3);
  const fq_real t5 = (t3 / t4);
  const fq_real t6 = x->var;
  const fq_real t7 = (t5 * t6);
  const fq_real t8 = c->k;
  const fq_real t9 = (t8 * t8);
  const fq_real t10 = (t7 * t9);
  const fq_real t11 = (FQ_C(2.0) - t5);
  const fq_real t12 = (t10 / t11);
  const fq_real t13 = x->corr[0];
  const fq_real t14 = (t13 * t13);
  const int t15 = (t12 < t14);
  const int t16 = (FQ_C(0.0) < t13);
  const fq_real t17 = FQ_SQRT(t12);
  const fq_real t18 = (t13 - t17);
  const fq_real t19 = (t17 + t13);
  const fq_real t20 = (t16 ? t18 : t19);
  const fq_real t21 = (t15 ? t20 : FQ_C(0.0));
  const fq_real t22 = (t0 + t21);
  const fq_real t23 = vel[1];
  const fq_real t24 = x->corr[1];
  const fq_real t25 = (t24 * t24);
  const int t26 = (t12 < t25);
  const int t27 = (FQ_C(0.0) < t24);
  const fq_real t28 = (t24 - t17);
  const fq_real t29 = (t17 + t24);
  const fq_real t30 = (t27 ? t28 : t29);
  const fq_real t31 = (t26 ? t30 : FQ_C(0.0));
  const fq_real t32 = (t23 + t31);
  const fq_real t33 = vel[2];
  const fq_real t34 = x->corr[2];
  const fq_real t35 = (t34 * t34);
  const int t36 = (t12 < t35);
  const int t37 = (FQ_C(0.0) < t34);
  const fq_real t38 = (t34 - t17);
  const fq_real t39 = (t17 + t34);
  const fq_real t40 = (t37 ? t38 : t39);
  const fq_real t41 = (t36 ? t40 : FQ_C(0.0));
  const fq_real t42 = (t33 + t41);
  vel_used[0] = t22;
  vel_used[1] = t32;
  vel_used[2] = t42;
}
