"""Exec-log analysis: split the instruction trace into measured windows, attribute each instruction to the
function it belongs to, find software-double code, and estimate Cortex-M4 cycles from the executed sequence.

A window runs from the instruction after the SysTick read in bench_mark_begin up to and including the read in
bench_mark_end; that is exactly what the SysTick delta measures under -icount. Inside a window, instructions below
__harness_end (main, the marks, the call thunk) are the harness; the rest is the call tree under test.

Each counted instruction also has an owner: the function it lies in when that function belongs to the code under
test, and for library code (a function the module objects do not define: libm, libc, libgcc) the function of the
code under test that ran last before it, i.e. the one that called into the library (library code calls no code
under test back). A shadow call stack (pushed by an executed BL/BLX, popped when a jump lands on the top return
address) gives the instructions inside the dynamic extent of named root functions (e.g. fqc_position_step as the
app calls it), tail calls included.

Generated code that the compiler inlined into its caller (the app's unity build makes the controller's steps
static: fq_core_unity.c) is attributed by the line table instead of the symbol: an instruction whose source line
lies in generated_c/<name>.c, <name> a function of codegen/registry.py, counts as <name> (the objects are
compiled with -g, which changes no code).
"""
from __future__ import annotations

import functools
import re
import subprocess
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flatquat.bench import arm

# Software floating point in double precision: libgcc's soft-fp / ARM EABI helpers and double libm functions.
SOFT_DOUBLE_RE = re.compile(
    r"^(__aeabi_(d\w*|[ilfu]+2d\w*|l2d|ul2d|cdcmp\w*|cdrcmp\w*)|__\w*df[23]?(_\w+)?|__\w*df\w*|__ieee754_(?!\w*f$)\w+|"
    r"__kernel_(?!\w*f$)\w+|(sqrt|sin|cos|tan|asin|acos|atan|atan2|exp|log|pow|fabs|fmax|fmin|floor|ceil|fmod|hypot)"
    r")$")


def is_soft_double(name: str) -> bool:
    return bool(SOFT_DOUBLE_RE.match(name))


@dataclass
class FunctionTable:
    starts: np.ndarray
    ends: np.ndarray
    names: list[str]

    @classmethod
    def from_elf(cls, elf: Path) -> "FunctionTable":
        out = subprocess.run([arm.tool("nm"), "-S", "-n", "--defined-only", str(elf)], capture_output=True,
                             text=True, check=True).stdout
        rows = []
        for line in out.splitlines():
            parts = line.split()
            if len(parts) == 4 and parts[2] in "tTwW":
                rows.append((int(parts[0], 16) & ~1, int(parts[1], 16), parts[3]))
            elif len(parts) == 3 and parts[1] in "tTwW" and not parts[2].startswith("$"):
                rows.append((int(parts[0], 16) & ~1, 0, parts[2]))
        rows.sort()
        # Unsized symbols extend to the next symbol.
        starts = [r[0] for r in rows]
        ends = []
        for k, (s, n, _) in enumerate(rows):
            nxt = starts[k + 1] if k + 1 < len(rows) else s + max(n, 2)
            ends.append(s + n if n else nxt)
        return cls(np.array(starts, dtype=np.int64), np.array(ends, dtype=np.int64), [r[2] for r in rows])

    def index(self, pcs: np.ndarray) -> np.ndarray:
        return np.searchsorted(self.starts, pcs, side="right") - 1

    def name_of(self, pc: int) -> str:
        k = int(self.index(np.array([pc]))[0])
        return self.names[k] if k >= 0 else "?"

    def range_of(self, name: str) -> tuple[int, int]:
        k = self.names.index(name)
        return int(self.starts[k]), int(self.ends[k])


@dataclass
class Insn:
    size: int
    mnemonic: str
    operands: str


_DIS_RE = re.compile(r"^\s*([0-9a-f]+):\s+([0-9a-f]{4}(?: [0-9a-f]{4})?)\s+(\S+)\s*(.*)$")


def disassemble(elf: Path) -> dict[int, Insn]:
    out = subprocess.run([arm.tool("objdump"), "-d", str(elf)], capture_output=True, text=True, check=True).stdout
    insns = {}
    for line in out.splitlines():
        m = _DIS_RE.match(line)
        if not m or m.group(3).startswith("."):
            continue
        raw = m.group(2).replace(" ", "")
        insns[int(m.group(1), 16)] = Insn(len(raw) // 2, m.group(3), m.group(4).split(";")[0].split("@")[0].strip())
    return insns


# ---------------------------------------------------------------------------------------------- cycle model

CYCLE_ASSUMPTIONS = (
    "Cortex-M4 timings (ARM Cortex-M4 TRM, table 3-1, and FPv4-SP timings): zero-wait-state fetches (the STM32F405's "
    "ART accelerator hits), 1 cycle per ALU/FPU add/mul/compare/convert/move, 14 for VDIV.F32 and VSQRT.F32, 3 for "
    "VMLA/VMLS/VFMA/VFMS-family, 2 for a load/store single (1 when pipelined right after another load/store "
    "single), 1+N for LDM/STM/PUSH/POP/VLDM/VSTM/VPUSH/VPOP of N registers, 2 for MLA/MLS, 7 for SDIV/UDIV "
    "(2..12), 1 for IT, a taken branch or a write to PC costs 1+2 (pipeline refill P=2, range 1..3), a "
    "not-taken conditional branch 1. An estimate: bus contention and FPU register dependencies are ignored.")

_COND = r"(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?"
REFILL = 2


def _nregs(ops: str) -> int:
    m = re.search(r"\{([^}]*)\}", ops)
    if not m:
        return 1
    n = 0
    for part in m.group(1).split(","):
        part = part.strip()
        r = re.match(r"([rsd])(\d+)-[rsd]?(\d+)", part)
        k = (int(r.group(3)) - int(r.group(2)) + 1) if r else 1
        if part.startswith("d"):
            k *= 2
        n += k
    return n


def insn_cycles(ins: Insn, taken: bool, prev_ldst: bool) -> tuple[int, bool]:
    """Estimated cycles of one executed instruction, and whether it is a load/store single (for pipelining)."""
    mn = ins.mnemonic.lower().split(".")[0] if not ins.mnemonic.lower().startswith("v") else ins.mnemonic.lower()
    ops = ins.operands.lower()
    writes_pc = "pc" in ops.split(",")[0] or ("{" in ops and "pc" in ops and not mn.startswith("push"))
    if mn.startswith("v"):
        base = mn.split(".")[0]
        if base in ("vdiv", "vsqrt"):
            return 14, False
        if base in ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"):
            return 3, False
        if base in ("vldr", "vstr"):
            return (1 if prev_ldst else 2), True
        if base in ("vpush", "vpop") or base.startswith(("vldm", "vstm")):
            return 1 + _nregs(ops), False
        return 1, False
    if re.fullmatch(r"(ldr|str)(b|h|sb|sh)?" + _COND, mn) or re.fullmatch(r"(ldr|str)" + _COND + r"(b|h|sb|sh)?", mn):
        c = 1 if prev_ldst else 2
        return c + (REFILL + 1 if mn.startswith("ldr") and ops.startswith("pc") else 0), True
    if re.fullmatch(r"(ldrd|strd)" + _COND, mn):
        return 3, False
    if mn.startswith(("push", "pop", "ldm", "stm")):
        return 1 + _nregs(ops) + (REFILL + 1 if writes_pc and mn.startswith(("pop", "ldm")) else 0), False
    if re.fullmatch(r"(b|bl|blx|bx|cbz|cbnz)" + _COND, mn):
        if mn.startswith("bl"):
            return 1 + REFILL, False
        return (1 + REFILL if taken else 1), False
    if re.fullmatch(r"(tbb|tbh)" + _COND, mn):
        return 2 + 1 + REFILL, False
    if re.fullmatch(r"(mla|mls)" + _COND, mn):
        return 2, False
    if re.fullmatch(r"(sdiv|udiv)" + _COND, mn):
        return 7, False
    if writes_pc and mn.startswith(("mov", "add")):
        return 1 + REFILL, False
    return 1, False


@dataclass
class Window:
    total: int                         # every instruction in the window (harness included): the SysTick figure
    counted: int                       # the call tree under test
    by_function: Counter = field(default_factory=Counter)
    soft_double: int = 0
    cycles: int = 0
    by_owner: Counter = field(default_factory=Counter)     # (owner, function) -> instructions; sums to by_function
    trees: dict = field(default_factory=dict)              # root -> Counter like by_owner, inside the root's calls


_CALL_RE = re.compile(r"^(bl|blx)" + r"(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?(\.w|\.n)?$")


def owners(names: list[str], module_functions: set[str] | None) -> list[str]:
    """The owner of each counted instruction, given the function of each (see the module docstring): library
    code is charged to the code under test that ran last before it ("?" when none did). Without
    module_functions every function is its own owner."""
    if module_functions is None:
        return list(names)
    out, last = [], "?"
    for n in names:
        if n in module_functions:
            last = n
        out.append(last)
    return out


def call_extents(seg: list[int], nxt: list[int], insns: dict[int, Insn], entries: dict[int, str]) -> list[set[str]]:
    """For each executed instruction of seg (next PCs in nxt), the roots (entry address -> name) whose call it
    runs inside. Shadow stack: an executed BL/BLX that leaves pushes its return address; a jump that lands on
    the top return address pops it. A root entered at stack depth d lasts until depth d - 1 is reached again (a
    root entered by a tail call ends where its caller's frame ends)."""
    stack: list[int] = []
    active: dict[str, int] = {}
    inside = []
    prev_jumped = False
    for pc, npc in zip(seg, nxt):
        if prev_jumped and stack and pc == stack[-1]:
            stack.pop()
            for r in [r for r, d in active.items() if len(stack) < d]:
                del active[r]
        r = entries.get(pc)
        if r is not None and r not in active:
            active[r] = len(stack)
        inside.append(set(active))
        ins = insns.get(pc)
        size = ins.size if ins is not None else 2
        prev_jumped = npc != pc + size
        if ins is not None and prev_jumped and _CALL_RE.match(ins.mnemonic.lower()):
            stack.append(pc + size)
    return inside


@functools.lru_cache(maxsize=None)
def generated_functions() -> frozenset[str]:
    """The generated functions: every spec of codegen/registry.py, the library functions (REGISTRY) and the
    controller's steps (STEPS)."""
    from flatquat.codegen.registry import REGISTRY, STEPS
    return frozenset(s.name for s in REGISTRY + STEPS)


def source_functions(elf: Path, pcs: list[int], names: frozenset[str]) -> dict[int, str]:
    """PC -> <name> for the PCs whose line-table entry is in a file <name>.c of the folder generated_c, <name> in
    names (addr2line: the innermost location, so code inlined into a caller keeps its own file)."""
    if not pcs:
        return {}
    out = subprocess.run([arm.tool("addr2line"), "-e", str(elf)], input="\n".join(f"{pc:#x}" for pc in pcs),
                         capture_output=True, text=True, check=True).stdout.splitlines()
    if len(out) != len(pcs):
        raise RuntimeError(f"addr2line gave {len(out)} lines for {len(pcs)} addresses")
    found = {}
    for pc, loc in zip(pcs, out):
        path = Path(loc.rsplit(":", 1)[0].split(" (discriminator")[0])
        if path.suffix == ".c" and path.parent.name == "generated_c" and path.stem in names:
            found[pc] = path.stem
    return found


def analyse(pcs: list[int], elf: Path, module_functions: set[str] | None = None,
            roots: tuple[str, ...] = ()) -> list[Window]:
    """The measured windows of an exec log, in program order. module_functions: the functions of the code under
    test (for the owners); roots: functions whose calls get their own breakdown (Window.trees)."""
    syms = arm.symbols(elf)
    table = FunctionTable.from_elf(elf)
    insns = disassemble(elf)
    pcs_a = np.asarray(pcs, dtype=np.int64)
    begins = np.nonzero(pcs_a == syms["bench_read_begin"])[0]
    ends = np.nonzero(pcs_a == syms["bench_read_end"])[0]
    if len(begins) != len(ends) or np.any(ends <= begins):
        raise RuntimeError(f"unbalanced marks in the exec log: {len(begins)} begins, {len(ends)} ends")
    harness_end = syms["__harness_end"]
    inlined = source_functions(elf, np.unique(pcs_a[pcs_a >= harness_end]).tolist(), generated_functions())
    if module_functions is not None:
        module_functions = set(module_functions) | set(inlined.values())
    windows = []
    for b, e in zip(begins, ends):
        seg = pcs_a[b + 1:e + 1]
        nxt = pcs_a[b + 2:e + 2]
        mask = seg >= harness_end
        counted = seg[mask]
        idx = table.index(counted)
        names = [table.names[k] if k >= 0 else "?" for k in idx.tolist()]
        names = [inlined.get(pc, n) for pc, n in zip(counted.tolist(), names)]
        by_func = Counter()
        for _, n in sorted(zip(idx.tolist(), names)):  # in address order (the order of ties in a breakdown)
            by_func[n] += 1
        soft = sum(n for f, n in by_func.items() if is_soft_double(f))
        own = owners(names, module_functions)
        by_owner = Counter(zip(own, names))
        trees = {}
        if roots:
            entries = {table.range_of(r)[0]: r for r in roots if r in table.names}
            inside = call_extents(seg.tolist(), nxt.tolist(), insns, entries)
            inside_counted = [x for x, m in zip(inside, mask.tolist()) if m]
            for r in roots:
                trees[r] = Counter(pair for pair, x in zip(zip(own, names), inside_counted) if r in x)
        cyc, prev = 0, False
        for pc, npc in zip(seg[mask].tolist(), nxt[mask].tolist()):
            ins = insns.get(pc)
            if ins is None:
                cyc += 1
                prev = False
                continue
            c, prev = insn_cycles(ins, taken=(npc != pc + ins.size), prev_ldst=prev)
            cyc += c
        windows.append(Window(total=int(e - b), counted=int(mask.sum()), by_function=by_func, soft_double=soft,
                              cycles=cyc, by_owner=by_owner, trees=trees))
    return windows
