/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (27); fq_app_motors.c, design note 'Motor effectiveness' from symbolic.steps.motor_gain_update. Operations: 86.
 */

#include "fq_steps.h"

/* One step of each motor's effectiveness estimate from the torque the body-frame attitude integrator holds, through the firmware's motor mixing; normalised to a mean of 1. */
FQ_STEP_LINKAGE void fq_motor_gain_step(const fq_params_t *p, const fq_real int_q[3], fq_real thrust, const fq_real eta[4], fq_real on, fq_real arm, fq_real t2t, fq_real tau, fq_real eta_next[4])
{
  const int t0 = (FQ_C(0.5) < on);
  const fq_real t1 = eta[0];
  const fq_real t2 = p->dt_pos;
  const fq_real t3 = (t2 + tau);
  const fq_real t4 = (t2 / t3);
  const fq_real t5 = int_q[0];
  const fq_real t6 = p->J[0];
  const fq_real t7 = (t5 * t6);
  const fq_real t8 = p->ki_q[0];
  const fq_real t9 = (t7 * t8);
  const fq_real t10 = (t9 + t9);
  const fq_real t11 = (FQ_C(0.7071067811865476) * arm);
  const fq_real r_t11 = FQ_C(1.0) / t11;
  const fq_real t12 = (t10 * r_t11);
  const fq_real t13 = int_q[1];
  const fq_real t14 = p->J[1];
  const fq_real t15 = (t13 * t14);
  const fq_real t16 = p->ki_q[1];
  const fq_real t17 = (t15 * t16);
  const fq_real t18 = (t17 + t17);
  const fq_real t19 = (t18 * r_t11);
  const fq_real t20 = (t12 + t19);
  const fq_real t21 = int_q[2];
  const fq_real t22 = p->J[2];
  const fq_real t23 = (t21 * t22);
  const fq_real t24 = p->ki_q[2];
  const fq_real t25 = (t23 * t24);
  const fq_real t26 = (t25 + t25);
  const fq_real t27 = (t26 / t2t);
  const fq_real t28 = (t20 + t27);
  const fq_real t29 = p->thrust_ground;
  const fq_real t30 = ((t29 > thrust) ? t29 : thrust);
  const fq_real r_t30 = FQ_C(1.0) / t30;
  const fq_real t31 = (t28 * r_t30);
  const fq_real t32 = (-t31);
  const fq_real t33 = ((FQ_C(0.5) < t32) ? FQ_C(0.5) : t32);
  const fq_real t34 = (((-FQ_C(0.5)) > t33) ? (-FQ_C(0.5)) : t33);
  const fq_real t35 = (FQ_C(1.0) + t34);
  const fq_real t36 = (FQ_C(1.0) / t35);
  const fq_real t37 = (t19 + t27);
  const fq_real t38 = (t37 - t12);
  const fq_real t39 = (t38 * r_t30);
  const fq_real t40 = ((FQ_C(0.5) < t39) ? FQ_C(0.5) : t39);
  const fq_real t41 = (((-FQ_C(0.5)) > t40) ? (-FQ_C(0.5)) : t40);
  const fq_real t42 = (FQ_C(1.0) + t41);
  const fq_real t43 = (FQ_C(1.0) / t42);
  const fq_real t44 = (t36 + t43);
  const fq_real t45 = (t20 - t27);
  const fq_real t46 = (t45 * r_t30);
  const fq_real t47 = ((FQ_C(0.5) < t46) ? FQ_C(0.5) : t46);
  const fq_real t48 = (((-FQ_C(0.5)) > t47) ? (-FQ_C(0.5)) : t47);
  const fq_real t49 = (FQ_C(1.0) + t48);
  const fq_real t50 = (FQ_C(1.0) / t49);
  const fq_real t51 = (t44 + t50);
  const fq_real t52 = (t12 + t27);
  const fq_real t53 = (t52 - t19);
  const fq_real t54 = (t53 * r_t30);
  const fq_real t55 = ((FQ_C(0.5) < t54) ? FQ_C(0.5) : t54);
  const fq_real t56 = (((-FQ_C(0.5)) > t55) ? (-FQ_C(0.5)) : t55);
  const fq_real t57 = (FQ_C(1.0) + t56);
  const fq_real t58 = (FQ_C(1.0) / t57);
  const fq_real t59 = (t51 + t58);
  const fq_real t60 = (FQ_C(4.0) / t59);
  const fq_real t61 = (t60 / t35);
  const fq_real t62 = (t61 - t1);
  const fq_real t63 = (t4 * t62);
  const fq_real t64 = (t1 + t63);
  const fq_real t65 = ((FQ_C(1.5) < t64) ? FQ_C(1.5) : t64);
  const fq_real t66 = ((FQ_C(0.5) > t65) ? FQ_C(0.5) : t65);
  const fq_real t67 = (t0 ? t66 : t1);
  const fq_real t68 = eta[1];
  const fq_real t69 = (t60 / t42);
  const fq_real t70 = (t69 - t68);
  const fq_real t71 = (t4 * t70);
  const fq_real t72 = (t68 + t71);
  const fq_real t73 = ((FQ_C(1.5) < t72) ? FQ_C(1.5) : t72);
  const fq_real t74 = ((FQ_C(0.5) > t73) ? FQ_C(0.5) : t73);
  const fq_real t75 = (t0 ? t74 : t68);
  const fq_real t76 = eta[2];
  const fq_real t77 = (t60 / t49);
  const fq_real t78 = (t77 - t76);
  const fq_real t79 = (t4 * t78);
  const fq_real t80 = (t76 + t79);
  const fq_real t81 = ((FQ_C(1.5) < t80) ? FQ_C(1.5) : t80);
  const fq_real t82 = ((FQ_C(0.5) > t81) ? FQ_C(0.5) : t81);
  const fq_real t83 = (t0 ? t82 : t76);
  const fq_real t84 = eta[3];
  const fq_real t85 = (t60 / t57);
  const fq_real t86 = (t85 - t84);
  const fq_real t87 = (t4 * t86);
  const fq_real t88 = (t84 + t87);
  const fq_real t89 = ((FQ_C(1.5) < t88) ? FQ_C(1.5) : t88);
  const fq_real t90 = ((FQ_C(0.5) > t89) ? FQ_C(0.5) : t89);
  const fq_real t91 = (t0 ? t90 : t84);
  eta_next[0] = t67;
  eta_next[1] = t75;
  eta_next[2] = t83;
  eta_next[3] = t91;
}
