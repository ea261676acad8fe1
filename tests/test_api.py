"""flatquat.api, the checked NumPy layer over the generated C: every function of the registry is wrapped with its
declared sizes, gives what the raw cffi bindings give (both precisions, one call and batches), and refuses each
mistake the raw layer lets through (a short array, ffi.NULL, a raw pointer, a wrong dtype, mismatched batches)
with one ValueError naming the argument, what it expected and what it got."""
from __future__ import annotations

import numpy as np
import pytest

from envelope import call_c, sample
from flatquat import api
from flatquat.codegen import bindings
from flatquat.codegen.bindings import Buffers
from flatquat.codegen.registry import REGISTRY, by_name

PRECISIONS = ("float", "double")


def test_every_registry_function_is_wrapped_with_its_sizes():
    """The wrappers come from the header's CDEF block; the registry (which wrote that header) is the independent
    check: same functions, same inputs and outputs in order, same sizes, the flag word where there is one."""
    assert set(api.FUNCTIONS) == {s.name[3:] for s in REGISTRY}
    for s in REGISTRY:
        sig = api.FUNCTIONS[s.name[3:]].sig
        assert [(p.name, p.size, p.scalar) for p in sig.inputs] == [(a.name, a.size, a.scalar) for a in s.inputs]
        assert [(p.name, p.size, p.scalar) for p in sig.outputs] == [(a.name, a.size, a.scalar) for a in s.outputs]
        assert sig.returns_flags == s.has_flag
        assert getattr(api, s.name[3:]) is api.FUNCTIONS[s.name[3:]]


def test_a_declaration_it_cannot_wrap_stops_the_module():
    with pytest.raises(RuntimeError, match="cannot wrap the parameter"):
        api.parse_header("void fq_x(const fq_real a[3], double *b);")
    with pytest.raises(RuntimeError, match="cannot wrap the parameter"):
        api.parse_header("void fq_x(const fq_real *a, fq_real b[3]);")
    with pytest.raises(RuntimeError, match="inputs must come before outputs"):
        api.parse_header("void fq_x(fq_real b[3], const fq_real a[3]);")
    sig, = api.parse_header("int fq_x(const fq_real a[3], fq_real k, fq_real b[2], fq_real *c);")
    assert [(p.name, p.size, p.scalar, p.output) for p in sig.inputs + sig.outputs] == [
        ("a", 3, False, False), ("k", 1, True, False), ("b", 2, False, True), ("c", 1, True, True)]


def _as_tuple(res):
    return res if isinstance(res, tuple) else (res,)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("spec", REGISTRY, ids=lambda s: s.name)
def test_equals_the_raw_bindings(spec, precision):
    """Batch of 40 envelope samples through the API = 40 raw cffi calls, bit for bit; one call (no batch) = row 0."""
    dt = bindings.dtype(precision)
    args = {k: np.asarray(v, dtype=dt).astype(np.float64) for k, v in sample(spec.name, 40, seed=3).items()}
    fn = api.FUNCTIONS[spec.name[3:]]
    batch = _as_tuple(fn(*(args[a.name][:, 0] if a.scalar else args[a.name] for a in spec.inputs),
                         precision=precision))
    b = Buffers(precision)
    for i in range(40):
        raw, flag = call_c(b, spec, {k: v[i] for k, v in args.items()})
        for a, got in zip(spec.outputs, batch):
            assert got.dtype == dt
            want = raw[a.name][0] if a.scalar else raw[a.name]
            np.testing.assert_array_equal(got[i], want, err_msg=f"{spec.name} {a.name} row {i}")
        if spec.has_flag:
            assert batch[-1].dtype == np.int32 and batch[-1][i] == flag
    one = _as_tuple(fn(**{a.name: (args[a.name][0, 0] if a.scalar else args[a.name][0]) for a in spec.inputs},
                       precision=precision))
    assert len(one) == len(batch)
    for x, y in zip(one, batch):
        assert np.shape(x) == np.shape(y)[1:]
        np.testing.assert_array_equal(x, y[0])


def test_flat_map_as_in_the_readme():
    q, thrust, flags = api.flat_map([1.0, 0.0, 0.0], 0.0, 0.029, 9.81)
    assert q.shape == (4,) and q.dtype == np.float32 and flags == 0
    assert float(thrust) == pytest.approx(0.029 * np.hypot(1.0, 9.81), rel=1e-6)
    acc = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -9.81], [0.0, 2.0, 1.0]])
    q, thrust, flags = api.flat_map(acc, np.array([0.0, 0.0, 0.1]), 0.029, 9.81, precision="double")
    assert q.shape == (3, 4) and thrust.shape == (3,) and flags.tolist()[1] & 1       # free fall flagged
    assert flags[0] == 0 and flags[2] == 0


def test_flag_names_from_the_header():
    _, lib = bindings.load("float")
    assert api.FLAGS == {n: getattr(lib, n) for n in ("FQ_FLAG_FREEFALL", "FQ_FLAG_DOWNWARD", "FQ_FLAG_Q3",
                                                       "FQ_FLAG_QV_NORM", "FQ_FLAG_NONFINITE")}
    _, _, flags = api.flat_map([0.0, 0.0, -9.81], 0.0, 0.029, 9.81)
    assert api.flag_names(flags) == ["FQ_FLAG_FREEFALL"]
    _, _, flags = api.flat_map([np.nan, 0.0, 0.0], 0.0, 0.029, 9.81)
    assert "FQ_FLAG_NONFINITE" in api.flag_names(flags)
    assert api.flag_names(0) == []


def test_output_into_a_given_array():
    R = np.full(9, np.nan, dtype=np.float64)
    got = api.rotation([1.0, 0.0, 0.0, 0.0], precision="double", R=R)
    assert got is R
    np.testing.assert_array_equal(R, np.eye(3).ravel())


def _refused(fn, match, *args, **kw):
    with pytest.raises(ValueError, match=match) as ei:
        fn(*args, **kw)
    assert isinstance(ei.value, api.ArgumentError)
    return str(ei.value)


def test_refuses_a_short_array_where_four_are_expected():
    """A float[2] where a float[4] is expected: as a NumPy array, a list, or the cffi array itself."""
    ffi, _ = bindings.load("float")
    msg = _refused(api.rotation, r"rotation: q: expected shape \(4,\) or \(N, 4\).*got shape \(2,\)", [1.0, 0.0])
    assert msg.count("\n") == 0
    _refused(api.rotation, r"q: .*no cffi pointer.*float\[2\]", ffi.new("float[2]"))
    _refused(api.quat_mul, r"quat_mul: q: .*got shape \(3,\)", [1, 0, 0, 0], np.zeros(3))
    _refused(api.flat_map, r"flat_map: q3: expected a number .*got shape \(3, 1\)", [0, 0, 0], np.zeros((3, 1)), 0.03,
             9.81)
    _refused(api.rotation, r"q: .*got shape \(2, 3, 4\)", np.zeros((2, 3, 4)))


def test_refuses_null_and_pointers_as_outputs():
    ffi, _ = bindings.load("float")
    _refused(api.rotation, r"rotation: R: expected a writeable C-contiguous NumPy array of shape \(9,\).*NULL",
             [1, 0, 0, 0], R=ffi.NULL)
    _refused(api.rotation, r"R: .*float\[9\]", [1, 0, 0, 0], R=ffi.new("float[9]"))
    _refused(api.flat_map, r"thrust: .*shape \(\) and dtype float32.*got None", [0, 0, 1], 0.0, 0.03, 9.81,
             thrust=None)
    _refused(api.rotation, r"R: .*dtype float32.*got shape \(9,\) and dtype float64", [1, 0, 0, 0],
             R=np.zeros(9))
    _refused(api.rotation, r"R: .*shape \(9,\).*got shape \(3, 3\)", [1, 0, 0, 0], R=np.zeros((3, 3), np.float32))
    _refused(api.rotation, r"R: .*shape \(2, 9\).*got shape \(9,\)", np.eye(4)[:2], R=np.zeros(9, np.float32))
    ro = np.zeros(9, np.float32)
    ro.flags.writeable = False
    _refused(api.rotation, r"R: .*read-only", [1, 0, 0, 0], R=ro)
    _refused(api.rotation, r"R: .*non-contiguous", [1, 0, 0, 0], R=np.zeros(18, np.float32)[::2])
    p = np.array([1, 0, 0, 0], np.float32)
    _refused(api.quat_mul, r"quat_mul: pq: expected an array of its own, got memory shared with p", p, p, pq=p)
    buf = np.zeros(4, np.float64)
    _refused(api.flat_map, r"thrust: .*memory shared with q", [0, 0, 1], 0.0, 0.03, 9.81, precision="double",
             q=buf, thrust=buf[1:2].reshape(()))


def test_refuses_wrong_dtypes_and_calls():
    ffi, _ = bindings.load("double")
    _refused(api.rotation, r"q: .*got None", None)
    _refused(api.rotation, r"q: .*NULL", ffi.NULL)
    _refused(api.rotation, r"q: .*got dtype complex128", np.ones(4, complex))
    _refused(api.rotation, r"q: .*got dtype bool", np.ones(4, bool))
    _refused(api.rotation, r"q: .*got dtype <U1", list("abcd"))
    _refused(api.rotation, r"q: .*", [[1, 0], [0, 0, 0]])
    _refused(api.flat_map, r"flat_map: q3: .*the batch size N = 3 of acc.*N = 2",
             np.zeros((3, 3)), np.zeros(2), 0.03, 9.81)
    _refused(api.flat_map, r"flat_map: g: .*missing", [0, 0, 1], 0.0, 0.03)
    _refused(api.flat_map, r"arguments: expected 4 inputs.*got 5", [0, 0, 1], 0.0, 0.03, 9.81, 1.0)
    _refused(api.flat_map, r"acc: .*both by position and by name", [0, 0, 1], 0.0, 0.03, 9.81, acc=[0, 0, 1])
    _refused(api.flat_map, r"mas: .*unknown keyword", [0, 0, 1], 0.0, mas=0.03, g=9.81)
    _refused(api.rotation, r"precision: expected 'float' or 'double', got 'half'", [1, 0, 0, 0], precision="half")


def test_empty_batch_and_broadcast():
    q = api.rotation(np.zeros((0, 4)))
    assert q.shape == (0, 9)
    acc = np.tile([1.0, 0.0, 0.0], (5, 1))
    q5, t5, f5 = api.flat_map(acc, 0.0, 0.029, 9.81)
    q1, t1, f1 = api.flat_map(acc[0], 0.0, 0.029, 9.81)
    np.testing.assert_array_equal(q5, np.tile(q1, (5, 1)))
    assert (t5 == t1).all() and (f5 == f1).all()


def test_raw_buffers_check_their_sizes():
    """The raw layer's Buffers refuses to read past a buffer, NULL, another type or a wrong count; the C call
    itself stays unchecked there (the reason for flatquat.api)."""
    b = Buffers("float")
    with pytest.raises(ValueError, match="expected 4 values, got 2"):
        b.arr([1.0, 0.0], 4)
    with pytest.raises(ValueError, match="asked for 4 values of a buffer of 2"):
        b.np(b.out(2), 4)
    with pytest.raises(ValueError, match="asked for 3 values of a buffer of 1"):
        b.np(b.scalar_out(), 3)
    with pytest.raises(ValueError, match="expected a C buffer"):
        b.np(b.ffi.NULL, 1)
    with pytest.raises(ValueError, match="expected a float buffer"):
        b.np(b.ffi.new("int[4]"), 4)
    with pytest.raises(ValueError, match="size >= 1"):
        b.out(0)
    assert b.np(b.arr([1.0, 2.0, 3.0], 3), 3).tolist() == [1.0, 2.0, 3.0]
    assert by_name("fq_rotation").outputs[0].size == 9


def test_the_readme_python_blocks_run_as_written():
    """The snippets of the Python API page (docs/python-api.md), executed as they are."""
    import re

    from tooling import ROOT
    text = (ROOT / "docs" / "python-api.md").read_text()
    section = text[text.index("## Python API"):text.index("## The generated functions")]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 3
    ns: dict = {}
    exec(compile(blocks[0], "docs/python-api.md (Python API)", "exec"), ns)
    assert ns["q"].shape == (4,) and ns["flags"] == 0 and ns["q_batch"].shape == (2, 4)
    a = np.array([1.0, 0.0, 9.81])          # the thrust direction of acc [1, 0, 0] with gravity: R e_z
    np.testing.assert_allclose(ns["R"].reshape(3, 3) @ [0, 0, 1], a / np.linalg.norm(a), atol=1e-6)
    raw: dict = {}
    exec(compile(blocks[1], "docs/python-api.md (raw)", "exec"), raw)
    assert raw["flag"] == 0
    np.testing.assert_array_equal([raw["q"][i] for i in range(4)], ns["q"])
    assert raw["T"][0] == ns["thrust"]
    own: dict = {}
    exec(compile(blocks[2], "docs/python-api.md (own controller)", "exec"), own)
    r = own["r"]
    assert r.finite and r.info["controller"] == "weight" and r.duration_s == pytest.approx(0.3)
    assert r.max_pos_err_norm_m < 2e-3
