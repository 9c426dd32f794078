"""LAMMPS text dumps (``dump custom``): an own float64 parser and a lossless writer.

Reads ``ITEM: ATOMS id type x y z radius`` (or ``diameter``; ``xu``/``xs`` coordinates) in any column order,
the boundary flags of ``ITEM: BOX BOUNDS``, and several frames (the last by default).
"""

from __future__ import annotations

import io
import warnings

import numpy as np

from ..errors import InputError
from ..packing import Box, Packing
from ._common import atomic_write_text, check_writable, read_sidecar, write_sidecar


def _frame_offsets(text: str) -> list[int]:
    offs = []
    start = 0
    key = "ITEM: TIMESTEP"
    while True:
        k = text.find(key, start)
        if k < 0:
            return offs
        offs.append(k)
        start = k + len(key)


def _parse_frame(frame: str, path, fno: int):
    head = frame.split("ITEM: ATOMS", 1)
    if len(head) != 2:
        raise InputError(f"frame {fno}: no 'ITEM: ATOMS' section (truncated file?)", field="ITEM: ATOMS", path=path)
    header, atoms = head
    hl = [ln.strip() for ln in header.strip().splitlines()]
    try:
        step = int(hl[hl.index("ITEM: TIMESTEP") + 1])
        n = int(hl[hl.index("ITEM: NUMBER OF ATOMS") + 1])
    except (ValueError, IndexError):
        raise InputError(f"frame {fno}: missing or malformed TIMESTEP / NUMBER OF ATOMS", field="header",
                         path=path) from None
    bb = [k for k, ln in enumerate(hl) if ln.startswith("ITEM: BOX BOUNDS")]
    if not bb:
        raise InputError(f"frame {fno}: no 'ITEM: BOX BOUNDS'", field="BOX BOUNDS", path=path)
    flags = hl[bb[0]].split()[3:]
    if any(f in ("xy", "xz", "yz") for f in flags):
        raise InputError(f"frame {fno}: triclinic boxes are not supported", field="BOX BOUNDS", value=flags,
                         path=path)
    if len(flags) != 3:
        raise InputError(f"frame {fno}: BOX BOUNDS needs three boundary flags (e.g. 'pp pp ff'), got {flags}",
                         field="BOX BOUNDS", value=flags, path=path)
    try:
        bounds = np.array([[float(v) for v in hl[bb[0] + 1 + a].split()[:2]] for a in range(3)])
    except (ValueError, IndexError):
        raise InputError(f"frame {fno}: malformed BOX BOUNDS lines", field="BOX BOUNDS", path=path) from None
    periodic = tuple(f == "pp" for f in flags)

    first_nl = atoms.find("\n")
    cols = atoms[:first_nl if first_nl >= 0 else len(atoms)].split()
    body = atoms[first_nl + 1:] if first_nl >= 0 else ""
    if n == 0:
        raise InputError(f"frame {fno} (step {step}) has no atoms", field="NUMBER OF ATOMS", value=0, path=path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        vals = np.fromstring(body, dtype=np.float64, sep=" ") if body.strip() else np.zeros(0)
    ncol = len(cols)
    if vals.size != n * ncol:
        nlines = len([ln for ln in body.splitlines() if ln.strip()])
        raise InputError(
            f"frame {fno} (step {step}): expected {n} atom lines of {ncol} numbers ({' '.join(cols)}), "
            f"read {vals.size} numbers on {nlines} lines (truncated file or a non-numeric value)",
            field="ITEM: ATOMS", value=vals.size, path=path)
    table = vals.reshape(n, ncol)
    return step, bounds, periodic, cols, table


def _column(cols, table, names, path, what, required=True):
    for nm in names:
        if nm in cols:
            return nm, table[:, cols.index(nm)]
    if required:
        raise InputError(f"missing column {what}: need one of {', '.join(names)}; the file has {' '.join(cols)}",
                         field=what, path=path)
    return None, None


def dump_frames(path) -> list[int]:
    """Timesteps of every frame of a dump file."""
    text = _read_text(path)
    return [_parse_frame(text[o:e], path, k)[0]
            for k, (o, e) in enumerate(zip(_frame_offsets(text), _frame_offsets(text)[1:] + [len(text)]))]


def _read_text(path) -> str:
    try:
        with open(path, "r") as fh:
            return fh.read()
    except FileNotFoundError:
        raise InputError("no such file", field="path", path=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", field="path", path=path) from None


def read_dump(path, frame: int = -1, max_overlap=None) -> Packing:
    """Read one frame of a LAMMPS text dump as a float64 :class:`~netheat.Packing`.

    Parameters
    ----------
    path : str or Path
        The dump file. A sidecar ``PATH.json`` (written by :func:`write_dump`) adds the container, walls and
        metadata.
    frame : int
        Frame index; negative counts from the end (default: the last frame).
    max_overlap : float, optional
        Overlap bound passed to :class:`~netheat.Packing` (default: the sidecar's value, else the default).

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> d = tempfile.mkdtemp()
    >>> pk = nh.gallery.simple_cubic((2, 2, 2), radius=1e-3)
    >>> _ = nh.write_packing(pk, os.path.join(d, "sc.dump"))
    >>> nh.read_packing(os.path.join(d, "sc.dump")).n_grains
    8
    """
    text = _read_text(path)
    offs = _frame_offsets(text)
    if not offs:
        raise InputError("not a LAMMPS dump: no 'ITEM: TIMESTEP' line", field="format", path=path)
    ends = offs[1:] + [len(text)]
    nf = len(offs)
    k = frame if frame >= 0 else nf + frame
    if not 0 <= k < nf:
        raise InputError(f"frame {frame} does not exist; the file has {nf} frame(s)", field="frame", value=frame,
                         path=path)
    step, bounds, periodic, cols, table = _parse_frame(text[offs[k]:ends[k]], path, k)
    _, ids = _column(cols, table, ["id"], path, "id")
    _, types = _column(cols, table, ["type"], path, "type", required=False)
    lo, hi = bounds[:, 0], bounds[:, 1]
    pos = np.empty((table.shape[0], 3))
    for a, ax in enumerate("xyz"):
        nm, v = _column(cols, table, [ax, ax + "u", ax + "s", ax + "su"], path, ax)
        pos[:, a] = lo[a] + v * (hi[a] - lo[a]) if nm.endswith("s") or nm.endswith("su") else v
    nm, r = _column(cols, table, ["radius", "diameter"], path, "radius")
    radii = r / 2.0 if nm == "diameter" else r.copy()
    for name, v in (("id", ids), ("type", types)):
        if v is not None and np.any(v != np.round(v)):
            i = np.flatnonzero(v != np.round(v))[0]
            raise InputError(f"column {name} must hold integers; line {i + 1} of frame {k} has {v[i]!r}",
                             field=name, value=float(v[i]), path=path)
    side = read_sidecar(path) or {}
    kw = {}
    mo = max_overlap if max_overlap is not None else side.get("max_overlap")
    if mo is not None:
        kw["max_overlap"] = mo
    meta = dict(side.get("metadata", {}))
    meta.setdefault("timestep", step)
    return Packing(pos, radii, box=Box(lo, hi, periodic), ids=ids.astype(np.int64),
                   types=None if types is None else types.astype(np.int64), container=side.get("container"),
                   walls=side.get("walls", ()), metadata=meta, source=str(path), **kw)


def format_dump(packing, timestep: int = 0, extra: dict | None = None) -> str:
    """The text of a one-frame LAMMPS dump of ``packing`` (%.17g, lossless), with optional extra columns."""
    b = packing.box
    flags = " ".join("pp" if p else "ff" for p in b.periodic)
    cols = ["id", "type", "x", "y", "z", "radius"]
    arrays = [packing.ids, packing.types, *packing.positions.T, packing.radii]
    fmts = ["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g"]
    for name, arr in (extra or {}).items():
        arr = np.asarray(arr)
        if arr.shape != (packing.n_grains,):
            raise InputError(f"extra column {name} has shape {arr.shape}, expected ({packing.n_grains},)",
                             field=name)
        cols.append(name)
        arrays.append(arr)
        fmts.append("%d" if np.issubdtype(arr.dtype, np.integer) or arr.dtype == bool else "%.17g")
    buf = io.StringIO()
    buf.write(f"ITEM: TIMESTEP\n{int(timestep)}\nITEM: NUMBER OF ATOMS\n{packing.n_grains}\n")
    buf.write(f"ITEM: BOX BOUNDS {flags}\n")
    for a in range(3):
        buf.write(f"{b.lo[a]:.17g} {b.hi[a]:.17g}\n")
    buf.write("ITEM: ATOMS " + " ".join(cols) + "\n")
    data = np.column_stack([np.asarray(a, dtype=np.float64) for a in arrays])
    np.savetxt(buf, data, fmt=fmts)
    return buf.getvalue()


def write_dump(packing, path, overwrite: bool = False, timestep: int | None = None, extra=None):
    """Write ``packing`` as a LAMMPS dump (lossless %.17g) plus its JSON sidecar, atomically.

    Parameters
    ----------
    packing : Packing
    path : str or Path
    overwrite : bool
        Replace an existing file (default: refuse).
    timestep : int, optional
        Step written in the header (default: ``packing.metadata['timestep']`` or 0).
    extra : dict of name -> (N,) array, optional
        Extra per-grain columns (e.g. temperature, S6), readable by OVITO.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> pk = nh.gallery.simple_cubic((2, 1, 1), radius=1e-3)
    >>> p = nh.io.write_dump(pk, os.path.join(tempfile.mkdtemp(), "a.dump"))
    >>> p.name
    'a.dump'
    """
    step = packing.metadata.get("timestep", 0) if timestep is None else timestep
    check_writable(path, overwrite)
    text = format_dump(packing, step, extra)
    p = atomic_write_text(path, text, overwrite)
    write_sidecar(packing, p, overwrite=True)
    return p
