"""The ``netheat convert`` command: a packing file in another format (LAMMPS dump, data file, netheat's .npy).

Registered by :mod:`netheat.cli` through :func:`add_commands`; the handler returns ``(result_dict, human_text)``.
The output format follows the extension of OUT (:func:`netheat.write_packing`): ``.npy`` is netheat's binary
rows (48 bytes per grain), read by row ranges on the ranks of ``--engine petsc`` without parsing.

Examples
--------
>>> import argparse
>>> sub = argparse.ArgumentParser(prog="netheat").add_subparsers()
>>> _ = add_commands(sub)
>>> sorted(sub.choices)
['convert']
"""

from __future__ import annotations

import time

from ..io import check_writable, read_packing, write_packing
from ._common import add_max_overlap_argument, integer


def add_commands(subparsers):
    """Add ``convert PACKING OUT [--frame K] [--max-overlap F] [--overwrite] [--json]``."""
    p = subparsers.add_parser(
        "convert", help="write a packing in another format (.dump, .data, .npy)",
        description="Read a packing (validated, float64) and write it losslessly in the format of OUT's extension: "
                    ".data/.lmp a LAMMPS data file, .npy netheat's binary rows (for --engine petsc on many ranks), "
                    "else a LAMMPS dump; the container, walls and metadata go into OUT.json.")
    p.add_argument("packing", help="LAMMPS dump or data file, .npy, or an MDAnalysis format")
    p.add_argument("out", help="the file to write")
    p.add_argument("--frame", type=integer(what="an integer (negative counts from the end)"), default=-1,
                   help="dump frame (default: the last)")
    add_max_overlap_argument(p)
    p.add_argument("--overwrite", action="store_true", help="replace OUT (and OUT.json) if they exist")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_convert)
    return p


def cmd_convert(args):
    """Handler of ``netheat convert``: returns ``(result_dict, human_text)``."""
    check_writable(args.out, args.overwrite)  # before reading: never after the work
    t0 = time.perf_counter()
    pk = read_packing(args.packing, frame=args.frame, max_overlap=args.max_overlap)
    t1 = time.perf_counter()
    path = write_packing(pk, args.out, overwrite=args.overwrite)
    out = {"packing": str(args.packing), "out": str(path), "n_grains": pk.n_grains, "bytes": path.stat().st_size,
           "read_seconds": t1 - t0, "write_seconds": time.perf_counter() - t1}
    return out, f"{args.packing}: {pk!r}\nwrote {path} ({out['bytes']} bytes)"
