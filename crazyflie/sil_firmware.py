"""The firmware's own Python bindings (`cffirmware`, SWIG) built from the user's crazyflie-firmware tree with this
project's out-of-tree app compiled in: `make sil-firmware CRAZYFLIE_BASE=<tree>` (= `python -m
flatquat.crazyflie.sil_firmware --base <tree> --out build/sil-firmware`). `flatquat compare` (crazyflie/compare.py) flies them.

It builds them the way the firmware's `make bindings_python` does (its Makefile runs `swig -python` on
bindings/cffirmware.i, then bindings/setup.py compiles the wrapper with the firmware sources listed there), read
from the tree each time, so a newer tree brings its own source list:

  1. configuration: `make -C <tree> O=<out>/kconfig <defconfig>` (cf2_defconfig), `CONFIG_CONTROLLER_OOT=y` added
     to that .config, then `silentoldconfig`: the firmware's own Kconfig writes autoconf.h into <out> (the tree,
     its build/ folder and its .config are not touched);
  2. SWIG: <out>/cffirmware_fq.i includes the tree's bindings/cffirmware.i and declares the three OOT hooks of
     controller.h (controllerOutOfTreeInit/Test, controllerOutOfTree); swig -python with the Makefile's -I list;
  3. compile: the `fw_sources`, `include` and `extra_compile_args` of the tree's bindings/setup.py (read with
     `ast`, nothing of it run), the include folder of step 1 instead of the tree's build/include/generated, plus
     the app (firmware_shim/app/src/*.c, which includes the controller core and the generated C) and its include
     folders, by setuptools' build_ext as there; into <out>/_cffirmware*.so and <out>/cffirmware.py (the
     compilers' output, with the firmware's own warnings, in <out>/build.log).

A stamp (<out>/sil-firmware.json: the tree, its `git describe`, a digest of every input) makes a rerun with
nothing changed a no-op. Nothing is written into the tree.
"""
from __future__ import annotations

import ast
import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from flatquat import paths

MODULE = "cffirmware"
STAMP = "sil-firmware.json"
# The -I list of the firmware Makefile's bindings_python rule (swig), relative to the tree.
SWIG_INCLUDES = ("src/modules/interface", "src/hal/interface", "src/utils/interface",
                 "src/modules/interface/controller", "src/platform/interface", "src/modules/interface/outlierfilter",
                 "src/modules/interface/kalman_core")
GENERATED_INCLUDE = "build/include/generated"      # setup.py's entry replaced by our configuration's
OOT_HOOKS = """
%{
#include "autoconf.h"
#include "controller.h"
/* param_logic.c is not among the bindings' sources: no parameter storage, so nothing stored to copy (the app's
   init calls this, param_logic.h) */
void paramLogicStorageInit(void) {}
%}
/* controller.h's out-of-tree hooks (declared there under CONFIG_CONTROLLER_OOT; the rest of controller.h is
   the firmware's dispatcher, which the bindings do not compile) */
void controllerOutOfTreeInit(void);
bool controllerOutOfTreeTest(void);
void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep);
"""


class BuildError(RuntimeError):
    pass


def check_tree(base: Path) -> Path:
    base = Path(base).resolve()
    for rel in ("src/modules/interface/stabilizer_types.h", "bindings/setup.py", "bindings/cffirmware.i",
                "src/modules/interface/controller/controller.h"):
        if not (base / rel).is_file():
            raise BuildError(f"{base} is not a crazyflie-firmware tree with Python bindings (no {rel})")
    return base


def setup_lists(base: Path) -> dict:
    """`include`, `fw_sources` and the Extension's `extra_compile_args` of the tree's bindings/setup.py."""
    tree = ast.parse((base / "bindings" / "setup.py").read_text())
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name) \
                and node.targets[0].id in ("include", "fw_sources"):
            out[node.targets[0].id] = ast.literal_eval(node.value)
        if isinstance(node, ast.keyword) and node.arg == "extra_compile_args":
            out["extra_compile_args"] = ast.literal_eval(node.value)
    missing = {"include", "fw_sources", "extra_compile_args"} - set(out)
    if missing:
        raise BuildError(f"{base}/bindings/setup.py: could not read {', '.join(sorted(missing))} "
                         "(its layout changed: see flatquat/sim/sil_firmware.py)")
    return out


def app_sources() -> list[Path]:
    return paths.APP_SOURCES


def app_includes() -> list[Path]:
    return [paths.CORE, paths.GENERATED_C]


def _run(cmd: list, **kw) -> None:
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if r.returncode:
        raise BuildError(f"{' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout[-3000:]}{r.stderr[-3000:]}")


def configure(base: Path, out: Path, defconfig: str) -> Path:
    """autoconf.h of `defconfig` with CONFIG_CONTROLLER_OOT=y, by the firmware's Kconfig, under out/kconfig."""
    kc = out / "kconfig"
    kc.mkdir(parents=True, exist_ok=True)
    _run(["make", "-C", base, f"O={kc}", defconfig])
    cfg = kc / ".config"
    text = cfg.read_text()
    if "CONFIG_CONTROLLER_OOT=y" not in text:
        cfg.write_text(text.replace("# CONFIG_CONTROLLER_OOT is not set\n", "") + "CONFIG_CONTROLLER_OOT=y\n")
    _run(["make", "-C", base, f"O={kc}", "silentoldconfig"])
    gen = kc / "include" / "generated"
    if "#define CONFIG_CONTROLLER_OOT 1" not in (gen / "autoconf.h").read_text():
        raise BuildError(f"the firmware's Kconfig did not keep CONFIG_CONTROLLER_OOT=y ({gen / 'autoconf.h'})")
    return gen


def git_describe(base: Path) -> str | None:
    try:
        r = subprocess.run(["git", "-C", str(base), "describe", "--tags", "--always", "--dirty"],
                           capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return (r.stdout.strip() or None) if r.returncode == 0 else None


def _digest(base: Path, lists: dict, defconfig: str) -> str:
    """Every input: the tree's bindings files, sources and headers of the include folders, the app, the core, the
    generated C, this builder, the tools' versions."""
    h = hashlib.sha256()
    files = [base / "bindings" / "setup.py", base / "bindings" / "cffirmware.i", Path(__file__),
             base / "configs" / defconfig]
    files += [base / s for s in lists["fw_sources"]] + app_sources()
    for d in [base / i for i in lists["include"] if i != GENERATED_INCLUDE] + app_includes():
        files += sorted(d.glob("*.h"))
    files += sorted(paths.GENERATED_C.glob("*.c")) + sorted(paths.CORE.glob("*.c"))
    for f in files:
        h.update(str(f).encode())
        h.update(f.read_bytes() if f.is_file() else b"<missing>")
    swig = subprocess.run(["swig", "-version"], capture_output=True, text=True).stdout
    h.update((swig + sys.version + json.dumps(lists, sort_keys=True)).encode())
    return h.hexdigest()


def build(base, out, defconfig: str = "cf2_defconfig", jobs: int = 2, force: bool = False, log=print) -> Path:
    """Build the bindings with the app into `out`; returns `out`. Raises BuildError with the failing step."""
    base = check_tree(base)
    out = Path(out).resolve()
    if shutil.which("swig") is None:
        raise BuildError("swig not found (Debian: apt-get install swig)")
    if shutil.which("make") is None:
        raise BuildError("make not found (Debian: apt-get install make)")
    lists = setup_lists(base)
    digest = _digest(base, lists, defconfig)
    stamp = out / STAMP
    if not force and stamp.is_file() and loaded_stamp(out).get("digest") == digest \
            and any(out.glob("_cffirmware*.so")) and (out / f"{MODULE}.py").is_file():
        log(f"sil-firmware: {out} is up to date")
        return out
    out.mkdir(parents=True, exist_ok=True)
    log(f"sil-firmware: configuring ({defconfig} + CONFIG_CONTROLLER_OOT=y)")
    gen = configure(base, out, defconfig)
    iface = out / "cffirmware_fq.i"
    iface.write_text("/* written by flatquat.crazyflie.sil_firmware: the firmware's bindings/cffirmware.i with the "
                     "out-of-tree controller hooks */\n%include \"cffirmware.i\"\n" + OOT_HOOKS)
    log("sil-firmware: swig")
    _run(["swig", "-python", *[f"-I{base / i}" for i in SWIG_INCLUDES], f"-I{base / 'bindings'}",
          "-outdir", out, "-o", out / "cffirmware_wrap.c", iface])
    includes = [str(gen) if i == GENERATED_INCLUDE else str(base / i) for i in lists["include"]]
    if str(gen) not in includes:
        includes.insert(0, str(gen))
    includes += [str(p) for p in app_includes()]
    sources = [str(base / s) for s in lists["fw_sources"]] + [str(p) for p in app_sources()] + \
        [str(out / "cffirmware_wrap.c")]
    log(f"sil-firmware: compiling {len(sources)} files (the tree's bindings/setup.py list and the app)")
    _compile(sources, includes, list(lists["extra_compile_args"]), out, jobs)
    stamp.write_text(json.dumps({"tree": str(base), "firmware": git_describe(base), "defconfig": defconfig,
                                 "digest": digest, "python": sysconfig.get_config_var("EXT_SUFFIX")}, indent=1))
    log(f"sil-firmware: {out} ({MODULE} with controllerOutOfTree; PYTHONPATH={out} or FLATQUAT_SIL_FIRMWARE={out})")
    return out


def _compile(sources: list, includes: list, cflags: list, out: Path, jobs: int) -> None:
    """bindings/setup.py's Extension, built by setuptools' build_ext into `out` (objects in out/obj)."""
    from setuptools import Distribution, Extension
    ext = Extension("_cffirmware", sources=sources, include_dirs=includes, extra_compile_args=cflags)
    dist = Distribution({"name": MODULE, "ext_modules": [ext], "script_name": "sil_firmware",
                         "script_args": []})
    cmd = dist.get_command_obj("build_ext")
    cmd.build_lib = str(out)
    cmd.build_temp = str(out / "obj")
    cmd.parallel = max(1, jobs)
    cmd.force = True
    from setuptools.errors import BaseError, CCompilerError
    log_path = out / "build.log"                   # the compilers' output (the firmware's own warnings)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    try:
        with open(log_path, "w") as fh:
            os.dup2(fh.fileno(), 1)
            os.dup2(fh.fileno(), 2)
            try:
                cmd.ensure_finalized()
                cmd.run()
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
    except (BaseError, CCompilerError) as e:       # CompileError, LinkError: one error naming the step
        tail = log_path.read_text(errors="replace")[-4000:]
        raise BuildError(f"compiling the bindings failed: {e}\n{tail}\n(all of it: {log_path})") from e
    finally:
        os.close(saved[0])
        os.close(saved[1])


def loaded_stamp(out) -> dict:
    try:
        return json.loads((Path(out) / STAMP).read_text())
    except (OSError, ValueError):
        return {}


def main(argv: list[str] | None = None) -> int:
    """`make sil-firmware` (a build step, not a `flatquat` command: its only parser)."""
    from flatquat.validate import Parser, positive_int
    ap = Parser(prog="python -m flatquat.crazyflie.sil_firmware",
                description="the firmware's cffirmware bindings with this project's app compiled in")
    ap.add_argument("--base", required=True, help="crazyflie-firmware tree (with its submodules)")
    ap.add_argument("--out", default="build/sil-firmware", help="build folder (default build/sil-firmware)")
    ap.add_argument("--defconfig", default="cf2_defconfig", help="the firmware's configuration (cf2_defconfig)")
    ap.add_argument("-j", "--jobs", type=positive_int, default=2, help="parallel compile jobs (default 2)")
    ap.add_argument("--force", action="store_true", help="rebuild even when nothing changed")
    a = ap.parse_args(argv)
    try:
        build(a.base, a.out, a.defconfig, a.jobs, a.force)
    except BuildError as e:
        print(f"sil-firmware: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
