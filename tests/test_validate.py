"""flatquat.validate: the option types and the one-line refusal every command shares."""
from __future__ import annotations

import argparse
import os

import pytest

from flatquat import validate as v


def _parser():
    p = v.Parser(prog="flatquat x")
    p.add_argument("--period", type=v.positive)
    p.add_argument("--frac", type=v.real(0.0, 1.0, hi_open=True))
    p.add_argument("-n", type=v.positive_int)
    p.add_argument("--json", type=v.output_file)
    p.add_argument("--plot", type=v.output_dir)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--pushes", action="store_true")
    g.add_argument("--no-pushes", action="store_true")
    return p


@pytest.mark.parametrize("argv, expect", [
    (["--period", "0"], "--period: must be a finite number > 0, got '0'"),
    (["--period", "-1"], "--period: must be a finite number > 0, got '-1'"),
    (["--period", "nan"], "--period: must be a finite number > 0, got 'nan'"),
    (["--period", "inf"], "--period: must be a finite number > 0, got 'inf'"),
    (["--period", "x"], "--period: must be a finite number > 0, got 'x'"),
    (["--frac", "1"], "--frac: must be a finite number >= 0 and < 1, got '1'"),
    (["--frac", "-0.1"], "--frac: must be a finite number >= 0 and < 1, got '-0.1'"),
    (["-n", "0"], "-n: must be an integer >= 1, got '0'"),
    (["-n", "1.5"], "-n: must be an integer >= 1, got '1.5'"),
    (["--pushes", "--no-pushes"], "--no-pushes: not allowed with --pushes"),
])
def test_refusal_is_one_line_and_exit_2(argv, expect, capsys):
    with pytest.raises(SystemExit) as e:
        _parser().parse_args(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err == f"flatquat: error: {expect}\n"


def test_good_values_pass():
    a = _parser().parse_args(["--period", "1e-3", "--frac", "0", "-n", "3"])
    assert (a.period, a.frac, a.n) == (1e-3, 0.0, 3)


def test_output_paths(tmp_path, capsys):
    p = _parser()
    assert p.parse_args(["--json", str(tmp_path / "a.json")]).json == tmp_path / "a.json"
    assert p.parse_args(["--plot", str(tmp_path / "new" / "deeper")]).plot == tmp_path / "new" / "deeper"
    (tmp_path / "file").write_text("x")
    for argv, what in ((["--json", str(tmp_path)], "is a directory: name a file"),
                       (["--json", str(tmp_path / "nowhere" / "a.json")], "does not exist"),
                       (["--plot", str(tmp_path / "file")], "is a file, not a folder"),
                       (["--plot", str(tmp_path / "file" / "sub")], "cannot be created")):
        with pytest.raises(SystemExit) as e:
            p.parse_args(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith(f"flatquat: error: {argv[0]}: ") and what in err and err.count("\n") == 1


def test_input_error_location():
    assert str(v.InputError("not a number", "t.csv", 4, 7)) == "t.csv:4:7: not a number"
    assert str(v.InputError("no pieces", "t.csv")) == "t.csv: no pieces"
    assert str(v.InputError("must be > 0", "--period")) == "--period: must be > 0"
    assert isinstance(v.InputError("x"), ValueError)
