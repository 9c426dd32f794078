"""Small validators and converters shared by every stage: positive numbers, choices, JSON cleaning.

They raise :class:`netheat.InputError` naming the field and showing the value plainly.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError, plain


def positive(name: str, value, *, allow_zero: bool = False, integer: bool = False, path=None):
    """``value`` as a finite positive (or non-negative) float, or an int with ``integer=True``.

    Examples
    --------
    >>> positive("pressure", "1e5"), positive("steps", 3.0, integer=True)
    (100000.0, 3)
    >>> positive("k", -1)
    Traceback (most recent call last):
    ...
    netheat.errors.InputError: k must be positive and finite, got -1
    """
    what = "non-negative" if allow_zero else "positive"
    if isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name} must be a number, got {value!r}", field=name, value=plain(value), path=path)
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be a number, got {plain(value)!r}", field=name, value=plain(value),
                         path=path) from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InputError(f"{name} must be {what} and finite, got {plain(value)!r}", field=name, value=plain(value),
                         path=path)
    if integer:
        if v != int(v):
            raise InputError(f"{name} must be a whole number, got {plain(value)!r}", field=name,
                             value=plain(value), path=path)
        return int(v)
    return v


def fraction(name: str, value, *, path=None) -> float:
    """``value`` as a float in the open interval (0, 1).

    Examples
    --------
    >>> fraction("tolerance", 0.01)
    0.01
    """
    v = positive(name, value, path=path)
    if not v < 1:
        raise InputError(f"{name} must lie in (0, 1), got {plain(value)!r}", field=name, value=plain(value),
                         path=path)
    return v


def choice(name: str, value, choices):
    """``value`` if it is one of ``choices`` (a registry's keys), else an InputError listing them.

    Examples
    --------
    >>> choice("solver", "rs", ("rs", "sa"))
    'rs'
    """
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{name} must be one of {', '.join(choices)}, got {plain(value)!r}", field=name,
                         value=plain(value))
    return value


def json_clean(obj):
    """Plain JSON values: numpy scalars and arrays to Python, NaN and inf to None (JSON has neither).

    Examples
    --------
    >>> json_clean({"a": np.float64(1.5), "b": [np.nan, np.int64(2)], "c": np.array([True])})
    {'a': 1.5, 'b': [None, 2], 'c': [True]}
    """
    if isinstance(obj, (np.ndarray, np.generic)):
        obj = obj.tolist()
    if isinstance(obj, dict):
        return {str(k): json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
