"""Property tests (hypothesis) of the flagged generated functions: for ANY inputs (NaN, Inf, huge, subnormal
included) the outputs are finite, and a nonzero flag always comes with the documented fallback."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flatquat.codegen.bindings import Buffers
from flatquat.codegen.registry import REGISTRY

FLAGGED = [s for s in REGISTRY if s.has_flag]


def _floats(width):
    return st.one_of(st.floats(width=width), st.sampled_from([0.0, -0.0, 1e-40, -1e-40, 1e30, -1e30, 9.81]))


@pytest.mark.parametrize("prec,width", [("float", 32), ("double", 64)])
@pytest.mark.parametrize("spec", FLAGGED, ids=[s.name for s in FLAGGED])
def test_outputs_finite_for_any_input(prec, width, spec):
    b = Buffers(prec)
    n_in = sum(a.size for a in spec.inputs)

    @settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(st.lists(_floats(width), min_size=n_in, max_size=n_in))
    def check(values):
        it = iter(values)
        args = []
        for a in spec.inputs:
            v = [next(it) for _ in range(a.size)]
            args.append(v[0] if a.scalar else b.arr(v))
        outs = [b.scalar_out() if a.scalar else b.out(a.size) for a in spec.outputs]
        flag = getattr(b.lib, spec.name)(*args, *outs)
        got = {a.name: b.np(o, a.size) for a, o in zip(spec.outputs, outs)}
        for a in spec.outputs:
            assert np.all(np.isfinite(got[a.name])), (spec.name, values, got)
            if flag != 0:
                np.testing.assert_array_equal(got[a.name], np.ravel(spec.fallback[a.name]))
        assert 0 <= flag < 32

    check()
