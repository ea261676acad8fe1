"""Static worst-path stack: per-function frames and the call graph of the linked ELF.

Frames come from GCC's -fstack-usage (.su files) for the objects we compile, and from the prologue in the
disassembly (push / vpush / sub sp) for library code (libm, libgcc) that has no .su file; the call graph from the
direct calls (bl) and tail calls (b.w to another function). Indirect calls cannot be followed and are reported.
"""
from __future__ import annotations

import bisect
import re
from dataclasses import dataclass, field
from pathlib import Path

from flatquat.bench import trace


@dataclass
class StackReport:
    root: str
    bytes: int
    path: list[str]
    frames: dict[str, int]
    indirect: list[str] = field(default_factory=list)   # functions on the graph with indirect calls


def su_frames(build_dirs: list[Path]) -> dict[str, int]:
    """Function -> frame bytes from every .su file under the build dirs (static frames only)."""
    frames = {}
    for d in build_dirs:
        for su in Path(d).rglob("*.su"):
            for line in su.read_text().splitlines():
                parts = line.split("\t")
                if len(parts) >= 3:
                    name = parts[0].rsplit(":", 1)[-1]
                    frames[name] = max(frames.get(name, 0), int(parts[1]))
    return frames


def _prologue_frame(insns: list[tuple[int, trace.Insn]]) -> int:
    total = 0
    for _, ins in insns[:12]:
        mn, ops = ins.mnemonic.lower(), ins.operands.lower()
        if mn.startswith(("push", "stmdb")) and ("sp!" in ops or mn.startswith("push")):
            total += 4 * trace._nregs(ops)
        elif mn.startswith("vpush") or (mn.startswith("vstmdb") and "sp!" in ops):
            total += 4 * trace._nregs(ops)
        elif mn.startswith(("sub", "subw")) and ops.startswith("sp"):
            m = re.search(r"#(\d+)", ops)
            if m:
                total += int(m.group(1))
        elif mn.startswith("str") and "[sp, #-" in ops and "]!" in ops:
            m = re.search(r"#-(\d+)", ops)
            total += int(m.group(1)) if m else 0
    return total


def analyse(elf: Path, roots: list[str], build_dirs: list[Path]) -> dict[str, StackReport]:
    table = trace.FunctionTable.from_elf(elf)
    insns = trace.disassemble(elf)
    ordered = sorted(insns.items())
    pcs = [pc for pc, _ in ordered]
    by_func: dict[str, list[tuple[int, trace.Insn]]] = {}
    for k, name in enumerate(table.names):
        s, e = int(table.starts[k]), int(table.ends[k])
        by_func[name] = ordered[bisect.bisect_left(pcs, s):bisect.bisect_left(pcs, e)]
    su = su_frames(build_dirs)
    frames, calls, indirect = {}, {}, set()
    for name, body in by_func.items():
        frames[name] = su.get(name, _prologue_frame(body))
        callees = set()
        s, e = table.range_of(name)
        for _, ins in body:
            mn = ins.mnemonic.lower()
            m = re.match(r"([0-9a-f]+)\s+<([^>+]+)>", ins.operands)
            if mn.startswith("bl") and not mn.startswith("blx"):
                if m:
                    callees.add(m.group(2))
            elif mn.startswith("blx"):
                indirect.add(name)
            elif mn.startswith("b") and m:
                target = int(m.group(1), 16)
                if not (s <= target < e) and m.group(2) in by_func:   # a tail call
                    callees.add(m.group(2))
        calls[name] = callees

    memo: dict[str, tuple[int, list[str]]] = {}

    def worst(f: str, active: frozenset) -> tuple[int, list[str]]:
        if f in memo:
            return memo[f]
        best, best_path = 0, []
        for c in sorted(calls.get(f, ())):   # sorted: a tie between two paths is broken the same on every run
            if c in active or c not in frames:
                continue   # recursion (none expected) or an unknown symbol
            d, p = worst(c, active | {c})
            if d > best:
                best, best_path = d, p
        res = (frames.get(f, 0) + best, [f] + best_path)
        memo[f] = res
        return res

    reports = {}
    for r in roots:
        if r not in frames:
            continue
        d, p = worst(r, frozenset({r}))
        reach, todo = set(), [r]
        while todo:
            f = todo.pop()
            if f in reach:
                continue
            reach.add(f)
            todo.extend(calls.get(f, ()))
        reports[r] = StackReport(root=r, bytes=d, path=p, frames={f: frames[f] for f in p},
                                 indirect=sorted(reach & indirect))
    return reports
