/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (26)-(27) from symbolic.control.ctc_torque (= ctc_torque_literal, proven). Operations: 117.
 */

#include "flatquat.h"

/* Computed-torque attitude law; qv_dot = Q^-1 omega from the measured body rate. */
int fq_ctc_torque(const fq_real qv[3], const fq_real omega[3], const fq_real qv_ref[3], const fq_real qv_ref_dot[3], const fq_real qv_ref_ddot[3], const fq_real int_err[3], const fq_real kp[3], const fq_real kd[3], const fq_real ki[3], const fq_real J[3], fq_real tau[3])
{
  const fq_real t0 = omega[1];
  const fq_real t1 = omega[2];
  const fq_real t2 = (t0 * t1);
  const fq_real t3 = J[2];
  const fq_real t4 = (t2 * t3);
  const fq_real t5 = J[0];
  const fq_real t6 = qv[0];
  const fq_real t7 = (FQ_C(0.5) * t6);
  const fq_real t8 = omega[0];
  const fq_real t9 = (t8 * t8);
  const fq_real t10 = (t0 * t0);
  const fq_real t11 = (t9 + t10);
  const fq_real t12 = (t1 * t1);
  const fq_real t13 = (t11 + t12);
  const fq_real t14 = (t6 * t6);
  const fq_real t15 = qv[1];
  const fq_real t16 = (t15 * t15);
  const fq_real t17 = (t14 + t16);
  const fq_real t18 = qv[2];
  const fq_real t19 = (t18 * t18);
  const fq_real t20 = (t17 + t19);
  const fq_real t21 = (FQ_C(1.0) - t20);
  const fq_real t22 = FQ_SQRT(t21);
  const fq_real t23 = (t13 / t22);
  const fq_real t24 = (t7 * t23);
  const fq_real t25 = qv_ref_ddot[1];
  const fq_real t26 = int_err[1];
  const fq_real t27 = ki[1];
  const fq_real t28 = (t26 * t27);
  const fq_real t29 = (t25 + t28);
  const fq_real t30 = kd[1];
  const fq_real t31 = qv_ref_dot[1];
  const fq_real t32 = (t1 * t6);
  const fq_real t33 = (FQ_C(0.5) * t32);
  const fq_real t34 = (t31 + t33);
  const fq_real t35 = (FQ_C(0.5) * t8);
  const fq_real t36 = (t35 * t18);
  const fq_real t37 = (t34 - t36);
  const fq_real t38 = (FQ_C(0.5) * t22);
  const fq_real t39 = (t38 * t0);
  const fq_real t40 = (t37 - t39);
  const fq_real t41 = (t30 * t40);
  const fq_real t42 = (t29 + t41);
  const fq_real t43 = kp[1];
  const fq_real t44 = qv_ref[1];
  const fq_real t45 = (t44 - t15);
  const fq_real t46 = (t43 * t45);
  const fq_real t47 = (t42 + t46);
  const fq_real t48 = (t18 + t18);
  const fq_real t49 = (t47 * t48);
  const fq_real t50 = (t24 + t49);
  const fq_real t51 = qv_ref_ddot[0];
  const fq_real t52 = int_err[0];
  const fq_real t53 = ki[0];
  const fq_real t54 = (t52 * t53);
  const fq_real t55 = (t51 + t54);
  const fq_real t56 = kd[0];
  const fq_real t57 = qv_ref_dot[0];
  const fq_real t58 = (t0 * t18);
  const fq_real t59 = (FQ_C(0.5) * t58);
  const fq_real t60 = (t57 + t59);
  const fq_real t61 = (FQ_C(0.5) * t15);
  const fq_real t62 = (t61 * t1);
  const fq_real t63 = (t60 - t62);
  const fq_real t64 = (t22 * t35);
  const fq_real t65 = (t63 - t64);
  const fq_real t66 = (t56 * t65);
  const fq_real t67 = (t55 + t66);
  const fq_real t68 = kp[0];
  const fq_real t69 = qv_ref[0];
  const fq_real t70 = (t69 - t6);
  const fq_real t71 = (t68 * t70);
  const fq_real t72 = (t67 + t71);
  const fq_real t73 = (t22 + t22);
  const fq_real t74 = (t72 * t73);
  const fq_real t75 = (t50 + t74);
  const fq_real t76 = (t6 + t6);
  const fq_real t77 = (t47 * t15);
  const fq_real t78 = (t72 * t6);
  const fq_real t79 = (t77 + t78);
  const fq_real t80 = qv_ref_ddot[2];
  const fq_real t81 = int_err[2];
  const fq_real t82 = ki[2];
  const fq_real t83 = (t81 * t82);
  const fq_real t84 = (t80 + t83);
  const fq_real t85 = kd[2];
  const fq_real t86 = qv_ref_dot[2];
  const fq_real t87 = (t35 * t15);
  const fq_real t88 = (t86 + t87);
  const fq_real t89 = (t7 * t0);
  const fq_real t90 = (t88 - t89);
  const fq_real t91 = (t38 * t1);
  const fq_real t92 = (t90 - t91);
  const fq_real t93 = (t85 * t92);
  const fq_real t94 = (t84 + t93);
  const fq_real t95 = kp[2];
  const fq_real t96 = qv_ref[2];
  const fq_real t97 = (t96 - t18);
  const fq_real t98 = (t95 * t97);
  const fq_real t99 = (t94 + t98);
  const fq_real t100 = (t99 * t18);
  const fq_real t101 = (t79 + t100);
  const fq_real t102 = (t101 / t22);
  const fq_real t103 = (t76 * t102);
  const fq_real t104 = (t75 + t103);
  const fq_real t105 = (t99 + t99);
  const fq_real t106 = (t105 * t15);
  const fq_real t107 = (t104 - t106);
  const fq_real t108 = (t5 * t107);
  const fq_real t109 = (t4 + t108);
  const fq_real t110 = J[1];
  const fq_real t111 = (t2 * t110);
  const fq_real t112 = (t109 - t111);
  const fq_real t113 = (t8 * t1);
  const fq_real t114 = (t113 * t5);
  const fq_real t115 = (t47 * t73);
  const fq_real t116 = (t61 * t23);
  const fq_real t117 = (t115 + t116);
  const fq_real t118 = (t15 + t15);
  const fq_real t119 = (t102 * t118);
  const fq_real t120 = (t117 + t119);
  const fq_real t121 = (t105 * t6);
  const fq_real t122 = (t120 + t121);
  const fq_real t123 = (t48 * t72);
  const fq_real t124 = (t122 - t123);
  const fq_real t125 = (t110 * t124);
  const fq_real t126 = (t114 + t125);
  const fq_real t127 = (t113 * t3);
  const fq_real t128 = (t126 - t127);
  const fq_real t129 = (t8 * t0);
  const fq_real t130 = (t129 * t110);
  const fq_real t131 = (t48 * t102);
  const fq_real t132 = (t72 * t118);
  const fq_real t133 = (t131 + t132);
  const fq_real t134 = (t22 * t105);
  const fq_real t135 = (t133 + t134);
  const fq_real t136 = (t23 * t18);
  const fq_real t137 = (FQ_C(0.5) * t136);
  const fq_real t138 = (t135 + t137);
  const fq_real t139 = (t47 * t76);
  const fq_real t140 = (t138 - t139);
  const fq_real t141 = (t3 * t140);
  const fq_real t142 = (t130 + t141);
  const fq_real t143 = (t129 * t5);
  const fq_real t144 = (t142 - t143);
  const fq_real t145 = ((FQ_C(0.999999) < t20) ? FQ_C(1.0) : FQ_C(0.0));
  const fq_real t146 = ((t145 != FQ_C(0.0)) ? FQ_C(8.0) : FQ_C(0.0));
  int flag = (int)t146;
  if (flag == 0) {
    /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
       inside the domain that can only come from a non-finite input. */
    const fq_real finite_probe = (t112 + t128 + t144) * FQ_C(0.0);
    if (finite_probe != finite_probe) {
      flag = FQ_FLAG_NONFINITE;
    }
  }
  if (flag != 0) {
    tau[0] = FQ_C(0.0);
    tau[1] = FQ_C(0.0);
    tau[2] = FQ_C(0.0);
  } else {
    tau[0] = t112;
    tau[1] = t128;
    tau[2] = t144;
  }
  return flag;
}
