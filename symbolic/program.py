"""Straight-line programs of SymPy assignments, for the forms the target runs.

SymPy re-expands products of sums and distributes numeric factors, which undoes a careful evaluation order (and
turns one reciprocal into several divisions). A `Program` keeps each intermediate as a named symbol: `let(e)`
records `sym = e` and returns `sym`, so the generator converts small expressions in order and the operation
count is the one written. `expand(e)` substitutes every intermediate back: the proofs and the numerical
references use that plain expression, so the program and the mathematics are the same object.
"""
from __future__ import annotations

import contextlib

import sympy as sp


class Program:
    def __init__(self, prefix: str = "_p"):
        self.prefix = prefix
        self.steps: list[tuple[sp.Symbol, sp.Expr]] = []
        self._full: dict = {}

    def let(self, expr):
        expr = sp.sympify(expr)
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1 and expr.args[1].is_Atom):
            return expr
        s = sp.Symbol(f"{self.prefix}{len(self.steps)}", real=True)
        self.steps.append((s, expr))
        self._full[s] = expr.xreplace(self._full)
        return s

    def expand(self, expr):
        return sp.sympify(expr).xreplace(self._full)


_ACTIVE: list[Program | None] = [None]


def let(expr):
    """Record `expr` in the active program (see `recording`), or return it unchanged when none is active."""
    p = _ACTIVE[-1]
    if p is None or not isinstance(expr, (sp.Basic, int, float)):
        return expr          # nothing recording, or not a SymPy value (a Jet: its parts are recorded already)
    return p.let(expr)


@contextlib.contextmanager
def recording(program: Program):
    _ACTIVE.append(program)
    try:
        yield program
    finally:
        _ACTIVE.pop()
