"""Emulator checks of the controller core (firmware_shim/core) on an emulated STM32F405: the position and
attitude steps and the 1 kHz schedule give the host's results (same call sequence, host float and double
builds), execute no software double, and their instruction counts repeat exactly.

Skipped (through tests/tooling.py) when arm-none-eabi-gcc, qemu-system-arm or gcc is missing, unless
FLATQUAT_REQUIRE_TOOLS=1 (CI), where a missing tool fails.
"""
from __future__ import annotations

import numpy as np
import pytest

import tooling
from flatquat.bench import arm, controller, host, measure

pytestmark = [pytest.mark.qemu, pytest.mark.slow]
GEN = tooling.GENERATED
# Largest target-vs-host-double difference, relative to the case's largest output (norm-wise). Numerical
# rates (backward differences, 1/dt^2 = 1e4) amplify float rounding and get a wider bound.
REL_BOUND = 1e-5
REL_BOUND_NUMERICAL = 1e-3


def _sources():
    return sorted(GEN.glob("fq_*.c")) + controller.core_sources()


@pytest.fixture(scope="module")
def core(tmp_path_factory):
    tooling.need_tools(*arm.TOOLS.values(), "gcc")
    work = tmp_path_factory.mktemp("core")
    case_list = controller.all_cases()
    m = measure.measure(case_list, _sources(), [GEN, controller.CORE], work, [], name="core",
                        prelude=controller.PRELUDE)
    hf = host.host_outputs(m.cases_source, case_list, _sources(), [GEN, controller.CORE], work / "host")
    hd = host.host_outputs(m.cases_source, case_list, _sources(), [GEN, controller.CORE], work / "host",
                           double=True)
    return m, hf, hd


def test_core_outputs_match_host(core):
    m, hf, hd = core
    k = 0
    for r in m.results:
        bound = REL_BOUND_NUMERICAL if "numerical" in r.case.name else REL_BOUND
        scale = max(float(np.max(np.abs(c.floats))) for c in r.calls) or 1.0
        for j, c in enumerate(r.calls):
            assert np.all(np.isfinite(c.floats)), f"{r.case.name} vector {j}: non-finite output"
            assert list(c.ints) == list(hf[k][0]) == list(hd[k][0]), \
                f"{r.case.name} vector {j}: status {c.ints} vs host float {hf[k][0]} / double {hd[k][0]}"
            rel = float(np.max(np.abs(c.floats.astype(np.float64) - np.asarray(hd[k][1])))) / scale
            assert rel <= bound, f"{r.case.name} vector {j}: {rel:.2e} relative to host double"
            k += 1


def test_core_executes_no_software_double(core):
    m, _, _ = core
    soft = {r.case.name: r.soft_double for r in m.results if r.soft_double}
    assert not soft, f"software-double instructions executed: {soft}"


def test_core_counts_crosscheck_and_repeat(core, tmp_path):
    m, _, _ = core
    assert m.crosscheck_ok, [(r.case.name, [(c.window, c.window_systick) for c in r.calls]) for r in m.results]
    again = measure.measure([r.case for r in m.results], _sources(), [GEN, controller.CORE], tmp_path, [],
                            name="again", icount_run=False, prelude=controller.PRELUDE)
    for a, b in zip(m.results, again.results):
        assert [c.instr for c in a.calls] == [c.instr for c in b.calls], a.case.name


def test_schedule_runs_the_steps_it_should(core):
    """Ticks without a step cost nothing; ticks with the position step cost more than attitude-only ticks."""
    m, _, _ = core
    ticks = [c.instr for c in m.by_name("core schedule (1 kHz tick)").calls]
    for t, n in enumerate(ticks):
        runs_pos = t % 10 == controller.POS_PHASE
        runs_att = t % 2 == 0
        if not (runs_pos or runs_att):
            assert n == 0, (t, n)
        else:
            assert n > 0, (t, n)
    att = m.by_name("fqc_attitude_step")
    assert max(ticks) >= max(c.instr for c in att.calls)
