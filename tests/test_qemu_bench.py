"""Emulator checks of the benchmark (issue 5): the generated C on an emulated STM32F405 (QEMU netduinoplus2)
gives the host's results, and the instruction counters are exact and repeatable.

Skipped (through tests/tooling.py) when arm-none-eabi-gcc or qemu-system-arm is missing, unless FLATQUAT_REQUIRE_TOOLS=1 (CI), where a
missing tool fails. Speed targets are not tested here: `make bench` reports them.
"""
from __future__ import annotations

import numpy as np
import pytest

import tooling
from flatquat.bench import accuracy, arm, cases, measure, stack

pytestmark = [pytest.mark.qemu, pytest.mark.slow]
GEN = tooling.GENERATED
# Norm-wise float32 ULPs (of each output's largest element) the target may differ from the host double build.
ULP_BOUND = 32.0


@pytest.fixture(scope="module")
def tools():
    tooling.need_tools(*arm.TOOLS.values())


def _specs():
    from flatquat.codegen.registry import REGISTRY
    return REGISTRY


@pytest.fixture(scope="module")
def generated(tools, tmp_path_factory):
    """The generated functions (4 random vectors each plus the edge vectors) and the loop, measured once."""
    case_list = [cases.generated_case(s, 4) for s in _specs()] + [measure.loop_case()]
    return measure.measure(case_list, sorted(GEN.glob("fq_*.c")), [GEN], tmp_path_factory.mktemp("gen"),
                           ["flatquat.h"], name="generated")


def test_hand_countable_loop_is_exact(generated):
    r = generated.by_name("bench_loop")
    for n, call in zip(measure.LOOP_N, r.calls):
        assert call.instr == measure.loop_expected(n), f"bench_loop({n}): {call.instr} instructions"
        assert call.by_function == {"bench_loop": measure.loop_expected(n)}
    # the harness overhead in the window is the same for every n: window - instr is constant
    overheads = {c.window - c.instr for c in r.calls}
    assert len(overheads) == 1, overheads


def test_exec_log_and_systick_agree(generated):
    """The two independent counters give the same window for every measured call."""
    bad = [(r.case.name, k, c.window, c.window_systick) for r in generated.results for k, c in enumerate(r.calls)
           if c.window != c.window_systick]
    assert not bad, f"exec log vs SysTick/icount mismatch (case, vector, exec, systick): {bad[:5]}"
    assert generated.crosscheck_ok


def test_counts_repeat_exactly(generated, tmp_path):
    """A second build and run of the same program gives the same count for every call."""
    again = measure.measure([r.case for r in generated.results], sorted(GEN.glob("fq_*.c")), [GEN], tmp_path,
                            ["flatquat.h"], name="again", icount_run=False)
    for a, b in zip(generated.results, again.results):
        assert [c.instr for c in a.calls] == [c.instr for c in b.calls], a.case.name
        assert [c.by_function for c in a.calls] == [c.by_function for c in b.calls], a.case.name


@pytest.mark.parametrize("name", [s.name for s in _specs()])
def test_target_outputs_match_host_double(generated, name):
    acc = accuracy.check(generated.by_name(name))
    assert acc.outputs_finite, f"{name}: a non-finite output on the target"
    assert acc.flags_match, f"{name}: target flags differ from the host build"
    assert acc.worst_ulp_double <= ULP_BOUND, (f"{name}: {acc.worst_ulp_double:.1f} ULP at {acc.worst_element} "
                                               f"(abs {acc.worst_abs_double:.3g})")


def test_no_software_double_in_generated_code(generated):
    soft = {r.case.name: r.soft_double for r in generated.results if r.soft_double}
    assert not soft, f"software-double instructions executed: {soft}"


def test_soft_double_detector_sees_double_code(tools, tmp_path):
    """Negative control: a function that computes in double is caught (instructions in __aeabi_d*)."""
    src = tmp_path / "dbl.c"
    src.write_text("#include <math.h>\nfloat dbl_fn(float x);\n"
                   "float dbl_fn(float x) { return (float)(sqrt((double)x) * 1.000001); }\n")
    case = cases.Case(name="dbl_fn", vectors=np.array([[2.0]], dtype=np.float32), in_domain=[True],
                      thunk="of[0] = dbl_fn(x[0]);", n_out_f=1, decls="float dbl_fn(float x);")
    m = measure.measure([case], [src], [], tmp_path, [], name="dbl", icount_run=False)
    r = m.results[0]
    assert r.soft_double > 0, r.calls[0].by_function
    assert abs(float(r.calls[0].floats[0]) - np.sqrt(2.0) * 1.000001) < 1e-6


def test_measured_stack_within_static_bound(generated):
    """The painted-stack measurement never exceeds the static worst path (frames + call graph)."""
    names = [s.name for s in _specs()]
    static = stack.analyse(generated.program.elf, names, [generated.program.build_dir / "module"])
    for n in names:
        measured = generated.by_name(n).stack_max
        assert measured <= static[n].bytes, f"{n}: measured {measured} B > static {static[n].bytes} B"
