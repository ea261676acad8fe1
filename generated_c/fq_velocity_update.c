/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements fq_app_velocity.c, design note 'Velocity from the position' from symbolic.steps.velocity_update. Operations: 58.
 */

#include "fq_steps.h"

/* The velocity correction's next state: the state estimate's inconsistency with its own position's rate, low-passed, and the variance of its innovation. */
FQ_STEP_LINKAGE void fq_velocity_update(const fq_measurement_t *m, const fq_velocity_set_t *c, fq_real n, const fq_velocity_t *x, fq_velocity_t *x_next, fq_real *n_next)
{
  const fq_real t0 = x->corr[0];
  const fq_real t1 = c->bw;
  const fq_real t2 = c->dt;
  const fq_real t3 = (t1 * t2);
  const fq_real t4 = (FQ_C(1.0) + t3);
  const fq_real t5 = (t3 / t4);
  const fq_real t6 = c->corr_max;
  const fq_real t7 = (-t6);
  const fq_real t8 = m->pos[0];
  const fq_real t9 = x->pos_prev[0];
  const fq_real t10 = (t8 - t9);
  const fq_real r_t2 = FQ_C(1.0) / t2;
  const fq_real t11 = (t10 * r_t2);
  const fq_real t12 = m->vel[0];
  const fq_real t13 = (t11 - t12);
  const fq_real t14 = m->acc[0];
  const fq_real t15 = (t2 * t14);
  const fq_real t16 = (FQ_C(0.5) * t15);
  const fq_real t17 = (t13 + t16);
  const fq_real t18 = ((t17 < t6) ? t17 : t6);
  const fq_real t19 = ((t7 > t18) ? t7 : t18);
  const fq_real t20 = (t19 - t0);
  const fq_real t21 = (t5 * t20);
  const fq_real t22 = (t0 + t21);
  const fq_real t23 = x->corr[1];
  const fq_real t24 = m->pos[1];
  const fq_real t25 = x->pos_prev[1];
  const fq_real t26 = (t24 - t25);
  const fq_real t27 = (t26 * r_t2);
  const fq_real t28 = m->vel[1];
  const fq_real t29 = (t27 - t28);
  const fq_real t30 = m->acc[1];
  const fq_real t31 = (t2 * t30);
  const fq_real t32 = (FQ_C(0.5) * t31);
  const fq_real t33 = (t29 + t32);
  const fq_real t34 = ((t33 < t6) ? t33 : t6);
  const fq_real t35 = ((t7 > t34) ? t7 : t34);
  const fq_real t36 = (t35 - t23);
  const fq_real t37 = (t5 * t36);
  const fq_real t38 = (t23 + t37);
  const fq_real t39 = x->corr[2];
  const fq_real t40 = m->pos[2];
  const fq_real t41 = x->pos_prev[2];
  const fq_real t42 = (t40 - t41);
  const fq_real t43 = (t42 * r_t2);
  const fq_real t44 = m->vel[2];
  const fq_real t45 = (t43 - t44);
  const fq_real t46 = m->acc[2];
  const fq_real t47 = (t2 * t46);
  const fq_real t48 = (FQ_C(0.5) * t47);
  const fq_real t49 = (t45 + t48);
  const fq_real t50 = ((t49 < t6) ? t49 : t6);
  const fq_real t51 = ((t7 > t50) ? t7 : t50);
  const fq_real t52 = (t51 - t39);
  const fq_real t53 = (t5 * t52);
  const fq_real t54 = (t39 + t53);
  const fq_real t55 = x->var;
  const fq_real t56 = c->var_tau;
  const fq_real t57 = (t2 + t56);
  const fq_real t58 = (t2 / t57);
  const fq_real t59 = (FQ_C(1.0) + n);
  const fq_real t60 = (FQ_C(1.0) / t59);
  const fq_real t61 = ((t58 > t60) ? t58 : t60);
  const fq_real t62 = (t36 * t36);
  const fq_real t63 = (FQ_C(0.3333333333333333) * t62);
  const fq_real t64 = (t63 - t55);
  const fq_real t65 = (t52 * t52);
  const fq_real t66 = (FQ_C(0.3333333333333333) * t65);
  const fq_real t67 = (t64 + t66);
  const fq_real t68 = (t20 * t20);
  const fq_real t69 = (FQ_C(0.3333333333333333) * t68);
  const fq_real t70 = (t67 + t69);
  const fq_real t71 = (t61 * t70);
  const fq_real t72 = (t55 + t71);
  const int t73 = (t58 < t60);
  const fq_real t74 = (t73 ? t59 : n);
  x_next->corr[0] = t22;
  x_next->corr[1] = t38;
  x_next->corr[2] = t54;
  x_next->var = t72;
  x_next->pos_prev[0] = t8;
  x_next->pos_prev[1] = t24;
  x_next->pos_prev[2] = t40;
  *n_next = t74;
}
