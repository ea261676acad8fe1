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
  const fq_real t35 = r_t13;
  const fq_real t36 = (t35 * t35);
  const fq_real t37 = (t34 * t36);
  const fq_real t38 = (t6 * t37);
  const fq_real t39 = (t24 - t38);
  const fq_real t40 = (q3 * q3_dot);
  const fq_real t41 = (FQ_C(4.0) * t40);
  const fq_real t42 = (t39 - t41);
  const fq_real t43 = (FQ_C(0.5) / t19);
  const fq_real t44 = (t42 * t43);
  const fq_real t45 = (FQ_C(0.7071067811865476) * t44);
  const fq_real t46 = (t45 * t9);
  const fq_real t47 = (t22 + t46);
  const fq_real t48 = (t4 - t47);
  const fq_real t49 = (t6 + t13);
  const fq_real r_t49 = FQ_C(1.0) / t49;
  const fq_real t50 = (t48 * r_t49);
  const fq_real t51 = (t34 + t23);
  const fq_real t52 = r_t49;
  const fq_real t53 = (t52 * t52);
  const fq_real t54 = (t51 * t53);
  const fq_real t55 = (t0 * q3);
  const fq_real t56 = (t20 * t9);
  const fq_real t57 = (t55 - t56);
  const fq_real t58 = (t54 * t57);
  const fq_real t59 = (t50 - t58);
  const fq_real t60 = (t20 * t2);
  const fq_real t61 = (t45 * t0);
  const fq_real t62 = (t60 + t61);
  const fq_real t63 = (t9 * q3_dot);
  const fq_real t64 = (t21 * q3);
  const fq_real t65 = (t63 + t64);
  const fq_real t66 = (t62 + t65);
  const fq_real t67 = (t66 * r_t49);
  const fq_real t68 = (t20 * t0);
  const fq_real t69 = (t9 * q3);
  const fq_real t70 = (t68 + t69);
  const fq_real t71 = (t54 * t70);
  const fq_real t72 = (t67 - t71);
  const fq_real t73 = (t0 * q3_ddot);
  const fq_real t74 = acc_ddot[0];
  const fq_real t75 = (t74 * q3);
  const fq_real t76 = (t73 + t75);
  const fq_real t77 = (t2 * q3_dot);
  const fq_real t78 = (t77 + t77);
  const fq_real t79 = (t76 + t78);
  const fq_real t80 = acc_ddot[1];
  const fq_real t81 = (t20 * t80);
  const fq_real t82 = acc_ddot[2];
  const fq_real t83 = (t82 * r_t13);
  const fq_real t84 = (t23 * t23);
  const fq_real t85 = (t84 + t84);
  const fq_real t86 = (t6 * t82);
  const fq_real t87 = (t86 + t86);
  const fq_real t88 = (t85 + t87);
  const fq_real t89 = (t2 * t2);
  const fq_real t90 = (t89 + t89);
  const fq_real t91 = (t0 * t74);
  const fq_real t92 = (t91 + t91);
  const fq_real t93 = (t90 + t92);
  const fq_real t94 = (t21 * t21);
  const fq_real t95 = (t94 + t94);
  const fq_real t96 = (t9 * t80);
  const fq_real t97 = (t96 + t96);
  const fq_real t98 = (t95 + t97);
  const fq_real t99 = (t93 + t98);
  const fq_real t100 = (t88 + t99);
  const fq_real t101 = (t34 * t34);
  const fq_real t102 = ((-FQ_C(2.0)) * t101);
  const fq_real t103 = (t100 + t102);
  const fq_real t104 = (t33 * t103);
  const fq_real t105 = (t104 * r_t13);
  const fq_real t106 = (t34 * t37);
  const fq_real t107 = ((-FQ_C(2.0)) * t106);
  const fq_real t108 = (t105 + t107);
  const fq_real t109 = (t108 * r_t13);
  const fq_real t110 = (t6 * t109);
  const fq_real t111 = (t83 - t110);
  const fq_real t112 = (t37 * t23);
  const fq_real t113 = (-t112);
  const fq_real t114 = (t113 + t113);
  const fq_real t115 = (t111 + t114);
  const fq_real t116 = (q3_dot * q3_dot);
  const fq_real t117 = (t116 + t116);
  const fq_real t118 = (q3 * q3_ddot);
  const fq_real t119 = (t118 + t118);
  const fq_real t120 = (t117 + t119);
  const fq_real t121 = (t120 + t120);
  const fq_real t122 = (t115 - t121);
  const fq_real t123 = (t44 * t44);
  const fq_real t124 = ((-FQ_C(2.0)) * t123);
  const fq_real t125 = (t122 + t124);
  const fq_real t126 = (t43 * t125);
  const fq_real t127 = (FQ_C(0.7071067811865476) * t126);
  const fq_real t128 = (t127 * t9);
  const fq_real t129 = (t81 + t128);
  const fq_real t130 = (t45 * t21);
  const fq_real t131 = (t130 + t130);
  const fq_real t132 = (t129 + t131);
  const fq_real t133 = (t79 - t132);
  const fq_real t134 = (t133 * r_t49);
  const fq_real t135 = (t104 + t82);
  const fq_real t136 = (t135 * r_t49);
  const fq_real t137 = (t51 * t54);
  const fq_real t138 = ((-FQ_C(2.0)) * t137);
  const fq_real t139 = (t136 + t138);
  const fq_real t140 = (t139 * r_t49);
  const fq_real t141 = (t140 * t57);
  const fq_real t142 = (t134 - t141);
  const fq_real t143 = (t54 * t48);
  const fq_real t144 = (-t143);
  const fq_real t145 = (t144 + t144);
  const fq_real t146 = (t142 + t145);
  const fq_real t147 = (t20 * t74);
  const fq_real t148 = (t127 * t0);
  const fq_real t149 = (t147 + t148);
  const fq_real t150 = (t45 * t2);
  const fq_real t151 = (t150 + t150);
  const fq_real t152 = (t149 + t151);
  const fq_real t153 = (t9 * q3_ddot);
  const fq_real t154 = (t80 * q3);
  const fq_real t155 = (t153 + t154);
  const fq_real t156 = (t21 * q3_dot);
  const fq_real t157 = (t156 + t156);
  const fq_real t158 = (t155 + t157);
  const fq_real t159 = (t152 + t158);
  const fq_real t160 = (t159 * r_t49);
  const fq_real t161 = (t140 * t70);
  const fq_real t162 = (t160 - t161);
  const fq_real t163 = (t54 * t66);
  const fq_real t164 = (-t163);
  const fq_real t165 = (t164 + t164);
  const fq_real t166 = (t162 + t165);
  const fq_real t167 = (FQ_C(1e-06) * t13);
  const fq_real t168 = (FQ_C(1e-06) + t15);
  const fq_real t169 = (t13 * t168);
  const fq_real t170 = (t169 + t169);
  /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
     inside the domain that can only come from a non-finite input. */
  const fq_real finite_probe = (t59 + t72 + q3_dot + t146 + t166 + q3_ddot) * FQ_C(0.0);
  if (!((t12 + finite_probe) >= FQ_C(1e-06)) || !(t49 >= t167) || !(t49 >= t170)) {
    int flag = 0;
    if (t12 < FQ_C(1e-06)) {
      flag |= FQ_FLAG_FREEFALL;
    }
    if (t49 < t167) {
      flag |= FQ_FLAG_DOWNWARD;
    }
    if (t49 < t170) {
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
  qv_dot[0] = t59;
  qv_dot[1] = t72;
  qv_dot[2] = q3_dot;
  qv_ddot[0] = t146;
  qv_ddot[1] = t166;
  qv_ddot[2] = q3_ddot;
  return FQ_OK;
}
