"""Robustness campaign of the controller core and the adapter (firmware_shim/fuzz/fq_fuzz.c), built with
AddressSanitizer and UndefinedBehaviorSanitizer (host gcc), seeded random inputs with NaN, Inf, huge, denormal
and signed-zero values, random and non-unit quaternions, mode tags and parameter perturbations.

Zero sanitizer reports, zero non-finite outputs, thrust and torque always within their limits.
CI runs FLATQUAT_FUZZ_ITERATIONS (default 250 000) iterations per build and profile, 1.25 million in all;
`make fuzz` runs the long campaign (FLATQUAT_FUZZ_ITERATIONS=20000000, a fresh FLATQUAT_FUZZ_SEED).
A hypothesis property test drives the float and double cffi builds with structured inputs as well.
"""
from __future__ import annotations

import math
import os
import subprocess

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flatquat.codegen import bindings
import tooling
from tooling import need

pytestmark = pytest.mark.slow          # sanitizer builds and the fuzz campaign (~12 s)

FUZZ = tooling.FUZZ / "fq_fuzz.c"
CORE = tooling.CORE
GEN = tooling.GENERATED
APP = tooling.APP
APP_SOURCES = tooling.APP_SOURCES
STANDIN = tooling.STANDIN

ITERATIONS = int(os.environ.get("FLATQUAT_FUZZ_ITERATIONS", "250000"))
SEED = int(os.environ.get("FLATQUAT_FUZZ_SEED", "20260801"))
SAN = ["-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer",
       "-g", "-O1"]
WARN = ["-std=gnu11", "-Wall", "-Wextra", "-Werror", "-fno-math-errno"]


@pytest.fixture(scope="module")
def fuzzers(tmp_path_factory):
    cc = need("gcc")
    d = tmp_path_factory.mktemp("fuzz")
    gen = sorted(str(p) for p in GEN.glob("fq_*.c"))
    builds = {
        "float": [FUZZ, *sorted(CORE.glob("*.c")), *gen],
        "double": ["-DFQ_DOUBLE", FUZZ, *sorted(CORE.glob("*.c")), *gen],
        "adapter": ["-DFQ_FUZZ_ADAPTER", f"-I{STANDIN}", FUZZ, *APP_SOURCES],
    }
    out = {}
    for name, args in builds.items():
        exe = d / f"fq_fuzz_{name}"
        r = subprocess.run([cc, *WARN, *SAN, f"-I{GEN}", f"-I{CORE}", *map(str, args), "-lm", "-o", str(exe)],
                           capture_output=True, text=True)
        assert r.returncode == 0, f"{name} fuzzer does not build:\n{r.stderr}"
        out[name] = exe
    return out


def run_fuzz(exe, *args):
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0", UBSAN_OPTIONS="print_stacktrace=1")
    r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, env=env, timeout=3600)
    return r


def test_the_checks_catch_a_bad_command(fuzzers):
    r = run_fuzz(fuzzers["float"], "selftest", 0, 0, 0)
    assert r.returncode == 0 and "selftest ok" in r.stdout, r.stdout + r.stderr


@pytest.mark.parametrize("build,profile,part", [("float", 1, "core"), ("float", 0, "core"), ("double", 1, "core"),
                                                ("double", 0, "core"), ("adapter", 1, "adapter")])
def test_fuzz_campaign(fuzzers, build, profile, part, record_property):
    seed = SEED + 7919 * profile + {"float": 0, "double": 1, "adapter": 2}[build]
    r = run_fuzz(fuzzers[build], part, ITERATIONS, seed, profile)
    report = r.stdout[-2000:] + r.stderr[-4000:]
    assert r.returncode == 0, f"seed {seed}: {report}"
    assert "runtime error" not in r.stderr and "Sanitizer" not in r.stderr, report
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("fq_fuzz ok")]
    assert line, report
    _, _, n, inputs, *deep = line[0].split()
    assert int(n) == ITERATIONS
    record_property("scalar_inputs", int(inputs))
    if part == "core":
        pos_deep, att_deep = map(int, deep)
        # the campaign is not vacuous: most steps get past the input checks into the laws
        assert pos_deep > 0.3 * 0.25 * ITERATIONS and att_deep > 0.3 * ITERATIONS, line[0]


# ---------------------------------------------------------------------------------------------------------------
# hypothesis: structured inputs through the cffi builds

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False, width=32)
anyfloat = st.one_of(finite, st.sampled_from([math.nan, math.inf, -math.inf, 3e38, -3e38, 1e-40, -0.0]))
vec3 = st.lists(anyfloat, min_size=3, max_size=3)
quat = st.lists(st.one_of(st.floats(-1, 1, width=32), anyfloat), min_size=4, max_size=4)


@pytest.mark.parametrize("precision", ["float", "double"])
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pos=vec3, vel=vec3, acc=vec3, jerk=vec3, mpos=vec3, mvel=vec3, omega=vec3, q=quat, yaw=anyfloat,
       yaw_rate=anyfloat, manual=st.booleans(), profile=st.sampled_from(["paper", "crazyflie"]))
def test_any_input_gives_a_bounded_finite_command(precision, pos, vel, acc, jerk, mpos, mvel, omega, q, yaw,
                                                  yaw_rate, manual, profile):
    ffi, lib = bindings.load(precision)
    p = ffi.new("fqc_params_t *")
    getattr(lib, f"fqc_params_{profile}")(p)
    s = ffi.new("fqc_state_t *")
    lib.fqc_init(s, p)
    ref = ffi.new("fqc_reference_t *")
    m = ffi.new("fqc_measurement_t *")
    out = ffi.new("fqc_output_t *")
    for i in range(3):
        ref.pos[i], ref.vel[i], ref.acc[i], ref.jerk[i] = pos[i], vel[i], acc[i], jerk[i]
        m.pos[i], m.vel[i], m.omega[i] = mpos[i], mvel[i], omega[i]
    for i in range(4):
        m.q[i] = q[i]
    ref.yaw, ref.yaw_rate = yaw, yaw_rate
    for _ in range(3):
        if manual:
            lib.fqc_set_attitude_reference(s, list(q), acc[0], m)
        else:
            lib.fqc_position_step(s, ref, m)
        lib.fqc_attitude_step(s, m, out)
        assert math.isfinite(out.thrust) and 0 <= out.thrust <= p.thrust_max
        tau = np.array([out.torque[i] for i in range(3)])
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= np.array(list(p.torque_max)) * (1 + 1e-6))
        assert all(math.isfinite(s.q_ref[i]) for i in range(4))
        assert all(math.isfinite(s.int_xi[i]) and math.isfinite(s.int_q[i]) for i in range(3))
