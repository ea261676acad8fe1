"""Outputs of the emulated Cortex-M4F against the host builds of the same functions: the double build (the
accuracy of single precision on the target) and the float build (same code, different compiler, FMA contraction
and libm), in float32 ULPs; and the int flags, which must agree with the host float build on every vector.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flatquat.bench import cases as cases_mod
from flatquat.bench.measure import CaseResult


@dataclass
class Accuracy:
    name: str
    worst_ulp_double: float          # in-domain vectors, vs the host double build
    worst_element: str               # "<output>[<i>] of vector <k>"
    worst_abs_double: float
    worst_ulp_float: float           # in-domain vectors, vs the host float build
    flags_match: bool                # every vector: target flags == host float flags (and == host double)
    outputs_finite: bool             # every vector, edge cases included
    n_vectors: int


def _element_name(spec, j: int) -> str:
    off = 0
    for a in spec.outputs:
        if j < off + a.size:
            return f"{a.name}[{j - off}]" if not a.scalar else a.name
        off += a.size
    return f"out[{j}]"


def check(result: CaseResult) -> Accuracy:
    case = result.case
    spec = case.spec
    worst_u, worst_el, worst_abs, worst_uf = 0.0, "-", 0.0, 0.0
    flags_ok, finite = True, True
    for k, (row, call, dom) in enumerate(zip(case.vectors, result.calls, case.in_domain)):
        flag_d, ref_d = cases_mod.host_call(spec, "double", row)
        flag_f, ref_f = cases_mod.host_call(spec, "float", row)
        finite &= bool(np.all(np.isfinite(call.floats)))
        if spec.has_flag:
            flags_ok &= call.ints[0] == flag_f == flag_d
        if not dom:
            continue
        # outputs of each argument measured at that argument's own scale
        off = 0
        for a in spec.outputs:
            sl = slice(off, off + a.size)
            u = cases_mod.ulp_errors(call.floats[sl], ref_d[sl])
            uf = cases_mod.ulp_errors(call.floats[sl], ref_f[sl])
            j = int(np.argmax(u))
            if u[j] > worst_u:
                worst_u, worst_el = float(u[j]), f"{_element_name(spec, off + j)} of vector {k}"
            worst_abs = max(worst_abs, float(np.max(np.abs(call.floats[sl] - ref_d[sl]))))
            worst_uf = max(worst_uf, float(np.max(uf)))
            off += a.size
    return Accuracy(case.name, worst_u, worst_el, worst_abs, worst_uf, bool(flags_ok), bool(finite),
                    len(case.vectors))
