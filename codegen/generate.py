"""`flatquat codegen`: SymPy (symbolic/) -> CasADi SX (sympy2casadi) -> C (emit_c) for every registry entry.

Writes generated_c/: flatquat.h (types, flags, prototypes), one fq_<name>.c per function, README.md.
Deterministic: no timestamps, no paths, fixed iteration order; a rerun is byte-identical.
"""
from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import casadi as ca
import sympy as sp

from flatquat.paths import code_digest
from flatquat.codegen import emit_c
from flatquat.codegen import types
from flatquat.codegen import vehicles
from flatquat.codegen.registry import CONSTANTS, FLAGS, REGISTRY, STEPS, Spec
from flatquat.codegen.sympy2casadi import to_casadi


FLAG_NAMES = tuple((val, name) for name, val, _ in FLAGS)


def versions() -> str:
    return f"sympy {version('sympy')}, casadi {version('casadi')}, cffi {version('cffi')}"


def banner(what: str) -> str:
    return (
        "/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.\n"
        f" * Generator: flatquat codegen (codegen/generate.py), {versions()}.\n"
        f" * {what}\n"
        " */\n"
    )


@dataclass
class Generated:
    spec: Spec
    function: ca.Function
    ops: int
    source: str


def casadi_function(spec: Spec) -> ca.Function:
    """The SX function of the spec's runtime program: its outputs, then (lhs, rhs) of each flag condition."""
    ex, prog = spec.program()
    syms = spec.symbols()
    outs = [(o.name, list(ex[o.name])) for o in spec.outputs]
    for k, (_, lhs, rhs) in enumerate(ex.get("flag", [])):
        outs.append((f"flag{k}", [lhs, rhs]))
    if "finite" in ex:
        outs.append(("finite", list(ex["finite"])))
    return to_casadi(spec.name, [(a.name, syms[a.name]) for a in spec.inputs], outs, prog.steps)


# The linkage of the controller's steps: empty (external) unless a unity build defines it `static` before the
# header, as the Crazyflie app does (fq_core_unity.c), so that the compiler may inline a step into the core's one
# call of it. build_bindings.header_cdef drops the word for cffi.
STEP_LINKAGE = "FQ_STEP_LINKAGE"


def c_signature(spec: Spec, name: str | None = None, real: str = "fq_real") -> str:
    """The C prototype of a registry entry (by default its own name and fq_real)."""
    params = []
    for a in spec.inputs:
        if a.struct:
            params.append(f"const {a.struct} *{a.name}")
        else:
            params.append(f"{real} {a.name}" if a.scalar else f"const {real} {a.name}[{a.size}]")
    for a in spec.outputs:
        if a.struct:
            params.append(f"{a.struct} *{a.name}")
        else:
            params.append(f"{real} *{a.name}" if a.scalar else f"{real} {a.name}[{a.size}]")
    ret = "int" if spec.has_flag else "void"
    linkage = f"{STEP_LINKAGE} " if spec in STEPS and name is None else ""
    return f"{linkage}{ret} {name or spec.name}({', '.join(params)})"


def _store(a, i: int, value: str) -> str:
    if a.struct:
        return f"{a.access(i)} = {value};"
    return f"*{a.name} = {value};" if a.scalar else f"{a.name}[{i}] = {value};"


def c_source(spec: Spec, f: ca.Function) -> tuple[str, int]:
    ops = emit_c.operation_count(f)
    lines, outputs = emit_c.body(f, [a.access if a.struct else a.name for a in spec.inputs],
                                 [a.scalar for a in spec.inputs])
    out = [banner(f"Implements {spec.equations} from {spec.source}. Operations: {ops}."),
           '#include "fq_steps.h"' if spec in STEPS else '#include "flatquat.h"', "", f"/* {spec.doc} */",
           c_signature(spec), "{"]
    out += lines
    vals = {o.name: [outputs.get(k, {}).get(i, "FQ_C(0.0)") for i in range(o.n)]
            for k, o in enumerate(spec.outputs)}
    stores = [_store(o, i, v) for o in spec.outputs for i, v in enumerate(vals[o.name])]
    if not spec.has_flag:
        out += ["  " + s for s in stores]
    else:
        ex, _ = spec.program()
        bits = dict(FLAG_NAMES)
        if "finite" in ex:   # values finite only when every output is (the spec's "finite")
            probe = outputs[len(spec.outputs) + len(ex["flag"])]
            every = " + ".join(probe[i] for i in range(len(ex["finite"])))
            probe_doc = ("  /* NaN or Inf in any output shows in these values (the spec's \"finite\", "
                         "codegen/registry.py: every", "     input enters them), and makes their sum times zero NaN "
                         "(no -ffast-math: the compiler keeps it). */")
        else:
            every = " + ".join(v for o in spec.outputs for v in vals[o.name])
            probe_doc = ("  /* NaN or Inf in any output makes this sum times zero NaN (no -ffast-math: the compiler "
                         "keeps it);", "     inside the domain that can only come from a non-finite input. */")
        fallback = [_store(o, i, _fallback_value(spec, o, i)) for o in spec.outputs for i in range(o.n)]
        conds = []
        for k, (b, _, _) in enumerate(ex["flag"]):
            cond = outputs[len(spec.outputs) + k]
            conds.append((bits[b], cond.get(0, "FQ_C(0.0)"), cond.get(1, "FQ_C(0.0)")))
        # One test on the fast path: every domain condition negated (so NaN fails it too), the first one with the
        # finite probe added. The slow path then says which condition failed.
        fast = " || ".join(f"!(({l} + finite_probe) >= {r})" if k == 0 else f"!({l} >= {r})"
                           for k, (_, l, r) in enumerate(conds))
        out += [
            *probe_doc,
            f"  const fq_real finite_probe = ({every}) * FQ_C(0.0);",
            f"  if ({fast}) {{",
            "    int flag = 0;",
        ]
        for bname, l, r in conds:
            out += [f"    if ({l} < {r}) {{", f"      flag |= {bname};", "    }"]
        out += ["    if (flag == 0) {", "      flag = FQ_FLAG_NONFINITE;", "    }"]
        out += ["    " + s for s in fallback]
        out += ["    return flag;", "  }"]
        out += ["  " + s for s in stores]
        out += ["  return FQ_OK;"]
    out += ["}", ""]
    return "\n".join(out), ops


def _fallback_value(spec: Spec, o, i: int) -> str:
    """The C value output o[i] takes on a flag: a number, or "=input" (that input's element, which has the output's
    shape or struct: the state left unchanged); for a struct output also a list of "field=number" (every element)
    or "field=n0,n1,..." (one per element) by field."""
    v = spec.fallback[o.name]
    if isinstance(v, str):
        src = next(a for a in spec.inputs if a.name == v[1:])
        if src.struct != o.struct:
            raise ValueError(f"{spec.name}: fallback {o.name} = {src.name} needs the same struct")
        return src.access(i)
    if o.struct:
        field, idx, _ = o.fields()[i]
        for rule in v:
            name, val = rule.split("=", 1)
            if name == field:   # one number for every element, or one per element
                vs = val.split(",")
                return emit_c.literal(float(vs[max(idx, 0)] if len(vs) > 1 else vs[0]))
        raise KeyError(f"{spec.name}: no fallback for {o.name}.{field}")
    return emit_c.literal(v[i])


def _literal_c(v) -> str:
    return emit_c.literal(float(sp.Rational(v)))


# cffi reads its declarations from the header itself, between these markers (codegen/build_bindings.py,
# header_cdef): no second copy of the declarations exists.
CDEF_BEGIN = "/* CDEF-BEGIN */"
CDEF_END = "/* CDEF-END */"


def header(generated: list[Generated]) -> str:
    out = [banner("The flatquat C API: the paper's equations for any fq_real precision."),
           "#ifndef FLATQUAT_H", "#define FLATQUAT_H", "",
           "/* Conventions: quaternions [q0, q1, q2, q3], scalar first, q0 >= 0; qv = [q1, q2, q3];",
           " * 3x3 matrices row-major; SI units (m, s, kg, N, N m, rad). Compile with -DFQ_DOUBLE for double;",
           " * the float build uses only single-precision arithmetic and float libm functions.",
           " * Outputs may alias inputs: every input is read before any output is written.",
           " * No heap, no static state, no stdio. */", "",
           "#include <math.h>", "#include <stdint.h>", "",
           "#ifdef FQ_DOUBLE",
           "typedef double fq_real;",
           "#define FQ_C(x) x",
           "#define FQ_SQRT sqrt", "#define FQ_FABS fabs", "#define FQ_ATAN2 atan2", "#define FQ_ASIN asin",
           "#else",
           "typedef float fq_real;",
           "#define FQ_C(x) x##f",
           "#define FQ_SQRT sqrtf", "#define FQ_FABS fabsf", "#define FQ_ATAN2 atan2f", "#define FQ_ASIN asinf",
           "#endif", "",
           "/* Flag bits returned by the int functions (a bitwise OR; 0 inside the domain). When nonzero, the",
           " * outputs hold the documented finite fallback, never NaN or Inf. */"]
    out.append(CDEF_BEGIN)
    for name, val, doc in FLAGS:
        out.append(f"#define {name} {val}  /* {doc} */")
    out.append(CDEF_END)
    out.append("")
    for name, val, doc in CONSTANTS:
        out.append(f"#define {name} {_literal_c(val)}  /* {doc} */")
    out.append("")
    out += ["#ifdef __cplusplus", 'extern "C" {', "#endif", "", CDEF_BEGIN]
    out += _prototypes([g for g in generated if g.spec in REGISTRY])
    out += [CDEF_END, "", "#ifdef __cplusplus", "}", "#endif", "", "#endif /* FLATQUAT_H */", ""]
    return "\n".join(out)


def steps_header(generated: list[Generated]) -> str:
    """fq_steps.h: the controller's steps (STEPS) and the structs they read, for the controller core."""
    out = [banner("The controller's steps: the arithmetic of the core's position and attitude steps."),
           "#ifndef FQ_STEPS_H", "#define FQ_STEPS_H", "", '#include "flatquat.h"', "",
           f"/* {STEP_LINKAGE}: the steps' linkage, external unless a unity build defines it static first (the",
           " * Crazyflie app's fq_core_unity.c: then the compiler may inline a step into the core's one call). */",
           f"#ifndef {STEP_LINKAGE}", f"#define {STEP_LINKAGE}", "#endif", "",
           "/* A step takes its inputs, its state and its outputs as the small structs below, each by pointer; the",
           " * state it reads and the state it returns are two structs, never the same pointer (the core copies the",
           " * next state into place). */", "",
           "#ifdef __cplusplus", 'extern "C" {', "#endif", "", CDEF_BEGIN, "",
           "/* The structs the generated steps read (codegen/types.py; the controller core names them fqc_*). */"]
    for st in types.STRUCTS:
        out += st.declaration() + [""]
    out += _prototypes([g for g in generated if g.spec in STEPS])
    out += [CDEF_END, "", "#ifdef __cplusplus", "}", "#endif", "", "#endif /* FQ_STEPS_H */", ""]
    return "\n".join(out)


def _prototypes(generated: list[Generated]) -> list[str]:
    out = []
    for g in generated:
        s = g.spec
        out.append(f"/* {s.name}: {s.doc}")
        out.append(f" *   Paper: {s.equations}. Source: {s.source}. Operations: {g.ops}.")
        for a in s.inputs:
            out.append(f" *   in  {a.name}: {a.doc or 'dimensionless'}")
        for a in s.outputs:
            out.append(f" *   out {a.name}: {a.doc or 'dimensionless'}")
        if s.has_flag:
            fb = "; ".join(f"{k} = {v[1:]} (unchanged)" if isinstance(v, str) else
                           f"{k}: " + ", ".join(v) if all(isinstance(x, str) for x in v) else f"{k} = {v}"
                           for k, v in s.fallback.items())
            out.append(f" *   Returns 0 or {s.flag_doc}; then outputs: {fb}.")
        out.append(" */")
        out.append(c_signature(s) + ";")
        out.append("")
    return out


def readme(generated: list[Generated]) -> str:
    rows = "\n".join(f"| `{g.spec.name}` | {g.spec.equations} | {g.ops} | `fq_{g.spec.name[3:]}.c` |"
                     for g in generated)
    return f"""# generated_c/ — GENERATED, do not edit

Every file in this folder is written by `make codegen` (`flatquat codegen`, codegen/generate.py) from the SymPy
derivation in symbolic/ ({versions()}). Edit symbolic/ or codegen/ and regenerate; the drift test
(tests/test_codegen.py) fails when these files and the generator disagree.

Use: add `flatquat.h` and the `fq_*.c` files to your build. Single precision by default; `-DFQ_DOUBLE` for double.
Needs only `<math.h>` (sqrtf, fabsf; atan2f and asinf for fq_euler). No heap, no static data, no stdio.
`fq_steps.h` declares the controller's steps (the arithmetic of the core's position and attitude steps,
symbolic/steps.py) and the structs they read; firmware_shim/core includes it.

| function | paper | operations | file |
|---|---|---|---|
{rows}
"""


def generate_all() -> list[Generated]:
    gens = []
    for s in REGISTRY + STEPS:
        f = casadi_function(s)
        src, ops = c_source(s, f)
        gens.append(Generated(s, f, ops, src))
    return gens


def render() -> dict[str, str]:
    """All files of generated_c/ as {file name: text}."""
    gens = generate_all()
    files = {f"fq_{g.spec.name[3:]}.c": g.source for g in gens}
    files["flatquat.h"] = header(gens)
    files["fq_steps.h"] = steps_header(gens)
    files["README.md"] = readme(gens)
    files["fq_vehicles.h"] = vehicles.header(banner("The vehicles of vehicles/: controller profiles and platform "
                                                    "constants (codegen/vehicles.py)."))
    files["fq_platform.h"] = vehicles.platform_header(banner("The vehicle of the firmware's platform "
                                                             "(codegen/vehicles.py)."))
    files["fq_vehicles.c"] = vehicles.source(banner("The vehicles' controller profiles, from vehicles/profiles.py "
                                                    "(codegen/vehicles.py)."))
    return dict(sorted(files.items()))


def compare(out_dir: Path, files: dict[str, str] | None = None) -> str:
    """Unified diff from what `out_dir` holds to what the generator writes ("" when identical). Files the
    generator no longer writes show as deleted; nothing is written (compare-or-update: `write` updates)."""
    import difflib
    files = render() if files is None else files
    on_disk = {p.name for p in out_dir.iterdir() if p.is_file()} if out_dir.is_dir() else set()
    out = []
    for name in sorted(on_disk | set(files)):
        old = (out_dir / name).read_text() if name in on_disk else ""
        new = files.get(name, "")
        if old != new:
            out += difflib.unified_diff(old.splitlines(True), new.splitlines(True),
                                        f"{out_dir.name}/{name}" if name in on_disk else "/dev/null",
                                        f"{out_dir.name}/{name}" if name in files else "/dev/null")
    return "".join(out)


def write(out_dir: Path) -> dict[str, str]:
    """Write the generated files into out_dir, deleting the files it holds that the generator no longer writes."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = render()
    for stale in out_dir.iterdir():
        if stale.is_file() and stale.name not in files:
            stale.unlink()
    for name, text in files.items():
        p = out_dir / name
        if not p.exists() or p.read_text() != text:
            p.write_text(text)
    return files


def digest(files: dict[str, str]) -> str:
    """sha256 of the generated files (flatquat.paths.code_digest: the one definition `flatquat --version` uses)."""
    return code_digest(files)
