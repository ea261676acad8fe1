/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (26)-(27) from symbolic.control.ctc_torque (= ctc_torque_literal, proven). Operations: 104.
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
  const fq_real t18 = omega[0];
  const fq_real t19 = (t17 * t18);
  const fq_real t20 = omega[2];
  const fq_real t21 = (t20 * t10);
  const fq_real t22 = (t19 + t21);
  const fq_real t23 = omega[1];
  const fq_real t24 = (t23 * t13);
  const fq_real t25 = (t22 - t24);
  const fq_real t26 = ((-FQ_C(0.5)) * t25);
  const fq_real t27 = (t7 + t26);
  const fq_real t28 = (t6 * t27);
  const fq_real t29 = (t5 + t28);
  const fq_real t30 = kp[0];
  const fq_real t31 = qv_ref[0];
  const fq_real t32 = (t31 - t8);
  const fq_real t33 = (t30 * t32);
  const fq_real t34 = (t29 + t33);
  const fq_real t35 = (t34 * t8);
  const fq_real t36 = qv_ref_ddot[1];
  const fq_real t37 = int_err[1];
  const fq_real t38 = ki[1];
  const fq_real t39 = (t37 * t38);
  const fq_real t40 = (t36 + t39);
  const fq_real t41 = kd[1];
  const fq_real t42 = qv_ref_dot[1];
  const fq_real t43 = (t17 * t23);
  const fq_real t44 = (t18 * t13);
  const fq_real t45 = (t43 + t44);
  const fq_real t46 = (t20 * t8);
  const fq_real t47 = (t45 - t46);
  const fq_real t48 = ((-FQ_C(0.5)) * t47);
  const fq_real t49 = (t42 + t48);
  const fq_real t50 = (t41 * t49);
  const fq_real t51 = (t40 + t50);
  const fq_real t52 = kp[1];
  const fq_real t53 = qv_ref[1];
  const fq_real t54 = (t53 - t10);
  const fq_real t55 = (t52 * t54);
  const fq_real t56 = (t51 + t55);
  const fq_real t57 = (t56 * t10);
  const fq_real t58 = (t35 + t57);
  const fq_real t59 = qv_ref_ddot[2];
  const fq_real t60 = int_err[2];
  const fq_real t61 = ki[2];
  const fq_real t62 = (t60 * t61);
  const fq_real t63 = (t59 + t62);
  const fq_real t64 = kd[2];
  const fq_real t65 = qv_ref_dot[2];
  const fq_real t66 = (t17 * t20);
  const fq_real t67 = (t23 * t8);
  const fq_real t68 = (t66 + t67);
  const fq_real t69 = (t18 * t10);
  const fq_real t70 = (t68 - t69);
  const fq_real t71 = ((-FQ_C(0.5)) * t70);
  const fq_real t72 = (t65 + t71);
  const fq_real t73 = (t64 * t72);
  const fq_real t74 = (t63 + t73);
  const fq_real t75 = kp[2];
  const fq_real t76 = qv_ref[2];
  const fq_real t77 = (t76 - t13);
  const fq_real t78 = (t75 * t77);
  const fq_real t79 = (t74 + t78);
  const fq_real t80 = (t79 * t13);
  const fq_real t81 = (t58 + t80);
  const fq_real t82 = (t18 * t18);
  const fq_real t83 = (t23 * t23);
  const fq_real t84 = (t82 + t83);
  const fq_real t85 = (t20 * t20);
  const fq_real t86 = (t84 + t85);
  const fq_real t87 = (FQ_C(0.25) * t86);
  const fq_real t88 = (t81 + t87);
  const fq_real t89 = (t88 / t17);
  const fq_real t90 = (t89 * t8);
  const fq_real t91 = (t17 * t34);
  const fq_real t92 = (t90 + t91);
  const fq_real t93 = (t56 * t13);
  const fq_real t94 = (t92 + t93);
  const fq_real t95 = (t79 * t10);
  const fq_real t96 = (t94 - t95);
  const fq_real t97 = (t0 * t96);
  const fq_real t98 = (t97 + t97);
  const fq_real t99 = (t23 * t20);
  const fq_real t100 = J[2];
  const fq_real t101 = J[1];
  const fq_real t102 = (t100 - t101);
  const fq_real t103 = (t99 * t102);
  const fq_real t104 = (t98 + t103);
  const fq_real t105 = (t89 * t10);
  const fq_real t106 = (t17 * t56);
  const fq_real t107 = (t105 + t106);
  const fq_real t108 = (t79 * t8);
  const fq_real t109 = (t107 + t108);
  const fq_real t110 = (t34 * t13);
  const fq_real t111 = (t109 - t110);
  const fq_real t112 = (t101 * t111);
  const fq_real t113 = (t112 + t112);
  const fq_real t114 = (t18 * t20);
  const fq_real t115 = (t0 - t100);
  const fq_real t116 = (t114 * t115);
  const fq_real t117 = (t113 + t116);
  const fq_real t118 = (t89 * t13);
  const fq_real t119 = (t17 * t79);
  const fq_real t120 = (t118 + t119);
  const fq_real t121 = (t34 * t10);
  const fq_real t122 = (t120 + t121);
  const fq_real t123 = (t56 * t8);
  const fq_real t124 = (t122 - t123);
  const fq_real t125 = (t100 * t124);
  const fq_real t126 = (t125 + t125);
  const fq_real t127 = (t18 * t23);
  const fq_real t128 = (t101 - t0);
  const fq_real t129 = (t127 * t128);
  const fq_real t130 = (t126 + t129);
  const fq_real t131 = (FQ_C(1.0) - t9);
  const fq_real t132 = (t131 - t11);
  const fq_real t133 = (t132 - t14);
  /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
     inside the domain that can only come from a non-finite input. */
  const fq_real finite_probe = (t104 + t117 + t130) * FQ_C(0.0);
  if (!((t133 + finite_probe) >= FQ_C(1e-06))) {
    int flag = 0;
    if (t133 < FQ_C(1e-06)) {
      flag |= FQ_FLAG_QV_NORM;
    }
    if (flag == 0) {
      flag = FQ_FLAG_NONFINITE;
    }
    tau[0] = FQ_C(0.0);
    tau[1] = FQ_C(0.0);
    tau[2] = FQ_C(0.0);
    return flag;
  }
  tau[0] = t104;
  tau[1] = t117;
  tau[2] = t130;
  return FQ_OK;
}
