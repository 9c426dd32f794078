"""LAMMPS data files with ``atom_style sphere`` (``id type diameter density x y z [ix iy iz]``).

A data file holds no boundary flags; they come from the JSON sidecar if present (else non-periodic, or fully
periodic for a tilted cell: netheat takes a restricted-triclinic ``xy xz yz`` box only periodic on all three
axes), or from the ``periodic`` argument.
"""

from __future__ import annotations

import io
import re

import numpy as np

from ..errors import InputError
from ..packing import Box, Packing
from ._common import grain_lines, read_bytes, read_sidecar, write_pair
from ._table import _FLOAT, _INT, parse_table, row_line

_SECTIONS = ("Atoms", "Velocities", "Masses", "Ellipsoids", "Lines", "Triangles", "Bodies", "Bonds", "Angles",
             "Dihedrals", "Impropers", "Pair Coeffs", "PairIJ Coeffs")


_SECTION_RE = re.compile(r"(?:%s)\Z" % "|".join(re.escape(k) for k in _SECTIONS))


def read_data(path, periodic=None, max_overlap=None, sidecar: bool = True) -> Packing:
    """Read a LAMMPS data file (``atom_style sphere``) as a float64 :class:`~netheat.Packing`.

    Reads what ``write_data`` writes after a granular run: the header (``N atoms``, box bounds), ``Atoms #
    sphere`` rows ``id type diameter density x y z`` with or without image flags ``ix iy iz``, and any other
    sections (Velocities, Masses, ...), which are skipped.

    Parameters
    ----------
    path : str or Path
    periodic : (3,) bools, optional
        Boundary flags (a data file does not store them). Default: the sidecar's, else non-periodic (fully
        periodic for a tilted ``xy xz yz`` box).
    max_overlap : float, optional
        Overlap bound passed to :class:`~netheat.Packing`.
    sidecar : bool
        Read ``PATH.json`` if it exists (default); its recorded size and CRC-32 must match the file.

    Raises
    ------
    InputError
        With the file and line: a malformed header or box, a general triclinic box (avec/bvec/cvec), a tilt
        beyond half a box length or on a cell that is not fully periodic, another atom style, a value that
        is not a number, an id or type that is not a positive integer, a row count other than the header's,
        grains that fail :class:`~netheat.Packing` validation, or a sidecar of another version of the file.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> pk = nh.gallery.simple_cubic((2, 2, 1), radius=1e-3)
    >>> p = nh.io.write_data(pk, os.path.join(tempfile.mkdtemp(), "sc.data"), density=2500.0)
    >>> float(nh.io.read_data(p).radii[0])
    0.001
    """
    raw, text = read_bytes(path)
    lines = text.split("\n")
    n = None
    bounds = {}
    tilt = ((0.0, 0.0, 0.0), None)
    start = None
    style = None
    for k, full in enumerate(lines[1:], start=1):
        ln = full.split("#", 1)[0].strip()
        if not ln:
            continue
        if re.search(r"\b[abc]vec\b", ln) or re.search(r"\babc\s+origin\b", ln):
            raise InputError("general triclinic boxes are not supported; netheat reads orthogonal and restricted "
                             "triclinic (xy xz yz) boxes", field="avec bvec cvec", value=ln[:80], path=path,
                             line=k + 1)
        m = re.fullmatch(r"(\S+)\s+(\S+)\s+(\S+)\s+xy\s+xz\s+yz", ln)
        if m:
            if not all(_FLOAT.match(t) for t in m.groups()):
                raise InputError(f"tilt factors must be three numbers, got {ln[:80]!r}", field="xy xz yz",
                                 value=ln[:80], path=path, line=k + 1)
            tilt = (tuple(float(t) for t in m.groups()), k + 1)
            continue
        m = re.fullmatch(r"(\S+)\s+atoms", ln)
        if m:
            if not _INT.match(m.group(1)) or int(m.group(1)) < 1:
                raise InputError(f"the atom count must be a positive integer, got {m.group(1)[:80]!r}",
                                 field="atoms", value=m.group(1)[:80], path=path, line=k + 1)
            if n is not None:
                raise InputError("the header gives the atom count twice", field="atoms", path=path, line=k + 1)
            n = int(m.group(1))
            continue
        m = re.fullmatch(r"(\S+)\s+(\S+)\s+([xyz])lo\s+[xyz]hi", ln)
        if m:
            if not (_FLOAT.match(m.group(1)) and _FLOAT.match(m.group(2))):
                raise InputError(f"box bounds must be two numbers, got {ln[:80]!r}", field=f"{m.group(3)}lo "
                                 f"{m.group(3)}hi", value=ln[:80], path=path, line=k + 1)
            bounds["xyz".index(m.group(3))] = (float(m.group(1)), float(m.group(2)), k + 1)
            continue
        if ln == "Atoms":
            start = k + 1
            style = full.split("#", 1)[1].strip() if "#" in full else None
            break
    if n is None:
        raise InputError("no 'N atoms' line in the header", field="atoms", path=path, line=1)
    if len(bounds) != 3:
        raise InputError(f"box bounds missing for axes {[a for a in 'xyz' if 'xyz'.index(a) not in bounds]}",
                         field="xlo xhi", path=path, line=1)
    if start is None:
        raise InputError("no 'Atoms' section", field="Atoms", path=path, line=len(lines))
    if style not in (None, "sphere"):
        raise InputError(f"atom style {style!r} is not supported; need 'Atoms # sphere' "
                         "(id type diameter density x y z)", field="Atoms", value=style, path=path, line=start)
    stop = start
    while stop < len(lines) and not _SECTION_RE.match(lines[stop].split("#", 1)[0].strip()):
        stop += 1
    rows = [ln.split("#", 1)[0] for ln in lines[start:stop]]
    first = next((r.split() for r in rows if r.strip()), [])
    names = ["id", "type", "diameter", "density", "x", "y", "z"] + (["ix", "iy", "iz"] if len(first) == 10 else [])
    table = parse_table(rows, names, path=path, first_line=start + 1, where="Atoms # sphere", expected_rows=n,
                         rows_are="atoms")
    side = (read_sidecar(path, data=raw) if sidecar else None) or {}
    if periodic is None:
        # A data file holds no boundary flags: non-periodic unless the sidecar says otherwise, and a tilted
        # cell (which netheat takes only fully periodic) periodic on all three axes.
        periodic = side.get("periodic") or ((True, True, True) if any(tilt[0]) else (False, False, False))
    lo = np.array([bounds[a][0] for a in range(3)])
    hi = np.array([bounds[a][1] for a in range(3)])
    try:
        box = Box(lo, hi, periodic, tilt[0])
    except InputError as exc:
        tilted = exc.field in ("xy", "xz", "yz", "xy xz yz")
        raise InputError(exc.message, field=exc.field if tilted else "xlo xhi", value=exc.value, path=path,
                         line=tilt[1] if tilted else bounds[0][2]) from None
    meta = dict(side.get("metadata", {}))
    dens = np.unique(table["density"])
    meta.setdefault("density", float(dens[0]) if dens.size == 1 else dens.tolist())
    kw = {}
    mo = max_overlap if max_overlap is not None else side.get("max_overlap")
    if mo is not None:
        kw["max_overlap"] = mo
    pos = np.column_stack([table["x"], table["y"], table["z"]])
    with grain_lines(table["id"], lambda row: row_line(rows, row, start + 1), path, start):
        return Packing(pos, table["diameter"] / 2.0, box=box, ids=table["id"], types=table["type"],
                       container=side.get("container"), walls=side.get("walls", ()), metadata=meta,
                       source=str(path), **kw)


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
    try:
        ok = np.ndim(density) == 0 and float(density) > 0 and np.isfinite(float(density))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError(f"write_data needs one positive grain density [kg/m^3], got {density!r}",
                         field="density", value=density)
    b = packing.box
    buf = io.StringIO()
    buf.write("LAMMPS data file written by netheat (atom_style sphere)\n\n")
    buf.write(f"{packing.n_grains} atoms\n{int(packing.types.max())} atom types\n\n")
    for a, ax in enumerate("xyz"):
        buf.write(f"{b.lo[a]:.17g} {b.hi[a]:.17g} {ax}lo {ax}hi\n")
    if b.triclinic:
        buf.write(" ".join(f"{t:.17g}" for t in b.tilt) + " xy xz yz\n")
    buf.write("\nAtoms # sphere\n\n")
    data = np.column_stack([packing.ids, packing.types, 2.0 * packing.radii,
                            np.full(packing.n_grains, float(density)), packing.positions])
    np.savetxt(buf, data, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])
    return write_pair(packing, path, buf.getvalue(), overwrite)
