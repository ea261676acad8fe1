"""The single converter from SymPy expressions to a CasADi SX function.

CSE on both sides: `sympy.cse` first (it finds shared products and sums inside Add/Mul argument lists), then the
conversion memoises every SymPy node (identical subtrees become one SX node), and `casadi.cse` merges what is
still structurally equal in the SX graph.
"""
from __future__ import annotations

from functools import reduce

import casadi as ca
import sympy as sp
from sympy.logic.boolalg import BooleanFalse, BooleanTrue


class _Converter:
    def __init__(self, symbols: dict):
        self.memo: dict = dict(symbols)

    def __call__(self, e):
        try:
            return self.memo[e]
        except KeyError:
            pass
        r = self._convert(e)
        self.memo[e] = r
        return r

    def _fold(self, op, args):
        """op applied left to right over the converted args (a + b + c -> (a + b) + c)."""
        return reduce(op, [self(a) for a in args])

    def _pow(self, b, ex):
        x = self(b)
        if ex.is_Integer:
            n = int(ex)
            if n == 1:
                return x
            if n == 2:
                return x * x  # CasADi folds x*x into OP_SQ
            if n == -1:
                return 1 / x
            if n < 0:
                return 1 / self._pow(b, sp.Integer(-n))
            half = self._pow(b, sp.Integer(n // 2))
            sq = half * half
            return sq * x if n % 2 else sq
        if ex.is_Rational and ex.q == 2:
            # x^(p/2) = sqrt(x) * x^((p-1)/2)
            s = ca.sqrt(x)
            p = int(ex.p)
            if p == 1:
                return s
            if p == -1:
                return 1 / s
            rest = self._pow(b, sp.Integer((p - 1) // 2)) if p > 0 else 1 / self._pow(b, sp.Integer((-p + 1) // 2))
            return s * rest
        raise NotImplementedError(f"power {ex} of {b}")

    def _convert(self, e):
        if isinstance(e, BooleanTrue):
            return ca.SX(1)
        if isinstance(e, BooleanFalse):
            return ca.SX(0)
        if e.is_Number or e.is_NumberSymbol:
            return ca.SX(float(e))
        if e.is_Symbol:
            raise KeyError(f"unbound symbol {e}")
        if e.is_Add:
            return self._fold(lambda a, b: a + b, e.args)
        if e.is_Mul:
            coeff, rest = e.as_coeff_mul()
            r = self._fold(lambda a, b: a * b, rest) if rest else ca.SX(1)
            if coeff == -1:
                return -r
            if coeff != 1:
                return ca.SX(float(coeff)) * r
            return r
        if e.is_Pow:
            return self._pow(e.base, e.exp)
        if isinstance(e, sp.atan2):
            return ca.atan2(self(e.args[0]), self(e.args[1]))
        if isinstance(e, sp.asin):
            return ca.asin(self(e.args[0]))
        if isinstance(e, sp.Abs):
            return ca.fabs(self(e.args[0]))
        if isinstance(e, sp.Max):
            return self._fold(ca.fmax, e.args)
        if isinstance(e, sp.Min):
            return self._fold(ca.fmin, e.args)
        if isinstance(e, sp.Piecewise):
            # evaluated from the last piece backwards: if c1 then e1 else (if c2 then e2 else ...)
            r = None
            for val, cond in reversed(e.args):
                v = self(val)
                r = v if (r is None or cond is sp.true) else ca.if_else(self(cond), v, r)
            return r
        if isinstance(e, sp.StrictLessThan):
            return self(e.lhs) < self(e.rhs)
        if isinstance(e, sp.LessThan):
            return self(e.lhs) <= self(e.rhs)
        if isinstance(e, sp.StrictGreaterThan):
            return self(e.lhs) > self(e.rhs)
        if isinstance(e, sp.GreaterThan):
            return self(e.lhs) >= self(e.rhs)
        if isinstance(e, sp.And):
            return self._fold(ca.logic_and, e.args)
        if isinstance(e, sp.Or):
            return self._fold(ca.logic_or, e.args)
        if isinstance(e, sp.Not):
            return ca.logic_not(self(e.args[0]))
        raise NotImplementedError(f"no CasADi conversion for {type(e).__name__}: {e}")


def to_casadi(name: str, inputs: list[tuple[str, list]], outputs: list[tuple[str, list]],
              steps: list | tuple = ()) -> ca.Function:
    """Build `ca.Function(name, ...)` from SymPy.

    inputs: [(arg name, [sympy Symbol, ...])]; outputs: [(result name, [sympy expr, ...])]; steps: the
    assignments [(Symbol, expr)] of a symbolic.program.Program the outputs refer to, converted in order.
    """
    sx_in = []
    symmap = {}
    for arg, syms in inputs:
        x = ca.SX.sym(arg, len(syms))
        sx_in.append(x)
        for i, s in enumerate(syms):
            symmap[s] = x[i]
    flat = [sp.sympify(e) for _, exprs in outputs for e in exprs]
    repl, reduced = sp.cse(flat, symbols=sp.numbered_symbols("_cse"), order="canonical")
    conv = _Converter(symmap)
    for s, e in steps:
        conv.memo[s] = conv(e)
    for s, e in repl:
        conv.memo[s] = conv(e)
    sx_flat = [conv(e) for e in reduced]
    sx_out, k = [], 0
    for _, exprs in outputs:
        sx_out.append(ca.vertcat(*sx_flat[k:k + len(exprs)]))
        k += len(exprs)
    sx_out = [ca.cse(o) for o in sx_out] if len(sx_out) == 1 else list(ca.cse(sx_out))
    return ca.Function(name, sx_in, sx_out, [a for a, _ in inputs], [o for o, _ in outputs])
