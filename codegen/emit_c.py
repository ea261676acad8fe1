"""Print a CasADi SX function as allocation-free C in the flatquat dialect.

Why not `casadi.CodeGenerator` as is: with `casadi_real=float` its output still calls double `sqrt`, inlines
double literals (`2.*a1`), reads every argument through `arg[i] ? arg[i][j] : 0`, stores through
`if (res[i]!=0)`, and needs work vectors. On a Cortex-M4F the first two become software double, the rest cost
25-40% more instructions. So we walk CasADi's own instruction list (after CasADi's CSE) and print each
instruction once, in a dialect that is exact for either precision:
  - `fq_real` is float (or double with -DFQ_DOUBLE); literals are `FQ_C(0.5)`, math is `FQ_SQRT(...)` etc.;
  - one `const fq_real` temporary per instruction (registers; no work arrays, no static state);
  - all inputs are read before any output is written, so callers may alias outputs with inputs;
  - functions with a flag word validate their outputs (NaN/Inf) and write documented fallbacks.
"""
from __future__ import annotations

import casadi as ca

_BIN = {
    ca.OP_ADD: "({a} + {b})",
    ca.OP_SUB: "({a} - {b})",
    ca.OP_MUL: "({a} * {b})",
    ca.OP_DIV: "({a} / {b})",
    ca.OP_ATAN2: "FQ_ATAN2({a}, {b})",
    ca.OP_FMAX: "(({a} > {b}) ? {a} : {b})",
    ca.OP_FMIN: "(({a} < {b}) ? {a} : {b})",
    ca.OP_LT: "(({a} < {b}) ? FQ_C(1.0) : FQ_C(0.0))",
    ca.OP_LE: "(({a} <= {b}) ? FQ_C(1.0) : FQ_C(0.0))",
    ca.OP_EQ: "(({a} == {b}) ? FQ_C(1.0) : FQ_C(0.0))",
    ca.OP_NE: "(({a} != {b}) ? FQ_C(1.0) : FQ_C(0.0))",
    ca.OP_AND: "((({a} != FQ_C(0.0)) && ({b} != FQ_C(0.0))) ? FQ_C(1.0) : FQ_C(0.0))",
    ca.OP_OR: "((({a} != FQ_C(0.0)) || ({b} != FQ_C(0.0))) ? FQ_C(1.0) : FQ_C(0.0))",
    ca.OP_IF_ELSE_ZERO: "(({a} != FQ_C(0.0)) ? {b} : FQ_C(0.0))",
}
_UN = {
    ca.OP_NEG: "(-{a})",
    ca.OP_SQ: "({a} * {a})",
    ca.OP_TWICE: "({a} + {a})",
    ca.OP_INV: "(FQ_C(1.0) / {a})",
    ca.OP_SQRT: "FQ_SQRT({a})",
    ca.OP_FABS: "FQ_FABS({a})",
    ca.OP_ASIN: "FQ_ASIN({a})",
    ca.OP_NOT: "(({a} == FQ_C(0.0)) ? FQ_C(1.0) : FQ_C(0.0))",
    ca.OP_SIGN: "(({a} > FQ_C(0.0)) ? FQ_C(1.0) : (({a} < FQ_C(0.0)) ? FQ_C(-1.0) : FQ_C(0.0)))",
}
_NOT_ARITHMETIC = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)


def literal(v: float) -> str:
    """An exact literal for either precision: FQ_C(repr) (repr round-trips the double)."""
    r = repr(float(v))
    if r in ("inf", "-inf", "nan"):
        raise ValueError("non-finite constant in generated code")
    if r.startswith("-"):
        return f"(-FQ_C({r[1:]}))"
    return f"FQ_C({r})"


def operation_count(f: ca.Function) -> int:
    """Arithmetic instructions of the SX algorithm (inputs, outputs and constants not counted)."""
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in _NOT_ARITHMETIC)


def body(f: ca.Function, in_names: list, in_scalar: list[bool]) -> tuple[list[str], dict]:
    """C statements computing every output of `f` into temporaries.

    in_names[i]: an input's name (element nz is `name[nz]`), or a function nz -> its C expression (a struct
    argument's field). Returns (lines, outputs) with outputs[i][nz] = the C expression (a temporary or a literal)
    of that element.
    Shared reciprocals: CasADi folds x * (1/y) into x / y, so a jet-heavy graph divides by the same y many
    times; on a Cortex-M4 VDIV.F32 takes 14 cycles against 1 for VMUL.F32. Where a denominator is used twice or
    more, its reciprocal is computed once and the divisions become multiplications (one more instruction,
    13 cycles less per further division).
    """
    divisions: dict[str, int] = {}
    _walk(f, in_names, in_scalar, divisions, None)
    return _walk(f, in_names, in_scalar, None, {d for d, n in divisions.items() if n >= 2})


def _walk(f, in_names, in_scalar, count, shared):
    lines: list[str] = []
    work: dict[int, str] = {}
    outputs: dict[int, dict[int, str]] = {}
    recip: dict[str, str] = {}
    tmp = 0

    def over(den: str) -> str | None:
        if count is not None:
            count[den] = count.get(den, 0) + 1
            return None
        if den not in shared:
            return None
        if den not in recip:
            recip[den] = f"r_{den}"
            lines.append(f"  const fq_real r_{den} = FQ_C(1.0) / {den};")
        return recip[den]

    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = f.instruction_input(k)
        outs = f.instruction_output(k)
        if op == ca.OP_OUTPUT:
            outputs.setdefault(outs[0], {})[outs[1]] = work[ins[0]]
            continue
        if op == ca.OP_INPUT:
            i, nz = ins
            if in_scalar[i]:
                work[outs[0]] = in_names[i]
            else:
                name = in_names[i]
                work[outs[0]] = _new(lines, name(nz) if callable(name) else f"{name}[{nz}]", tmp)
                tmp += 1
            continue
        if op == ca.OP_CONST:
            work[outs[0]] = literal(f.instruction_constant(k))
            continue
        if op == ca.OP_DIV and (r := over(work[ins[1]])):
            expr = f"({work[ins[0]]} * {r})"
        elif op == ca.OP_INV and (r := over(work[ins[0]])):
            expr = r
        elif op in _BIN:
            expr = _BIN[op].format(a=work[ins[0]], b=work[ins[1]])
        elif op in _UN:
            expr = _UN[op].format(a=work[ins[0]])
        else:
            raise NotImplementedError(f"CasADi op {op} has no C form in the flatquat dialect")
        work[outs[0]] = _new(lines, expr, tmp)
        tmp += 1
    return lines, outputs


def _new(lines: list[str], expr: str, n: int) -> str:
    name = f"t{n}"
    lines.append(f"  const fq_real {name} = {expr};")
    return name
