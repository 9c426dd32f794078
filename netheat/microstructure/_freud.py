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
    tilt: tuple = (0.0, 0.0, 0.0)  # freud's dimensionless tilt factors xy / Ly, xz / Lz, yz / Lz

    @property
    def params(self) -> list:
        """Lx, Ly, Lz, xy, xz, yz: the arguments of ``freud.box.Box`` (and of ``tessellate``)."""
        return [float(v) for v in self.lengths] + [float(t) for t in self.tilt]

    def to_freud(self, x) -> np.ndarray:
        u = (np.asarray(x, dtype=np.float64) - self.origin) / self.scale
        # Wrap periodic axes into [-L/2, L/2) in float64, before rounding to float32 (a tilted cell: its
        # fractional coordinates into [-1/2, 1/2)).
        if any(self.tilt):
            Lx, Ly, Lz = self.lengths
            xy, xz, yz = self.tilt[0] * Ly, self.tilt[1] * Lz, self.tilt[2] * Lz
            for a, col in ((2, (xz, yz, Lz)), (1, (xy, Ly, 0.0)), (0, (Lx, 0.0, 0.0))):
                k = np.round(u[:, a] / col[a])
                for b in range(a + 1):
                    u[:, b] -= k * col[b]
            return u.astype(np.float32)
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
        return FreudFrame(origin, scale, length / scale, (xy / length[1], xz / length[2], yz / length[2]))
    return FreudFrame(origin, scale, length / scale)
