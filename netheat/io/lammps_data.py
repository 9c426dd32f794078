"""LAMMPS data files with ``atom_style sphere`` (``id type diameter density x y z [ix iy iz]``).

A data file holds no boundary flags; they come from the JSON sidecar if present (else non-periodic), or
from the ``periodic`` argument.
"""

from __future__ import annotations

import io
import re

import numpy as np

from ..errors import InputError
from ..packing import Box, Packing
from ._common import atomic_write_text, check_writable, read_sidecar, write_sidecar

_SECTIONS = ("Atoms", "Velocities", "Masses", "Ellipsoids", "Lines", "Triangles", "Bodies", "Bonds", "Angles",
             "Dihedrals", "Impropers", "Pair Coeffs", "PairIJ Coeffs")


def read_data(path, periodic=None, max_overlap=None) -> Packing:
    """Read a LAMMPS data file (``atom_style sphere``) as a float64 :class:`~netheat.Packing`.

    Parameters
    ----------
    path : str or Path
    periodic : (3,) bools, optional
        Boundary flags (a data file does not store them). Default: the sidecar's, else non-periodic.
    max_overlap : float, optional
        Overlap bound passed to :class:`~netheat.Packing`.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> pk = nh.gallery.simple_cubic((2, 2, 1), radius=1e-3)
    >>> p = nh.io.write_data(pk, os.path.join(tempfile.mkdtemp(), "sc.data"), density=2500.0)
    >>> float(nh.io.read_data(p).radii[0])
    0.001
    """
    try:
        text = open(path).read()
    except FileNotFoundError:
        raise InputError("no such file", field="path", path=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", field="path", path=path) from None
    lines = text.splitlines()
    n = None
    bounds = {}
    start = None
    style = None
    for k, raw in enumerate(lines[1:], start=1):
        ln = raw.split("#", 1)[0].strip()
        if not ln:
            continue
        m = re.fullmatch(r"(\d+)\s+atoms", ln)
        if m:
            n = int(m.group(1))
            continue
        m = re.fullmatch(r"(\S+)\s+(\S+)\s+([xyz])lo\s+[xyz]hi", ln)
        if m:
            bounds["xyz".index(m.group(3))] = (float(m.group(1)), float(m.group(2)))
            continue
        if re.search(r"xy\s+xz\s+yz", ln):
            raise InputError("triclinic boxes are not supported", field="xy xz yz", path=path)
        if ln == "Atoms":
            start = k + 1
            style = raw.split("#", 1)[1].strip() if "#" in raw else None
            break
    if n is None:
        raise InputError("no 'N atoms' line in the header", field="atoms", path=path)
    if len(bounds) != 3:
        raise InputError(f"box bounds missing for axes {[a for a in 'xyz' if 'xyz'.index(a) not in bounds]}",
                         field="xlo xhi", path=path)
    if start is None:
        raise InputError("no 'Atoms' section", field="Atoms", path=path)
    if style not in (None, "sphere"):
        raise InputError(f"atom style {style!r} is not supported; need 'Atoms # sphere' "
                         "(id type diameter density x y z)", field="Atoms", value=style, path=path)
    rows = []
    k = start
    while k < len(lines) and len(rows) < n:
        ln = lines[k].split("#", 1)[0].strip()
        k += 1
        if not ln:
            continue
        if ln in _SECTIONS:
            break
        rows.append(ln)
    if len(rows) != n:
        raise InputError(f"the header promises {n} atoms, the Atoms section has {len(rows)} (truncated file?)",
                         field="Atoms", value=len(rows), path=path)
    ncol = {len(r.split()) for r in rows}
    if not ncol <= {7, 10}:
        bad = next(i for i, r in enumerate(rows) if len(r.split()) not in (7, 10))
        raise InputError(f"Atoms line {bad + 1} has {len(rows[bad].split())} fields; atom_style sphere needs "
                         "7 (id type diameter density x y z) or 10 (with image flags)", field="Atoms",
                         value=rows[bad], path=path)
    try:
        table = np.array([r.split()[:7] for r in rows], dtype=np.float64)
    except ValueError as exc:
        raise InputError(f"non-numeric value in the Atoms section: {exc}", field="Atoms", path=path) from None
    side = read_sidecar(path) or {}
    if periodic is None:
        periodic = side.get("periodic") or (False, False, False)
    lo = np.array([bounds[a][0] for a in range(3)])
    hi = np.array([bounds[a][1] for a in range(3)])
    meta = dict(side.get("metadata", {}))
    dens = np.unique(table[:, 3])
    meta.setdefault("density", float(dens[0]) if dens.size == 1 else dens.tolist())
    kw = {}
    mo = max_overlap if max_overlap is not None else side.get("max_overlap")
    if mo is not None:
        kw["max_overlap"] = mo
    return Packing(table[:, 4:7], table[:, 2] / 2.0, box=Box(lo, hi, periodic), ids=table[:, 0].astype(np.int64),
                   types=table[:, 1].astype(np.int64), container=side.get("container"), walls=side.get("walls", ()),
                   metadata=meta, source=str(path), **kw)


def write_data(packing, path, density=None, overwrite: bool = False):
    """Write ``packing`` as a LAMMPS data file (``atom_style sphere``, %.17g) plus its sidecar, atomically.

    Parameters
    ----------
    density : float, optional
        Grain density [kg/m^3] (default ``packing.metadata['density']``; required one way or the other,
        since LAMMPS derives masses from it).
    """
    if density is None:
        density = packing.metadata.get("density")
    if density is None or np.ndim(density) != 0 or not float(density) > 0:
        raise InputError(f"write_data needs one positive grain density [kg/m^3], got {density!r}",
                         field="density", value=density)
    check_writable(path, overwrite)
    b = packing.box
    buf = io.StringIO()
    buf.write("LAMMPS data file written by netheat (atom_style sphere)\n\n")
    buf.write(f"{packing.n_grains} atoms\n{int(packing.types.max())} atom types\n\n")
    for a, ax in enumerate("xyz"):
        buf.write(f"{b.lo[a]:.17g} {b.hi[a]:.17g} {ax}lo {ax}hi\n")
    buf.write("\nAtoms # sphere\n\n")
    data = np.column_stack([packing.ids, packing.types, 2.0 * packing.radii,
                            np.full(packing.n_grains, float(density)), packing.positions])
    np.savetxt(buf, data, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])
    p = atomic_write_text(path, buf.getvalue(), overwrite)
    write_sidecar(packing, p, overwrite=True)
    return p
