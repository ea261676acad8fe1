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


def body(f: ca.Function, in_names: list[str], in_scalar: list[bool]) -> tuple[list[str], dict]:
    """C statements computing every output of `f` into temporaries.

    Returns (lines, outputs) with outputs[i][nz] = the C expression (a temporary or a literal) of that element.
    """
    lines: list[str] = []
    work: dict[int, str] = {}
    outputs: dict[int, dict[int, str]] = {}
    tmp = 0
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = f.instruction_input(k)
        outs = f.instruction_output(k)
        if op == ca.OP_OUTPUT:
            outputs.setdefault(outs[0], {})[outs[1]] = work[ins[0]]
            continue
        if op == ca.OP_INPUT:
            i, nz = ins
            expr = in_names[i] if in_scalar[i] else f"{in_names[i]}[{nz}]"
            work[outs[0]] = expr if in_scalar[i] else _new(lines, expr, tmp)
            if not in_scalar[i]:
                tmp += 1
            continue
        if op == ca.OP_CONST:
            work[outs[0]] = literal(f.instruction_constant(k))
            continue
        if op in _BIN:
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
