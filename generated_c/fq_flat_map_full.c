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
  const fq_real t45 = (r_t9 * r_t9);
  const fq_real t46 = (t44 * t45);
  const fq_real t47 = (t1 * t46);
  const fq_real t48 = (t34 - t47);
  const fq_real t49 = (q3 * q3_dot);
  const fq_real t50 = (FQ_C(4.0) * t49);
  const fq_real t51 = (t48 - t50);
  const fq_real t52 = (FQ_C(0.5) / t15);
  const fq_real t53 = (t51 * t52);
  const fq_real t54 = (FQ_C(0.7071067811865476) * t53);
  const fq_real t55 = (t54 * t5);
  const fq_real t56 = (t32 + t55);
  const fq_real t57 = (t30 - t56);
  const fq_real t58 = (t57 * r_t20);
  const fq_real t59 = (t44 + t33);
  const fq_real t60 = (r_t20 * r_t20);
  const fq_real t61 = (t59 * t60);
  const fq_real t62 = (t61 * t19);
  const fq_real t63 = (t58 - t62);
  const fq_real t64 = (t16 * t28);
  const fq_real t65 = (t54 * t3);
  const fq_real t66 = (t64 + t65);
  const fq_real t67 = (t5 * q3_dot);
  const fq_real t68 = (t31 * q3);
  const fq_real t69 = (t67 + t68);
  const fq_real t70 = (t66 + t69);
  const fq_real t71 = (t70 * r_t20);
  const fq_real t72 = (t61 * t24);
  const fq_real t73 = (t71 - t72);
  const fq_real t74 = (t3 * q3_ddot);
  const fq_real t75 = acc_ddot[0];
  const fq_real t76 = (t75 * q3);
  const fq_real t77 = (t74 + t76);
  const fq_real t78 = (t28 * q3_dot);
  const fq_real t79 = (t78 + t78);
  const fq_real t80 = (t77 + t79);
  const fq_real t81 = acc_ddot[1];
  const fq_real t82 = (t16 * t81);
  const fq_real t83 = acc_ddot[2];
  const fq_real t84 = (t83 * r_t9);
  const fq_real t85 = (t33 * t33);
  const fq_real t86 = (t85 + t85);
  const fq_real t87 = (t1 * t83);
  const fq_real t88 = (t87 + t87);
  const fq_real t89 = (t86 + t88);
  const fq_real t90 = (t28 * t28);
  const fq_real t91 = (t90 + t90);
  const fq_real t92 = (t3 * t75);
  const fq_real t93 = (t92 + t92);
  const fq_real t94 = (t91 + t93);
  const fq_real t95 = (t31 * t31);
  const fq_real t96 = (t95 + t95);
  const fq_real t97 = (t5 * t81);
  const fq_real t98 = (t97 + t97);
  const fq_real t99 = (t96 + t98);
  const fq_real t100 = (t94 + t99);
  const fq_real t101 = (t89 + t100);
  const fq_real t102 = (t44 * t44);
  const fq_real t103 = ((-FQ_C(2.0)) * t102);
  const fq_real t104 = (t101 + t103);
  const fq_real t105 = (t43 * t104);
  const fq_real t106 = (t105 * r_t9);
  const fq_real t107 = (t44 * t46);
  const fq_real t108 = ((-FQ_C(2.0)) * t107);
  const fq_real t109 = (t106 + t108);
  const fq_real t110 = (t109 * r_t9);
  const fq_real t111 = (t1 * t110);
  const fq_real t112 = (t84 - t111);
  const fq_real t113 = (t46 * t33);
  const fq_real t114 = (-t113);
  const fq_real t115 = (t114 + t114);
  const fq_real t116 = (t112 + t115);
  const fq_real t117 = (q3_dot * q3_dot);
  const fq_real t118 = (t117 + t117);
  const fq_real t119 = (q3 * q3_ddot);
  const fq_real t120 = (t119 + t119);
  const fq_real t121 = (t118 + t120);
  const fq_real t122 = (t121 + t121);
  const fq_real t123 = (t116 - t122);
  const fq_real t124 = (t53 * t53);
  const fq_real t125 = ((-FQ_C(2.0)) * t124);
  const fq_real t126 = (t123 + t125);
  const fq_real t127 = (t52 * t126);
  const fq_real t128 = (FQ_C(0.7071067811865476) * t127);
  const fq_real t129 = (t128 * t5);
  const fq_real t130 = (t82 + t129);
  const fq_real t131 = (t54 * t31);
  const fq_real t132 = (t131 + t131);
  const fq_real t133 = (t130 + t132);
  const fq_real t134 = (t80 - t133);
  const fq_real t135 = (t134 * r_t20);
  const fq_real t136 = (t105 + t83);
  const fq_real t137 = (t136 * r_t20);
  const fq_real t138 = (t59 * t61);
  const fq_real t139 = ((-FQ_C(2.0)) * t138);
  const fq_real t140 = (t137 + t139);
  const fq_real t141 = (t140 * r_t20);
  const fq_real t142 = (t141 * t19);
  const fq_real t143 = (t135 - t142);
  const fq_real t144 = (t61 * t57);
  const fq_real t145 = (-t144);
  const fq_real t146 = (t145 + t145);
  const fq_real t147 = (t143 + t146);
  const fq_real t148 = (t16 * t75);
  const fq_real t149 = (t128 * t3);
  const fq_real t150 = (t148 + t149);
  const fq_real t151 = (t54 * t28);
  const fq_real t152 = (t151 + t151);
  const fq_real t153 = (t150 + t152);
  const fq_real t154 = (t5 * q3_ddot);
  const fq_real t155 = (t81 * q3);
  const fq_real t156 = (t154 + t155);
  const fq_real t157 = (t31 * q3_dot);
  const fq_real t158 = (t157 + t157);
  const fq_real t159 = (t156 + t158);
  const fq_real t160 = (t153 + t159);
  const fq_real t161 = (t160 * r_t20);
  const fq_real t162 = (t141 * t24);
  const fq_real t163 = (t161 - t162);
  const fq_real t164 = (t61 * t70);
  const fq_real t165 = (-t164);
  const fq_real t166 = (t165 + t165);
  const fq_real t167 = (t163 + t166);
  const fq_real t168 = (FQ_C(1e-06) * t9);
  const fq_real t169 = (FQ_C(1e-06) + t11);
  const fq_real t170 = (t9 * t169);
  const fq_real t171 = (t170 + t170);
  /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
     inside the domain that can only come from a non-finite input. */
  const fq_real finite_probe = (t16 + t21 + t25 + q3 + t26 + t63 + t73 + q3_dot + t147 + t167 + q3_ddot) * FQ_C(0.0);
  if (!((t8 + finite_probe) >= FQ_C(1e-06)) || !(t20 >= t168) || !(t20 >= t171)) {
    int flag = 0;
    if (t8 < FQ_C(1e-06)) {
      flag |= FQ_FLAG_FREEFALL;
    }
    if (t20 < t168) {
      flag |= FQ_FLAG_DOWNWARD;
    }
    if (t20 < t171) {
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
  qv_dot[0] = t63;
  qv_dot[1] = t73;
  qv_dot[2] = q3_dot;
  qv_ddot[0] = t147;
  qv_ddot[1] = t167;
  qv_ddot[2] = q3_ddot;
  return FQ_OK;
}
