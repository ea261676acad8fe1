/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (16)-(17), (A.3)-(A.8) and their time derivatives from symbolic.flat.flat_map, symbolic.flat.flat_map_rates. Operations: 165.
 */

#include "flatquat.h"

/* fq_flat_map and fq_flat_map_rates in one call, sharing every intermediate (what the core runs). */
int fq_flat_map_full(const fq_real acc[3], const fq_real acc_dot[3], const fq_real acc_ddot[3], fq_real q3, fq_real q3_dot, fq_real q3_ddot, fq_real mass, fq_real g, fq_real q[4], fq_real *thrust, fq_real qv_dot[3], fq_real qv_ddot[3])
{
  const fq_real t0 = acc[2];
  const fq_real t1 = (t0 + g);
  const fq_real t2 = (t1 * t1);
  const fq_real t3 = acc[0];
  const fq_real t4 = (t3 * t3);
  const fq_real t5 = acc[1];
  const fq_real t6 = (t5 * t5);
  const fq_real t7 = (t4 + t6);
  const fq_real t8 = (t2 + t7);
  const fq_real t9 = FQ_SQRT(t8);
  const fq_real r_t9 = FQ_C(1.0) / t9;
  const fq_real t10 = (t1 * r_t9);
  const fq_real t11 = (q3 * q3);
  const fq_real t12 = (t11 + t11);
  const fq_real t13 = (t10 - t12);
  const fq_real t14 = (FQ_C(1.0) + t13);
  const fq_real t15 = FQ_SQRT(t14);
  const fq_real t16 = (FQ_C(0.7071067811865476) * t15);
  const fq_real t17 = (t3 * q3);
  const fq_real t18 = (t16 * t5);
  const fq_real t19 = (t17 - t18);
  const fq_real t20 = (t1 + t9);
  const fq_real r_t20 = FQ_C(1.0) / t20;
  const fq_real t21 = (t19 * r_t20);
  const fq_real t22 = (t16 * t3);
  const fq_real t23 = (t5 * q3);
  const fq_real t24 = (t22 + t23);
  const fq_real t25 = (t24 * r_t20);
  const fq_real t26 = (t9 * mass);
  const fq_real t27 = (t3 * q3_dot);
  const fq_real t28 = acc_dot[0];
  const fq_real t29 = (t28 * q3);
  const fq_real t30 = (t27 + t29);
  const fq_real t31 = acc_dot[1];
  const fq_real t32 = (t16 * t31);
  const fq_real t33 = acc_dot[2];
  const fq_real t34 = (t33 * r_t9);
  const fq_real t35 = (t1 * t33);
  const fq_real t36 = (t35 + t35);
  const fq_real t37 = (t3 * t28);
  const fq_real t38 = (t37 + t37);
  const fq_real t39 = (t5 * t31);
  const fq_real t40 = (t39 + t39);
  const fq_real t41 = (t38 + t40);
  const fq_real t42 = (t36 + t41);
  const fq_real t43 = (FQ_C(0.5) * r_t9);
  const fq_real t44 = (t42 * t43);
  const fq_real t45 = r_t9;
  const fq_real t46 = (t45 * t45);
  const fq_real t47 = (t44 * t46);
  const fq_real t48 = (t1 * t47);
  const fq_real t49 = (t34 - t48);
  const fq_real t50 = (q3 * q3_dot);
  const fq_real t51 = (FQ_C(4.0) * t50);
  const fq_real t52 = (t49 - t51);
  const fq_real t53 = (FQ_C(0.5) / t15);
  const fq_real t54 = (t52 * t53);
  const fq_real t55 = (FQ_C(0.7071067811865476) * t54);
  const fq_real t56 = (t55 * t5);
  const fq_real t57 = (t32 + t56);
  const fq_real t58 = (t30 - t57);
  const fq_real t59 = (t58 * r_t20);
  const fq_real t60 = (t44 + t33);
  const fq_real t61 = r_t20;
  const fq_real t62 = (t61 * t61);
  const fq_real t63 = (t60 * t62);
  const fq_real t64 = (t63 * t19);
  const fq_real t65 = (t59 - t64);
  const fq_real t66 = (t16 * t28);
  const fq_real t67 = (t55 * t3);
  const fq_real t68 = (t66 + t67);
  const fq_real t69 = (t5 * q3_dot);
  const fq_real t70 = (t31 * q3);
  const fq_real t71 = (t69 + t70);
  const fq_real t72 = (t68 + t71);
  const fq_real t73 = (t72 * r_t20);
  const fq_real t74 = (t63 * t24);
  const fq_real t75 = (t73 - t74);
  const fq_real t76 = (t3 * q3_ddot);
  const fq_real t77 = acc_ddot[0];
  const fq_real t78 = (t77 * q3);
  const fq_real t79 = (t76 + t78);
  const fq_real t80 = (t28 * q3_dot);
  const fq_real t81 = (t80 + t80);
  const fq_real t82 = (t79 + t81);
  const fq_real t83 = acc_ddot[1];
  const fq_real t84 = (t16 * t83);
  const fq_real t85 = acc_ddot[2];
  const fq_real t86 = (t85 * r_t9);
  const fq_real t87 = (t33 * t33);
  const fq_real t88 = (t87 + t87);
  const fq_real t89 = (t1 * t85);
  const fq_real t90 = (t89 + t89);
  const fq_real t91 = (t88 + t90);
  const fq_real t92 = (t28 * t28);
  const fq_real t93 = (t92 + t92);
  const fq_real t94 = (t3 * t77);
  const fq_real t95 = (t94 + t94);
  const fq_real t96 = (t93 + t95);
  const fq_real t97 = (t31 * t31);
  const fq_real t98 = (t97 + t97);
  const fq_real t99 = (t5 * t83);
  const fq_real t100 = (t99 + t99);
  const fq_real t101 = (t98 + t100);
  const fq_real t102 = (t96 + t101);
  const fq_real t103 = (t91 + t102);
  const fq_real t104 = (t44 * t44);
  const fq_real t105 = ((-FQ_C(2.0)) * t104);
  const fq_real t106 = (t103 + t105);
  const fq_real t107 = (t43 * t106);
  const fq_real t108 = (t107 * r_t9);
  const fq_real t109 = (t44 * t47);
  const fq_real t110 = ((-FQ_C(2.0)) * t109);
  const fq_real t111 = (t108 + t110);
  const fq_real t112 = (t111 * r_t9);
  const fq_real t113 = (t1 * t112);
  const fq_real t114 = (t86 - t113);
  const fq_real t115 = (t47 * t33);
  const fq_real t116 = (-t115);
  const fq_real t117 = (t116 + t116);
  const fq_real t118 = (t114 + t117);
  const fq_real t119 = (q3_dot * q3_dot);
  const fq_real t120 = (t119 + t119);
  const fq_real t121 = (q3 * q3_ddot);
  const fq_real t122 = (t121 + t121);
  const fq_real t123 = (t120 + t122);
  const fq_real t124 = (t123 + t123);
  const fq_real t125 = (t118 - t124);
  const fq_real t126 = (t54 * t54);
  const fq_real t127 = ((-FQ_C(2.0)) * t126);
  const fq_real t128 = (t125 + t127);
  const fq_real t129 = (t53 * t128);
  const fq_real t130 = (FQ_C(0.7071067811865476) * t129);
  const fq_real t131 = (t130 * t5);
  const fq_real t132 = (t84 + t131);
  const fq_real t133 = (t55 * t31);
  const fq_real t134 = (t133 + t133);
  const fq_real t135 = (t132 + t134);
  const fq_real t136 = (t82 - t135);
  const fq_real t137 = (t136 * r_t20);
  const fq_real t138 = (t107 + t85);
  const fq_real t139 = (t138 * r_t20);
  const fq_real t140 = (t60 * t63);
  const fq_real t141 = ((-FQ_C(2.0)) * t140);
  const fq_real t142 = (t139 + t141);
  const fq_real t143 = (t142 * r_t20);
  const fq_real t144 = (t143 * t19);
  const fq_real t145 = (t137 - t144);
  const fq_real t146 = (t63 * t58);
  const fq_real t147 = (-t146);
  const fq_real t148 = (t147 + t147);
  const fq_real t149 = (t145 + t148);
  const fq_real t150 = (t16 * t77);
  const fq_real t151 = (t130 * t3);
  const fq_real t152 = (t150 + t151);
  const fq_real t153 = (t55 * t28);
  const fq_real t154 = (t153 + t153);
  const fq_real t155 = (t152 + t154);
  const fq_real t156 = (t5 * q3_ddot);
  const fq_real t157 = (t83 * q3);
  const fq_real t158 = (t156 + t157);
  const fq_real t159 = (t31 * q3_dot);
  const fq_real t160 = (t159 + t159);
  const fq_real t161 = (t158 + t160);
  const fq_real t162 = (t155 + t161);
  const fq_real t163 = (t162 * r_t20);
  const fq_real t164 = (t143 * t24);
  const fq_real t165 = (t163 - t164);
  const fq_real t166 = (t63 * t72);
  const fq_real t167 = (-t166);
  const fq_real t168 = (t167 + t167);
  const fq_real t169 = (t165 + t168);
  const fq_real t170 = (FQ_C(1e-06) * t9);
  const fq_real t171 = (FQ_C(1e-06) + t11);
  const fq_real t172 = (t9 * t171);
  const fq_real t173 = (t172 + t172);
  /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
     inside the domain that can only come from a non-finite input. */
  const fq_real finite_probe = (t16 + t21 + t25 + q3 + t26 + t65 + t75 + q3_dot + t149 + t169 + q3_ddot) * FQ_C(0.0);
  if (!((t8 + finite_probe) >= FQ_C(1e-06)) || !(t20 >= t170) || !(t20 >= t173)) {
    int flag = 0;
    if (t8 < FQ_C(1e-06)) {
      flag |= FQ_FLAG_FREEFALL;
    }
    if (t20 < t170) {
      flag |= FQ_FLAG_DOWNWARD;
    }
    if (t20 < t173) {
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
    qv_dot[0] = FQ_C(0.0);
    qv_dot[1] = FQ_C(0.0);
    qv_dot[2] = FQ_C(0.0);
    qv_ddot[0] = FQ_C(0.0);
    qv_ddot[1] = FQ_C(0.0);
    qv_ddot[2] = FQ_C(0.0);
    return flag;
  }
  q[0] = t16;
  q[1] = t21;
  q[2] = t25;
  q[3] = q3;
  *thrust = t26;
  qv_dot[0] = t65;
  qv_dot[1] = t75;
  qv_dot[2] = q3_dot;
  qv_ddot[0] = t149;
  qv_ddot[1] = t169;
  qv_ddot[2] = q3_ddot;
  return FQ_OK;
}
