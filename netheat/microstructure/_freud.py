"""The freud loader and the coordinate frame freud computes in.

freud is imported only through :func:`import_freud`, which protects its voro++ from the copy LAMMPS exports.
freud works in float32 in a periodic box: :func:`freud_frame` centres and scales the coordinates (to units of
the mean grain diameter) and gives every non-periodic axis a padded period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..packing import Box, Packing
from ._voro import import_freud
from .boundaries import Bounds

__all__ = ["import_freud", "FreudFrame", "freud_frame"]


@dataclass(frozen=True)
class FreudFrame:
    """The scaled, centred, float32-safe coordinates freud sees: x_freud = (x - origin) / scale."""

    origin: np.ndarray
    scale: float
    lengths: np.ndarray  # freud box lengths in scaled units
    cell: Box | None = None  # the packing's tilted periodic cell, if it is one

    @property
    def params(self) -> list:
        """Lx, Ly, Lz, xy, xz, yz: the arguments of ``freud.box.Box`` (and of ``tessellate``); freud's tilt
        factors are dimensionless, LAMMPS's xy / Ly, xz / Lz, yz / Lz."""
        tilt = (0.0, 0.0, 0.0) if self.cell is None else np.asarray(self.cell.tilt) / self.cell.lengths[[1, 2, 2]]
        return [float(v) for v in self.lengths] + [float(t) for t in tilt]

    def to_freud(self, x) -> np.ndarray:
        # Wrap periodic axes into [-L/2, L/2) in float64, before rounding to float32 (a tilted cell: the
        # cell's own minimum image about its centre).
        if self.cell is not None:
            return (self.cell.minimum_image(np.asarray(x, dtype=np.float64) - self.origin, inplace=True)
                    / self.scale).astype(np.float32)
        u = (np.asarray(x, dtype=np.float64) - self.origin) / self.scale
        u -= self.lengths * np.round(u / self.lengths)
        return u.astype(np.float32)

    def box(self):
        freud = import_freud()
        return freud.box.Box(*self.params)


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
    box = packing.box
    if box.triclinic:  # fully periodic: centred on the cell's centre, lo + H (1/2, 1/2, 1/2)
        xy, xz, yz = box.tilt
        origin = box.lo + 0.5 * (box.lengths + np.array([xy + xz, yz, 0.0]))
        return FreudFrame(origin, scale, length / scale, box)
    return FreudFrame(origin, scale, length / scale)
