"""A broken C source fails the build that compiles it, loudly: never a skip, never a silent fallback.

The repository's C folders (generated_c/, firmware_shim/, sim/csrc/) and the cffi build scripts
(codegen/build_bindings.py, sim/build_cloop.py, sim/build_fw.py) are copied to a temporary root; the scripts,
loaded by path from the copy, take every path from their own location (ROOT), so they build the copy. Then an
`#error` or a syntax error is planted in turn into the controller core, the simulation's plant, a generated
function and the Crazyflie adapter, and each build that compiles that file -- the bindings
(flatquat.codegen._fq_*), the simulation's C loop (flatquat.sim._cloop_*), its firmware-path loop
(flatquat.sim._fw_float), and the adapter as tests/test_adapter.py builds it -- must raise cffi's
VerificationError (the compiler's CompileError) with the compiler's message naming the planted line. The clean
copy is built first, so the failures are the planted ones and not a missing compiler.

The last tests read the test sources: the one gate for a missing tool is tests/tooling.py (FLATQUAT_REQUIRE_TOOLS=1
turns its skips into failures), so no test skips by itself, and none turns an exception into a skip.
"""
from __future__ import annotations

import ast
import importlib.util
import re
import shutil
from pathlib import Path

import pytest
from cffi import FFI, VerificationError

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
C_FOLDERS = ("generated_c", "firmware_shim", "sim/csrc")
BUILD_SCRIPTS = ("codegen/build_bindings.py", "sim/build_cloop.py", "sim/build_fw.py")
_BUILD_OUTPUTS = shutil.ignore_patterns("*.o", "*.so", "build", "__pycache__")

# The adapter build of tests/test_adapter.py (its `app` fixture): the adapter and the core's unity file against the
# firmware stand-in, declarations from the stand-in headers' CDEF blocks.
ADAPTER_HEADERS = ("imu_types.h", "stabilizer_types.h", "controller.h", "param.h", "log.h")
ADAPTER_ACCESSORS = ("const fq_standin_var_t *fq_standin_param_group_ctrlFq(void);\n"
                     "const fq_standin_var_t *fq_standin_log_group_ctrlFq(void);\n")


def copy_sources(dst: Path) -> Path:
    for rel in C_FOLDERS:
        shutil.copytree(ROOT / rel, dst / rel, ignore=_BUILD_OUTPUTS)
    for rel in BUILD_SCRIPTS:
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, dst / rel)
    return dst


def load_script(path: Path):
    spec = importlib.util.spec_from_file_location(f"_fq_build_{path.stem}_{abs(hash(path))}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def build_bindings(root: Path) -> str:
    bb = load_script(root / "codegen" / "build_bindings.py")
    assert bb.ROOT == root and bb.GEN == root / "generated_c"      # builds the copy, not the repository
    return bb.make_ffi("float").compile(tmpdir=str(root))


def build_cloop(root: Path) -> str:
    bc = load_script(root / "sim" / "build_cloop.py")
    assert bc.ROOT == root and bc.bb.ROOT == root
    return bc.make_ffi("float").compile(tmpdir=str(root))


def build_fw(root: Path) -> str:
    bf = load_script(root / "sim" / "build_fw.py")
    assert bf.ROOT == root and bf.bb.ROOT == root
    return bf.make_ffi("float").compile(tmpdir=str(root))


def build_adapter(root: Path) -> str:
    bb = load_script(root / "codegen" / "build_bindings.py")
    fw = root / "firmware_shim"
    ffi = FFI()
    ffi.cdef("".join(bb.header_cdef(fw / "standin" / h) for h in ADAPTER_HEADERS) + ADAPTER_ACCESSORS)
    ffi.set_source("_fq_adapter", '#include "autoconf.h"\n#include "controller.h"\n#include "param.h"\n'
                   '#include "log.h"\n' + ADAPTER_ACCESSORS,
                   sources=[str(f) for f in sorted((fw / "app" / "src").glob("*.c"))],
                   include_dirs=[str(fw / "standin"), str(fw / "core"), str(root / "generated_c")],
                   extra_compile_args=["-std=gnu11", "-O1", "-fno-math-errno"])
    out = root / "adapter_build"
    out.mkdir(exist_ok=True)
    return ffi.compile(tmpdir=str(out))


BUILDS = {"bindings": build_bindings, "cloop": build_cloop, "fw": build_fw, "adapter": build_adapter}

# (file, what is planted, where, the builds that compile the file)
PLANTS = [
    ("firmware_shim/core/fq_controller.c", "#error planted\n", "top", ("bindings", "cloop", "fw", "adapter")),
    ("sim/csrc/fqs_plant.c", "#error planted\n", "top", ("cloop", "fw")),
    ("generated_c/fq_ctc_torque.c", "\nint planted_syntax_error = ;\n", "end", ("bindings", "cloop")),
    ("generated_c/fq_attitude_step_body.c", "\nint planted_syntax_error = ;\n", "end",
     ("bindings", "cloop", "fw", "adapter")),
    ("firmware_shim/core/fq_core_position.c", "#error planted\n", "top", ("bindings", "cloop", "fw", "adapter")),
    ("firmware_shim/app/src/fq_oot_controller.c", "#error planted\n", "top", ("fw", "adapter")),
]
CASES = [pytest.param(f, text, where, b, id=f"{Path(f).name}-{b}") for f, text, where, bs in PLANTS for b in bs]


@pytest.mark.slow                      # the builds (~25 s in all); the source checks below are fast
def test_the_clean_copy_builds(tmp_path):
    """The control: every build of the unplanted copy succeeds (a compiler is there, the copy is complete)."""
    root = copy_sources(tmp_path / "src")
    for name, build in BUILDS.items():
        so = Path(build(root))
        assert so.is_file() and root in so.parents, (name, so)


@pytest.mark.slow
@pytest.mark.parametrize("rel, text, where, build", CASES)
def test_a_planted_error_fails_the_build(tmp_path, capfd, rel, text, where, build):
    root = copy_sources(tmp_path / "src")
    f = root / rel
    assert f.is_file(), f"{rel} is not in the repository any more: update PLANTS"
    src = f.read_text()
    f.write_text(text + src if where == "top" else src + text)
    with pytest.raises(VerificationError, match="CompileError"):
        BUILDS[build](root)
    out = capfd.readouterr()
    log = out.out + out.err
    assert f.name in log and "planted" in log, f"the compiler's message does not name the planted line:\n{log}"


# ---------------------------------------------------------------------------------------------------------------
# No test skips by itself: the only skips are tests/tooling.py's, which FLATQUAT_REQUIRE_TOOLS=1 makes failures.

SKIP_CALL = re.compile(r"pytest\s*\.\s*(skip\s*\(|importorskip\s*\(|mark\s*\.\s*skip)")
SKIP_HELPERS = {"tooling.py"}


def _test_sources():
    me = Path(__file__).resolve()
    return [p for p in sorted(TESTS.rglob("*.py")) if p.resolve() != me and "__pycache__" not in p.parts]


def _broad(handler: ast.ExceptHandler) -> bool:
    t = handler.type
    names = [t] if not isinstance(t, ast.Tuple) else t.elts
    return t is None or any(isinstance(n, ast.Name) and n.id in ("Exception", "BaseException") or
                            isinstance(n, ast.Attribute) and n.attr in ("Exception", "BaseException")
                            for n in names)


def _skips(body) -> bool:
    for node in ast.walk(ast.Module(body=body, type_ignores=[])):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if "skip" in name.lower():
                return True
    return False


def broad_excepts_that_skip(source: str) -> list[int]:
    return [h.lineno for h in ast.walk(ast.parse(source)) if isinstance(h, ast.ExceptHandler) and _broad(h)
            and _skips(h.body)]


def test_no_skip_outside_the_tooling_helper():
    bad = [f"{p.relative_to(ROOT)}:{i}: {line.strip()}" for p in _test_sources() if p.name not in SKIP_HELPERS
           for i, line in enumerate(p.read_text().splitlines(), 1) if SKIP_CALL.search(line)]
    assert not bad, "skip through tests/tooling.py (need, need_tools, need_firmware_tree) only:\n  " + \
        "\n  ".join(bad)


def test_no_broad_handler_hides_a_failure():
    """The guard itself (it skips nothing): no test source has a broad exception handler whose body skips, so a
    broken build cannot pass as a skip; optional tools go through tests/tooling.py, which FLATQUAT_REQUIRE_TOOLS=1
    turns into failures."""
    bad = [f"{p.relative_to(ROOT)}:{n}" for p in _test_sources() for n in broad_excepts_that_skip(p.read_text())]
    assert not bad, "a broad handler whose body skips hides a failure:\n  " + "\n  ".join(bad)


def test_the_source_checks_catch_a_planted_skip():
    assert broad_excepts_that_skip("try:\n    f()\nexcept Exception as e:\n    pytest.skip(str(e))\n") == [3]
    assert broad_excepts_that_skip("try:\n    f()\nexcept:\n    tooling.skip_if('x')\n") == [3]
    assert broad_excepts_that_skip("try:\n    f()\nexcept (OSError, Exception):\n    skip()\n") == [3]
    assert broad_excepts_that_skip("try:\n    f()\nexcept Exception:\n    raise\n") == []
    for line in ("pytest.skip('no')", "pytest.importorskip('scipy')", "@pytest.mark.skipif(True, reason='x')",
                 "@pytest.mark.skip"):
        assert SKIP_CALL.search(line), line
    assert not SKIP_CALL.search("need('gcc')")
