"""Mesh convergence: observed order and Richardson extrapolation of a refinement sequence."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: Safety factor of the grid-convergence index (Roache) used as the uncertainty of the extrapolated value.
GCI_SAFETY = 1.25


@dataclass(frozen=True)
class Richardson:
    """Extrapolation of the three finest values of a sequence: ``order`` p (observed), ``value`` the
    extrapolated limit, ``uncertainty`` the grid-convergence index 1.25 |f_n - f_{n-1}| / (r^p - 1) of the
    finest value (taken as |f_n - f_{n-1}| x 1.25 when the sequence does not converge monotonically, p = NaN)."""

    order: float
    value: float
    uncertainty: float
    finest: float
    monotone: bool

    def to_dict(self) -> dict:
        return {"order": self.order, "value": self.value, "uncertainty": self.uncertainty, "finest": self.finest,
                "monotone": self.monotone}


def _order(f1, f2, f3, h1, h2, h3) -> float:
    """p with (f1 - f2) / (f2 - f3) = (h1^p - h2^p) / (h2^p - h3^p) (f1 on the coarsest mesh)."""
    ratio = (f1 - f2) / (f2 - f3)
    if abs(h1 / h2 - h2 / h3) < 1e-9 * (h1 / h2):
        return math.log(ratio) / math.log(h1 / h2)

    def g(p):
        return (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - ratio
    lo, hi = 1e-3, 12.0
    if g(lo) * g(hi) > 0:
        return math.log(ratio) / math.log(math.sqrt(h1 / h3))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(lo) * g(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def richardson(values, sizes) -> Richardson:
    """Observed order and extrapolated limit of ``values`` computed on meshes of characteristic size ``sizes``
    (any unit, e.g. n_dofs^(-1/dim); coarse to fine or in any order), from the three finest.

    Examples
    --------
    >>> h = np.array([0.4, 0.2, 0.1])
    >>> r = richardson(1.0 + 0.5 * h ** 2, h)
    >>> round(r.order, 6), round(r.value, 9), r.uncertainty < 0.01
    (2.0, 1.0, True)
    """
    f = np.asarray(values, dtype=np.float64)
    h = np.asarray(sizes, dtype=np.float64)
    if f.shape != h.shape or f.size < 3:
        raise InputError(f"richardson needs three or more values with one size each, got {f.size} values and "
                         f"{h.size} sizes", field="values", value=int(f.size))
    k = np.argsort(-h)
    f, h = f[k][-3:], h[k][-3:]
    d1, d2 = f[0] - f[1], f[1] - f[2]
    if d2 == 0.0:
        return Richardson(float("nan"), float(f[2]), 0.0, float(f[2]), True)
    if d1 * d2 <= 0 or abs(d1) <= abs(d2) * (h[0] / h[1]) ** 1e-3:
        return Richardson(float("nan"), float(f[2]), GCI_SAFETY * abs(d2), float(f[2]), False)
    p = _order(f[0], f[1], f[2], h[0], h[1], h[2])
    rp = (h[1] / h[2]) ** p
    ext = f[2] + (f[2] - f[1]) / (rp - 1.0)
    return Richardson(float(p), float(ext), float(GCI_SAFETY * abs(f[2] - f[1]) / (rp - 1.0)), float(f[2]), True)
