"""Small validators and converters shared by every stage: positive numbers, choices, JSON cleaning.

They raise :class:`netheat.InputError` naming the field and showing the value plainly.
"""

from __future__ import annotations

import ctypes
import functools
import math
import os
import sys
import threading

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


#: Environment variables in which MPI launchers give a process its rank: MPICH/Hydra (the mpich wheel's
#: mpiexec), Open MPI, PMIx, Slurm's srun.
RANK_VARIABLES = ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK", "SLURM_PROCID")


def mpi_rank() -> int:
    """This process's MPI rank as its launcher set it (0 outside MPI), without initialising MPI.

    Examples
    --------
    >>> mpi_rank() >= 0
    True
    """
    for name in RANK_VARIABLES:
        v = os.environ.get(name)
        if v is not None and v.strip().isdigit():
            return int(v)
    return 0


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


# ---------------------------------------------------------------------------------------------- memory
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc mallopt parameters (malloc.h)
_GLIBC_DEFAULT = 128 * 1024  # both thresholds' glibc defaults [bytes]
_MEMORY = {"depth": 0, "lock": threading.Lock(), "libc": None}


def _glibc():
    if _MEMORY["libc"] is None:
        lib = False
        if sys.platform.startswith("linux") and os.environ.get("NETHEAT_MALLOC_TUNING", "1") != "0":
            try:
                lib = ctypes.CDLL("libc.so.6")
                lib.mallopt, lib.malloc_trim  # glibc, not musl
            except (OSError, AttributeError):
                lib = False
        _MEMORY["libc"] = lib
    return _MEMORY["libc"]


def reuse_freed_memory(func):
    """Decorator for the heavy stages (reading, solving): while one runs, glibc keeps the large blocks that
    numpy frees and hands them out again, instead of returning each to the system and faulting fresh pages in
    for the next temporary (glibc gives blocks above 128 KiB-32 MiB their own mmap). Afterwards both thresholds
    are set back to glibc's 128 KiB default and the kept memory is returned (``malloc_trim``).

    Peak memory is unchanged (what is kept is what was just freed). On this project's 2-core VM, where a page
    fault is expensive, 1e6 grains from file to keff took 18.5 s with this setting against 23.2 s with glibc's
    defaults, back to back (benchmarks/everyday_path_malloc_tuned.md, _default.md). A no-op off glibc, and with the environment variable
    NETHEAT_MALLOC_TUNING=0. Side effect: glibc's dynamic mmap threshold is static (128 KiB) after the first use.
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        lib = _glibc()
        if not lib:
            return func(*args, **kwargs)
        with _MEMORY["lock"]:
            if _MEMORY["depth"] == 0:
                lib.mallopt(_M_MMAP_THRESHOLD, 1 << 30)
                lib.mallopt(_M_TRIM_THRESHOLD, (1 << 31) - 1)
            _MEMORY["depth"] += 1
        try:
            return func(*args, **kwargs)
        finally:
            with _MEMORY["lock"]:
                _MEMORY["depth"] -= 1
                if _MEMORY["depth"] == 0:
                    lib.mallopt(_M_MMAP_THRESHOLD, _GLIBC_DEFAULT)
                    lib.mallopt(_M_TRIM_THRESHOLD, _GLIBC_DEFAULT)
                    lib.malloc_trim(0)
    return wrapper
