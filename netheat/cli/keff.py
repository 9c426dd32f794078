"""``netheat keff PACKING``: keff of a packing file, with per-grain results and the audit of each term."""

from __future__ import annotations

import time
import warnings

from ..audit import audit
from ..io import atomic_write_text, check_writable, read_packing
from ..io.grains import format_csv
from ..microstructure import structure
from .._util import mpi_rank
from ..distributed import collective, distributed_conductivity, engine_model, petsc_world, read_piece
from ..errors import InputError, NetheatError
from ..pipeline import effective_conductivity, sweep
from ._common import add_engine_argument, add_max_overlap_argument, add_physics_arguments, integer, physics


def add_commands(subparsers):
    """Add ``keff`` to netheat's argument parser."""
    k = subparsers.add_parser("keff", help="keff of a packing file")
    k.add_argument("packing", help="LAMMPS dump or data file (or an MDAnalysis format)")
    k.add_argument("--frame", type=integer(what="an integer (negative counts from the end)"),
                   default=-1, help="dump frame (default: last)")
    add_max_overlap_argument(k)
    add_physics_arguments(k)
    add_engine_argument(k)
    k.add_argument("--grains", metavar="CSV", help="write per-grain results to this CSV")
    k.add_argument("--overwrite", action="store_true", help="replace existing output files")
    k.add_argument("--json", action="store_true", help="print one JSON object")
    k.set_defaults(func=cmd_keff)
    return k


def run_keff(packing, args, t_read=0.0):
    """Solve ``packing`` with the physics options of ``args``; (result, JSON dict) with the audit if asked.

    With several conditions (``--pressure`` or ``--temperature`` lists) the result is a
    :class:`netheat.SweepResult` and the JSON holds one full result object per condition under ``sweep``."""
    solid, gases = physics(args)
    kw = dict(axis=args.axis, walls=args.walls, model=args.model, delta_T=args.delta_t, solver=args.solver,
              tol=args.tol, smoluchowski=not args.no_smoluchowski, auto_tolerance=args.auto_tolerance)
    if args.radiation:
        kw["radiation"] = True
    if args.wall_emissivity is not None:
        kw["wall_emissivity"] = args.wall_emissivity
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if len(gases) == 1:
            res = effective_conductivity(packing, solid, gases[0], **kw)
            runs = [res]
        else:
            res = sweep(packing, solid, gases, **kw)
            runs = res.results
        res.seconds += t_read
        res.timings["read"] = t_read
        out = res.to_dict()
        res.audit_text = ""
        if args.audit:
            for k, r in enumerate(runs):
                a = audit(packing, r.conductance.model, full=r, axis=args.axis, walls=args.walls,
                          solver=args.solver, tol=args.tol, delta_T=1.0 if args.delta_t is None else args.delta_t)
                (out if len(runs) == 1 else out["sweep"][k])["audit"] = a.to_dict()
                g = r.conductance.model.gas
                head = "" if len(runs) == 1 else f"\n{g.name} at {g.pressure:g} Pa, {g.temperature:g} K:"
                res.audit_text += head + "\n" + a.summary()
    out["warnings"] = [str(w.message) for w in caught]
    return res, out


def cmd_keff(args):
    if args.engine == "petsc":
        return cmd_keff_petsc(args)
    if args.grid is not None:
        raise InputError("--grid cuts the packing among MPI ranks: it needs --engine petsc", field="--grid",
                         value=args.grid)
    t0 = time.perf_counter()
    if args.grains and len(args.pressure) * len(args.temperature) > 1:
        raise InputError("--grains writes the grains of one condition: give one --pressure and one --temperature",
                         field="--grains", value=args.grains)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pk = read_packing(args.packing, frame=args.frame, max_overlap=args.max_overlap)
    t_read = time.perf_counter() - t0
    res, out = run_keff(pk, args, t_read)
    out["warnings"] = [str(w.message) for w in caught] + out["warnings"]
    out["packing"] = str(args.packing)
    if args.grains:
        check_writable(args.grains, args.overwrite)
        atomic_write_text(args.grains, grain_table(res), overwrite=args.overwrite)
        out["grains_file"] = str(args.grains)
    if args.json:  # the text is not printed: do not build it
        return out, ""
    text = f"{args.packing}: {pk!r}\n" + res.summary() + res.audit_text
    text += "".join(f"\nwarning: {w}" for w in out["warnings"])
    return out, text


def cmd_keff_petsc(args):
    """``--engine petsc``: the walled solve on PETSc over the MPI ranks (netheat.distributed). Rank 0 reports an
    error (one line, status 2, by ``main``); every other rank exits with status 2 and says nothing."""
    try:
        return _keff_petsc(args)
    except (NetheatError, OSError, MemoryError):
        if mpi_rank() != 0:
            raise SystemExit(2) from None
        raise


def _keff_petsc(args):
    off = [name for name, on in (("--audit", args.audit), ("--radiation", args.radiation),
                                 ("--wall-emissivity", args.wall_emissivity is not None),
                                 ("--grains", bool(args.grains)),
                                 ("a sweep (several --pressure or --temperature values)",
                                  len(args.pressure) * len(args.temperature) > 1)) if on]
    if off:
        raise InputError(f"--engine petsc does not do {', '.join(off)} yet; use --engine serial", field="--engine",
                         value="petsc")
    if args.walls == "none":
        raise InputError("--engine petsc does not do periodic cells (--walls none) yet; use --engine serial",
                         field="--walls", value="none")
    solid, gases = physics(args)
    comm = petsc_world()
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        piece = read_piece(args.packing, comm, axis=args.axis, frame=args.frame, max_overlap=args.max_overlap,
                           grid=args.grid)
    t_read = time.perf_counter() - t0
    cm = collective(comm, engine_model, piece.packing, solid, gases[0], args.model,
                    smoluchowski=not args.no_smoluchowski)
    res = distributed_conductivity(piece, cm, axis=args.axis, walls=args.walls,
                                   delta_T=1.0 if args.delta_t is None else args.delta_t, solver=args.solver,
                                   tol=args.tol, comm=comm)
    res.seconds += t_read
    res.timings["read"] = t_read
    out = res.to_dict()
    out["warnings"] = [str(w.message) for w in caught] + res.warnings
    out["packing"] = str(args.packing)
    if args.json:
        return out, ""
    text = f"{args.packing}: {piece.describe()}\n" + res.summary() + "".join(f"\nwarning: {w}" for w in out["warnings"])
    return out, text


def grain_table(res) -> str:
    """CSV text of the per-grain results of a keff solve, with the structure columns (netheat.structure):
    id, x, y, z, radius, S6, q6, phi_V, voronoi_volume, surface, ..., temperature, Q_flow, k_ax, k_ay, k_az,
    k_aa_over_ks, theta_a for heat axis a (k_zx, k_zy, k_zz, k_zz_over_ks, theta_z for heat along z; see
    :meth:`netheat.KeffResult.grain_transport`). A periodic cell (``--walls none``) writes phi_x, phi_y, phi_z,
    the temperature fluctuation per unit gradient along each axis, instead."""
    st = structure(res.packing)
    if hasattr(res, "fluctuation"):  # periodic cell: the periodic temperature fluctuation per unit gradient
        extra = {f"phi_{a}": res.fluctuation[:, k] for k, a in enumerate("xyz")}
    else:
        tr = res.grain_transport(st)
        a = tr["axis"]
        extra = {"temperature": res.temperature, "Q_flow": tr["Q_flow"],
                 **{f"k_{a}{c}": tr["k_vector"][:, k] for k, c in enumerate("xyz")},
                 f"k_{a}{a}_over_ks": tr["k_axis_over_ks"], f"theta_{a}": tr["theta"]}
    return format_csv(st.columns(extra))
