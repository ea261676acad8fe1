"""The `flatquat` command: `flatquat codegen`, and the simulation subcommands of sim/."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def _codegen(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="flatquat codegen", description="write generated_c/ from symbolic/")
    p.add_argument("--out", type=Path, default=Path("generated_c"), help="output folder (default generated_c)")
    a = p.parse_args(argv)
    from . import generate
    t = time.perf_counter()
    files = generate.write(a.out)
    print(f"flatquat codegen: {len(files)} files in {a.out} ({time.perf_counter() - t:.1f} s, "
          f"sha256 {generate.digest(files)[:16]})")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"codegen": _codegen}
    try:
        from sim import cli as sim_cli   # the simulation layer sits downstream of codegen
        commands["simulate"] = sim_cli.simulate_main
        commands["montecarlo"] = sim_cli.montecarlo_main
    except ImportError:
        pass
    if not argv or argv[0] not in commands:
        print(f"usage: flatquat {{{','.join(commands)}}} [options]   (flatquat CMD --help)", file=sys.stderr)
        return 2
    return commands[argv[0]](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
