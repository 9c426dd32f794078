"""Per-grain tables (CSV, one row per grain) and JSON summaries, from plain dicts of arrays.

:meth:`netheat.Structure.columns` and the keff transport columns are such dicts; these writers know nothing of
where the columns come from. Writes are atomic and refuse to replace an existing file unless asked.
"""

from __future__ import annotations

import csv
import io as _io
import json

import numpy as np

from .._util import json_clean
from ..errors import InputError
from ._common import atomic_write_text


def format_csv(columns: dict) -> str:
    """CSV text of per-grain columns {name: (N,) array}: integers and booleans as integers, floats as %.17g
    (lossless).

    Examples
    --------
    >>> import numpy as np
    >>> print(format_csv({"id": np.array([1, 2]), "S6": np.array([11.5, 0.25]), "surface": np.array([True, False])}))
    id,S6,surface
    1,11.5,1
    2,0.25,0
    <BLANKLINE>
    """
    names = list(columns)
    if not names:
        raise InputError("a grain table needs at least one column", field="columns")
    for name in names:
        if not isinstance(name, str) or "," in name or "\n" in name or '"' in name:
            raise InputError(f"column name {name!r} cannot go into a CSV header", field="columns", value=name)
    arrays = [np.asarray(columns[k]) for k in names]
    for name, a in zip(names, arrays):
        if a.ndim != 1 or len(a) != len(arrays[0]):
            raise InputError(f"column {name!r} has shape {a.shape}, expected ({len(arrays[0])},): one value per "
                             "grain", field=name, value=a.shape)
    fmt = ["%d" if a.dtype == bool or np.issubdtype(a.dtype, np.integer) else "%.17g" for a in arrays]
    buf = _io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, np.column_stack([a.astype(np.float64) for a in arrays]), fmt=fmt, delimiter=",")
    return buf.getvalue()


def write_grains_csv(columns: dict, path, overwrite: bool = False):
    """Write :func:`format_csv` of ``columns`` atomically; refuses to replace an existing file unless
    ``overwrite=True``. Returns the path.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> p = write_grains_csv({"id": np.arange(1, 4), "S6": np.ones(3)}, os.path.join(tempfile.mkdtemp(), "g.csv"))
    >>> read_grains_csv(p)["S6"].shape
    (3,)
    """
    return atomic_write_text(path, format_csv(columns), overwrite=overwrite)


def read_grains_csv(path) -> dict:
    """Read a per-grain CSV written by :func:`write_grains_csv` into a dict of arrays (``id`` and ``surface``
    as int64 and bool, everything else float64).

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> cols = {"id": np.array([7, 9]), "phi_V": np.array([0.6, 0.7]), "surface": np.array([True, False])}
    >>> back = read_grains_csv(write_grains_csv(cols, os.path.join(tempfile.mkdtemp(), "g.csv")))
    >>> back["id"].tolist(), back["surface"].tolist()
    ([7, 9], [True, False])
    """
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise InputError(f"cannot read the grain table: {exc.strerror}", field="path", path=path) from None
    if not rows:
        raise InputError("empty grain table", field="path", path=path)
    names, body = rows[0], rows[1:]
    try:
        data = np.array(body, dtype=np.float64).reshape(len(body), len(names))
    except ValueError as exc:
        raise InputError(f"malformed grain table: {exc}", field="path", path=path) from None
    out = {}
    for k, name in enumerate(names):
        col = data[:, k]
        out[name] = col.astype(np.int64) if name == "id" else (col != 0) if name == "surface" else col
    return out


def write_structure_json(summary: dict, path, overwrite: bool = False):
    """Write a summary dict (e.g. :meth:`netheat.Structure.to_dict`) as strict JSON (NaN and inf as null),
    atomically. Returns the path.

    Examples
    --------
    >>> import os, tempfile, json
    >>> p = write_structure_json({"S6_mean": float("nan"), "n_grains": 3}, os.path.join(tempfile.mkdtemp(), "s.json"))
    >>> json.load(open(p))
    {'S6_mean': None, 'n_grains': 3}
    """
    return atomic_write_text(path, json.dumps(json_clean(summary), indent=2, allow_nan=False) + "\n",
                             overwrite=overwrite)
