"""The baseline the generator is measured against: the same laws (the registry's SymPy expressions, the same
signatures, flags and fallbacks) printed by plain SymPy `ccode`, one expression per output, without common
subexpression elimination and without the generator's rewriting. Single precision (float32 type aliases:
sqrtf, powf, float literals), compiled with the same firmware flags.
"""
from __future__ import annotations

from pathlib import Path

import sympy as sp
from sympy.codegen.ast import float32, real

from flatquat.codegen.generate import c_signature

PREFIX = "fq_base_"

# ccode prints constants such as sqrt(2) as math.h's double macros (M_SQRT2): redefine them as float literals,
# which is what the float32 type alias means (and what -Wdouble-promotion asks for).
_MATH_MACROS = {"M_E": "2.718281828459045235f", "M_LOG2E": "1.442695040888963407f",
                "M_LOG10E": "0.434294481903251828f", "M_LN2": "0.693147180559945309f",
                "M_LN10": "2.302585092994045684f", "M_PI": "3.141592653589793238f", "M_PI_2": "1.570796326794896619f",
                "M_PI_4": "0.785398163397448310f", "M_1_PI": "0.318309886183790672f",
                "M_2_PI": "0.636619772367581343f", "M_2_SQRTPI": "1.128379167095512574f",
                "M_SQRT2": "1.414213562373095049f", "M_SQRT1_2": "0.707106781186547524f"}
_PRELUDE = "#include <math.h>\n" + "".join(f"#undef {k}\n#define {k} {v}\n" for k, v in _MATH_MACROS.items())


def _ccode(expr) -> str:
    return " ".join(sp.ccode(sp.sympify(expr), type_aliases={real: float32}).split())


def _signature(spec, name: str) -> str:
    return c_signature(spec, name=name, real="float")


def emit_function(spec) -> str:
    """C source of fq_base_<name>: inputs unpacked into the SymPy symbol names, every output printed alone."""
    lines = [_signature(spec, PREFIX + spec.name[len("fq_"):]) + "\n{"]
    for a in spec.inputs:
        if not a.scalar:
            for i, s in enumerate(a.symbols()):
                lines.append(f"    const float {s.name} = {a.name}[{i}];")
    exprs = spec.expressions()
    values = []
    for a in spec.outputs:
        for i, e in enumerate(exprs[a.name]):
            v = f"o_{a.name}_{i}"
            lines.append(f"    const float {v} = {_ccode(e)};")
            values.append((a, i, v))
    if spec.has_flag:
        flag = exprs["flag"]
        if isinstance(flag, (list, tuple)):    # [(bit, lhs, rhs)]: bit set when lhs < rhs
            lines.append("    int flag = 0;")
            for b, lhs, rhs in flag:
                lines.append(f"    if (({_ccode(lhs)}) < ({_ccode(rhs)})) {{\n        flag |= {int(b)};\n    }}")
        else:                                  # one expression of the flag word
            lines.append(f"    int flag = (int)({_ccode(flag)});")
        probe = " + ".join(v for _, _, v in values)
        lines.append(f"    const float probe = ({probe}) * 0.0f;")
        lines.append("    if (probe != probe) {\n        flag |= 16;\n    }")
        lines.append("    if (flag != 0) {")
        for a in spec.outputs:
            for i, fb in enumerate(spec.fallback[a.name]):
                dst = f"*{a.name}" if a.scalar else f"{a.name}[{i}]"
                lines.append(f"        {dst} = {float(fb)!r}f;")
        lines.append("        return flag;\n    }")
    for a, i, v in values:
        dst = f"*{a.name}" if a.scalar else f"{a.name}[{i}]"
        lines.append(f"    {dst} = {v};")
    if spec.has_flag:
        lines.append("    return 0;")
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_baseline(specs, out_dir: Path) -> tuple[list[Path], Path]:
    """Write fq_base.h and one fq_base_<name>.c per spec into out_dir; return (sources, header)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    header = out_dir / "fq_base.h"
    protos = [_signature(s, PREFIX + s.name[len("fq_"):]) + ";" for s in specs]
    header.write_text("/* Baseline: plain SymPy ccode, no CSE (bench/baseline.py). Generated, do not edit. */\n"
                      "#ifndef FQ_BASE_H\n#define FQ_BASE_H\n" + "\n".join(protos) + "\n#endif\n")
    sources = []
    for s in specs:
        p = out_dir / f"{PREFIX}{s.name[len('fq_'):]}.c"
        p.write_text("/* Baseline: plain SymPy ccode, no CSE (bench/baseline.py). Generated, do not edit. */\n"
                     + _PRELUDE + "#include \"fq_base.h\"\n\n" + emit_function(s))
        sources.append(p)
    return sources, header
