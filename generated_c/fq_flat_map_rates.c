/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements d/dt of (A.5)-(A.8) from symbolic.flat.flat_map_rates (second-order jets through the flat maps). Operations: 162.
 */

#include "flatquat.h"

/* Exact first and second time derivatives of the reference vector part qv_r = [q1, q2, q3] of (16). */
int fq_flat_map_rates(const fq_real acc[3], const fq_real acc_dot[3], const fq_real acc_ddot[3], fq_real q3, fq_real q3_dot, fq_real q3_ddot, fq_real g, fq_real qv_dot[3], fq_real qv_ddot[3])
{
  const fq_real t0 = acc[0];
  const fq_real t1 = (t0 * q3_dot);
  const fq_real t2 = acc_dot[0];
  const fq_real t3 = (t2 * q3);
  const fq_real t4 = (t1 + t3);
  const fq_real t5 = acc[2];
  const fq_real t6 = (t5 + g);
  const fq_real t7 = (t6 * t6);
  const fq_real t8 = (t0 * t0);
  const fq_real t9 = acc[1];
  const fq_real t10 = (t9 * t9);
  const fq_real t11 = (t8 + t10);
  const fq_real t12 = (t7 + t11);
  const fq_real t13 = FQ_SQRT(t12);
  const fq_real r_t13 = FQ_C(1.0) / t13;
  const fq_real t14 = (t6 * r_t13);
  const fq_real t15 = (q3 * q3);
  const fq_real t16 = (t15 + t15);
  const fq_real t17 = (t14 - t16);
  const fq_real t18 = (FQ_C(1.0) + t17);
  const fq_real t19 = FQ_SQRT(t18);
  const fq_real t20 = (FQ_C(0.7071067811865476) * t19);
  const fq_real t21 = acc_dot[1];
  const fq_real t22 = (t20 * t21);
  const fq_real t23 = acc_dot[2];
  const fq_real t24 = (t23 * r_t13);
  const fq_real t25 = (t6 * t23);
  const fq_real t26 = (t25 + t25);
  const fq_real t27 = (t0 * t2);
  const fq_real t28 = (t27 + t27);
  const fq_real t29 = (t9 * t21);
  const fq_real t30 = (t29 + t29);
  const fq_real t31 = (t28 + t30);
  const fq_real t32 = (t26 + t31);
  const fq_real t33 = (FQ_C(0.5) * r_t13);
  const fq_real t34 = (t32 * t33);
  const fq_real t35 = (r_t13 * r_t13);
  const fq_real t36 = (t34 * t35);
  const fq_real t37 = (t6 * t36);
  const fq_real t38 = (t24 - t37);
  const fq_real t39 = (q3 * q3_dot);
  const fq_real t40 = (FQ_C(4.0) * t39);
  const fq_real t41 = (t38 - t40);
  const fq_real t42 = (FQ_C(0.5) / t19);
  const fq_real t43 = (t41 * t42);
  const fq_real t44 = (FQ_C(0.7071067811865476) * t43);
  const fq_real t45 = (t44 * t9);
  const fq_real t46 = (t22 + t45);
  const fq_real t47 = (t4 - t46);
  const fq_real t48 = (t6 + t13);
  const fq_real r_t48 = FQ_C(1.0) / t48;
  const fq_real t49 = (t47 * r_t48);
  const fq_real t50 = (t34 + t23);
  const fq_real t51 = (r_t48 * r_t48);
  const fq_real t52 = (t50 * t51);
  const fq_real t53 = (t0 * q3);
  const fq_real t54 = (t20 * t9);
  const fq_real t55 = (t53 - t54);
  const fq_real t56 = (t52 * t55);
  const fq_real t57 = (t49 - t56);
  const fq_real t58 = (t20 * t2);
  const fq_real t59 = (t44 * t0);
  const fq_real t60 = (t58 + t59);
  const fq_real t61 = (t9 * q3_dot);
  const fq_real t62 = (t21 * q3);
  const fq_real t63 = (t61 + t62);
  const fq_real t64 = (t60 + t63);
  const fq_real t65 = (t64 * r_t48);
  const fq_real t66 = (t20 * t0);
  const fq_real t67 = (t9 * q3);
  const fq_real t68 = (t66 + t67);
  const fq_real t69 = (t52 * t68);
  const fq_real t70 = (t65 - t69);
  const fq_real t71 = (t0 * q3_ddot);
  const fq_real t72 = acc_ddot[0];
  const fq_real t73 = (t72 * q3);
  const fq_real t74 = (t71 + t73);
  const fq_real t75 = (t2 * q3_dot);
  const fq_real t76 = (t75 + t75);
  const fq_real t77 = (t74 + t76);
  const fq_real t78 = acc_ddot[1];
  const fq_real t79 = (t20 * t78);
  const fq_real t80 = acc_ddot[2];
  const fq_real t81 = (t80 * r_t13);
  const fq_real t82 = (t23 * t23);
  const fq_real t83 = (t82 + t82);
  const fq_real t84 = (t6 * t80);
  const fq_real t85 = (t84 + t84);
  const fq_real t86 = (t83 + t85);
  const fq_real t87 = (t2 * t2);
  const fq_real t88 = (t87 + t87);
  const fq_real t89 = (t0 * t72);
  const fq_real t90 = (t89 + t89);
  const fq_real t91 = (t88 + t90);
  const fq_real t92 = (t21 * t21);
  const fq_real t93 = (t92 + t92);
  const fq_real t94 = (t9 * t78);
  const fq_real t95 = (t94 + t94);
  const fq_real t96 = (t93 + t95);
  const fq_real t97 = (t91 + t96);
  const fq_real t98 = (t86 + t97);
  const fq_real t99 = (t34 * t34);
  const fq_real t100 = ((-FQ_C(2.0)) * t99);
  const fq_real t101 = (t98 + t100);
  const fq_real t102 = (t33 * t101);
  const fq_real t103 = (t102 * r_t13);
  const fq_real t104 = (t34 * t36);
  const fq_real t105 = ((-FQ_C(2.0)) * t104);
  const fq_real t106 = (t103 + t105);
  const fq_real t107 = (t106 * r_t13);
  const fq_real t108 = (t6 * t107);
  const fq_real t109 = (t81 - t108);
  const fq_real t110 = (t36 * t23);
  const fq_real t111 = (-t110);
  const fq_real t112 = (t111 + t111);
  const fq_real t113 = (t109 + t112);
  const fq_real t114 = (q3_dot * q3_dot);
  const fq_real t115 = (t114 + t114);
  const fq_real t116 = (q3 * q3_ddot);
  const fq_real t117 = (t116 + t116);
  const fq_real t118 = (t115 + t117);
  const fq_real t119 = (t118 + t118);
  const fq_real t120 = (t113 - t119);
  const fq_real t121 = (t43 * t43);
  const fq_real t122 = ((-FQ_C(2.0)) * t121);
  const fq_real t123 = (t120 + t122);
  const fq_real t124 = (t42 * t123);
  const fq_real t125 = (FQ_C(0.7071067811865476) * t124);
  const fq_real t126 = (t125 * t9);
  const fq_real t127 = (t79 + t126);
  const fq_real t128 = (t44 * t21);
  const fq_real t129 = (t128 + t128);
  const fq_real t130 = (t127 + t129);
  const fq_real t131 = (t77 - t130);
  const fq_real t132 = (t131 * r_t48);
  const fq_real t133 = (t102 + t80);
  const fq_real t134 = (t133 * r_t48);
  const fq_real t135 = (t50 * t52);
  const fq_real t136 = ((-FQ_C(2.0)) * t135);
  const fq_real t137 = (t134 + t136);
  const fq_real t138 = (t137 * r_t48);
  const fq_real t139 = (t138 * t55);
  const fq_real t140 = (t132 - t139);
  const fq_real t141 = (t52 * t47);
  const fq_real t142 = (-t141);
  const fq_real t143 = (t142 + t142);
  const fq_real t144 = (t140 + t143);
  const fq_real t145 = (t20 * t72);
  const fq_real t146 = (t125 * t0);
  const fq_real t147 = (t145 + t146);
  const fq_real t148 = (t44 * t2);
  const fq_real t149 = (t148 + t148);
  const fq_real t150 = (t147 + t149);
  const fq_real t151 = (t9 * q3_ddot);
  const fq_real t152 = (t78 * q3);
  const fq_real t153 = (t151 + t152);
  const fq_real t154 = (t21 * q3_dot);
  const fq_real t155 = (t154 + t154);
  const fq_real t156 = (t153 + t155);
  const fq_real t157 = (t150 + t156);
  const fq_real t158 = (t157 * r_t48);
  const fq_real t159 = (t138 * t68);
  const fq_real t160 = (t158 - t159);
  const fq_real t161 = (t52 * t64);
  const fq_real t162 = (-t161);
  const fq_real t163 = (t162 + t162);
  const fq_real t164 = (t160 + t163);
  const fq_real t165 = (FQ_C(1e-06) * t13);
  const fq_real t166 = (FQ_C(1e-06) + t15);
  const fq_real t167 = (t13 * t166);
  const fq_real t168 = (t167 + t167);
  /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
     inside the domain that can only come from a non-finite input. */
  const fq_real finite_probe = (t57 + t70 + q3_dot + t144 + t164 + q3_ddot) * FQ_C(0.0);
  if (!((t12 + finite_probe) >= FQ_C(1e-06)) || !(t48 >= t165) || !(t48 >= t168)) {
    int flag = 0;
    if (t12 < FQ_C(1e-06)) {
      flag |= FQ_FLAG_FREEFALL;
    }
    if (t48 < t165) {
      flag |= FQ_FLAG_DOWNWARD;
    }
    if (t48 < t168) {
      flag |= FQ_FLAG_Q3;
    }
    if (flag == 0) {
      flag = FQ_FLAG_NONFINITE;
    }
    qv_dot[0] = FQ_C(0.0);
    qv_dot[1] = FQ_C(0.0);
    qv_dot[2] = FQ_C(0.0);
    qv_ddot[0] = FQ_C(0.0);
    qv_ddot[1] = FQ_C(0.0);
    qv_ddot[2] = FQ_C(0.0);
    return flag;
  }
  qv_dot[0] = t57;
  qv_dot[1] = t70;
  qv_dot[2] = q3_dot;
  qv_ddot[0] = t144;
  qv_ddot[1] = t164;
  qv_ddot[2] = q3_ddot;
  return FQ_OK;
}
