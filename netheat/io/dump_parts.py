"""One frame of a LAMMPS text dump read in parts: each MPI rank parses one contiguous run of the atom rows.

:func:`read_dump_part` is :func:`netheat.io.read_dump` for ranks that must not each hold the whole file (the
PETSc engine, netheat.distributed). The file is cut into ``size`` byte ranges: each rank reads its own range once
(its CRC-32, its line count and the offsets of its ``ITEM:`` lines), the ranks exchange those few numbers, parse
the frame's header, cut the frame's atom table into ``size`` runs of whole lines and parse one run each. Memory
per rank is one run of the table plus a block of :data:`BLOCK` bytes, whatever the file's size; no rank reads the
file twice except its small header items.

The checks are the serial reader's, with the same messages: file lines, the row of the whole table, the
sidecar's signature (combined from the ranks' parts with :func:`~netheat.io._common.crc32_combine`). The
grain checks of :class:`~netheat.Packing` run later, on each rank's slab (netheat.distributed).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from .._mpi import collective
from ..errors import InputError
from ..packing import Box
from ._common import combined_crc, open_packing, read_sidecar
from ._table import parse_table, row_line
from .lammps_dump import _atoms_where, _grains, _group_frames, _Item, _packing_options, _parse_header, \
    _pick_frame

#: Bytes read at a time by the scan of a rank's byte range.
BLOCK = 1 << 24


@dataclass(eq=False)
class DumpPart:
    """The rows of one frame of a dump that one rank parsed: table rows ``first_row`` ... of ``n_atoms``.

    Attributes
    ----------
    ids, types : (n,) int64
    positions : (n, 3) float64 [m] (scaled coordinates already unscaled)
    radii : (n,) float64 [m]
    lines : (n,) int64
        The file line of each row (for messages).
    first_row : int
        Global (file-order) index of the first row; row k of the part is grain ``first_row + k``.
    n_atoms : int
        Rows of the whole frame.
    box : Box
    options : dict
        The :class:`~netheat.Packing` keywords of the sidecar: container, walls, metadata, max_overlap.
    atoms_line : int
        File line of the ``ITEM: ATOMS`` header.
    bytes_read : int
        Bytes of the atom table this rank parsed.
    """

    path: str
    frame: int
    step: int
    n_atoms: int
    first_row: int
    ids: np.ndarray
    types: np.ndarray
    positions: np.ndarray
    radii: np.ndarray
    lines: np.ndarray
    box: Box
    options: dict
    atoms_line: int
    bytes_read: int

    @property
    def n(self) -> int:
        return int(self.ids.shape[0])

    def line_numbers(self) -> np.ndarray:
        """The file line of each row, or -1 for each row of a file without lines (binary)."""
        return self.lines if self.lines is not None else np.full(self.n, -1, np.int64)


class _FileText:
    """Slices of a file's text by byte offset, read on demand (the small header items of a dump)."""

    def __init__(self, fh):
        self.fh = fh

    def __getitem__(self, s: slice) -> str:
        self.fh.seek(s.start)
        return self.fh.read(max(0, s.stop - s.start)).decode("utf-8")


def _scan(path, start: int, stop: int) -> dict:
    """CRC-32, newlines and ``ITEM:`` line offsets of the bytes [start, stop) of a file, and the first byte
    there that is not UTF-8 (if any), reading :data:`BLOCK` bytes at a time."""
    crc, nl, items, bad = 0, 0, [], None
    with open_packing(path) as fh:
        pos = start
        while pos < stop:
            end = min(pos + BLOCK, stop)
            base = max(pos - 1, 0)
            fh.seek(base)
            data = fh.read(end - base + 5)  # a byte before (the newline of a line start) and 5 after ("ITEM:")
            body = data[pos - base:end - base]
            crc = zlib.crc32(body, crc)
            if pos == 0 and data.startswith(b"ITEM:"):
                items.append((0, nl))
            k = data.find(b"\nITEM:")
            while k >= 0:
                at = base + k + 1
                if pos <= at < end:
                    items.append((at, nl + body.count(b"\n", 0, at - pos)))
                k = data.find(b"\nITEM:", k + 1)
            if bad is None and not body.isascii():
                bad = _first_non_utf8(body, data[end - base:end - base + 3], pos)
                if bad is not None:
                    bad = (bad, nl + body.count(b"\n", 0, bad - pos))
            nl += body.count(b"\n")
            pos = end
    return {"crc": crc, "bytes": stop - start, "newlines": nl, "items": items, "bad": bad}


def _first_non_utf8(body: bytes, tail: bytes, offset: int):
    """File offset of the first byte of ``body`` (at ``offset``) that is not UTF-8, or None; ``tail`` are the
    bytes after it (a character cut at the end), and continuation bytes at its start belong to the range before."""
    lead = 0
    if offset > 0:
        while lead < min(3, len(body)) and body[lead] & 0xC0 == 0x80:
            lead += 1
    try:
        (body[lead:] + tail).decode("utf-8")
    except UnicodeDecodeError as exc:
        if exc.start < len(body) - lead:
            return offset + lead + exc.start
    return None


def _items(path, offsets, size: int) -> list:
    """The _Item of every ``ITEM:`` line (file offset, 1-based line) of a file of ``size`` bytes."""
    out = []
    with open_packing(path) as fh:
        for k, (at, line) in enumerate(offsets):
            fh.seek(at)
            head = fh.read(min(1 << 16, size - at))
            eol = head.find(b"\n")
            eol = len(head) if eol < 0 else eol
            body = head[5:eol].decode("utf-8")
            if body.startswith(" "):
                body = body[1:]
            text = body.rstrip(" \t\r")
            name = next((n for n in ("NUMBER OF ATOMS", "BOX BOUNDS") if text.startswith(n)), None)
            words = text.split()
            if name is None:
                name, args = (words[0] if words else ""), words[1:]
            else:
                args = text[len(name):].split()
            end = offsets[k + 1][0] if k + 1 < len(offsets) else size
            out.append(_Item(name, args, line, min(at + eol + 1, end), end))
    return out


def _line_start(fh, b: int, lo: int, hi: int) -> int:
    """The first line start at or after byte ``b`` within [lo, hi]."""
    if b <= lo:
        return lo
    if b >= hi:
        return hi
    pos = b - 1
    while pos < hi:
        fh.seek(pos)
        chunk = fh.read(min(1 << 16, hi - pos))
        k = chunk.find(b"\n")
        if k >= 0:
            return min(pos + k + 1, hi)
        pos += len(chunk)
    return hi


def read_dump_part(path, comm, frame: int = -1, max_overlap=None, sidecar: bool = True) -> DumpPart:
    """Read this rank's run of the atom rows of one frame of a LAMMPS text dump; every rank of ``comm`` calls it.

    Parameters
    ----------
    path : str or Path
    comm : communicator
        mpi4py's (lower-case methods), or :class:`netheat._mpi.SelfComm` for one process.
    frame, max_overlap, sidecar
        As :func:`netheat.io.read_dump`.

    Returns
    -------
    DumpPart
        Rank r holds the rows whose lines start in the r-th of ``size`` equal byte ranges of the frame's table.

    Raises
    ------
    InputError
        On every rank, with the serial reader's message (file, line, row, column, value), for anything that
        :func:`netheat.io.read_dump` refuses before it builds the Packing.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> from netheat._mpi import SelfComm
    >>> p = nh.write_packing(nh.gallery.simple_cubic((2, 2, 2), 1e-3), os.path.join(tempfile.mkdtemp(), "c.dump"))
    >>> part = read_dump_part(p, SelfComm())
    >>> part.n, part.first_row, part.lines[:2].tolist()
    (8, 0, [10, 11])
    """
    rank, size = comm.rank, comm.size
    path_s = str(path)

    def scan():
        with open_packing(path) as fh:
            fh.seek(0, 2)
            total = fh.tell()
        return total, _scan(path, rank * total // size, (rank + 1) * total // size)

    total, mine = collective(comm, scan)
    parts = comm.allgather(mine)

    def header():
        nl_before = np.concatenate([[0], np.cumsum([p["newlines"] for p in parts])])
        bad = next(((r, p["bad"]) for r, p in enumerate(parts) if p["bad"] is not None), None)
        if bad is not None:
            r, (at, nl) = bad
            raise InputError(f"not a text file (byte {at} is not UTF-8)", field="encoding", path=path,
                             line=int(nl_before[r] + nl + 1))
        offsets = [(at, int(nl_before[r] + nl + 1)) for r, p in enumerate(parts) for at, nl in p["items"]]
        frames = _group_frames(_items(path, offsets, total), path)
        if not frames:
            raise InputError("not a LAMMPS dump: no 'ITEM: TIMESTEP' line", field="format", path=path, line=1)
        k = _pick_frame(frames, frame, path)
        with open_packing(path) as fh:
            step, n, bounds, periodic, at, tilt = _parse_header(_FileText(fh), frames[k], path, k)
            lo_b, hi_b = at.start, at.end
            s = _line_start(fh, lo_b + rank * (hi_b - lo_b) // size, lo_b, hi_b)
            e = _line_start(fh, lo_b + (rank + 1) * (hi_b - lo_b) // size, lo_b, hi_b)
            fh.seek(s)
            text = fh.read(e - s).decode("utf-8")
        lines = text.split("\n")
        nonblank = sum(1 for ln in lines if ln.strip())
        return k, frames[k], step, n, bounds, periodic, at, tilt, lines, nonblank, text.count("\n"), e - s

    k, fr, step, n, bounds, periodic, at, tilt, lines, nonblank, newlines, nbytes = collective(comm, header)
    counts = comm.allgather((nonblank, newlines))
    first_row = int(sum(c[0] for c in counts[:rank]))
    first_line = at.line + 1 + int(sum(c[1] for c in counts[:rank]))
    n_rows = int(sum(c[0] for c in counts))

    def table():
        return parse_table(lines, at.args, path=path, first_line=first_line, where=_atoms_where(k, step, at),
                           rows_are="atoms", first_row=first_row)

    tab = collective(comm, table)
    # the row count of the whole table, as the serial parse_table words it: the line of the first extra row
    extra = None
    if first_row <= n < first_row + nonblank:
        extra = row_line(lines, n - first_row, first_line)
    extra = next((x for x in comm.allgather(extra) if x is not None), None)

    def grains():
        if n_rows != n:
            line = extra if n_rows > n else at.line + 2 + int(sum(c[1] for c in counts))
            raise InputError(f"{_atoms_where(k, step, at)}: the header promises {n} atoms, the file has {n_rows} "
                             f"({'extra lines' if n_rows > n else 'truncated file?'})", field="rows",
                             value=n_rows, path=path, line=line)
        ids, types, pos, radii, box = _grains(tab, at, bounds, periodic, tilt, path, k, fr["BOX BOUNDS"].line)
        sig = {"bytes": total, "crc32": combined_crc((p["crc"], p["bytes"]) for p in parts)}
        side = (read_sidecar(path, signature=sig) if sidecar else None) or {}
        opts = _packing_options(side, periodic, fr["BOX BOUNDS"], step, max_overlap, path)
        nb = np.array([i for i, ln in enumerate(lines) if ln.strip()], np.int64)
        return ids, types, pos, radii, box, opts, first_line + nb

    ids, types, pos, radii, box, opts, row_lines = collective(comm, grains)
    return DumpPart(path_s, k, step, n, first_row, ids, types, pos, radii, row_lines, box, opts, at.line, nbytes)


__all__ = ["read_dump_part", "DumpPart", "BLOCK"]
