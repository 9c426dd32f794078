"""The freud loader and the coordinate frame freud computes in.

freud is imported only through :func:`import_freud`, which protects its voro++ from the copy LAMMPS exports.
freud works in float32 in a periodic box: :func:`freud_frame` centres and scales the coordinates (to units of
the mean grain diameter) and gives every non-periodic axis a padded period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..packing import Packing
from ._voro import import_freud
from .boundaries import Bounds

__all__ = ["import_freud", "FreudFrame", "freud_frame"]


@dataclass(frozen=True)
class FreudFrame:
    """The scaled, centred, float32-safe coordinates freud sees: x_freud = (x - origin) / scale."""

    origin: np.ndarray
    scale: float
    lengths: np.ndarray  # freud box lengths in scaled units

    def to_freud(self, x) -> np.ndarray:
        u = (np.asarray(x, dtype=np.float64) - self.origin) / self.scale
        # Wrap periodic axes into [-L/2, L/2) in float64, before rounding to float32.
        u -= self.lengths * np.round(u / self.lengths)
        return u.astype(np.float32)

    def box(self):
        freud = import_freud()
        return freud.box.Box(*[float(v) for v in self.lengths])


def freud_frame(packing: Packing, bounds: Bounds, pad) -> FreudFrame:
    """freud box: the packing's own period on periodic axes; the bounds plus ``pad`` [m] (a number or one per
    axis) on each side else."""
    pad = np.broadcast_to(np.asarray(pad, dtype=np.float64), (3,))
    scale = 2.0 * float(packing.radii.mean())
    origin, length = np.empty(3), np.empty(3)
    c = bounds.cylinder
    for a in range(3):
        if bounds.periodic[a]:
            origin[a] = 0.5 * (packing.box.lo[a] + packing.box.hi[a])
            length[a] = bounds.period[a]
        elif c is not None and a in c.plane_axes:
            origin[a] = c.center[c.plane_axes.index(a)]
            length[a] = 2.0 * c.radius + 2.0 * pad[a]
        else:
            origin[a] = 0.5 * (bounds.lo[a] + bounds.hi[a])
            length[a] = bounds.hi[a] - bounds.lo[a] + 2.0 * pad[a]
    return FreudFrame(origin, scale, length / scale)
