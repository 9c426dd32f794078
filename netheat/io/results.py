"""Per-grain results in files OVITO opens: extended XYZ and LAMMPS dumps with extra columns.

Extended XYZ (``.xyz``/``.extxyz``) carries the box as ``Lattice``, the periodic flags as ``pbc`` and one
typed column per quantity in ``Properties``; OVITO, ASE and ParaView (via ASE) read it. The LAMMPS dump is the
same as :func:`netheat.io.write_dump` with the quantities as extra ``ITEM: ATOMS`` columns. Both are written
atomically and never replace an existing file unless asked.

Examples
--------
>>> import os, tempfile, numpy as np, netheat as nh
>>> pk = nh.gallery.simple_cubic((2, 2, 2), 1e-3)
>>> p = write_results(pk, {"T": np.arange(8.0)}, os.path.join(tempfile.mkdtemp(), "r.xyz"))
>>> open(p).read().splitlines()[0]
'8'
"""

from __future__ import annotations

import io as _io
import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from ._common import atomic_write_text, write_pair
from .lammps_dump import format_dump

XYZ_EXT = (".xyz", ".extxyz")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_RESERVED = {"species", "pos", "id", "radius", "type", "x", "y", "z"}


def _check_columns(packing, columns: dict) -> dict:
    out = {}
    for name, arr in columns.items():
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError(f"column name {name!r} must be a plain identifier (letters, digits, _)", field="columns",
                             value=name)
        if name in _RESERVED:
            raise InputError(f"column name {name!r} is reserved for the grain geometry", field="columns", value=name)
        a = np.asarray(arr)
        if a.shape != (packing.n_grains,):
            raise InputError(f"column {name!r} has shape {a.shape}, expected ({packing.n_grains},)", field=name,
                             value=a.shape)
        out[name] = a
    return out


def _kind(a: np.ndarray) -> str:
    if a.dtype == bool or np.issubdtype(a.dtype, np.integer):
        return "I"
    return "R"


def format_extxyz(packing, columns: dict, comment: str = "netheat per-grain results") -> str:
    """Extended-XYZ text: ``species pos id radius`` then ``columns`` (bool as 0/1), lossless %.17g.

    The box goes into ``Lattice`` and ``Origin``, periodicity into ``pbc``. Units: positions and radius in m.

    Examples
    --------
    >>> import numpy as np, netheat as nh
    >>> pk = nh.gallery.simple_cubic((2, 1, 1), 1e-3)
    >>> print(format_extxyz(pk, {"S6": np.array([1.5, 2.0])}).splitlines()[2])
    G 0.001 0.001 0.001 1 0.001 1.5
    """
    cols = _check_columns(packing, columns)
    b = packing.box
    lattice = " ".join(f"{v:.17g}" for v in b.matrix.T.reshape(-1))  # the edge vectors a, b, c
    props = ["species:S:1", "pos:R:3", "id:I:1", "radius:R:1"] + [f"{k}:{_kind(a)}:1" for k, a in cols.items()]
    pbc = " ".join("T" if p else "F" for p in b.periodic)
    origin = " ".join(f"{v:.17g}" for v in b.lo)
    safe = comment.replace('"', "'")
    buf = _io.StringIO()
    buf.write(f"{packing.n_grains}\n")
    buf.write(f'Lattice="{lattice}" Origin="{origin}" Properties={":".join(props)} pbc="{pbc}" '
              f'units="m" comment="{safe}"\n')
    fields = [packing.positions[:, 0], packing.positions[:, 1], packing.positions[:, 2], packing.ids, packing.radii]
    kinds = ["R", "R", "R", "I", "R"] + [_kind(a) for a in cols.values()]
    fields += [a.astype(np.int64) if a.dtype == bool else a for a in cols.values()]
    fmt = " ".join("%d" if k == "I" else "%.17g" for k in kinds)
    data = np.column_stack([np.asarray(f, dtype=np.float64) for f in fields])
    species = np.array(["G"] * packing.n_grains)
    lines = [f"{s} {fmt % tuple(row)}" for s, row in zip(species, data)]
    buf.write("\n".join(lines) + "\n")
    return buf.getvalue()


def write_results(packing, columns: dict, path, overwrite: bool = False, comment: str = "netheat per-grain results"):
    """Write per-grain ``columns`` {name: (N,) array} with the packing in a file OVITO opens.

    ``.xyz`` / ``.extxyz``: extended XYZ. Anything else: a LAMMPS dump with extra columns (and its JSON
    sidecar, which keeps walls and container so ``netheat.read_packing`` can read it back).

    Parameters
    ----------
    packing : Packing
    columns : dict of str -> (N,) array
        E.g. ``Structure.columns()`` without the geometry, or k_zz, theta_z, Q_flow of a keff solve.
    path : str or Path
    overwrite : bool
        Replace existing files (default: refuse).

    Returns
    -------
    Path

    Examples
    --------
    >>> import os, tempfile, numpy as np, netheat as nh
    >>> pk = nh.gallery.simple_cubic((2, 2, 2), 1e-3)
    >>> p = write_results(pk, {"S6": np.ones(8)}, os.path.join(tempfile.mkdtemp(), "r.dump"))
    >>> nh.read_packing(p).n_grains
    8
    """
    p = Path(path)
    cols = {k: v for k, v in columns.items() if k not in _RESERVED}
    if p.suffix.lower() in XYZ_EXT:
        return atomic_write_text(p, format_extxyz(packing, cols, comment), overwrite=overwrite)
    cols = _check_columns(packing, cols)
    step = packing.metadata.get("timestep", 0)
    extra = {k: (a.astype(np.int64) if a.dtype == bool else a) for k, a in cols.items()}
    # the pair is written as write_packing writes it: sidecar (with the file's signature) first, then the file
    return write_pair(packing, p, format_dump(packing, step, extra), overwrite)


def write_structure_results(packing, columns: dict, path, overwrite: bool = False):
    """Write per-grain structure columns for OVITO, e.g. ``Structure.columns(extra)`` (id, S6, q6, q6_norm,
    phi_V, voronoi_volume, surface and any extra columns); see :func:`write_results`. An ``id`` column must
    match the packing's grain ids (the columns belong to this packing).

    Examples
    --------
    >>> import os, tempfile, numpy as np, netheat as nh
    >>> pk = nh.gallery.fcc((2, 2, 2), 1e-3)
    >>> cols = {"id": pk.ids, "S6": np.full(pk.n_grains, 12.0)}
    >>> p = write_structure_results(pk, cols, os.path.join(tempfile.mkdtemp(), "s.xyz"))
    >>> "S6:R:1" in open(p).read()
    True
    """
    ids = columns.get("id")
    if ids is not None and (np.shape(ids) != (packing.n_grains,) or not np.array_equal(ids, packing.ids)):
        raise InputError("the structure belongs to another packing (grain ids differ)", field="ids")
    return write_results(packing, columns, path, overwrite=overwrite)
