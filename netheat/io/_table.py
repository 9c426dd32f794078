"""Whitespace-separated numeric tables of the text readers: float64, strict integers, exact error locations.

The fast path is numpy's C parser (``np.loadtxt`` with one structured dtype, so integer columns are parsed as
integers and never cast from floats). When it refuses a table, a line-by-line scan finds the first bad line
and reports its file line, the column and the text, so a user can fix the file by hand.
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import InputError

#: LAMMPS per-atom columns that hold integers (``dump custom`` names; ``atom`` is the data-file atom id).
INT_COLUMNS = frozenset({"id", "type", "mol", "proc", "procp1", "ix", "iy", "iz"})
#: Columns whose integers must be positive (LAMMPS counts atoms and types from 1).
POSITIVE_COLUMNS = frozenset({"id", "type"})
#: Columns that hold text (skipped, never parsed).
STRING_COLUMNS = frozenset({"element"})

_INT = re.compile(r"[+-]?\d+\Z")
_FLOAT = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf(?:inity)?|nan)\Z", re.IGNORECASE)
_INT64_MAX = np.iinfo(np.int64).max


def _kind(name: str) -> str:
    if name in STRING_COLUMNS:
        return "str"
    return "int" if name in INT_COLUMNS else "float"


def _token_ok(tok: str, kind: str) -> bool:
    if kind == "str":
        return True
    if kind == "int":
        return bool(_INT.match(tok)) and abs(int(tok)) <= _INT64_MAX
    return bool(_FLOAT.match(tok))


def parse_table(lines, names, *, path, first_line: int, where: str, expected_rows: int | None = None,
                rows_are: str = "rows", first_row: int = 0) -> dict:
    """Parse rows of whitespace-separated values into one array per column.

    Parameters
    ----------
    lines : list of str
        The table's lines (blank lines are skipped).
    names : list of str
        Column names; integer columns (:data:`INT_COLUMNS`) become int64 and must be written as integers,
        :data:`STRING_COLUMNS` are kept as text, every other column becomes float64.
    path : str or Path
        The file, for messages.
    first_line : int
        The 1-based file line of ``lines[0]``.
    where : str
        What the table is, for messages (e.g. ``"frame 0 (step 100), ITEM: ATOMS"``).
    expected_rows : int, optional
        The number of rows the header promises.
    rows_are : str
        What a row is, for messages (e.g. ``"atoms"``).
    first_row : int
        Rows of the table before ``lines[0]`` (a part of a longer table): messages count rows from there.

    Returns
    -------
    dict of name -> (rows,) array

    Raises
    ------
    InputError
        Naming the file line, the column (number and name) and the text that failed: a value that is not a
        number, a non-integer in an integer column, a non-positive id or type, a line with the wrong number of
        values, or a row count other than ``expected_rows``.

    Examples
    --------
    >>> t = parse_table(["1 1 0.5", "2 1 1.5"], ["id", "type", "x"], path="a.dump", first_line=10, where="atoms")
    >>> t["id"].tolist(), t["x"].tolist()
    ([1, 2], [0.5, 1.5])
    >>> parse_table(["1 1 0.5", "2 1 1.5e"], ["id", "type", "x"], path="a.dump", first_line=10, where="atoms")
    Traceback (most recent call last):
    ...
    netheat.errors.InputError: a.dump, line 11: atoms, row 2: column 3 (x) has '1.5e', which is not a number
    """
    names = list(names)
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"{where}: column(s) {', '.join(dup)} named more than once in {' '.join(names)}",
                         field=dup[0], value=" ".join(names), path=path, line=first_line - 1)
    if not names:
        raise InputError(f"{where}: the header names no columns", field="columns", path=path, line=first_line - 1)
    kinds = [_kind(n) for n in names]
    dtype = np.dtype([(f"c{k}", {"int": np.int64, "float": np.float64, "str": "U64"}[kd])
                      for k, kd in enumerate(kinds)])
    try:
        rec = np.loadtxt(lines, dtype=dtype, comments=None, ndmin=1) if any(ln.strip() for ln in lines) \
            else np.zeros(0, dtype)
    except (ValueError, OverflowError) as exc:
        _locate(lines, names, kinds, path, first_line, where, first_row)
        raise InputError(f"{where}: {exc}", field="table", path=path, line=first_line) from None
    out = {n: np.ascontiguousarray(rec[f"c{k}"]) for k, n in enumerate(names) if kinds[k] != "str"}
    if expected_rows is not None and rec.shape[0] != expected_rows:
        nonblank = [k for k, ln in enumerate(lines) if ln.strip()]
        line = first_line + (nonblank[expected_rows] if rec.shape[0] > expected_rows else len(lines))
        raise InputError(f"{where}: the header promises {expected_rows} {rows_are}, the file has {rec.shape[0]} "
                         f"({'extra lines' if rec.shape[0] > expected_rows else 'truncated file?'})",
                         field="rows", value=int(rec.shape[0]), path=path, line=line)
    for n in POSITIVE_COLUMNS & set(out):
        bad = np.flatnonzero(out[n] < 1)
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{where}, row {first_row + k + 1}: column {names.index(n) + 1} ({n}) must be a positive "
                             f"integer, got {int(out[n][k])}", field=n, value=int(out[n][k]), path=path,
                             line=row_line(lines, k, first_line))
    return out


def row_line(lines, row: int, first_line: int) -> int:
    """The 1-based file line of table row ``row`` (0-based, blank lines skipped)."""
    k = -1
    for idx, ln in enumerate(lines):
        if ln.strip():
            k += 1
            if k == row:
                return first_line + idx
    return first_line + len(lines)


def _locate(lines, names, kinds, path, first_line, where, first_row=0):
    """Raise an InputError at the first line that the strict per-token rules refuse (if any)."""
    row = first_row
    for idx, ln in enumerate(lines):
        toks = ln.split()
        if not toks:
            continue
        row += 1
        line = first_line + idx
        if len(toks) != len(names):
            raise InputError(f"{where}, row {row}: {len(toks)} values, the header names {len(names)} columns "
                             f"({' '.join(names)})", field="columns", value=ln.strip()[:200], path=path, line=line)
        for c, (tok, kind) in enumerate(zip(toks, kinds)):
            if not _token_ok(tok, kind):
                what = "an integer (integers are written without a decimal point or exponent)" if kind == "int" \
                    else "a number"
                raise InputError(f"{where}, row {row}: column {c + 1} ({names[c]}) has {tok[:80]!r}, which is not "
                                 f"{what}", field=names[c], value=tok[:80], path=path, line=line)
