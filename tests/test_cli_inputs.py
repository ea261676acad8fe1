"""The `flatquat` command as a user meets it (issue 14 items 1, 2, 3, 8): every mistake of the issue's list is one
line `flatquat: error: <where>: <what>` with exit 2 (a traceback only with --debug), the trajectory checks before a
flight, the Crazyflie's conventions, the help and the version. Refusals never fly (fast); the flights here are
short."""
from __future__ import annotations

import argparse
import re

import numpy as np
import pytest

from flatquat import cli

HEADER = "Duration," + ",".join(f"{a}^{i}" for a in ("x", "y", "z", "yaw") for i in range(8))


def _row(duration=1.0, x0=0.0, y0=0.0, z0=0.0, yaw0=0.0) -> list[str]:
    c = np.zeros((4, 8))
    c[:, 0] = (x0, y0, z0, yaw0)
    return [repr(duration)] + [repr(float(v)) for v in c.reshape(-1)]


def _csv(path, rows, header=True):
    lines = ([HEADER] if header else []) + [",".join(r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def _run(argv, capsys):
    rc = cli.main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(err: str) -> str:
    assert err.count("\n") == 1 and err.startswith("flatquat: error: "), err
    assert "Traceback" not in err
    return err[len("flatquat: error: "):-1]


# ----------------------------------------------------------------------------------------------------------------
# item 1: the file refusals of the list, each with the place it names
# ----------------------------------------------------------------------------------------------------------------
def _bad_files(tmp):
    """(name, file, expected location, a word of the message)."""
    good = [_row() for _ in range(5)]
    cases = []
    cases.append(("missing", tmp / "nope.csv", "nope.csv", "no such file"))
    cases.append(("empty", _w(tmp / "empty.csv", ""), "empty.csv", "empty file"))
    cases.append(("header only", _csv(tmp / "header.csv", []), "header.csv", "a header and no pieces"))
    cases.append(("3 columns", _w(tmp / "c3.csv", HEADER + "\n1,2,3\n"), "c3.csv:2", "3 columns"))
    r = _row() + ["0.0"] * 0
    cases.append(("32 columns", _csv(tmp / "c32.csv", [r[:32]]), "c32.csv:2", "32 columns"))
    nan = [list(x) for x in good]
    nan[1][9] = "nan"
    cases.append(("NaN", _csv(tmp / "nan.csv", nan), "nan.csv:3:10", "not finite"))
    inf = [list(x) for x in good]
    inf[2][17] = "-inf"
    cases.append(("Inf", _csv(tmp / "inf.csv", inf), "inf.csv:4:18", "not finite"))
    zero = [list(x) for x in good]
    zero[0][0] = "0"
    cases.append(("zero duration", _csv(tmp / "zero.csv", zero), "zero.csv:2:1", "must be > 0"))
    neg = [list(x) for x in good]
    neg[3][0] = "-0.5"
    cases.append(("negative duration", _csv(tmp / "neg.csv", neg), "neg.csv:5:1", "must be > 0"))
    cases.append(("semicolons", _w(tmp / "semi.csv", "\n".join(";".join(x) for x in good) + "\n"),
                  "semi.csv:1", "';'"))
    cases.append(("tabs", _w(tmp / "tab.csv", "\n".join("\t".join(x) for x in good) + "\n"), "tab.csv:1", "tabs"))
    d = tmp / "adir.csv"
    d.mkdir()
    cases.append(("directory", d, "adir.csv", "is a directory"))
    typo = [list(x) for x in good]
    typo[2][6] = "abc"                                      # file row 4 (header is row 1), column 7
    cases.append(("abc in row 4", _csv(tmp / "typo.csv", typo), "typo.csv:4:7", "'abc' is not a number"))
    return cases


def _w(path, text):
    path.write_text(text)
    return path


FILE_CASES = ["missing", "empty", "header only", "3 columns", "32 columns", "NaN", "Inf", "zero duration",
              "negative duration", "semicolons", "tabs", "directory", "abc in row 4"]


@pytest.mark.parametrize("case", FILE_CASES)
def test_bad_trajectory_file_is_one_line_with_its_place(case, tmp_path, capsys):
    name, path, where, word = next(c for c in _bad_files(tmp_path) if c[0] == case)
    rc, out, err = _run(["simulate", "--trajectory", str(path), "--profile", "crazyflie"], capsys)
    assert rc == 2
    msg = _one_line_error(err)
    loc = msg.split(": ", 1)[0]
    assert loc.endswith(where) and (loc == str(path) or loc.startswith(str(path) + ":")), msg
    assert word in msg, msg
    assert out == ""                                        # nothing flown, nothing printed


def test_abc_row_is_refused_not_dropped(tmp_path):
    """The issue's worst case: a typo that used to drop the row (a piece lost, exit 0)."""
    from flatquat.sim.trajectory import Poly7Trajectory
    from flatquat.validate import InputError
    rows = [_row(x0=0.1 * k) for k in range(5)]
    ok = Poly7Trajectory.read_csv(_csv(tmp_path / "ok.csv", rows))
    assert ok.durations.size == 5
    rows[2][6] = "abc"
    with pytest.raises(InputError) as e:
        Poly7Trajectory.read_csv(_csv(tmp_path / "typo.csv", rows))
    assert (e.value.row, e.value.col) == (4, 7)


def test_debug_adds_the_traceback(tmp_path, capsys):
    path = _bad_files(tmp_path)[-1][1]
    rc, _, err = _run(["--debug", "simulate", "--trajectory", str(path)], capsys)
    assert rc == 2 and "Traceback" in err
    assert err.rstrip("\n").splitlines()[-1] == f"flatquat: error: {path}:4:7: 'abc' is not a number"


# ----------------------------------------------------------------------------------------------------------------
# item 1: the option refusals of the list
# ----------------------------------------------------------------------------------------------------------------
OPTION_CASES = [
    (["simulate", "--scenario", "figure8", "--period", "0"], "--period", "> 0"),
    (["simulate", "--scenario", "figure8", "--period", "-1"], "--period", "> 0"),
    (["simulate", "--scenario", "figure8", "--period", "nan"], "--period", "finite"),
    (["simulate", "--mass-scale", "0"], "--mass-scale", "> 0"),
    (["simulate", "--att-rate", "0"], "--att-rate", "> 0"),
    (["simulate", "--motor-lag", "-0.02"], "--motor-lag", ">= 0"),
    (["simulate", "--pushes", "--no-pushes"], "--no-pushes", "not allowed with --pushes"),
    (["simulate", "--engine", "c", "--mode", "continuous"], "--engine", "--mode continuous"),
    (["simulate", "--engine", "c"], "--engine", "paper profile"),
    (["simulate", "--period", "3"], "--period", "only with --scenario figure8"),
    (["simulate", "--timescale", "0"], "--timescale", "> 0"),
    (["simulate", "--takeoff", "-1"], "--takeoff", "> 0"),
    (["montecarlo", "-n", "0"], "-n", ">= 1"),
    (["montecarlo", "--mass-spread", "1.5"], "--mass-spread", "< 1"),
    (["montecarlo", "--inertia-spread", "-0.1"], "--inertia-spread", ">= 0"),
    (["montecarlo", "--workers", "0"], "--workers", ">= 1"),
]


@pytest.mark.parametrize("argv, where, word", OPTION_CASES, ids=[" ".join(c[0]) for c in OPTION_CASES])
def test_bad_option_is_one_line_naming_it(argv, where, word, capsys):
    rc, out, err = _run(argv, capsys)
    assert rc == 2
    msg = _one_line_error(err)
    assert msg.startswith(where + ": ") and word in msg, msg


def test_uncreatable_plot_folder_and_json_directory(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    for argv, where in ((["simulate", "--plot", str(f / "sub")], "--plot"),
                        (["simulate", "--plot", str(f)], "--plot"),
                        (["simulate", "--json", str(tmp_path)], "--json"),
                        (["montecarlo", "--plot", str(f / "sub")], "--plot"),
                        (["montecarlo", "--json", str(tmp_path)], "--json")):
        rc, out, err = _run(argv, capsys)
        assert rc == 2, argv
        assert _one_line_error(err).startswith(where + ": "), (argv, err)


# ----------------------------------------------------------------------------------------------------------------
# item 8: help, version, help text on every option
# ----------------------------------------------------------------------------------------------------------------
def test_help_lists_the_commands(capsys):
    rc, out, err = _run(["--help"], capsys)
    assert rc == 0
    for name in cli.COMMANDS:
        assert re.search(rf"^\s+{name}\s+\S", out, re.M), name
    rc, out, err = _run(["simulate", "--help"], capsys)
    assert rc == 0 and "--trajectory" in out


def test_unknown_command_is_one_line(capsys):
    rc, out, err = _run(["simulat"], capsys)
    assert rc == 2
    assert "simulat" in _one_line_error(err)


def test_version_names_the_generated_code(capsys):
    from flatquat import __version__
    from flatquat.paths import generated_c_digest
    rc, out, err = _run(["--version"], capsys)
    assert rc == 0
    assert out.strip() == f"flatquat {__version__} (generated C sha256 {generated_c_digest()[:16]})"


def test_version_hash_is_the_one_codegen_prints():
    """One definition of the hash: what `flatquat codegen` prints for the files it writes."""
    from flatquat.codegen import generate
    from flatquat.paths import GENERATED_C, generated_c_digest
    files = {p.name: p.read_text() for p in sorted(GENERATED_C.iterdir()) if p.is_file()}
    assert generate.digest(files) == generated_c_digest()
    files[next(iter(files))] += " "
    assert generate.digest(files) != generated_c_digest()


class _Captured(Exception):
    pass


def _parsers(monkeypatch) -> dict[str, argparse.ArgumentParser]:
    """Every command's parser, as the command builds it: parse_args is stopped before it parses."""
    got = {}

    def grab(self, args=None, namespace=None):
        got.setdefault(name, self)
        raise _Captured

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", grab)
    out = {"flatquat": cli._top_parser()}
    for name, (fn, _) in cli.COMMANDS.items():
        with pytest.raises(_Captured):
            fn([])
        out[name] = got[name]
    return out


def test_every_option_has_help_text(monkeypatch):
    missing = []
    parsers = _parsers(monkeypatch)
    assert set(parsers) == {"flatquat", *cli.COMMANDS}
    for name, p in parsers.items():
        for act in p._actions:
            if isinstance(act, argparse._SubParsersAction):
                for ch in act._choices_actions:
                    if not (ch.help or "").strip():
                        missing.append(f"{name} {ch.dest}")
                continue
            if not (act.help or "").strip() or act.help == argparse.SUPPRESS:
                missing.append(f"{name} {'/'.join(act.option_strings) or act.dest}")
    assert not missing, "options without help text: " + ", ".join(missing)
