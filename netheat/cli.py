"""The ``netheat`` command.

Every command takes ``--json`` (one JSON object on stdout and nothing else there). Errors are one line on
stderr with exit code 2; never a traceback for bad input.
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


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def _clean(d):
    """JSON has no NaN or inf: write null for them."""
    if isinstance(d, dict):
        return {k: _clean(v) for k, v in d.items()}
    if isinstance(d, (list, tuple)):
        return [_clean(v) for v in d]
    if isinstance(d, float) and not math.isfinite(d):
        return None
    return d


def _float(name):
    def conv(text):
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
    return conv


def add_physics_arguments(p):
    """The material, gas and model options shared by ``keff`` and ``demo``."""
    p.add_argument("--solid", default="glass",
                   help="glass | steel304 | li4sio4 | k=..,E=..,nu=..,M=.. (SI: W/m/K, Pa, -, kg/mol)")
    p.add_argument("--gas", default="helium", choices=["helium", "air"])
    p.add_argument("--pressure", type=_float("--pressure"), default=101325.0, help="gas pressure [Pa]; 0 = vacuum")
    p.add_argument("--temperature", type=_float("--temperature"), default=293.15, help="temperature [K]")
    p.add_argument("--axis", default="z", choices=["x", "y", "z"], help="heat axis (hot wall at its upper end)")
    p.add_argument("--walls", default="box", choices=["box", "tangent", "none"],
                   help="box: stored walls or the box faces; tangent: tangent to the outermost grains; "
                        "none: fully periodic cell, full keff tensor")
    p.add_argument("--model", default="bob", choices=["bob", "contact-radius", "auto"],
                   help="auto: the simplest model within --auto-tolerance of the full BOB keff (measured)")
    p.add_argument("--auto-tolerance", type=_float("--auto-tolerance"), default=0.01)
    p.add_argument("--audit", action="store_true",
                   help="also solve with each term switched off and report its effect on keff")
    p.add_argument("--no-smoluchowski", action="store_true", help="k_g' = k_g (paper Fig. 12)")
    p.add_argument("--solver", default="rs", choices=["rs", "sa", "jacobi-cg", "direct", "auto"])
    p.add_argument("--tol", type=_float("--tol"), default=1e-10, help="relative residual target")
    p.add_argument("--delta-t", type=_float("--delta-t"), default=1.0, help="wall temperature difference [K]")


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
        pk = read_packing(args.packing, frame=args.frame)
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
    id, x, y, z, radius, S6, q6, phi_V, voronoi_volume, surface, ..., temperature, Q_flow, k_zx, k_zy, k_zz,
    k_zz_over_ks, theta_z."""
    from .structure import format_csv, grain_columns, structure
    st = structure(res.packing)
    if hasattr(res, "fluctuation"):  # periodic cell: the periodic temperature fluctuation per unit gradient
        extra = {f"phi_{a}": res.fluctuation[:, k] for k, a in enumerate("xyz")}
    else:
        tr = res.grain_transport(st)
        extra = {"temperature": res.temperature, "Q_flow": tr["Q_flow"], "k_zx": tr["k_z"][:, 0],
                 "k_zy": tr["k_z"][:, 1], "k_zz": tr["k_z"][:, 2], "k_zz_over_ks": tr["k_zz_over_ks"],
                 "theta_z": tr["theta_z"]}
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
    p = argparse.ArgumentParser(prog="netheat", description="Effective thermal conductivity of granular media "
                                "from grain-scale structure (modified BOB contact network, steady-state solve).")
    from . import __version__
    p.add_argument("--version", action="version", version=f"netheat {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    k = sub.add_parser("keff", help="keff of a packing file")
    k.add_argument("packing", help="LAMMPS dump or data file (or an MDAnalysis format)")
    k.add_argument("--frame", type=int, default=-1, help="dump frame (default: last)")
    add_physics_arguments(k)
    k.add_argument("--grains", metavar="CSV", help="write per-grain results to this CSV")
    k.add_argument("--overwrite", action="store_true", help="replace existing output files")
    k.add_argument("--json", action="store_true", help="print one JSON object")
    k.set_defaults(func=cmd_keff)

    d = sub.add_parser("demo", help="run a small built-in scene end to end")
    d.add_argument("--grains", type=int, default=2000, help="number of grains (default 2000)")
    d.add_argument("--seed", type=int, default=1)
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
    try:
        parser = build_parser()
    except ImportError as exc:  # pragma: no cover - broken installation
        print(f"netheat: cannot load a command module: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        out, text = args.func(args)
    except NetheatError as exc:
        print(f"netheat {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (OSError, MemoryError) as exc:
        print(f"netheat {args.command}: error: {exc}", file=sys.stderr)
        return 2
    if getattr(args, "json", False):
        print(json.dumps(_clean(out), default=_json_default))
    else:
        print(text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
