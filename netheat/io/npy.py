"""netheat's binary packing: one NumPy ``.npy`` file of grain rows, with the JSON sidecar, read by row ranges.

The rows are a structured array with the fields ``id`` and ``type`` (int64) and ``x``, ``y``, ``z``, ``radius``
(float64), 48 bytes per grain against ~80 for a %.17g text dump, lossless, and read without parsing: a rank of the
PETSc engine reads the bytes of its rows only (:func:`read_npy_part`). The box, which a ``.npy`` cannot hold,
is in the sidecar (version 3) with the container, walls and metadata; the sidecar's size and CRC-32 of the file
are checked as for dumps. The format is NumPy's own (``numpy.lib.format``), so any NumPy reads it:
``np.load("pack.npy")["z"]``.
"""

from __future__ import annotations

import io
import zlib

import numpy as np

from .._mpi import collective
from ..errors import InputError
from ..packing import Box, Packing
from ._common import combined_crc, open_packing, read_raw, read_sidecar, sidecar_path, write_pair
from .dump_parts import DumpPart

#: The fields of a row; ``type`` may be absent (all 1), extra fields are ignored.
DTYPE = np.dtype([("id", "<i8"), ("type", "<i8"), ("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("radius", "<f8")])
_REQUIRED = ("id", "x", "y", "z", "radius")


def format_npy(packing) -> bytes:
    """The bytes of the ``.npy`` file of ``packing`` (rows in the packing's order).

    Examples
    --------
    >>> import netheat as nh
    >>> data = format_npy(nh.gallery.chain(2, 1e-3))
    >>> data[:6], len(data) % 64 == 48 * 2 % 64
    (b'\\x93NUMPY', True)
    """
    rows = np.empty(packing.n_grains, DTYPE)
    rows["id"], rows["type"] = packing.ids, packing.types
    for a, name in enumerate("xyz"):
        rows[name] = packing.positions[:, a]
    rows["radius"] = packing.radii
    buf = io.BytesIO()
    np.lib.format.write_array(buf, rows, allow_pickle=False)
    return buf.getvalue()


def write_npy(packing, path, overwrite: bool = False):
    """Write ``packing`` as a ``.npy`` of rows plus its sidecar (with the box), atomically.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> pk = nh.gallery.simple_cubic((2, 2, 2), radius=1e-3)
    >>> p = write_npy(pk, os.path.join(tempfile.mkdtemp(), "a.npy"))
    >>> bool((np.load(p)["z"] == pk.positions[:, 2]).all()), read_npy(p).n_grains
    (True, 8)
    """
    return write_pair(packing, path, format_npy(packing), overwrite, box=True)


def _header(fh, path):
    """(dtype, number of rows, header bytes) of an open ``.npy`` file, checked for a table of grains."""
    try:
        major, _ = np.lib.format.read_magic(fh)
        read = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
        shape, fortran, dtype = read(fh)
    except Exception as exc:  # noqa: BLE001 - numpy's header parser raises ValueError, SyntaxError, TokenError ...
        raise InputError(f"not a NumPy .npy file: {type(exc).__name__}: {exc}", field="format", path=path) from None
    if dtype.names is None or len(shape) != 1:
        raise InputError(f"a .npy packing holds one row per grain with the fields {', '.join(DTYPE.names)}; this "
                         f"file has dtype {dtype} and shape {shape}", field="dtype", value=str(dtype), path=path)
    missing = [f for f in _REQUIRED if f not in dtype.names]
    if missing:
        raise InputError(f"missing field(s) {', '.join(missing)}: a .npy packing needs {', '.join(_REQUIRED)} "
                         f"(and type); the file has {', '.join(dtype.names)}", field=missing[0], path=path)
    if dtype.hasobject:
        raise InputError("the .npy file holds Python objects; a packing holds numbers only", field="dtype",
                         path=path)
    return dtype, int(shape[0]), fh.tell()


def _fields(rows, path):
    """ids, types, positions, radii of structured rows, with the serial reader's type checks."""
    for f in ("id", "type"):
        if f in rows.dtype.names and not np.issubdtype(rows.dtype[f], np.integer):
            raise InputError(f"field {f} must hold integers, the file has {rows.dtype[f]}", field=f,
                             value=str(rows.dtype[f]), path=path)
    ids = np.asarray(rows["id"], np.int64)
    types = np.asarray(rows["type"], np.int64) if "type" in rows.dtype.names else np.ones(ids.size, np.int64)
    pos = np.column_stack([np.asarray(rows[f], np.float64) for f in "xyz"]) if ids.size else np.zeros((0, 3))
    return ids, types, pos, np.asarray(rows["radius"], np.float64)


def _box(side, path) -> Box:
    bx = side.get("box") if side else None
    if bx is None:
        raise InputError(f"a .npy packing needs its sidecar {sidecar_path(path).name} with the box (write it with "
                         "netheat.write_packing)", field="box", path=sidecar_path(path))
    periodic = side.get("periodic") or (False, False, False)
    return Box(bx["lo"], bx["hi"], tuple(periodic), tuple(bx["tilt"]))


def _options(side, max_overlap) -> dict:
    kw = {"container": side.get("container"), "walls": side.get("walls", ()), "metadata": dict(side["metadata"])}
    mo = max_overlap if max_overlap is not None else side.get("max_overlap")
    if mo is not None:
        kw["max_overlap"] = mo
    return kw


def _check_size(total: int, head: int, n: int, itemsize: int, path):
    if total != head + n * itemsize:
        raise InputError(f"the header promises {n} rows of {itemsize} bytes after {head} header bytes, the file has "
                         f"{total} bytes ({'truncated file?' if total < head + n * itemsize else 'extra bytes'})",
                         field="rows", value=total, path=path)


def read_npy(path, max_overlap=None):
    """Read a ``.npy`` packing and its sidecar as a :class:`~netheat.Packing`.

    Raises
    ------
    InputError
        A file that is not a ``.npy`` of grain rows, a missing field, a truncated file, a missing sidecar (the box
        is there) or one written for another version of the file, and grains that fail :class:`~netheat.Packing`
        validation (with their ids).

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> p = write_npy(nh.gallery.cylinder_bed(50, seed=1), os.path.join(tempfile.mkdtemp(), "c.npy"))
    >>> read_npy(p).container is not None
    True
    """
    data = read_raw(path)
    fh = io.BytesIO(data)
    dtype, n, head = _header(fh, path)
    _check_size(len(data), head, n, dtype.itemsize, path)
    side = read_sidecar(path, data=data) or {}
    box = _box(side, path)
    rows = np.frombuffer(data, dtype, count=n, offset=head)
    ids, types, pos, rad = _fields(rows, path)
    return Packing(pos, rad, box=box, ids=ids, types=types, source=str(path), **_options(side, max_overlap))


def read_npy_part(path, comm, max_overlap=None):
    """This rank's rows [r N / size, (r + 1) N / size) of a ``.npy`` packing (every rank of ``comm`` calls it):
    a :class:`~netheat.io.dump_parts.DumpPart` without file lines. Each rank reads only the bytes of its rows
    (rank 0 the header too); the sidecar's CRC-32 is combined from the ranks' parts.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> from netheat._mpi import SelfComm
    >>> p = nh.write_packing(nh.gallery.simple_cubic((2, 2, 3), 1e-3), os.path.join(tempfile.mkdtemp(), "c.npy"))
    >>> part = read_npy_part(p, SelfComm())
    >>> part.n, part.first_row, part.bytes_read
    (12, 0, 576)
    """
    rank, size = comm.rank, comm.size

    def read():
        with open_packing(path) as fh:
            dtype, n, head = _header(fh, path)
            fh.seek(0, 2)
            total = fh.tell()
            _check_size(total, head, n, dtype.itemsize, path)
            r0, r1 = rank * n // size, (rank + 1) * n // size
            b0 = 0 if rank == 0 else head + r0 * dtype.itemsize
            b1 = total if rank == size - 1 else head + r1 * dtype.itemsize
            fh.seek(b0)
            raw = fh.read(b1 - b0)
        body = raw[head:] if rank == 0 else raw
        rows = np.frombuffer(body, dtype, count=r1 - r0)
        return dtype, n, r0, rows, zlib.crc32(raw), len(raw), total

    dtype, n, r0, rows, crc, nbytes, total = collective(comm, read)
    parts = comm.allgather((crc, nbytes))

    def finish():
        side = read_sidecar(path, signature={"bytes": total, "crc32": combined_crc(parts)}) or {}
        box = _box(side, path)
        ids, types, pos, rad = _fields(rows, path)
        return box, _options(side, max_overlap), ids, types, pos, rad

    box, opts, ids, types, pos, rad = collective(comm, finish)
    return DumpPart(str(path), 0, int(opts["metadata"].get("timestep", 0)), n, r0, ids, types, pos, rad, None, box,
                    opts, 0, int(rows.nbytes))


__all__ = ["write_npy", "read_npy", "read_npy_part", "format_npy", "DTYPE"]
