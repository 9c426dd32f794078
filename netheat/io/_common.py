"""Shared helpers for readers and writers: atomic writes, the JSON sidecar."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..packing import Cylinder, PlaneWall

SIDECAR_FORMAT = "netheat-packing"
SIDECAR_VERSION = 1


def sidecar_path(path) -> Path:
    """The JSON sidecar that stores container, walls and metadata beside a packing file: ``PATH.json``."""
    p = Path(path)
    return p.with_name(p.name + ".json")


def atomic_write_text(path, text: str, overwrite: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file in the same folder, then rename).

    Refuses to replace an existing file unless ``overwrite=True``.
    """
    p = Path(path)
    if p.exists() and not overwrite:
        raise InputError(f"{p} exists; pass overwrite=True (CLI: --overwrite) to replace it", field="out",
                         value=str(p))
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return p


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def sidecar_dict(packing) -> dict:
    """What the sidecar stores: everything a packing file format cannot hold."""
    c = packing.container
    return {
        "format": SIDECAR_FORMAT,
        "version": SIDECAR_VERSION,
        "periodic": list(packing.box.periodic),
        "container": None if c is None else {"kind": "cylinder", "radius": c.radius, "center": list(c.center),
                                             "axis": "xyz"[c.axis]},
        "walls": [w.to_dict() for w in packing.walls],
        "max_overlap": packing.max_overlap,
        "metadata": _jsonable(packing.metadata),
    }


def check_writable(path, overwrite: bool) -> None:
    """Refuse, before anything is written, to replace ``path`` or its sidecar unless ``overwrite``."""
    for p in (Path(path), sidecar_path(path)):
        if p.exists() and not overwrite:
            raise InputError(f"{p} exists; pass overwrite=True (CLI: --overwrite) to replace it", field="out",
                             value=str(p))


def write_sidecar(packing, path, overwrite=False) -> Path:
    return atomic_write_text(sidecar_path(path), json.dumps(sidecar_dict(packing), indent=2) + "\n", overwrite)


def read_sidecar(path) -> dict | None:
    """Read ``PATH.json`` if it exists; returns the parsed container, walls, metadata (or None)."""
    sp = sidecar_path(path)
    if not sp.exists():
        return None
    try:
        d = json.loads(sp.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read the packing sidecar: {exc}", field="sidecar", path=sp) from None
    if not isinstance(d, dict) or d.get("format") != SIDECAR_FORMAT:
        raise InputError(f"not a netheat packing sidecar (format={d.get('format') if isinstance(d, dict) else d!r})",
                         field="format", path=sp)
    out = {"metadata": d.get("metadata", {}) or {}, "walls": (), "container": None,
           "max_overlap": d.get("max_overlap"), "periodic": d.get("periodic")}
    try:
        out["walls"] = tuple(PlaneWall(w["axis"], w["position"], w["side"]) for w in d.get("walls", []))
        c = d.get("container")
        if c is not None:
            if c.get("kind") != "cylinder":
                raise InputError(f"unknown container kind {c.get('kind')!r}", field="container.kind", path=sp)
            out["container"] = Cylinder(c["radius"], tuple(c.get("center", (0.0, 0.0))), c.get("axis", "z"))
    except (KeyError, TypeError) as exc:
        raise InputError(f"malformed sidecar entry: {exc!r}", field="sidecar", path=sp) from None
    return out
