"""The generated C: drift against the generator, determinism, banners, and compile hygiene (host and Cortex-M4F)."""
from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from flatquat.codegen import generate
from flatquat.codegen.registry import REGISTRY
from tooling import ARM_FLAGS, GENERATED, ROOT, STRICT, need

C_FILES = sorted(GENERATED.glob("fq_*.c"))


@pytest.fixture(scope="module")
def rendered():
    return generate.render()


def test_generated_c_is_up_to_date(rendered):
    """Compare-or-update: the committed generated_c/ is what the generator writes; on a difference the failure
    shows the unified diff and the command that updates it."""
    diff = generate.compare(GENERATED, rendered)
    assert not diff, ("generated_c/ differs from the generator; update it with `make codegen` "
                      "(flatquat codegen --out generated_c):\n" + diff[:20000])


def test_compare_shows_a_diff_and_write_updates(tmp_path, rendered):
    out = tmp_path / "gen"
    generate.write(out)
    assert generate.compare(out, rendered) == ""
    name = "fq_Q.c"
    (out / name).write_text((out / name).read_text().replace("fq_Q", "fq_Q_edited", 1))
    (out / "fq_stale.c").write_text("int old;\n")
    diff = generate.compare(out, rendered)
    assert f"--- gen/{name}" in diff and "-" in diff and "+++ /dev/null" in diff, diff[:2000]
    generate.write(out)
    assert generate.compare(out, rendered) == "" and not (out / "fq_stale.c").exists()


def test_codegen_is_byte_identical_across_processes(tmp_path, rendered):
    """Two runs of `flatquat codegen` with different hash seeds write the same bytes (and what render() gives)."""
    outs = []
    for seed in ("1", "12345"):
        out = tmp_path / f"gen{seed}"
        env = dict(os.environ, PYTHONHASHSEED=seed)
        subprocess.run([sys.executable, "-m", "flatquat.cli", "codegen", "--out", str(out)], cwd=ROOT, env=env,
                       check=True, capture_output=True)
        outs.append({p.name: p.read_bytes() for p in out.iterdir()})
    assert outs[0] == outs[1]
    assert outs[0] == {k: v.encode() for k, v in rendered.items()}


def test_every_file_is_marked_generated_and_pins_versions(rendered):
    v = generate.versions()
    for name, text in rendered.items():
        if name.endswith((".c", ".h")):
            assert text.startswith("/* GENERATED FILE - DO NOT EDIT."), name
            assert v in text, name
        assert "GENERATED" in text, name
        roots = ["work", "home", "root", "tmp"]   # absolute machine paths must never be embedded
        assert not re.search("|".join(f"/{r}/" for r in roots) + r"|[A-Z]:\\\\", text), f"machine path in {name}"


def test_every_registry_entry_is_declared_and_documented(rendered):
    h = rendered["flatquat.h"]
    for s in REGISTRY:
        assert generate.c_signature(s) + ";" in h
        assert f"Paper: {s.equations}" in h


def test_no_heap_stdio_or_long_long_in_generated_sources(rendered):
    for name, text in rendered.items():
        if name.endswith((".c", ".h")):
            for bad in ("malloc", "free(", "printf", "long long", "static fq_real", "double "):
                if bad == "double " and name == "flatquat.h":
                    continue  # the FQ_DOUBLE typedef
                assert bad not in text, f"{bad!r} in {name}"


@pytest.mark.parametrize("precision", ["float", "double"])
def test_host_compile_is_warning_free(tmp_path, precision):
    gcc = need("gcc")
    defs = ["-DFQ_DOUBLE"] if precision == "double" else []
    for c in C_FILES:
        r = subprocess.run([gcc, "-std=c99", *STRICT, "-pedantic", *defs, f"-I{GENERATED}", "-c", str(c),
                            "-o", str(tmp_path / (c.stem + ".o"))], capture_output=True, text=True)
        assert r.returncode == 0, f"{c.name}:\n{r.stderr}"


DOUBLE_LIBM = {"sqrt", "sin", "cos", "tan", "atan", "atan2", "asin", "acos", "exp", "log", "pow", "fabs", "fmax",
               "fmin", "hypot", "floor", "ceil"}
ALLOWED_UNDEFINED = {"atan2f", "asinf"}   # float libm, used by fq_euler only


def _arm_objects(tmp_path):
    cc = need("arm-none-eabi-gcc")
    objs = []
    for c in C_FILES:
        o = tmp_path / (c.stem + ".o")
        r = subprocess.run([cc, *ARM_FLAGS, "-std=gnu11", *STRICT, f"-I{GENERATED}", "-c", str(c), "-o", str(o)],
                           capture_output=True, text=True)
        assert r.returncode == 0, f"{c.name}:\n{r.stderr}"
        objs.append(o)
    return objs


def test_arm_objects_are_pure_single_precision(tmp_path):
    objs = _arm_objects(tmp_path)
    nm = need("arm-none-eabi-nm")
    for o in objs:
        und = set(subprocess.run([nm, "-u", str(o)], capture_output=True, text=True, check=True).stdout.split()) - {"U"}
        assert not {s for s in und if s.startswith("__aeabi_d")}, f"software double in {o.name}: {und}"
        assert not und & DOUBLE_LIBM, f"double libm in {o.name}: {und & DOUBLE_LIBM}"
        assert not und & {"malloc", "free", "calloc", "realloc"}, o.name
        assert und <= ALLOWED_UNDEFINED, f"unexpected external symbols in {o.name}: {und - ALLOWED_UNDEFINED}"
        # no static state: nothing in .data or .bss
        size = subprocess.run([need("arm-none-eabi-size"), str(o)], capture_output=True, text=True, check=True)
        text, data, bss = (int(x) for x in size.stdout.splitlines()[1].split()[:3])
        assert data == 0 and bss == 0, f"{o.name} has static data: {data} B data, {bss} B bss"


def test_arm_link_pulls_in_no_software_double(tmp_path):
    """Linked with newlib's libm, the float functions fq_euler needs bring no __aeabi_d* along."""
    objs = _arm_objects(tmp_path)
    cc = need("arm-none-eabi-gcc")
    main = tmp_path / "main.c"
    # scalar inputs take buf[0] by value; pointer arguments take buf
    lines = ['#include "flatquat.h"', "static fq_real buf[16];", "int main(void) {"]
    for s in REGISTRY:
        args = [("buf[0]" if a.scalar else "buf") for a in s.inputs] + [("buf" if not a.scalar else "&buf[0]")
                                                                         for a in s.outputs]
        lines.append(f"  (void){s.name}({', '.join(args)});" if s.has_flag else f"  {s.name}({', '.join(args)});")
    lines += ["  return (int)buf[0];", "}"]
    main.write_text("\n".join(lines) + "\n")
    elf = tmp_path / "a.elf"
    r = subprocess.run([cc, *ARM_FLAGS, "-std=gnu11", f"-I{GENERATED}", str(main), *map(str, objs),
                        "-specs=nosys.specs", "-Wl,--gc-sections", "-lm", "-o", str(elf)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    syms = subprocess.run([need("arm-none-eabi-nm"), str(elf)], capture_output=True, text=True, check=True).stdout
    names = {line.split()[-1] for line in syms.splitlines() if line.strip()}
    assert not {n for n in names if n.startswith("__aeabi_d") or n in {"__adddf3", "__muldf3", "__divdf3"}}
    assert not names & DOUBLE_LIBM
