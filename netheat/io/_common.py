"""Shared helpers for readers and writers: atomic writes, the JSON sidecar, grain lines in messages."""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import tempfile
import zlib
from pathlib import Path

import numpy as np

from ..errors import InputError, plain
from ..packing import Cylinder, PlaneWall

SIDECAR_FORMAT = "netheat-packing"
#: 2: the sidecar records the size and CRC-32 of the packing file it belongs to. 1 (no check) is still read.
SIDECAR_VERSION = 2
#: 3: the sidecar may also record the box (``box``: lo, hi, tilt), for packing files that cannot hold it (.npy).
SIDECAR_VERSION_BOX = 3
_SIDECAR_KEYS = {"format", "version", "periodic", "container", "walls", "max_overlap", "metadata", "data", "box"}


def sidecar_path(path) -> Path:
    """The JSON sidecar that stores container, walls and metadata beside a packing file: ``PATH.json``.

    Examples
    --------
    >>> sidecar_path("runs/pack.dump").name
    'pack.dump.json'
    """
    p = Path(path)
    return p.with_name(p.name + ".json")


def _refuse_existing(p: Path):
    raise InputError(f"{p} exists; pass overwrite=True (CLI: --overwrite) to replace it", field="out", value=str(p))


def atomic_write_bytes(path, data: bytes, overwrite: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file in the same folder, flushed to disk, then put
    in place in one step. A reader (or a kill) sees the old file or the new one, never a part.

    Without ``overwrite`` the file is put in place with a hard link, which fails if ``path`` exists by then: of
    two processes writing the same new path, one wins and the other gets an :class:`InputError`.
    """
    p = Path(path)
    if p.exists() and not overwrite:
        _refuse_existing(p)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        if overwrite:
            os.replace(tmp, p)
        else:
            try:
                os.link(tmp, p)
            except FileExistsError:
                _refuse_existing(p)
            except OSError as exc:  # a file system without hard links: check, then rename
                if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
                    raise
                if p.exists():
                    _refuse_existing(p)
                os.replace(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return p


def atomic_write_text(path, text: str, overwrite: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`atomic_write_bytes`.

    Refuses to replace an existing file unless ``overwrite=True``.

    Examples
    --------
    >>> import tempfile, os
    >>> p = atomic_write_text(os.path.join(tempfile.mkdtemp(), "a.txt"), "hello\\n")
    >>> atomic_write_text(p, "again\\n")
    Traceback (most recent call last):
    ...
    netheat.errors.InputError: ...a.txt exists; pass overwrite=True (CLI: --overwrite) to replace it
    """
    return atomic_write_bytes(path, text.encode("utf-8"), overwrite)


def _jsonable(obj, key="metadata"):
    """Plain JSON types; anything else (a callable, an object) is an InputError naming its key."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v, f"{key}.{k}") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v, f"{key}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, (np.ndarray, np.generic)):
        return _jsonable(obj.tolist(), key)
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise InputError(f"{key} holds a {type(obj).__name__}, which a JSON sidecar cannot store; store plain numbers, "
                     "strings, lists and dicts", field=key, value=repr(obj)[:80])


def data_signature(data: bytes) -> dict:
    """The size and CRC-32 of a packing file's bytes, which its sidecar records.

    Examples
    --------
    >>> data_signature(b"abc")
    {'bytes': 3, 'crc32': 891568578}
    """
    return {"bytes": len(data), "crc32": zlib.crc32(data)}


def _gf2_times(mat, vec: int) -> int:
    s, k = 0, 0
    while vec:
        if vec & 1:
            s ^= mat[k]
        vec >>= 1
        k += 1
    return s


def _gf2_square(mat) -> list:
    return [_gf2_times(mat, m) for m in mat]


def crc32_combine(crc1: int, crc2: int, len2: int) -> int:
    """The CRC-32 of the bytes A + B from crc32(A), crc32(B) and len(B) (zlib's crc32_combine): ranks that each
    read one part of a file agree on the file's signature without one rank reading it all.

    Examples
    --------
    >>> a, b = b"ITEM: TIMESTEP ", b"ITEM: NUMBER OF ATOMS"
    >>> crc32_combine(zlib.crc32(a), zlib.crc32(b), len(b)) == zlib.crc32(a + b)
    True
    """
    if len2 <= 0:
        return crc1
    odd = [0xEDB88320] + [1 << k for k in range(31)]  # the operator of one zero bit
    even = _gf2_square(odd)  # two zero bits
    odd = _gf2_square(even)  # four zero bits
    while True:  # apply len2 zero bytes to crc1, one bit of len2 at a time
        even = _gf2_square(odd)
        if len2 & 1:
            crc1 = _gf2_times(even, crc1)
        len2 >>= 1
        if not len2:
            break
        odd = _gf2_square(even)
        if len2 & 1:
            crc1 = _gf2_times(odd, crc1)
        len2 >>= 1
        if not len2:
            break
    return crc1 ^ crc2


def combined_crc(parts) -> int:
    """The CRC-32 of consecutive parts of a file from each part's (CRC-32, length), in file order.

    Examples
    --------
    >>> combined_crc([(zlib.crc32(b"ab"), 2), (zlib.crc32(b"cde"), 3)]) == zlib.crc32(b"abcde")
    True
    """
    crc = 0
    for part_crc, length in parts:
        crc = crc32_combine(crc, part_crc, length)
    return crc


def sidecar_dict(packing, data: bytes | None = None, box: bool = False) -> dict:
    """What the sidecar stores: everything a packing file format cannot hold (with ``box``, the box too), and the
    signature of ``data``."""
    c = packing.container
    d = {
        "format": SIDECAR_FORMAT,
        "version": SIDECAR_VERSION_BOX if box else SIDECAR_VERSION,
        "periodic": list(packing.box.periodic),
        "container": None if c is None else {"kind": "cylinder", "radius": c.radius, "center": list(c.center),
                                             "axis": "xyz"[c.axis]},
        "walls": [w.to_dict() for w in packing.walls],
        "max_overlap": packing.max_overlap,
        "metadata": _jsonable(packing.metadata),
    }
    if box:
        b = packing.box
        d["box"] = {"lo": [float(v) for v in b.lo], "hi": [float(v) for v in b.hi],
                    "tilt": [float(v) for v in b.tilt]}
    if data is not None:
        d["data"] = data_signature(data)
    return d


def open_packing(path):
    """A packing file opened for binary reading; a missing or unreadable file is an InputError."""
    try:
        return open(path, "rb")
    except FileNotFoundError:
        raise InputError("no such file", field="path", path=path) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc}", field="path", path=path) from None


def read_raw(path) -> bytes:
    """A packing file's bytes; a missing or unreadable file is an InputError."""
    with open_packing(path) as fh:
        try:
            return fh.read()
        except OSError as exc:
            raise InputError(f"cannot read: {exc}", field="path", path=path) from None


def read_bytes(path):
    """A packing file's bytes and its text (UTF-8); a missing or unreadable file is an InputError."""
    raw = read_raw(path)
    try:
        return raw, raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise InputError(f"not a text file (byte {exc.start} is not UTF-8)", field="encoding", path=path,
                         line=line) from None


def check_writable(path, overwrite: bool) -> None:
    """Refuse, before anything is written, to replace ``path`` or its sidecar unless ``overwrite``."""
    for p in (Path(path), sidecar_path(path)):
        if p.exists() and not overwrite:
            _refuse_existing(p)


def write_pair(packing, path, text, overwrite: bool = False, box: bool = False) -> Path:
    """Write a packing file's ``text`` (str or bytes) and its sidecar, each atomically, the sidecar first
    (with ``box``, the sidecar records the box).

    The sidecar records the file's size and CRC-32, so a pair cut by a kill between the two writes (a new
    sidecar beside the old file) is refused when read instead of mixing two packings. Without ``overwrite``
    the sidecar is created first and claims the path: a second writer of the same path is refused.
    """
    p = Path(path)
    check_writable(p, overwrite)
    data = text.encode("utf-8") if isinstance(text, str) else bytes(text)
    sc = sidecar_path(p)
    atomic_write_text(sc, json.dumps(sidecar_dict(packing, data, box), indent=2) + "\n", overwrite)
    try:
        atomic_write_bytes(p, data, overwrite)
    except BaseException:
        if not overwrite:  # the sidecar was ours and new: do not leave it beside somebody else's file
            with contextlib.suppress(OSError):
                sc.unlink()
        raise
    return p


def write_sidecar(packing, path, overwrite=False) -> Path:
    """Write ``PATH.json`` for the packing file ``path`` as it is now on disk (its signature included)."""
    data = Path(path).read_bytes() if Path(path).exists() else None
    return atomic_write_text(sidecar_path(path), json.dumps(sidecar_dict(packing, data), indent=2) + "\n",
                             overwrite)


def _number(v, key, sp, minimum=None, integer=False):
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or (isinstance(v, float) and not math.isfinite(v)):
        raise InputError(f"sidecar key {key} must be a finite {'integer' if integer else 'number'}, got {v!r}",
                         field=key, value=plain(v), path=sp)
    if minimum is not None and v < minimum:
        raise InputError(f"sidecar key {key} must be >= {minimum}, got {v!r}", field=key, value=v, path=sp)
    return v


def _axis(v, key, sp):
    if v in ("x", "y", "z") or (isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 2):
        return v
    raise InputError(f"sidecar key {key} must be 'x', 'y' or 'z', got {v!r}", field=key, value=plain(v), path=sp)


def _parse_sidecar(d, sp) -> dict:
    """Validate a sidecar's JSON object strictly: a wrong type is an error, never a silent default."""
    if not isinstance(d, dict) or d.get("format") != SIDECAR_FORMAT:
        fmt = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise InputError(f"not a netheat packing sidecar (format={fmt!r})", field="format", value=plain(fmt),
                         path=sp)
    unknown = sorted(set(d) - _SIDECAR_KEYS)
    if unknown:
        raise InputError(f"unknown sidecar key(s) {', '.join(map(repr, unknown))}; known: "
                         f"{', '.join(sorted(_SIDECAR_KEYS))}", field=unknown[0], path=sp)
    version = _number(d.get("version"), "version", sp, 1, integer=True)
    if version > SIDECAR_VERSION_BOX:
        raise InputError(f"sidecar version {version} is newer than this netheat reads ({SIDECAR_VERSION_BOX})",
                         field="version", value=version, path=sp)
    out = {"metadata": {}, "walls": (), "container": None, "max_overlap": None, "periodic": None, "data": None,
           "box": None}
    bx = d.get("box")
    if bx is not None:
        if not (isinstance(bx, dict) and set(bx) == {"lo", "hi", "tilt"}
                and all(isinstance(bx[k], list) and len(bx[k]) == 3 for k in bx)):
            raise InputError(f"sidecar key box must be {{'lo', 'hi', 'tilt'}}, three numbers each, got {bx!r}",
                             field="box", value=plain(bx), path=sp)
        out["box"] = {k: [_number(v, f"box.{k}", sp) for v in bx[k]] for k in ("lo", "hi", "tilt")}
    per = d.get("periodic")
    if per is not None:
        if not (isinstance(per, list) and len(per) == 3 and all(isinstance(v, bool) for v in per)):
            raise InputError(f"sidecar key periodic must be three booleans, got {per!r}", field="periodic",
                             value=plain(per), path=sp)
        out["periodic"] = tuple(per)
    meta = d.get("metadata")
    if meta is not None and not isinstance(meta, dict):
        raise InputError(f"sidecar key metadata must be an object, got {type(meta).__name__}", field="metadata",
                         path=sp)
    out["metadata"] = meta or {}
    if d.get("max_overlap") is not None:
        mo = _number(d["max_overlap"], "max_overlap", sp, 0)
        if not mo < 1:
            raise InputError(f"sidecar key max_overlap must lie in [0, 1), got {mo!r}", field="max_overlap",
                             value=mo, path=sp)
        out["max_overlap"] = mo
    walls = d.get("walls", [])
    if not isinstance(walls, list):
        raise InputError(f"sidecar key walls must be a list, got {type(walls).__name__}", field="walls", path=sp)
    ws = []
    for k, w in enumerate(walls):
        key = f"walls[{k}]"
        if not isinstance(w, dict) or set(w) != {"axis", "position", "side"}:
            raise InputError(f"sidecar {key} must be an object with axis, position and side, got {w!r}", field=key,
                             value=plain(w), path=sp)
        if w["side"] not in ("lo", "hi"):
            raise InputError(f"sidecar {key}.side must be 'lo' or 'hi', got {w['side']!r}", field=f"{key}.side",
                             value=plain(w["side"]), path=sp)
        ws.append(PlaneWall(_axis(w["axis"], f"{key}.axis", sp), _number(w["position"], f"{key}.position", sp),
                            w["side"]))
    out["walls"] = tuple(ws)
    c = d.get("container")
    if c is not None:
        if not isinstance(c, dict) or c.get("kind") != "cylinder" or set(c) != {"kind", "radius", "center", "axis"}:
            raise InputError(f"sidecar key container must be {{'kind': 'cylinder', 'radius', 'center', 'axis'}}, "
                             f"got {c!r}", field="container", value=plain(c), path=sp)
        center = c["center"]
        if not (isinstance(center, list) and len(center) == 2):
            raise InputError(f"sidecar key container.center must be two numbers, got {center!r}",
                             field="container.center", value=plain(center), path=sp)
        radius = _number(c.get("radius"), "container.radius", sp)
        if not radius > 0:
            raise InputError(f"sidecar key container.radius must be positive, got {radius!r}",
                             field="container.radius", value=radius, path=sp)
        out["container"] = Cylinder(radius, tuple(_number(v, "container.center", sp) for v in center),
                                    _axis(c["axis"], "container.axis", sp))
    sig = d.get("data")
    if sig is not None:
        if not (isinstance(sig, dict) and set(sig) == {"bytes", "crc32"}):
            raise InputError(f"sidecar key data must be {{'bytes', 'crc32'}}, got {sig!r}", field="data",
                             value=plain(sig), path=sp)
        out["data"] = {k: _number(sig[k], f"data.{k}", sp, 0, integer=True) for k in ("bytes", "crc32")}
    return out


def read_sidecar(path, data: bytes | None = None, signature: dict | None = None) -> dict | None:
    """Read and validate ``PATH.json`` if it exists: container, walls, periodic flags, metadata (or None).

    Parameters
    ----------
    path : str or Path
        The packing file (not the sidecar).
    data : bytes, optional
        The packing file's bytes: if the sidecar records a signature, it must match them.
    signature : dict, optional
        Instead of ``data``, their :func:`data_signature` (``{'bytes', 'crc32'}``), e.g. combined from the parts
        that several ranks read.

    Raises
    ------
    InputError
        A sidecar that is not valid JSON (with its line), has a key of the wrong type, or belongs to another
        version of the packing file (an interrupted write, or a file edited after it was written).
    """
    sp = sidecar_path(path)
    try:
        text = sp.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the packing sidecar: {exc}", field="sidecar", path=sp) from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"the packing sidecar is not valid JSON: {exc.msg} (column {exc.colno})", field="sidecar",
                         path=sp, line=exc.lineno) from None
    except RecursionError:
        raise InputError("the packing sidecar nests too deeply", field="sidecar", path=sp) from None
    out = _parse_sidecar(d, sp)
    sig = data_signature(data) if data is not None else signature
    if sig is not None and out["data"] is not None and out["data"] != sig:
        raise InputError(f"{sp.name} was written for another version of {Path(path).name} (recorded "
                         f"{out['data']['bytes']} bytes, CRC-32 {out['data']['crc32']}; the file has {sig['bytes']} "
                         f"bytes, CRC-32 {sig['crc32']}): an interrupted write or an edit. Rewrite the packing "
                         "with netheat.write_packing, or read the file alone with sidecar=False",
                         field="sidecar", value=out["data"], path=sp)
    return out


@contextlib.contextmanager
def grain_lines(ids, line_of_row, path, header_line: int):
    """Add the file lines of the grains that a :class:`~netheat.Packing` validation error names."""
    try:
        yield
    except InputError as exc:
        if exc.line is not None or (exc.path is not None and exc.path != str(path)):
            raise
        rows = {}
        for k, v in enumerate(np.asarray(ids).tolist() if exc.ids else ()):
            rows.setdefault(int(v), []).append(k)
        lines = sorted(line_of_row(r) for i in exc.ids[:8] for r in rows.get(i, ()))[:8]
        msg = exc.message
        if lines:
            msg += f" (file line{'s' if len(lines) > 1 else ''} {', '.join(map(str, lines))}" \
                   f"{' ...' if len(exc.ids) > 8 else ''})"
        raise InputError(msg, field=exc.field, ids=exc.ids, value=exc.value, path=path,
                         line=lines[0] if lines else header_line) from None
