"""Build one benchmark program for a list of cases, run it twice on QEMU (SysTick under -icount, and the exec
log), and return per-call records: instructions (exact, from the exec log), the SysTick cross-check, a cycle
estimate, stack, software-double instructions, the per-function breakdown, and the outputs.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flatquat.bench import arm, cases as cases_mod, trace

# A hand-countable loop: bench_loop(n) executes 2 n + 1 instructions (bench/target/loop.S).
LOOP_N = (1, 10, 1000)


def loop_case() -> cases_mod.Case:
    vec = np.array([[n] for n in LOOP_N], dtype=np.float32)
    return cases_mod.Case(name="bench_loop", vectors=vec, in_domain=[True] * len(LOOP_N),
                          thunk="bench_loop((uint32_t)x[0]);", n_out_f=0,
                          decls="void bench_loop(uint32_t n);", labels=[f"n={n}" for n in LOOP_N])


def loop_expected(n: int) -> int:
    return 2 * n + 1


@dataclass
class Call:
    instr: int                 # instructions of the call tree under test (exec log)
    window: int                # every instruction between the two SysTick reads (exec log)
    window_systick: int        # the same window from the SysTick delta under -icount
    cycles: int                # Cortex-M4 cycle estimate (trace.CYCLE_ASSUMPTIONS)
    stack_bytes: int           # measured: painted stack the call overwrote
    soft_double: int
    by_function: Counter
    ints: list[int]
    floats: np.ndarray
    by_owner: Counter = field(default_factory=Counter)  # (owner, function) -> instructions (trace.owners)
    trees: dict = field(default_factory=dict)           # root function -> the same, inside its calls


@dataclass
class CaseResult:
    case: cases_mod.Case
    calls: list[Call] = field(default_factory=list)

    def domain_calls(self) -> list[Call]:
        return [c for c, d in zip(self.calls, self.case.in_domain) if d]

    @property
    def instr_max(self) -> int:
        return max(c.instr for c in self.domain_calls())

    @property
    def instr_min(self) -> int:
        return min(c.instr for c in self.domain_calls())

    @property
    def instr_all_max(self) -> int:
        return max(c.instr for c in self.calls)

    @property
    def cycles_max(self) -> int:
        return max(c.cycles for c in self.domain_calls())

    @property
    def stack_max(self) -> int:
        return max(c.stack_bytes for c in self.calls)

    @property
    def soft_double(self) -> int:
        return sum(c.soft_double for c in self.calls)

    def worst_call(self) -> Call:
        return max(self.domain_calls(), key=lambda c: c.instr)


@dataclass
class Measurement:
    program: arm.Program
    cases_source: Path
    results: list[CaseResult]
    high_water: int
    crosscheck_ok: bool

    def by_name(self, name: str) -> CaseResult:
        for r in self.results:
            if r.case.name == name:
                return r
        raise KeyError(name)


def measure(case_list: list[cases_mod.Case], module_sources: list[Path], include_dirs: list[Path],
            build_dir: Path, includes: list[str], name: str = "bench", extra_cflags: list[str] = (),
            icount_run: bool = True, prelude: str = "", roots: tuple[str, ...] = ()) -> Measurement:
    """roots: functions whose calls get their own per-owner breakdown (Call.trees)."""
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    src = build_dir / f"{name}_cases.c"
    src.write_text(cases_mod.emit_cases_c(case_list, includes, prelude))
    prog = arm.build_program(build_dir, module_sources, src, include_dirs, list(extra_cflags), name=name)
    syms = arm.symbols(prog.elf)
    log = build_dir / f"{name}.exec.log"
    run_x = arm.run_qemu(prog.elf, icount_shift=None, exec_log=log, trace_from=syms["__traced_start"])
    windows = trace.analyse(arm.exec_log_pcs(log), prog.elf, arm.code_functions(prog.module_objects), roots)
    res_x, high_water = arm.parse_results(run_x.stdout)
    if icount_run:
        run_i = arm.run_qemu(prog.elf, icount_shift=arm.ICOUNT_SHIFT)
        res_i, _ = arm.parse_results(run_i.stdout)
    else:
        res_i = res_x
    if not (len(res_x) == len(res_i) == len(windows)):
        raise RuntimeError(f"{name}: {len(res_x)} results, {len(res_i)} icount results, {len(windows)} windows")
    results = [CaseResult(c) for c in case_list]
    ok = True
    for rx, ri, w in zip(res_x, res_i, windows):
        case = case_list[rx.case]
        ints, floats = cases_mod.decode(case, rx.words)
        sys_w = arm.ticks_to_instructions(ri.ticks) if icount_run else -1
        ok &= (not icount_run) or sys_w == w.total
        results[rx.case].calls.append(Call(instr=w.counted, window=w.total, window_systick=sys_w, cycles=w.cycles,
                                           stack_bytes=rx.stack_bytes, soft_double=w.soft_double,
                                           by_function=w.by_function, ints=ints, floats=floats,
                                           by_owner=w.by_owner, trees=w.trees))
    return Measurement(program=prog, cases_source=src, results=results, high_water=high_water, crosscheck_ok=bool(ok))
