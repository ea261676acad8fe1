"""Input validation at the edge: the one way a bad option or a bad file is refused.

Every refusal is one line, `flatquat: error: <where>: <what>`, and exit status 2; `<where>` is an option
(`--period`) or a place in a file (`traj.csv:4:7`, row and column counted from 1). A traceback only with
`flatquat --debug`.

* `InputError(what, where, row, col)`: raised by whatever reads user input (the CSV loader, output checks); the
  command's wrapper (`flatquat.cli.main`) prints `flatquat: error: ` + str(e) and returns 2.
* `Parser`: an `argparse.ArgumentParser` whose errors are that one line (no usage block).
* argparse `type=` factories: `real(lo, hi, ...)` and `integer(lo, hi)` (always finite; bounds open or closed),
  and the shorthands `finite`, `positive`, `nonnegative`, `positive_int`, `nonnegative_int`; `fields(...)`, the
  action of an option of several numbers, each checked by its own factory (`--motor-fault MOTOR GAIN T0 DUR`);
  `output_file` and
  `output_dir` check a path the command will write (without writing anything).

Layer 0 (imports nothing of the package): the CLI, the simulation's file readers and any command may use it.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path

PREFIX = "flatquat: error: "


class InputError(ValueError):
    """Bad input from the user. str(e) is `<where>[:row[:col]]: <what>` (or `<what>` alone)."""

    def __init__(self, what: str, where: str | os.PathLike | None = None, row: int | None = None,
                 col: int | None = None):
        self.what, self.where, self.row, self.col = what, where, row, col
        loc = "" if where is None else str(where)
        if row is not None:
            loc += f":{row}"
            if col is not None:
                loc += f":{col}"
        super().__init__(f"{loc}: {what}" if loc else what)


def refuse(message: str, status: int = 2):
    """Print the one line and exit (for code that has no parser at hand)."""
    print(PREFIX + message, file=sys.stderr)
    raise SystemExit(status)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: `flatquat: error: --period: must be > 0, got '0'` and exit 2. A negative number
    in any spelling float() reads (-1e-3, -.5, -inf) is a value, not an option: argparse's own test takes only
    -12 and -1.5, so `--pos-jump 1 -1e-3 0 0` was "expected 4 arguments" (Python < 3.13)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$",
                                                   re.I)

    def error(self, message: str):
        message = re.sub(r"^argument ([^:]+): ", r"\1: ", message)
        message = re.sub(r"argument (-[-\w]+(/-[-\w]+)*)", r"\1", message)   # "not allowed with argument --x"
        refuse(message.replace("\n", " "))


def _fmt(x: float) -> str:
    return f"{x:g}"


def real(lo: float | None = None, hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
         unit: str = ""):
    """An argparse type: a finite float in [lo, hi] (bounds None: unbounded; `*_open`: strict)."""
    u = f" {unit}" if unit else ""
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {_fmt(lo)}{u}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {_fmt(hi)}{u}")
    need = "a finite number" + (" " + " and ".join(parts) if parts else "")

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {need}, got {text!r}") from None
        bad = (not math.isfinite(x) or (lo is not None and (x <= lo if lo_open else x < lo))
               or (hi is not None and (x >= hi if hi_open else x > hi)))
        if bad:
            raise argparse.ArgumentTypeError(f"must be {need}, got {text!r}")
        return x

    parse.__name__ = "number"
    parse.need = need
    parse.bounds = (lo, hi)
    return parse


def integer(lo: int | None = None, hi: int | None = None):
    """An argparse type: an integer in [lo, hi]."""
    parts = ([f">= {lo}"] if lo is not None else []) + ([f"<= {hi}"] if hi is not None else [])
    need = "an integer" + (" " + " and ".join(parts) if parts else "")

    def parse(text: str) -> int:
        try:
            x = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {need}, got {text!r}") from None
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            raise argparse.ArgumentTypeError(f"must be {need}, got {text!r}")
        return x

    parse.__name__ = "integer"
    parse.need = need
    parse.bounds = (lo, hi)
    return parse


def fields(*named: tuple):
    """An argparse action for an option of several numbers, `nargs` one per (NAME, type) of `named`, each parsed by
    its own type (a `real` or `integer` above); the value is the tuple. A refusal names the field:
    `flatquat: error: --motor-fault: MOTOR must be an integer >= 1 and <= 4, got '5'`."""
    names = tuple(n for n, _ in named)

    class Fields(argparse.Action):
        def __init__(self, option_strings, dest, **kw):
            kw.setdefault("metavar", names)
            super().__init__(option_strings, dest, nargs=len(names), **kw)

        def __call__(self, parser, namespace, values, option_string=None):
            out = []
            for (name, parse), text in zip(named, values):
                try:
                    out.append(parse(text))
                except argparse.ArgumentTypeError as e:
                    raise argparse.ArgumentError(self, f"{name} {e}") from None
            setattr(namespace, self.dest, tuple(out))

    Fields.fields = named
    return Fields


finite = real()
positive = real(0.0, lo_open=True)
nonnegative = real(0.0)
positive_int = integer(1)
nonnegative_int = integer(0)


def _nearest_existing(p: Path) -> Path:
    p = p.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def output_file(text: str) -> Path:
    """An argparse type: a file the command will write. Refused: a directory, a folder that does not exist or
    cannot be written."""
    p = Path(text)
    if text == "" or p.is_dir() or text.endswith(("/", os.sep)):
        raise argparse.ArgumentTypeError(f"{text!r} is a directory: name a file")
    parent = p.absolute().parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise argparse.ArgumentTypeError(f"{text!r}: not writable")
    return p


def output_dir(text: str) -> Path:
    """An argparse type: a folder the command will create if needed and write into. Refused: an existing file, a
    path below a file, a place that cannot be written."""
    p = Path(text)
    if text == "":
        raise argparse.ArgumentTypeError("empty folder name")
    if p.exists() and not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a folder")
    base = _nearest_existing(p)
    if not base.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} cannot be created: {str(base)!r} is a file")
    if not os.access(base, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text!r} cannot be created: {str(base)!r} is not writable")
    return p


def make_output_dir(p: Path, option: str) -> Path:
    """Create the folder of `option` (checked by `output_dir` at parse time); OSError -> InputError."""
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"{str(p)!r} cannot be created: {e.strerror or e}", option) from None
    return p
