/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (26)-(27) from symbolic.control.ctc_torque (= ctc_torque_literal, proven). Operations: 108.
 */

#include "flatquat.h"

/* Computed-torque attitude law; qv_dot = Q^-1 omega from the measured body rate. */
int fq_ctc_torque(const fq_real qv[3], const fq_real omega[3], const fq_real qv_ref[3], const fq_real qv_ref_dot[3], const fq_real qv_ref_ddot[3], const fq_real int_err[3], const fq_real kp[3], const fq_real kd[3], const fq_real ki[3], const fq_real J[3], fq_real tau[3])
{
  const fq_real t0 = J[0];
  const fq_real t1 = qv_ref_ddot[0];
  const fq_real t2 = int_err[0];
  const fq_real t3 = ki[0];
  const fq_real t4 = (t2 * t3);
  const fq_real t5 = (t1 + t4);
  const fq_real t6 = kd[0];
  const fq_real t7 = qv_ref_dot[0];
  const fq_real t8 = qv[0];
  const fq_real t9 = (t8 * t8);
  const fq_real t10 = qv[1];
  const fq_real t11 = (t10 * t10);
  const fq_real t12 = (t9 + t11);
  const fq_real t13 = qv[2];
  const fq_real t14 = (t13 * t13);
  const fq_real t15 = (t12 + t14);
  const fq_real t16 = (FQ_C(1.0) - t15);
  const fq_real t17 = FQ_SQRT(t16);
  const fq_real t18 = (FQ_C(0.5) * t17);
  const fq_real t19 = omega[0];
  const fq_real t20 = (t18 * t19);
  const fq_real t21 = omega[2];
  const fq_real t22 = (t21 * t10);
  const fq_real t23 = (FQ_C(0.5) * t22);
  const fq_real t24 = (t20 + t23);
  const fq_real t25 = omega[1];
  const fq_real t26 = (t25 * t13);
  const fq_real t27 = ((-FQ_C(0.5)) * t26);
  const fq_real t28 = (t24 + t27);
  const fq_real t29 = (t7 - t28);
  const fq_real t30 = (t6 * t29);
  const fq_real t31 = (t5 + t30);
  const fq_real t32 = kp[0];
  const fq_real t33 = qv_ref[0];
  const fq_real t34 = (t33 - t8);
  const fq_real t35 = (t32 * t34);
  const fq_real t36 = (t31 + t35);
  const fq_real t37 = (t36 * t8);
  const fq_real t38 = qv_ref_ddot[1];
  const fq_real t39 = int_err[1];
  const fq_real t40 = ki[1];
  const fq_real t41 = (t39 * t40);
  const fq_real t42 = (t38 + t41);
  const fq_real t43 = kd[1];
  const fq_real t44 = qv_ref_dot[1];
  const fq_real t45 = (t18 * t25);
  const fq_real t46 = (t19 * t13);
  const fq_real t47 = (FQ_C(0.5) * t46);
  const fq_real t48 = (t45 + t47);
  const fq_real t49 = (t21 * t8);
  const fq_real t50 = ((-FQ_C(0.5)) * t49);
  const fq_real t51 = (t48 + t50);
  const fq_real t52 = (t44 - t51);
  const fq_real t53 = (t43 * t52);
  const fq_real t54 = (t42 + t53);
  const fq_real t55 = kp[1];
  const fq_real t56 = qv_ref[1];
  const fq_real t57 = (t56 - t10);
  const fq_real t58 = (t55 * t57);
  const fq_real t59 = (t54 + t58);
  const fq_real t60 = (t59 * t10);
  const fq_real t61 = (t37 + t60);
  const fq_real t62 = qv_ref_ddot[2];
  const fq_real t63 = int_err[2];
  const fq_real t64 = ki[2];
  const fq_real t65 = (t63 * t64);
  const fq_real t66 = (t62 + t65);
  const fq_real t67 = kd[2];
  const fq_real t68 = qv_ref_dot[2];
  const fq_real t69 = (t18 * t21);
  const fq_real t70 = (t25 * t8);
  const fq_real t71 = (FQ_C(0.5) * t70);
  const fq_real t72 = (t69 + t71);
  const fq_real t73 = (t19 * t10);
  const fq_real t74 = ((-FQ_C(0.5)) * t73);
  const fq_real t75 = (t72 + t74);
  const fq_real t76 = (t68 - t75);
  const fq_real t77 = (t67 * t76);
  const fq_real t78 = (t66 + t77);
  const fq_real t79 = kp[2];
  const fq_real t80 = qv_ref[2];
  const fq_real t81 = (t80 - t13);
  const fq_real t82 = (t79 * t81);
  const fq_real t83 = (t78 + t82);
  const fq_real t84 = (t83 * t13);
  const fq_real t85 = (t61 + t84);
  const fq_real t86 = (t19 * t19);
  const fq_real t87 = (t25 * t25);
  const fq_real t88 = (t86 + t87);
  const fq_real t89 = (t21 * t21);
  const fq_real t90 = (t88 + t89);
  const fq_real t91 = (FQ_C(0.25) * t90);
  const fq_real t92 = (t85 + t91);
  const fq_real t93 = (t92 / t17);
  const fq_real t94 = (t93 * t8);
  const fq_real t95 = (t17 * t36);
  const fq_real t96 = (t94 + t95);
  const fq_real t97 = (t59 * t13);
  const fq_real t98 = (t96 + t97);
  const fq_real t99 = (t83 * t10);
  const fq_real t100 = (t98 - t99);
  const fq_real t101 = (t0 * t100);
  const fq_real t102 = (t101 + t101);
  const fq_real t103 = (t25 * t21);
  const fq_real t104 = J[2];
  const fq_real t105 = J[1];
  const fq_real t106 = (t104 - t105);
  const fq_real t107 = (t103 * t106);
  const fq_real t108 = (t102 + t107);
  const fq_real t109 = (t93 * t10);
  const fq_real t110 = (t17 * t59);
  const fq_real t111 = (t109 + t110);
  const fq_real t112 = (t83 * t8);
  const fq_real t113 = (t111 + t112);
  const fq_real t114 = (t36 * t13);
  const fq_real t115 = (t113 - t114);
  const fq_real t116 = (t105 * t115);
  const fq_real t117 = (t116 + t116);
  const fq_real t118 = (t19 * t21);
  const fq_real t119 = (t0 - t104);
  const fq_real t120 = (t118 * t119);
  const fq_real t121 = (t117 + t120);
  const fq_real t122 = (t93 * t13);
  const fq_real t123 = (t17 * t83);
  const fq_real t124 = (t122 + t123);
  const fq_real t125 = (t36 * t10);
  const fq_real t126 = (t124 + t125);
  const fq_real t127 = (t59 * t8);
  const fq_real t128 = (t126 - t127);
  const fq_real t129 = (t104 * t128);
  const fq_real t130 = (t129 + t129);
  const fq_real t131 = (t19 * t25);
  const fq_real t132 = (t105 - t0);
  const fq_real t133 = (t131 * t132);
  const fq_real t134 = (t130 + t133);
  const fq_real t135 = (FQ_C(1.0) - t9);
  const fq_real t136 = (t135 - t11);
  const fq_real t137 = (t136 - t14);
  int flag = 0;
  if (t137 < FQ_C(1e-06)) {
    flag |= FQ_FLAG_QV_NORM;
  }
  if (flag == 0) {
    /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
       inside the domain that can only come from a non-finite input. */
    const fq_real finite_probe = (t108 + t121 + t134) * FQ_C(0.0);
    if (finite_probe != finite_probe) {
      flag = FQ_FLAG_NONFINITE;
    }
  }
  if (flag != 0) {
    tau[0] = FQ_C(0.0);
    tau[1] = FQ_C(0.0);
    tau[2] = FQ_C(0.0);
  } else {
    tau[0] = t108;
    tau[1] = t121;
    tau[2] = t134;
  }
  return flag;
}
