"""No input escapes the command line: every numeric option of every command (listed from the parsers themselves,
the values of --set NAME=VALUE and --core NAME=VALUE with them) gets values from the edges of the floats (0, -0.0,
subnormals, 1e300, inf, -inf, nan), huge integers written out, its own bounds and just past them, and ordinary
values; the commands that need no hardware (simulate, montecarlo, compare, trajectory) run them through
`flatquat.cli.main` on a short flight, fly and sim-server only parse them. The contract: exit 0, 1 or 2, never an
exception out of main, never an exit 0 that flew "0.00 s", and an exit 2 of a value its option refuses is one line
`flatquat: error: <option>: ...`. Then the cases a user met, one by one."""
from __future__ import annotations

import argparse
import contextlib
import io
import math
from pathlib import Path
from unittest import mock

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flatquat import cli, cli_options

EXAMPLES = 5          # per option; the whole file: see the slow marks below
EDGES = ["0", "-0.0", "5e-324", "2.2250738585072014e-308", "1e-300", "1e300", "-1e300", "inf", "-inf", "nan",
         str(10**30), str(-10**30), str(10**400), "1e12", "0.5", "1", "-1", "abc", ""]


class _Grabbed(Exception):
    pass


def _parser(command: str) -> argparse.ArgumentParser:
    """The parser `command` builds, stopped before it parses."""
    got = []

    def grab(self, args=None, namespace=None):
        got.append(self)
        raise _Grabbed

    with mock.patch.object(argparse.ArgumentParser, "parse_args", grab):
        with contextlib.suppress(_Grabbed):
            cli.COMMANDS[command][0]([])
    return got[0]


def _near(parse) -> list[str]:
    """A factory's bounds and the values just past them."""
    out = []
    for b in getattr(parse, "bounds", (None, None)):
        if b is None:
            continue
        if isinstance(b, int) and parse.__name__ == "integer":
            out += [str(b), str(b - 1), str(b + 1)]
        else:
            out += [repr(float(b)), repr(math.nextafter(b, -math.inf)), repr(math.nextafter(b, math.inf))]
    return out


def _values(parse):
    return st.one_of(st.sampled_from(EDGES + _near(parse)),
                     st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.floats(-10.0, 10.0).map(repr),                        # ordinary, and short flights
                     st.integers(-10**6, 10**6).map(str), st.integers(10**18, 10**40).map(str))


def _accepts(parse, text: str) -> bool:
    try:
        parse(text)
        return True
    except argparse.ArgumentTypeError:
        return False


def _numeric(parser):
    """(option, action) of every numeric option: a `real`/`integer` type or a validate.fields action."""
    for act in parser._actions:
        if act.option_strings and (hasattr(act.type, "bounds") or hasattr(type(act), "fields")):
            yield max(act.option_strings, key=len), act


# the valid values each field of an option of several numbers keeps while another one is drawn
FIELD_DEFAULTS = {"--motor-fault": ["1", "0.5", "0.1", "0.1"], "--pos-jump": ["0.1", "0", "0", "0.01"],
                  "--bad-quat": ["0.1", "5", "0"], "--start": ["0", "0"], "--geofence": ["-1", "-1", "0", "1", "1", "2"]}


def _cases(command: str, base: list[str], special: dict, settings_loops: dict):
    """(id, argv of a value, the type that judges the value, where a refusal must point) of `command`."""
    out = []
    for opt, act in _numeric(_parser(command)):
        pre = special.get(opt, base)
        if hasattr(type(act), "fields"):
            for i, (name, parse) in enumerate(type(act).fields):
                def argv(text, opt=opt, i=i, pre=pre):
                    vals = list(FIELD_DEFAULTS[opt])
                    vals[i] = text
                    return [*pre, opt, *vals]
                out.append((f"{command} {opt} {name}", argv, parse, f"{opt}: {name} "))
        else:
            out.append((f"{command} {opt}", lambda text, opt=opt, pre=pre: [*pre, opt, text], act.type, f"{opt}: "))
    for option, (table, pre) in settings_loops.items():
        for name, s in table.items():
            if not hasattr(s.parse, "need") and name != "cg_offset":
                continue                         # on|off and the named choices
            text_of = (lambda t: f"{t},0,0") if name == "cg_offset" else (lambda t: t)
            out.append((f"{command} {option} {name}",
                        lambda text, option=option, name=name, pre=pre, f=text_of: [*pre, option, f"{name}={f(text)}"],
                        (lambda t, s=s, f=text_of: s.parse(f(t))), f"{option} {name}: "))
    return out


SIM = ["simulate", "--profile", "crazyflie", "--scenario", "hover"]
SIM_SHORT = SIM + ["--duration", "0.2"]
MC = ["montecarlo", "-n", "2", "--rerun", "0", "--profile", "crazyflie"]     # one flight of the paper scenario, 20 s


def _simulate_cases(tmp):
    return _cases("simulate", SIM_SHORT,
                  {"--duration": SIM, "--time-scale": SIM,           # the trajectory's own length: at most 100 s
                   "--period": ["simulate", "--profile", "crazyflie", "--scenario", "figure8", "--duration", "0.2"],
                   "--takeoff-duration": SIM_SHORT + ["--takeoff", "1"],
                   **{o: SIM_SHORT + ["--write-trajectory", str(tmp / "w.csv")]
                      for o in ("--pieces", "--piece-duration", "--max-pieces")}},
                  {"--set": (cli_options.VEHICLE_SETTINGS, SIM_SHORT),
                   "--core": (cli_options.CORE_SETTINGS, SIM_SHORT + ["--loop", "core"])})


def _montecarlo_cases(tmp):
    mc_n = [x for x in MC if x not in ("-n", "2")]
    mc_k = [x for x in MC if x not in ("--rerun", "0")]
    return _cases("montecarlo", MC, {"-n": mc_n, "--rerun": mc_k, "--period": MC + ["--scenario", "figure8"]},
                  {"--set": (cli_options.VEHICLE_SETTINGS, MC),
                   "--core": (cli_options.CORE_SETTINGS, MC + ["--loop", "core"])})


def _compare_cases(tmp):
    # no bindings: the options are parsed and the trajectory checked, then `flatquat compare: error: ...`
    base = ["compare", "--bindings", str(tmp / "no-bindings"), "--controllers", "flatquat", "--scenario", "hover"]
    short = base + ["--duration", "0.2"]
    fig8 = ["compare", "--bindings", str(tmp / "no-bindings"), "--controllers", "flatquat", "--scenario", "figure8",
            "--duration", "0.2"]
    return _cases("compare", short, {"--duration": base, "--period": fig8},
                  {"--set": (cli_options.VEHICLE_SETTINGS, short)})


def _trajectory_cases(tmp):
    return _cases("trajectory", ["trajectory", str(tmp / "waypoints.csv"), "-o", str(tmp / "t.csv")],
                  {"--period": ["trajectory", "--scenario", "figure8", "-o", str(tmp / "f.csv")]}, {})


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    """Module-scoped (hypothesis reruns a test's body, not its function-scoped fixtures)."""
    t = tmp_path_factory.mktemp("fuzz")
    (t / "waypoints.csv").write_text("0,0,1\n1,0,1\n1,1,1\n")     # untimed x,y,z: the times are allocated
    return t


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(argv)                       # an exception here fails the test: it escaped main
    return rc, out.getvalue(), err.getvalue()


def _check_run(argv, parse, where, text, bindings_line=False):
    rc, out, err = _run(argv)
    assert rc in (0, 1, 2), (argv, rc, err)
    assert "Traceback" not in err, (argv, err)
    if rc == 0:
        assert " 0.00 s flown" not in out and " 0.0 s flown" not in out, (argv, out)
    if not _accepts(parse, text):
        assert rc == 2, (argv, rc, out, err)
        assert err.count("\n") == 1 and err.startswith("flatquat: error: " + where), (argv, err)
    elif rc == 2:                                 # a value in range refused in combination: still one line
        lines = [x for x in err.splitlines() if not x.startswith("flatquat: warning: ")]
        ok = ("flatquat: error: ", "flatquat compare: error: ") if bindings_line else ("flatquat: error: ",)
        assert len(lines) == 1 and lines[0].startswith(ok), (argv, err)


def _ids(cases):
    return [c[0] for c in cases]


_NAMES_ONLY = Path("tmp")          # the cases' names do not depend on the folder their argv write into
SIM_CASES, MC_CASES = _simulate_cases(_NAMES_ONLY), _montecarlo_cases(_NAMES_ONLY)
COMPARE_CASES, TRAJ_CASES = _compare_cases(_NAMES_ONLY), _trajectory_cases(_NAMES_ONLY)


BUILDERS = {"simulate": _simulate_cases, "montecarlo": _montecarlo_cases, "compare": _compare_cases,
            "trajectory": _trajectory_cases}
RUN_CASES = _ids(SIM_CASES + MC_CASES + COMPARE_CASES + TRAJ_CASES)


@pytest.mark.slow
@pytest.mark.parametrize("name", RUN_CASES)
@settings(max_examples=EXAMPLES, deadline=None)
@given(data=st.data())
def test_a_value_of_an_option_is_flown_or_refused(name, tmp, data):
    command = name.split()[0]
    _, argv, parse, where = next(c for c in BUILDERS[command](tmp) if c[0] == name)
    text = data.draw(_values(parse), label="value")
    _check_run(argv(text), parse, where, text, bindings_line=command == "compare")


PARSE_ONLY = [c for command in ("fly", "sim-server") for c in _cases(command, [], {}, {})]


@pytest.mark.parametrize("name", _ids(PARSE_ONLY))
@settings(max_examples=4 * EXAMPLES, deadline=None)
@given(data=st.data())
def test_fly_and_sim_server_parse(name, data):
    """Hardware or a server: the parser only, as the command calls it (the combination checks after it are
    tests/test_cli_inputs.py's)."""
    _, argv, parse, where = next(c for c in PARSE_ONLY if c[0] == name)
    command = name.split()[0]
    text = data.draw(_values(parse), label="value")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            _parser(command).parse_args(argv(text))
            rc = 0
        except SystemExit as e:
            rc = e.code
    if _accepts(parse, text):
        assert rc == 0, (argv(text), err.getvalue())
    else:
        assert rc == 2 and err.getvalue().count("\n") == 1, (argv(text), err.getvalue())
        assert err.getvalue().startswith("flatquat: error: " + where), err.getvalue()


def test_every_numeric_option_is_fuzzed():
    """The lists above come from the parsers: a new numeric option is fuzzed without a line here, and an option
    that takes a number without a checked type is caught here."""
    for command in ("simulate", "montecarlo", "compare", "trajectory", "fly", "sim-server"):
        for act in _parser(command)._actions:
            if act.type in (int, float):
                pytest.fail(f"{command} {act.option_strings}: a bare {act.type.__name__} type (no range)")
    names = set(_ids(SIM_CASES))
    assert {"simulate --duration", "simulate --motor-fault MOTOR", "simulate --bad-quat TICKS",
            "simulate --set mass_scale", "simulate --core att_rate", "simulate --set cg_offset"} <= names, names
    assert {"sim-server --count", "sim-server --start X", "fly --geofence ZMAX"} <= set(_ids(PARSE_ONLY))


# ----------------------------------------------------------------------------------------------------------------
# the cases a user met: a traceback, a flight of nothing or 136 processes before; one line, exit 2 now
# ----------------------------------------------------------------------------------------------------------------
FW = ["simulate", "--profile", "crazyflie", "--loop", "firmware", "--vehicle", "crazyflie21"]
MET = [
    (FW + ["--scenario", "figure8", "--period", "1e300"], "--period"),              # ValueError (np.arange)
    (FW + ["--scenario", "hover", "--duration", "1e12"], "--duration"),            # OverflowError
    (FW + ["--scenario", "hover", "--bad-quat", "5", "1e12", "0"], "--bad-quat: TICKS"),   # OverflowError
    (FW + ["--scenario", "figure8", "--period", "1e-6"], "--period"),              # KeyError: no tick flown
    (FW + ["--scenario", "hover", "--time-scale", "1e-300"], "--time-scale"),      # KeyError
    (FW + ["--scenario", "hover", "--duration", "1e-300"], "--duration"),          # KeyError
    (FW + ["--scenario", "hover", "--takeoff", "1e300"], "--takeoff"),             # exit 0
    (FW + ["--scenario", "hover", "--set", "mass_scale=1e-300"], "--set mass_scale"),   # "0.0 s flown"
    (FW + ["--scenario", "hover", "--set", "motor_lag=1e9"], "--set motor_lag"),   # motors that never move
    (["simulate", "--profile", "crazyflie", "--loop", "continuous", "--scenario", "hover", "--set",
      "motor_lag=0.002"], "--set motor_lag"),                                       # RK4 diverged
    (["sim-server", "--count", "1000"], "--count"),                                 # 136 processes
    (["sim-server", "--start", "nan", "0"], "--start: X"),                          # died at 0.01 s
    (["sim-server", "--positioning", "mocap", "--bindings", "no-such-dir"], "--bindings"),
    (["sim-server", "--positioning", "mocap"], "--positioning"),
    (["sim-server", "--set", "mass_scale=2"], "--set mass_scale"),
    (["montecarlo", "-n", "2", "--positioning", "mocap", "--bindings", "no-such-dir"], "--bindings"),
]


@pytest.mark.parametrize("argv, where", MET, ids=[" ".join(a[1:]) for a, _ in MET])
def test_what_a_user_met_is_one_line(argv, where):
    rc, out, err = _run(argv)
    assert rc == 2 and out == "", (rc, out, err)
    assert err.count("\n") == 1 and err.startswith(f"flatquat: error: {where}"), err


def test_a_file_too_short_to_fly_is_refused_naming_it(tmp):
    """Each piece of a file is only > 0 s: no range reaches their sum (check_flown)."""
    head = "Duration," + ",".join(f"{a}^{i}" for a in ("x", "y", "z", "yaw") for i in range(8))
    row = ["1e-6"] + ["0.0"] * 16 + ["1.0"] + ["0.0"] * 15
    f = tmp / "tiny.csv"
    f.write_text(head + "\n" + ",".join(row) + "\n")
    for argv in (["simulate", "--profile", "crazyflie"], MC,
                 ["compare", "--bindings", str(tmp / "none"), "--controllers", "flatquat"]):
        rc, out, err = _run([*argv, "--trajectory", str(f)])
        assert rc == 2 and err == f"flatquat: error: {f}: lasts 1e-06 s as flown: less than one 0.01 s step of " \
                                  "the position law\n", err


def test_the_shortest_flight_says_what_it_flew():
    rc, out, err = _run(SIM + ["--duration", "0.01"])
    assert rc == 0 and ": 0.01 s flown" in out, out
