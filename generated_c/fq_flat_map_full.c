/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * Implements (16)-(17), (A.3)-(A.8) and their time derivatives from symbolic.flat.flat_map, symbolic.flat.flat_map_rates. Operations: 179.
 */

#include "flatquat.h"

/* fq_flat_map and fq_flat_map_rates in one call, sharing every intermediate (what the core runs). */
int fq_flat_map_full(const fq_real acc[3], const fq_real acc_dot[3], const fq_real acc_ddot[3], fq_real q3, fq_real q3_dot, fq_real q3_ddot, fq_real mass, fq_real g, fq_real q[4], fq_real *thrust, fq_real qv_dot[3], fq_real qv_ddot[3])
{
  const fq_real t0 = (q3 * q3);
  const fq_real t1 = ((-FQ_C(2.0)) * t0);
  const fq_real t2 = (FQ_C(1.0) + t1);
  const fq_real t3 = acc[2];
  const fq_real t4 = (t3 + g);
  const fq_real t5 = (t4 * t4);
  const fq_real t6 = acc[0];
  const fq_real t7 = (t6 * t6);
  const fq_real t8 = (t5 + t7);
  const fq_real t9 = acc[1];
  const fq_real t10 = (t9 * t9);
  const fq_real t11 = (t8 + t10);
  const fq_real t12 = FQ_SQRT(t11);
  const fq_real t13 = (t4 / t12);
  const fq_real t14 = (t2 + t13);
  const fq_real t15 = FQ_SQRT(t14);
  const fq_real t16 = (FQ_C(0.7071067811865476) * t15);
  const fq_real t17 = (t6 * q3);
  const fq_real t18 = (t16 * t9);
  const fq_real t19 = (t17 - t18);
  const fq_real t20 = (t4 + t12);
  const fq_real r_t20 = FQ_C(1.0) / t20;
  const fq_real t21 = (t19 * r_t20);
  const fq_real t22 = (t16 * t6);
  const fq_real t23 = (t9 * q3);
  const fq_real t24 = (t22 + t23);
  const fq_real t25 = (t24 * r_t20);
  const fq_real t26 = (mass * t12);
  const fq_real t27 = (t6 * q3_dot);
  const fq_real t28 = acc_dot[0];
  const fq_real t29 = (t28 * q3);
  const fq_real t30 = (t27 + t29);
  const fq_real t31 = (t10 + t7);
  const fq_real t32 = (t31 + t5);
  const fq_real t33 = FQ_SQRT(t32);
  const fq_real r_t33 = FQ_C(1.0) / t33;
  const fq_real t34 = (t4 * r_t33);
  const fq_real t35 = (t0 + t0);
  const fq_real t36 = (t34 - t35);
  const fq_real t37 = (FQ_C(1.0) + t36);
  const fq_real t38 = FQ_SQRT(t37);
  const fq_real t39 = (FQ_C(0.7071067811865476) * t38);
  const fq_real t40 = acc_dot[1];
  const fq_real t41 = (t39 * t40);
  const fq_real t42 = acc_dot[2];
  const fq_real t43 = (t42 * r_t33);
  const fq_real t44 = (t6 * t28);
  const fq_real t45 = (t44 + t44);
  const fq_real t46 = (t9 * t40);
  const fq_real t47 = (t46 + t46);
  const fq_real t48 = (t45 + t47);
  const fq_real t49 = (t4 * t42);
  const fq_real t50 = (t49 + t49);
  const fq_real t51 = (t48 + t50);
  const fq_real t52 = (FQ_C(0.5) * r_t33);
  const fq_real t53 = (t51 * t52);
  const fq_real t54 = r_t33;
  const fq_real t55 = (t54 * t54);
  const fq_real t56 = (t53 * t55);
  const fq_real t57 = (t56 * t4);
  const fq_real t58 = (t43 - t57);
  const fq_real t59 = (q3 * q3_dot);
  const fq_real t60 = (FQ_C(4.0) * t59);
  const fq_real t61 = (t58 - t60);
  const fq_real t62 = (FQ_C(0.5) / t38);
  const fq_real t63 = (t61 * t62);
  const fq_real t64 = (FQ_C(0.7071067811865476) * t63);
  const fq_real t65 = (t64 * t9);
  const fq_real t66 = (t41 + t65);
  const fq_real t67 = (t30 - t66);
  const fq_real t68 = (t33 + t4);
  const fq_real r_t68 = FQ_C(1.0) / t68;
  const fq_real t69 = (t67 * r_t68);
  const fq_real t70 = (t53 + t42);
  const fq_real t71 = r_t68;
  const fq_real t72 = (t71 * t71);
  const fq_real t73 = (t70 * t72);
  const fq_real t74 = (t39 * t9);
  const fq_real t75 = (t17 - t74);
  const fq_real t76 = (t73 * t75);
  const fq_real t77 = (t69 - t76);
  const fq_real t78 = (t39 * t28);
  const fq_real t79 = (t64 * t6);
  const fq_real t80 = (t78 + t79);
  const fq_real t81 = (t9 * q3_dot);
  const fq_real t82 = (t40 * q3);
  const fq_real t83 = (t81 + t82);
  const fq_real t84 = (t80 + t83);
  const fq_real t85 = (t84 * r_t68);
  const fq_real t86 = (t39 * t6);
  const fq_real t87 = (t86 + t23);
  const fq_real t88 = (t73 * t87);
  const fq_real t89 = (t85 - t88);
  const fq_real t90 = (t6 * q3_ddot);
  const fq_real t91 = acc_ddot[0];
  const fq_real t92 = (t91 * q3);
  const fq_real t93 = (t90 + t92);
  const fq_real t94 = (t28 * q3_dot);
  const fq_real t95 = (t94 + t94);
  const fq_real t96 = (t93 + t95);
  const fq_real t97 = acc_ddot[1];
  const fq_real t98 = (t39 * t97);
  const fq_real t99 = acc_ddot[2];
  const fq_real t100 = (t99 * r_t33);
  const fq_real t101 = (t28 * t28);
  const fq_real t102 = (t101 + t101);
  const fq_real t103 = (t6 * t91);
  const fq_real t104 = (t103 + t103);
  const fq_real t105 = (t102 + t104);
  const fq_real t106 = (t40 * t40);
  const fq_real t107 = (t106 + t106);
  const fq_real t108 = (t9 * t97);
  const fq_real t109 = (t108 + t108);
  const fq_real t110 = (t107 + t109);
  const fq_real t111 = (t105 + t110);
  const fq_real t112 = (t42 * t42);
  const fq_real t113 = (t112 + t112);
  const fq_real t114 = (t4 * t99);
  const fq_real t115 = (t114 + t114);
  const fq_real t116 = (t113 + t115);
  const fq_real t117 = (t111 + t116);
  const fq_real t118 = (t53 * t53);
  const fq_real t119 = ((-FQ_C(2.0)) * t118);
  const fq_real t120 = (t117 + t119);
  const fq_real t121 = (t52 * t120);
  const fq_real t122 = (t121 * r_t33);
  const fq_real t123 = (t53 * t56);
  const fq_real t124 = ((-FQ_C(2.0)) * t123);
  const fq_real t125 = (t122 + t124);
  const fq_real t126 = (t125 * r_t33);
  const fq_real t127 = (t126 * t4);
  const fq_real t128 = (t100 - t127);
  const fq_real t129 = (t56 * t42);
  const fq_real t130 = (-t129);
  const fq_real t131 = (t130 + t130);
  const fq_real t132 = (t128 + t131);
  const fq_real t133 = (q3_dot * q3_dot);
  const fq_real t134 = (t133 + t133);
  const fq_real t135 = (q3 * q3_ddot);
  const fq_real t136 = (t135 + t135);
  const fq_real t137 = (t134 + t136);
  const fq_real t138 = (t137 + t137);
  const fq_real t139 = (t132 - t138);
  const fq_real t140 = (t63 * t63);
  const fq_real t141 = ((-FQ_C(2.0)) * t140);
  const fq_real t142 = (t139 + t141);
  const fq_real t143 = (t62 * t142);
  const fq_real t144 = (FQ_C(0.7071067811865476) * t143);
  const fq_real t145 = (t144 * t9);
  const fq_real t146 = (t98 + t145);
  const fq_real t147 = (t64 * t40);
  const fq_real t148 = (t147 + t147);
  const fq_real t149 = (t146 + t148);
  const fq_real t150 = (t96 - t149);
  const fq_real t151 = (t150 * r_t68);
  const fq_real t152 = (t121 + t99);
  const fq_real t153 = (t152 * r_t68);
  const fq_real t154 = (t70 * t73);
  const fq_real t155 = ((-FQ_C(2.0)) * t154);
  const fq_real t156 = (t153 + t155);
  const fq_real t157 = (t156 * r_t68);
  const fq_real t158 = (t157 * t75);
  const fq_real t159 = (t151 - t158);
  const fq_real t160 = (t73 * t67);
  const fq_real t161 = (-t160);
  const fq_real t162 = (t161 + t161);
  const fq_real t163 = (t159 + t162);
  const fq_real t164 = (t39 * t91);
  const fq_real t165 = (t144 * t6);
  const fq_real t166 = (t164 + t165);
  const fq_real t167 = (t64 * t28);
  const fq_real t168 = (t167 + t167);
  const fq_real t169 = (t166 + t168);
  const fq_real t170 = (t9 * q3_ddot);
  const fq_real t171 = (t97 * q3);
  const fq_real t172 = (t170 + t171);
  const fq_real t173 = (t40 * q3_dot);
  const fq_real t174 = (t173 + t173);
  const fq_real t175 = (t172 + t174);
  const fq_real t176 = (t169 + t175);
  const fq_real t177 = (t176 * r_t68);
  const fq_real t178 = (t157 * t87);
  const fq_real t179 = (t177 - t178);
  const fq_real t180 = (t73 * t84);
  const fq_real t181 = (-t180);
  const fq_real t182 = (t181 + t181);
  const fq_real t183 = (t179 + t182);
  const fq_real t184 = (FQ_C(1e-06) * t12);
  const fq_real t185 = (FQ_C(1e-06) + t0);
  const fq_real t186 = (t12 * t185);
  const fq_real t187 = (t186 + t186);
  int flag = 0;
  if (t11 < FQ_C(1e-06)) {
    flag |= FQ_FLAG_FREEFALL;
  }
  if (t20 < t184) {
    flag |= FQ_FLAG_DOWNWARD;
  }
  if (t20 < t187) {
    flag |= FQ_FLAG_Q3;
  }
  if (flag == 0) {
    /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler keeps it);
       inside the domain that can only come from a non-finite input. */
    const fq_real finite_probe = (t16 + t21 + t25 + q3 + t26 + t77 + t89 + q3_dot + t163 + t183 + q3_ddot) * FQ_C(0.0);
    if (finite_probe != finite_probe) {
      flag = FQ_FLAG_NONFINITE;
    }
  }
  if (flag != 0) {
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
  } else {
    q[0] = t16;
    q[1] = t21;
    q[2] = t25;
    q[3] = q3;
    *thrust = t26;
    qv_dot[0] = t77;
    qv_dot[1] = t89;
    qv_dot[2] = q3_dot;
    qv_ddot[0] = t163;
    qv_ddot[1] = t183;
    qv_ddot[2] = q3_ddot;
  }
  return flag;
}
