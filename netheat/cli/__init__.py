"""The ``netheat`` command: ``keff``, ``demo``, ``structure`` and ``pack``, one module each.

Every command takes ``--json`` (one JSON object on stdout and nothing else there). Errors are one line on
stderr with exit code 2; never a traceback for bad input. Bad arguments read ``netheat <command>: error:
<message> (see netheat <command> --help)``; numeric options are checked before any work (tests/test_cli_fuzz.py
fuzzes them). Each command module has ``add_commands(subparsers)`` and handlers that return
``(result_dict, human_text)``.
"""

from __future__ import annotations

import argparse
import sys

from .._util import mpi_rank
from .._version import __version__
from ..errors import NetheatError
from . import convert, demo, keff, pack, structure
from ._common import Parser, one_line, print_result

#: The command modules, in the order ``netheat --help`` lists them.
COMMANDS = (keff, demo, structure, pack, convert)


def build_parser() -> argparse.ArgumentParser:
    """The ``netheat`` parser with every command of :data:`COMMANDS`."""
    p = Parser(prog="netheat", description="Effective thermal conductivity of granular media "
               "from grain-scale structure (modified BOB contact network, steady-state solve).")
    p.add_argument("--version", action="version", version=f"netheat {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for command in COMMANDS:
        command.add_commands(sub)
    return p


def main(argv=None) -> int:
    """Run the ``netheat`` command; returns the exit status (0, or 2 with one line on stderr)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argument errors (one line, status 2), --help and --version (status 0)
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):  # no command (or ``pack`` without its sub-command)
        chosen = parser._chosen(args)
        names = next((", ".join(a.choices) for a in chosen._actions
                      if isinstance(a, argparse._SubParsersAction)), "")
        try:
            chosen.error(f"a command is required: {names}")
        except SystemExit as exc:
            return exc.code
    try:
        out, text = args.func(args)
        # Printing is inside: a closed stdout (``netheat keff F --json | head -c 1``) is an OSError too.
        print_result(out, text, getattr(args, "json", False))
    except (NetheatError, OSError, MemoryError) as exc:
        msg = one_line(exc) or type(exc).__name__
        if mpi_rank() == 0:  # under mpiexec every rank fails alike; one of them says so (as print_result prints)
            print(f"netheat {args.command}: error: {msg}", file=sys.stderr)
        return 2
    return 0


__all__ = ["main", "build_parser"]
