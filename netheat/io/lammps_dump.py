"""LAMMPS text dumps (``dump custom``): an own float64 parser and a lossless writer.

Reads ``ITEM: ATOMS id type x y z radius`` (or ``diameter``; ``xu``/``xs``/``xsu`` coordinates) in any column
order with any extra columns, the boundary flags of ``ITEM: BOX BOUNDS``, ``ITEM: UNITS``/``TIME``, and several
frames (the last by default). Every malformed value is an :class:`~netheat.InputError` with its file line.
"""

from __future__ import annotations

import functools
import io
import re
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..packing import Box, Packing
from ._common import grain_lines, read_bytes, read_sidecar, sidecar_path, write_pair
from ._table import _FLOAT, _INT, parse_table, row_line


_ITEM = re.compile(r"^ITEM: ?(.*?)[ \t\r]*$", re.MULTILINE)
_BOUNDARY_FLAGS = {"pp", "ff", "fs", "fm", "sf", "ss", "sm", "mf", "ms", "mm"}
_FRAME_ITEMS = ("TIMESTEP", "NUMBER OF ATOMS", "BOX BOUNDS", "ATOMS")


@dataclass
class _Item:
    name: str  # e.g. "BOX BOUNDS"
    args: list  # the words after the name on the ITEM line
    line: int  # 1-based file line of the ITEM line
    start: int  # text offset of the first content line
    end: int  # text offset where the content ends


def _item_lines(text: str):
    """(offset of the line, offset of its end, header text) of every line that starts with ``ITEM:``.

    str.find over the text (C speed) instead of a multi-line regular expression: the header text is what
    ``^ITEM: ?(.*?)[ \t\r]*$`` captures, the end offset where that match ends."""
    if text.startswith("ITEM:"):
        pos = 0
    else:
        pos = text.find("\nITEM:")
        pos = -1 if pos < 0 else pos + 1
    while pos >= 0:
        eol = text.find("\n", pos)
        eol = len(text) if eol < 0 else eol
        body = text[pos + 5:eol]
        if body.startswith(" "):
            body = body[1:]
        head = body.rstrip(" \t\r")
        yield pos, eol, head
        nxt = text.find("\nITEM:", eol)
        pos = -1 if nxt < 0 else nxt + 1


def _items(text: str) -> list:
    """Every ``ITEM:`` section of a dump, in order."""
    found = list(_item_lines(text))
    items, nl, last = [], 0, 0
    for k, (at, stop, head) in enumerate(found):
        nl += text.count("\n", last, at)
        last = at
        words = head.split()
        name = next((n for n in ("NUMBER OF ATOMS", "BOX BOUNDS") if head.startswith(n)), None)
        if name is None:
            name, args = (words[0] if words else ""), words[1:]
        else:
            args = head[len(name):].split()
        start = stop + 1
        end = found[k + 1][0] if k + 1 < len(found) else len(text)
        items.append(_Item(name, args, nl + 1, min(start, end), end))
    return items


def _frames(text: str, path) -> list:
    """Group the ITEM sections into frames: dicts name -> _Item (a frame starts at TIMESTEP, or at the UNITS or
    TIME item before it)."""
    return _group_frames(_items(text), path)


def _group_frames(items, path) -> list:
    """The frames of a dump from its ITEM sections in file order (:func:`_frames`)."""
    frames = []
    for it in items:
        if it.name not in _FRAME_ITEMS + ("UNITS", "TIME"):
            raise InputError(f"ITEM: {it.name} {' '.join(it.args)} is not an item of a per-atom dump (expected one "
                             f"of TIMESTEP, NUMBER OF ATOMS, BOX BOUNDS, ATOMS, UNITS, TIME)", field="ITEM",
                             value=it.name, path=path, line=it.line)
        cur = frames[-1] if frames else None
        new = cur is None or (it.name in ("TIMESTEP", "UNITS", "TIME") and "TIMESTEP" in cur) \
            or (it.name in ("UNITS", "TIME") and it.name in cur)
        if new:
            cur = {}
            frames.append(cur)
        if it.name in cur:
            raise InputError(f"frame {len(frames) - 1}: ITEM: {it.name} appears twice", field=it.name,
                             path=path, line=it.line)
        cur[it.name] = it
    return frames


def _content(text, it: _Item, nlines: int, path, fno: int) -> list:
    """The ``nlines`` non-blank lines of an item (exactly), as (file line, text) pairs."""
    raw = text[it.start:it.end].split("\n")
    rows = [(it.line + 1 + k, ln.strip()) for k, ln in enumerate(raw) if ln.strip()]
    if len(rows) != nlines:
        line = rows[nlines][0] if len(rows) > nlines else it.line + len(raw)
        raise InputError(f"frame {fno}: ITEM: {it.name} needs {nlines} line(s) of values, found {len(rows)}",
                         field=it.name, value=len(rows), path=path, line=line)
    return rows


def _header_int(text, it, path, fno, minimum):
    (line, tok), = _content(text, it, 1, path, fno)
    if not _INT.match(tok) or int(tok) < minimum:
        raise InputError(f"frame {fno}: ITEM: {it.name} must be an integer >= {minimum} written without a "
                         f"decimal point or exponent, got {tok[:80]!r}", field=it.name, value=tok[:80], path=path,
                         line=line)
    return int(tok)


def _parse_frame(text: str, frame: dict, path, fno: int):
    """Header and atom table of one frame: (step, bounds (3, 2), periodic, atoms header line, columns, tilt)."""
    step, n, bounds, periodic, at, tilt = _parse_header(text, frame, path, fno)
    table = parse_table(text[at.start:at.end].split("\n"), at.args, path=path, first_line=at.line + 1,
                        where=_atoms_where(fno, step, at), expected_rows=n, rows_are="atoms")
    return step, bounds, periodic, at, table, tilt


def _pick_frame(frames: list, frame, path) -> int:
    """The index of frame ``frame`` (negative: from the end) among ``frames``."""
    nf = len(frames)
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)):
        raise InputError(f"frame must be an integer, got {frame!r}", field="frame", value=str(frame), path=path)
    k = int(frame) if frame >= 0 else nf + int(frame)
    if not 0 <= k < nf:
        last = min(it.line for it in frames[-1].values())
        raise InputError(f"frame {frame} does not exist; the file has {nf} frame(s), the last starting here",
                         field="frame", value=int(frame), path=path, line=last)
    return k


def _atoms_where(fno: int, step: int, at: _Item) -> str:
    return f"frame {fno} (step {step}), ITEM: ATOMS {' '.join(at.args)}"


def _parse_header(text, frame: dict, path, fno: int):
    """The header of one frame: (step, number of atoms, bounds (3, 2), periodic, ATOMS item, tilt). ``text`` is
    only sliced at the items before ATOMS."""
    missing = [n for n in _FRAME_ITEMS if n not in frame]
    if missing:
        line = max(it.line for it in frame.values())
        raise InputError(f"frame {fno}: no ITEM: {', '.join(missing)} (truncated file?)", field=missing[0],
                         path=path, line=line)
    step = _header_int(text, frame["TIMESTEP"], path, fno, 0)
    n = _header_int(text, frame["NUMBER OF ATOMS"], path, fno, 1)
    bb = frame["BOX BOUNDS"]
    flags = bb.args
    if any(f in ("abc", "origin") for f in flags):
        raise InputError(f"frame {fno}: general triclinic boxes are not supported (BOX BOUNDS {' '.join(flags)}); "
                         "netheat reads orthogonal and restricted triclinic (xy xz yz) boxes", field="BOX BOUNDS",
                         value=" ".join(flags), path=path, line=bb.line)
    tilted = tuple(flags[:3]) == ("xy", "xz", "yz")
    if tilted:
        flags = flags[3:]
    if len(flags) != 3 or any(f not in _BOUNDARY_FLAGS for f in flags):
        raise InputError(f"frame {fno}: BOX BOUNDS needs three LAMMPS boundary flags (pp, ff, fs, fm, ss, sm, "
                         f"...), got {' '.join(flags)!r}", field="BOX BOUNDS", value=" ".join(flags), path=path,
                         line=bb.line)
    bounds = np.zeros((3, 2))
    tilt = np.zeros(3)
    for a, (line, ln) in enumerate(_content(text, bb, 3, path, fno)):
        toks = ln.split()
        if len(toks) != 2 + tilted or not all(_FLOAT.match(t) for t in toks):
            form = "'lo_bound hi_bound tilt'" if tilted else "'lo hi'"
            raise InputError(f"frame {fno}: BOX BOUNDS line for {'xyz'[a]} must be {2 + tilted} numbers {form}, "
                             f"got {ln[:80]!r}", field="BOX BOUNDS", value=ln[:80], path=path, line=line)
        bounds[a] = [float(t) for t in toks[:2]]
        if tilted:
            tilt[a] = float(toks[2])
        if not (np.all(np.isfinite(bounds[a])) and bounds[a, 1] > bounds[a, 0] and np.isfinite(tilt[a])):
            raise InputError(f"frame {fno}: BOX BOUNDS for {'xyz'[a]} must be finite with lo < hi, got {ln[:80]!r}",
                             field="BOX BOUNDS", value=ln[:80], path=path, line=line)
    if tilted:  # LAMMPS writes the bounding box of the tilted cell: x_bound = x + min/max(0, xy, xz, xy + xz) ...
        xy, xz, yz = tilt
        bounds[0] -= [min(0.0, xy, xz, xy + xz), max(0.0, xy, xz, xy + xz)]
        bounds[1] -= [min(0.0, yz), max(0.0, yz)]
    periodic = tuple(f == "pp" for f in flags)
    return step, n, bounds, periodic, frame["ATOMS"], tuple(tilt)


def _column(table, names, path, what, at: _Item, required=True):
    for nm in names:
        if nm in table:
            return nm, table[nm]
    if required:
        raise InputError(f"missing column {what}: need one of {', '.join(names)}; the file has "
                         f"{' '.join(at.args)}", field=what, path=path, line=at.line)
    return None, None


def dump_frames(path) -> list[int]:
    """Timesteps of every frame of a dump file.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> p = nh.write_packing(nh.gallery.chain(2, 1e-3), os.path.join(tempfile.mkdtemp(), "c.dump"))
    >>> dump_frames(p)
    [0]
    """
    _, text = read_bytes(path)
    fr = _frames(text, path)
    return [_header_int(text, f["TIMESTEP"], path, k, 0) if "TIMESTEP" in f else None for k, f in enumerate(fr)]


def read_dump(path, frame: int = -1, max_overlap=None, sidecar: bool = True) -> Packing:
    """Read one frame of a LAMMPS text dump as a float64 :class:`~netheat.Packing`.

    Parameters
    ----------
    path : str or Path
        The dump file. A sidecar ``PATH.json`` (written by :func:`write_dump`) adds the container, walls and
        metadata; it must describe this very file (its size and CRC-32 are checked).
    frame : int
        Frame index; negative counts from the end (default: the last frame).
    max_overlap : float, optional
        Overlap bound passed to :class:`~netheat.Packing` (default: the sidecar's value, else the default).
    sidecar : bool
        Read ``PATH.json`` if it exists (default). ``False`` reads the dump alone.

    Raises
    ------
    InputError
        With the file and line: anything that is not a well-formed orthogonal LAMMPS per-atom dump (a value
        that is not a number, an id or type that is not a positive integer, a wrong number of values or rows, a
        triclinic box, missing columns), grains that fail :class:`~netheat.Packing` validation (the message
        gives their ids and lines), or a sidecar that belongs to another version of the file.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> d = tempfile.mkdtemp()
    >>> pk = nh.gallery.simple_cubic((2, 2, 2), radius=1e-3)
    >>> _ = nh.write_packing(pk, os.path.join(d, "sc.dump"))
    >>> nh.read_packing(os.path.join(d, "sc.dump")).n_grains
    8
    """
    raw, text = read_bytes(path)
    frames = _frames(text, path)
    if not frames:
        raise InputError("not a LAMMPS dump: no 'ITEM: TIMESTEP' line", field="format", path=path, line=1)
    k = _pick_frame(frames, frame, path)
    step, bounds, periodic, at, table, tilt = _parse_frame(text, frames[k], path, k)
    ids, types, pos, radii, box = _grains(table, at, bounds, periodic, tilt, path, k, frames[k]["BOX BOUNDS"].line)
    side = (read_sidecar(path, data=raw) if sidecar else None) or {}
    kw = _packing_options(side, periodic, frames[k]["BOX BOUNDS"], step, max_overlap, path)
    body = functools.lru_cache(maxsize=1)(lambda: text[at.start:at.end].split("\n"))
    with grain_lines(ids, lambda row: row_line(body(), row, at.line + 1), path, at.line):
        return Packing(pos, radii, box=box, ids=ids, types=types, source=str(path), **kw)


def _grains(table, at: _Item, bounds, periodic, tilt, path, k: int, box_line: int):
    """(ids, types, positions, radii, Box) from the columns of an atoms table (coordinates unscaled)."""
    _, ids = _column(table, ["id"], path, "id", at)
    _, types = _column(table, ["type"], path, "type", at, required=False)
    lo, hi = bounds[:, 0], bounds[:, 1]
    pos = np.empty((ids.shape[0], 3))
    scaled = np.zeros(3, bool)
    for a, ax in enumerate("xyz"):
        nm, v = _column(table, [ax, ax + "u", ax + "s", ax + "su"], path, ax, at)
        scaled[a] = nm.endswith("s") or nm.endswith("su")
        pos[:, a] = v
    nm, r = _column(table, ["radius", "diameter"], path, "radius", at)
    radii = r / 2.0 if nm == "diameter" else r
    try:
        box = Box(lo, hi, periodic, tilt)
    except InputError as exc:
        raise InputError(f"frame {k}: {exc.message}", field="BOX BOUNDS", value=exc.value, path=path,
                         line=box_line) from None
    if box.triclinic and scaled.any():
        if not scaled.all():
            raise InputError(f"frame {k}: a tilted box needs all three coordinates scaled or none (columns "
                             f"{' '.join(at.args)})", field="ATOMS", value=" ".join(at.args), path=path, line=at.line)
        pos = box.cartesian(pos)  # scaled coordinates are fractional: x = lo + H s
    else:
        for a in np.flatnonzero(scaled):
            pos[:, a] = lo[a] + pos[:, a] * (hi[a] - lo[a])
    return ids, types, pos, radii, box


def _packing_options(side: dict, periodic, box_item: _Item, step: int, max_overlap, path) -> dict:
    """The Packing keywords a dump's sidecar gives (container, walls, metadata with the timestep, max_overlap)."""
    if side.get("periodic") is not None and tuple(side["periodic"]) != periodic:
        raise InputError(f"the sidecar's periodic flags {side['periodic']} disagree with BOX BOUNDS "
                         f"{' '.join(box_item.args)}", field="periodic", value=side["periodic"],
                         path=sidecar_path(path))
    kw = {}
    mo = max_overlap if max_overlap is not None else side.get("max_overlap")
    if mo is not None:
        kw["max_overlap"] = mo
    meta = dict(side.get("metadata", {}))
    meta.setdefault("timestep", step)
    return dict(kw, container=side.get("container"), walls=side.get("walls", ()), metadata=meta)


def format_dump(packing, timestep: int = 0, extra: dict | None = None) -> str:
    """The text of a one-frame LAMMPS dump of ``packing`` (%.17g, lossless), with optional extra columns."""
    b = packing.box
    flags = " ".join("pp" if p else "ff" for p in b.periodic)
    if b.triclinic:
        flags = "xy xz yz " + flags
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
    if b.triclinic:  # LAMMPS's form: the tilted cell's bounding box, then the tilt factor, per line
        xy, xz, yz = b.tilt
        ext = [(min(0.0, xy, xz, xy + xz), max(0.0, xy, xz, xy + xz)), (min(0.0, yz), max(0.0, yz)), (0.0, 0.0)]
        for a in range(3):
            buf.write(f"{b.lo[a] + ext[a][0]:.17g} {b.hi[a] + ext[a][1]:.17g} {b.tilt[a]:.17g}\n")
    else:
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
    return write_pair(packing, path, format_dump(packing, step, extra), overwrite)
