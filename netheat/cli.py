"""The ``netheat`` command.

Every command takes ``--json`` (one JSON object on stdout and nothing else there). Errors are one line on
stderr with exit code 2; never a traceback for bad input. Bad arguments read ``netheat <command>: error:
<message> (see netheat <command> --help)``; numeric options are checked before any work (tests/test_cli_fuzz.py
fuzzes them).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings

import numpy as np

from .errors import NetheatError


def _one_line(text) -> str:
    """Error text on one line (a message with line breaks would break the one-line contract)."""
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2:
    ``netheat <command>: error: <message> (see netheat <command> --help)`` (no usage block).

    Used for the top parser and, through ``parser_class``, for every sub-command parser.
    """

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {_one_line(message)} (see {self.prog} --help)\n")

    def parse_args(self, args=None, namespace=None):
        # Unknown arguments are the chosen command's: let its parser name them (argparse's top parser would).
        ns, extra = self.parse_known_args(args, namespace)
        if extra:
            self._chosen(ns).error(f"unrecognized arguments: {' '.join(extra)}")
        return ns

    def _chosen(self, ns):
        """The parser of the (sub-)command selected in ``ns``."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                sub = action.choices.get(getattr(ns, action.dest, None) or "")
                if isinstance(sub, Parser):
                    return sub._chosen(ns)
        return self


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def _clean(d):
    """JSON has no NaN or inf: write null for them (numpy scalars and arrays included)."""
    if isinstance(d, np.ndarray):
        d = d.tolist()
    elif isinstance(d, np.generic):
        d = d.item()
    if isinstance(d, dict):
        return {k: _clean(v) for k, v in d.items()}
    if isinstance(d, (list, tuple)):
        return [_clean(v) for v in d]
    if isinstance(d, float) and not math.isfinite(d):
        return None
    return d


def _number(check=None, what=""):
    """An argparse type: a float, and if ``check`` is given, one with ``check(v)`` true (``what`` says which).
    argparse puts the option's name in front of the message."""
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if check is not None and not check(v):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return v
    return conv


def _integer(minimum=None, what="an integer"):
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        if minimum is not None and v < minimum:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return v
    return conv


def _finite(v):
    return math.isfinite(v)


def _fraction(v):
    return 0.0 < v < 1.0


PRESSURE = _number(lambda v: _finite(v) and v >= 0, "non-negative and finite [Pa]")
TEMPERATURE = _number(lambda v: _finite(v) and v > 0, "positive and finite [K]")
TOL = _number(_fraction, "in (0, 1)")
DELTA_T = _number(lambda v: _finite(v) and v > 0, "positive and finite [K]")
AUTO_TOLERANCE = _number(_fraction, "in (0, 1)")
#: Packing requires max_overlap < 1 (an overlap of a whole radius is no contact).
MAX_OVERLAP = _number(_fraction, "a fraction of the smaller radius in (0, 1)")


def add_max_overlap_argument(p):
    """``--max-overlap F`` for every command that reads a packing (passed to ``read_packing``)."""
    from .packing import DEFAULT_MAX_OVERLAP
    p.add_argument("--max-overlap", type=MAX_OVERLAP, default=None, metavar="F",
                   help="largest accepted overlap of two grains (or a grain and a wall), as a fraction of the "
                        f"smaller radius (default: the packing file's sidecar, else {DEFAULT_MAX_OVERLAP})")


def add_physics_arguments(p):
    """The material, gas and model options shared by ``keff`` and ``demo``."""
    p.add_argument("--solid", default="glass",
                   help="glass | steel304 | li4sio4 | k=..,E=..,nu=..,M=.. (SI: W/m/K, Pa, -, kg/mol)")
    p.add_argument("--gas", default="helium", choices=["helium", "air"])
    p.add_argument("--pressure", type=PRESSURE, default=101325.0, help="gas pressure [Pa]; 0 = vacuum")
    p.add_argument("--temperature", type=TEMPERATURE, default=293.15, help="temperature [K]")
    p.add_argument("--axis", default="z", choices=["x", "y", "z"], help="heat axis (hot wall at its upper end)")
    p.add_argument("--walls", default="box", choices=["box", "tangent", "none"],
                   help="box: stored walls or the box faces; tangent: tangent to the outermost grains; "
                        "none: fully periodic cell, full keff tensor")
    p.add_argument("--model", default="bob", choices=["bob", "contact-radius", "auto"],
                   help="auto: the simplest model within --auto-tolerance of the full BOB keff (measured)")
    p.add_argument("--auto-tolerance", type=AUTO_TOLERANCE, default=0.01,
                   help="relative keff error accepted by --model auto, in (0, 1) (default 0.01)")
    p.add_argument("--audit", action="store_true",
                   help="also solve with each term switched off and report its effect on keff")
    p.add_argument("--no-smoluchowski", action="store_true", help="k_g' = k_g (paper Fig. 12)")
    p.add_argument("--solver", default="rs", choices=["rs", "sa", "jacobi-cg", "direct", "auto"])
    p.add_argument("--tol", type=TOL, default=1e-10, help="relative residual target, in (0, 1)")
    p.add_argument("--delta-t", type=DELTA_T, default=1.0, help="wall temperature difference [K]")


def _physics(args):
    from .materials import Gas, Solid
    solid = Solid.parse(args.solid)
    gas = Gas.make(args.gas, args.pressure, args.temperature)
    return solid, gas


def _run_keff(packing, args, t_read=0.0):
    from .analysis import effective_conductivity
    solid, gas = _physics(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = effective_conductivity(packing, solid, gas, axis=args.axis, walls=args.walls, model=args.model,
                                     delta_T=args.delta_t, solver=args.solver, tol=args.tol,
                                     smoluchowski=not args.no_smoluchowski, auto_tolerance=args.auto_tolerance)
        res.seconds += t_read
        res.timings["read"] = t_read
        out = res.to_dict()
        if args.audit:
            from .pathways import audit
            a = audit(packing, res.conductance.model, full=res, axis=args.axis, walls=args.walls,
                      solver=args.solver, tol=args.tol)
            out["audit"] = a.to_dict()
            res.audit_text = a.summary()
    out["warnings"] = [str(w.message) for w in caught]
    return res, out


def cmd_keff(args):
    from .io import read_packing
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pk = read_packing(args.packing, frame=args.frame, max_overlap=args.max_overlap)
    t_read = time.perf_counter() - t0
    res, out = _run_keff(pk, args, t_read)
    out["warnings"] = [str(w.message) for w in caught] + out["warnings"]
    out["packing"] = str(args.packing)
    if args.grains:
        from .io import atomic_write_text, check_writable
        check_writable(args.grains, args.overwrite)
        atomic_write_text(args.grains, grain_table(res), overwrite=args.overwrite)
        out["grains_file"] = str(args.grains)
    text = f"{args.packing}: {pk!r}\n" + res.summary() + ("\n" + res.audit_text if args.audit else "")
    text += "".join(f"\nwarning: {w}" for w in out["warnings"])
    return out, text


def grain_table(res) -> str:
    """CSV text of the per-grain results of a keff solve, with the structure columns (netheat.structure):
    id, x, y, z, radius, S6, q6, phi_V, voronoi_volume, surface, ..., temperature, Q_flow, k_ax, k_ay, k_az,
    k_aa_over_ks, theta_a for heat axis a (k_zx, k_zy, k_zz, k_zz_over_ks, theta_z for heat along z; see
    :meth:`netheat.KeffResult.grain_transport`). A periodic cell (``--walls none``) writes phi_x, phi_y, phi_z,
    the temperature fluctuation per unit gradient along each axis, instead."""
    from .structure import format_csv, grain_columns, structure
    st = structure(res.packing)
    if hasattr(res, "fluctuation"):  # periodic cell: the periodic temperature fluctuation per unit gradient
        extra = {f"phi_{a}": res.fluctuation[:, k] for k, a in enumerate("xyz")}
    else:
        tr = res.grain_transport(st)
        a = tr["axis"]
        extra = {"temperature": res.temperature, "Q_flow": tr["Q_flow"],
                 **{f"k_{a}{c}": tr["k_vector"][:, k] for k, c in enumerate("xyz")},
                 f"k_{a}{a}_over_ks": tr["k_axis_over_ks"], f"theta_{a}": tr["theta"]}
    return format_csv(grain_columns(st, extra))


def cmd_demo(args):
    """A small built-in scene, end to end: a random dense bed of 2.3 mm glass grains in helium."""
    from . import gallery
    t0 = time.perf_counter()
    pk = gallery.random_dense(args.grains, radius=1.15e-3, phi=0.58, seed=args.seed, periodic=(True, True, False))
    t_make = time.perf_counter() - t0
    res, out = _run_keff(pk, args, 0.0)
    out["scene"] = f"random dense bed of {pk.n_grains} glass grains (d = 2.3 mm), x/y periodic, walls on z"
    out["packing_seconds"] = t_make
    text = (f"netheat demo: {out['scene']}, made in {t_make:.2f} s\n" + res.summary()
            + ("\n" + res.audit_text if args.audit else "")
            + "".join(f"\nwarning: {w}" for w in out["warnings"]))
    return out, text


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="netheat", description="Effective thermal conductivity of granular media "
               "from grain-scale structure (modified BOB contact network, steady-state solve).")
    from . import __version__
    p.add_argument("--version", action="version", version=f"netheat {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    k = sub.add_parser("keff", help="keff of a packing file")
    k.add_argument("packing", help="LAMMPS dump or data file (or an MDAnalysis format)")
    k.add_argument("--frame", type=_integer(what="an integer (negative counts from the end)"),
                   default=-1, help="dump frame (default: last)")
    add_max_overlap_argument(k)
    add_physics_arguments(k)
    k.add_argument("--grains", metavar="CSV", help="write per-grain results to this CSV")
    k.add_argument("--overwrite", action="store_true", help="replace existing output files")
    k.add_argument("--json", action="store_true", help="print one JSON object")
    k.set_defaults(func=cmd_keff)

    d = sub.add_parser("demo", help="run a small built-in scene end to end")
    d.add_argument("--grains", type=_integer(1, "a positive integer"), default=2000,
                   help="number of grains (default 2000)")
    d.add_argument("--seed", type=_integer(0, "a non-negative integer"), default=1)
    add_physics_arguments(d)
    d.add_argument("--json", action="store_true", help="print one JSON object")
    d.set_defaults(func=cmd_demo)

    for register in _extra_commands():
        register(sub)
    return p


def _extra_commands():
    """Commands defined next to their stage (structure, LAMMPS packings)."""
    import importlib
    import importlib.util
    regs = []
    for name in ("netheat.structure_cli", "netheat.lammps.cli"):
        try:
            found = importlib.util.find_spec(name) is not None
        except ModuleNotFoundError:  # the parent package (netheat.lammps) is absent
            found = False
        if found:  # an import error inside an existing module is raised, not hidden
            regs.append(importlib.import_module(name).add_commands)
    return regs


def main(argv=None) -> int:
    """Run the ``netheat`` command; returns the exit status (0, or 2 with one line on stderr)."""
    try:
        parser = build_parser()
    except ImportError as exc:  # pragma: no cover - broken installation
        print(f"netheat: cannot load a command module: {_one_line(exc)}", file=sys.stderr)
        return 2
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
        if getattr(args, "json", False):
            print(json.dumps(_clean(out), default=_json_default, allow_nan=False))
        else:
            print(text)
        sys.stdout.flush()
    except (NetheatError, OSError, MemoryError) as exc:
        msg = _one_line(exc) or type(exc).__name__
        print(f"netheat {args.command}: error: {msg}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
