"""Boundaries of a packing's Voronoi cells: walls, box faces, free surfaces, the cylinder; mirroring; surface
grains.

freud needs a periodic box and its Voronoi cells know no walls. Periodic axes keep the packing's own period.
Every other axis is padded, and the grains near each boundary are mirrored across it (across planes; across
tangent planes of a cylinder), so that the cells next to a boundary are bounded by it. A box face without a
stored wall that lies far beyond the outermost grains (a poured bed under an open top) is a *free surface*,
replaced by a plane tangent to the outermost grain, so that the top cells stay finite. *Surface grains* (U11
of model.md: the paper does not define them) are excluded from the means; :func:`surface_grains` applies the
rules.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._util import choice
from ..errors import InputError
from ..packing import Packing

SURFACE_RULES = ("cell", "shell", "either", "neighbors", "distance")
FREE_SURFACE_MODES = ("auto", "none", "all")

#: A box face without a stored wall counts as a free surface (``free_surface='auto'``) when it lies more than
#: this many mean grain diameters beyond the outermost grain surface.
FREE_SURFACE_GAP = 0.5
#: Grains within this many largest diameters of a boundary are mirrored across it. Cells in a dense packing
#: reach about one diameter from their centre; three leave room for loose and rough surfaces.
MIRROR_DEPTH = 3.0


@dataclass(frozen=True)
class Bounds:
    """The region the Voronoi cells of a packing fill: planes on the non-periodic axes, maybe a cylinder.

    Attributes
    ----------
    lo, hi : (3,) float arrays
        Bounding plane positions [m] per axis; NaN on periodic axes and on the two axes normal to a cylinder.
    lo_kind, hi_kind : tuple of str
        What bounds each side: ``'wall'`` (a stored :class:`~netheat.PlaneWall`), ``'box'`` (the box face),
        ``'free'`` (a free surface: a plane tangent to the outermost grain), ``'periodic'`` or
        ``'cylinder'``.
    period : (3,) float array
        Box lengths [m] (the period on periodic axes).
    periodic : tuple of bool
    cylinder : Cylinder or None

    Examples
    --------
    >>> import netheat as nh
    >>> b = container_bounds(nh.gallery.fcc((2, 2, 2), 1e-3, periodic=(True, True, False)))
    >>> b.hi_kind
    ('periodic', 'periodic', 'box')
    """

    lo: np.ndarray
    hi: np.ndarray
    lo_kind: tuple
    hi_kind: tuple
    period: np.ndarray
    periodic: tuple
    cylinder: object = None

    @property
    def planar_axes(self) -> tuple:
        """Axes bounded by two planes."""
        return tuple(a for a in range(3) if np.isfinite(self.lo[a]))

    @property
    def has_boundary(self) -> bool:
        """False for a fully periodic packing (no grain can be a surface grain)."""
        return bool(self.planar_axes) or self.cylinder is not None

    @property
    def volume(self) -> float:
        """Container volume [m^3]: the volume the Voronoi cells must fill."""
        v = 1.0
        for a in range(3):
            if self.periodic[a]:
                v *= self.period[a]
            elif np.isfinite(self.lo[a]):
                v *= self.hi[a] - self.lo[a]
        if self.cylinder is not None:
            v *= self.cylinder.cross_section
        return float(v)

    def distance(self, positions) -> np.ndarray:
        """Distance [m] of each point from the nearest boundary (inf if there is none)."""
        p = np.asarray(positions, dtype=np.float64)
        d = np.full(len(p), np.inf)
        for a in self.planar_axes:
            d = np.minimum(d, np.minimum(p[:, a] - self.lo[a], self.hi[a] - p[:, a]))
        if self.cylinder is not None:
            d = np.minimum(d, self.cylinder.radius - self.cylinder.radial_distance(p))
        return d

    def to_dict(self) -> dict:
        """JSON-ready description (NaN as None)."""
        def side(vals, kinds):
            return {"xyz"[a]: {"kind": kinds[a], "position": None if not np.isfinite(vals[a]) else float(vals[a])}
                    for a in range(3)}
        c = self.cylinder
        return {"lo": side(self.lo, self.lo_kind), "hi": side(self.hi, self.hi_kind),
                "cylinder": None if c is None else {"radius": c.radius, "center": list(c.center),
                                                    "axis": "xyz"[c.axis]},
                "volume": self.volume}


def container_bounds(packing: Packing, free_surface: str = "auto") -> Bounds:
    """The boundaries that close the Voronoi cells of ``packing``.

    A box container is bounded on each non-periodic axis by its stored :class:`~netheat.PlaneWall` or else by
    the box face; a cylinder container is bounded radially by the cylinder and along its axis in the same
    way. A side without a stored wall is a *free surface*, bounded by a plane tangent to the outermost grain
    (``max(x + r)`` or ``min(x - r)``), when

    * ``free_surface='auto'``: the box face lies more than ``FREE_SURFACE_GAP`` (0.5) mean grain diameters
      beyond the outermost grain surface (e.g. a poured bed under a tall LAMMPS box);
    * ``free_surface='all'``: always;
    * ``free_surface='none'``: never (the box faces are walls).

    Parameters
    ----------
    packing : Packing
    free_surface : {'auto', 'none', 'all'}

    Returns
    -------
    Bounds

    Examples
    --------
    >>> import numpy as np, netheat as nh
    >>> pk = nh.Packing([[0, 0, 1e-3]], [1e-3], box=nh.Box([-1e-3, -1e-3, 0], [1e-3, 1e-3, 1e-2]))
    >>> b = container_bounds(pk)
    >>> b.hi_kind[2], float(b.hi[2])
    ('free', 0.002)
    """
    choice("free_surface", free_surface, FREE_SURFACE_MODES)
    box, pos, rad = packing.box, packing.positions, packing.radii
    cyl = packing.container
    gap = FREE_SURFACE_GAP * 2.0 * float(rad.mean())
    lo, hi = np.full(3, np.nan), np.full(3, np.nan)
    lo_kind, hi_kind = ["periodic"] * 3, ["periodic"] * 3
    for a in range(3):
        if cyl is not None and a in cyl.plane_axes:
            lo_kind[a] = hi_kind[a] = "cylinder"
            continue
        if box.periodic[a]:
            continue
        for side, vals, kinds in (("lo", lo, lo_kind), ("hi", hi, hi_kind)):
            w = packing.wall(a, side)
            if w is not None:
                vals[a], kinds[a] = w.position, "wall"
                continue
            face = box.lo[a] if side == "lo" else box.hi[a]
            outer = float(np.min(pos[:, a] - rad)) if side == "lo" else float(np.max(pos[:, a] + rad))
            free = free_surface == "all" or (free_surface == "auto" and abs(face - outer) > gap)
            vals[a], kinds[a] = (outer, "free") if free else (face, "box")
        if hi[a] <= lo[a]:
            raise InputError(f"the bounds on {'xyz'[a]} are empty: lo={lo[a]!r} ({lo_kind[a]}), "
                             f"hi={hi[a]!r} ({hi_kind[a]})", field="walls", value=(lo[a], hi[a]),
                             path=packing.source)
    return Bounds(lo, hi, tuple(lo_kind), tuple(hi_kind), box.lengths.copy(), tuple(box.periodic), cyl)


def mirror_images(positions, bounds: Bounds, depth: float, cylinder_planes: int = 5, grain_diameter=None):
    """Mirror images of the grains near each boundary, so that Voronoi cells end at the boundary.

    A grain is mirrored across a boundary if it lies less than ``depth`` [m] deeper than the outermost grain
    on that side. The bisector of a grain and its image across a plane is the plane itself, and every image
    lies farther from any point inside the container than its original, so the cells of the real grains are
    exactly their Voronoi cells clipped by the planes.

    A cylinder has no such exact mirror. A grain is reflected across the plane tangent to the cylinder at its
    own azimuth (rho -> 2R - rho); that image, too, is farther than the grain from every point inside, so it
    never takes volume from a real cell, but the cells then end at a polygon of tangent planes around the
    circle, and overfill the container by about (d/R)^2/12 of its volume. The grains within one diameter of
    the outermost are therefore also reflected across the tangent planes at ``cylinder_planes - 1`` nearby
    azimuths (steps of d / (R (K + 1)), K = (cylinder_planes - 1) / 2 on each side), which closes the polygon
    much more tightly (about 1e-4 of the volume at R = 10 d with 5 planes).

    Parameters
    ----------
    positions : (N, 3) array [m]
    bounds : Bounds
    depth : float [m]
    cylinder_planes : int
        Tangent planes per grain next to a cylinder wall (odd, >= 1; 1 = the plain radial reflection).
    grain_diameter : float, optional
        d in the azimuth step and the "one diameter" layer (default depth / MIRROR_DEPTH).

    Returns
    -------
    images : (M, 3) float64 array [m]
    source : (M,) int64 array
        Index of the grain each image mirrors.

    Examples
    --------
    >>> import numpy as np, netheat as nh
    >>> box = nh.Box([-1e-3, -1e-3, 0], [1e-3, 1e-3, 4e-3], (True, True, False))
    >>> pk = nh.Packing([[0, 0, 1e-3], [0, 0, 3e-3]], [1e-3, 1e-3], box=box)
    >>> img, src = mirror_images(pk.positions, container_bounds(pk), 1.5e-3)
    >>> img[:, 2].round(12).tolist(), src.tolist()
    ([-0.001, 0.005], [0, 1])
    """
    cp = int(cylinder_planes)
    if cp < 1 or cp % 2 == 0:
        raise InputError(f"cylinder_planes must be an odd number >= 1, got {cylinder_planes!r}",
                         field="cylinder_planes", value=cylinder_planes)
    p = np.asarray(positions, dtype=np.float64)
    d = depth / MIRROR_DEPTH if grain_diameter is None else float(grain_diameter)
    imgs, srcs = [], []
    for a in bounds.planar_axes:
        for plane, sign in ((bounds.lo[a], 1.0), (bounds.hi[a], -1.0)):
            gap = sign * (p[:, a] - plane)
            # Depth counts from the outermost grain, so that a wall far from the grains still closes cells.
            near = np.flatnonzero(gap < depth + gap.min())
            q = p[near].copy()
            q[:, a] = 2.0 * plane - q[:, a]
            imgs.append(q)
            srcs.append(near)
    c = bounds.cylinder
    if c is not None:
        a, b = c.plane_axes
        dx, dy = p[:, a] - c.center[0], p[:, b] - c.center[1]
        wall_gap = c.radius - np.hypot(dx, dy)
        theta = np.arctan2(dy, dx)  # arbitrary (0) on the axis, where any tangent plane is valid
        K = (cp - 1) // 2
        step = d / (c.radius * (K + 1))
        for k in range(-K, K + 1):
            reach = depth if k == 0 else d
            near = np.flatnonzero(wall_gap < reach + wall_gap.min())
            nx, ny = np.cos(theta[near] + k * step), np.sin(theta[near] + k * step)
            # Reflect across the tangent plane {x . n = R}: x' = x + 2 (R - x . n) n.
            h = c.radius - (dx[near] * nx + dy[near] * ny)
            q = p[near].copy()
            q[:, a] += 2.0 * h * nx
            q[:, b] += 2.0 * h * ny
            imgs.append(q)
            srcs.append(near)
    if not imgs:
        return np.zeros((0, 3)), np.zeros(0, np.int64)
    return np.concatenate(imgs), np.concatenate(srcs).astype(np.int64)


def surface_grains(rule: str, cell_on_boundary, boundary_distance, nn12_distance, surface_distance: float,
                   neighbors=None):
    """Apply a surface-grain rule (U11 of model.md); see :func:`netheat.structure` for the rules.

    Examples
    --------
    >>> import numpy as np
    >>> surface_grains("shell", np.zeros(2, bool), np.array([1e-3, 5e-3]), np.array([2e-3, 2e-3]), 0.0).tolist()
    [True, False]
    """
    choice("surface", rule, SURFACE_RULES)
    cell = np.asarray(cell_on_boundary, bool)
    shell = np.asarray(boundary_distance) < np.asarray(nn12_distance)
    if rule == "cell":
        return cell.copy()
    if rule == "shell":
        return shell
    if rule == "either":
        return cell | shell
    if rule == "neighbors":
        if neighbors is None:
            raise InputError("surface='neighbors' needs the neighbour lists", field="surface", value=rule)
        return cell | shell | shell[np.asarray(neighbors)].any(axis=1)
    return np.asarray(boundary_distance) < surface_distance  # 'distance'
