"""Grain-scale structure: bond order q6 and S6, Voronoi packing fraction phi_V, surface grains.

model.md section 10 (S1)-(S4) defines q6 and S6; section 9 (M27) defines phi_V. freud does the heavy lifting
(spherical harmonics in :class:`freud.order.Steinhardt`, Voronoi cells in :class:`freud.locality.Voronoi`);
this module supplies what freud lacks:

* **Boundaries.** freud needs a periodic box and its Voronoi cells know no walls. Periodic axes keep the
  packing's own period. Every other axis is padded, and the grains near each boundary are mirrored across it
  (across planes; across tangent planes of a cylinder), so that the cells next to a boundary are bounded by
  it. The sum of the cell volumes is then checked against the container volume.
* **Free surfaces.** A box face without a stored wall that lies far beyond the outermost grains (a poured bed
  under an open top) is replaced by a plane tangent to the outermost grain, so that the top cells stay finite.
* **Surface grains** (U11 of model.md: the paper does not define them), excluded from ``S6_mean`` and
  ``phi_V_mean``. The rule is a parameter, see :func:`structure`.
* **Precision.** freud computes in float32. Coordinates are centred and scaled to units of the mean grain
  diameter before they reach freud, the 12-NN lists come from float64 positions, and the bond similarities
  are summed in float64, so that S6 of a perfect lattice is 12 to ~1e-10. ``harmonics='numpy'`` evaluates
  the harmonics in float64 without freud (and faster); freud still does the Voronoi cells.

Examples
--------
>>> import netheat as nh
>>> st = structure(nh.gallery.fcc((3, 3, 3), 1e-3))
>>> round(st.S6_mean, 6), round(st.phi_V_mean, 5), st.n_surface
(12.0, 0.74048, 0)
"""

from __future__ import annotations

import csv
import io as _io
import json
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .errors import InputError
from .io import atomic_write_text
from .packing import Packing

#: Number of nearest neighbours of (S2): 12, not Voronoi neighbours and not a cutoff radius.
N_NEIGHBORS = 12
#: Spherical-harmonic degree of (S1)-(S3).
L_DEGREE = 6
#: m = -6..6, the order of the columns of :attr:`Structure.q6`.
M_VALUES = np.arange(-L_DEGREE, L_DEGREE + 1)

SURFACE_RULES = ("cell", "shell", "either", "neighbors", "distance")
FREE_SURFACE_MODES = ("auto", "none", "all")

#: A box face without a stored wall counts as a free surface (``free_surface='auto'``) when it lies more than
#: this many mean grain diameters beyond the outermost grain surface.
FREE_SURFACE_GAP = 0.5
#: Grains within this many largest diameters of a boundary are mirrored across it. Cells in a dense packing
#: reach about one diameter from their centre; three leave room for loose and rough surfaces.
MIRROR_DEPTH = 3.0
#: Empty space [mean diameters] between the mirror layers of opposite boundaries in the padded freud box.
PAD_GAP = 2.0
#: Voronoi faces smaller than this [mean diameter^2] are rounding noise, not contacts with a boundary.
MIN_FACE_AREA = 1e-6
#: Default tolerance on |sum of cell volumes / container volume - 1|. Planar boundaries are exact up to
#: float32 rounding (~1e-7). At a cylinder wall the cells end at tangent planes instead of the curved wall
#: and overfill the container a little (~1e-4 at R = 10 d, ~2e-3 at R = 3 d; see :func:`mirror_images`).
VOLUME_RTOL = 1e-4
CYLINDER_RTOL = 5e-3


def import_freud():
    """Import freud so that its voro++ cannot be interposed by another copy in the process.

    LAMMPS's library (VORONOI package) exports its own voro++ and is opened with RTLD_GLOBAL by the lammps
    module; a freud loaded after it would bind its voro++ calls to LAMMPS's copy and crash in Voronoi. Loading
    freud's extensions with RTLD_DEEPBIND makes them prefer their own symbols, whatever was loaded first.
    netheat.lammps also imports freud before it creates a LAMMPS instance.
    """
    import os
    import sys
    if "freud" in sys.modules:
        return sys.modules["freud"]
    old = sys.getdlopenflags()
    try:
        sys.setdlopenflags(old | getattr(os, "RTLD_DEEPBIND", 0))
        import freud
        import freud.locality  # noqa: F401
        import freud.order  # noqa: F401
    finally:
        sys.setdlopenflags(old)
    return freud


class VoronoiVolumeWarning(UserWarning):
    """The Voronoi cell volumes do not add up to the container volume."""


# ---------------------------------------------------------------------------------------------- boundaries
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
    if free_surface not in FREE_SURFACE_MODES:
        raise InputError(f"free_surface must be one of {', '.join(FREE_SURFACE_MODES)}, got {free_surface!r}",
                         field="free_surface", value=free_surface)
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


@dataclass(frozen=True)
class _Frame:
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


def _image_reach(images, bounds: Bounds) -> np.ndarray:
    """How far [m] the mirror images reach beyond the bounds, per axis (0 on periodic axes)."""
    reach = np.zeros(3)
    if len(images) == 0:
        return reach
    for a in bounds.planar_axes:
        reach[a] = max(0.0, bounds.lo[a] - images[:, a].min(), images[:, a].max() - bounds.hi[a])
    c = bounds.cylinder
    if c is not None:
        r = max(0.0, float(c.radial_distance(images).max()) - c.radius)
        reach[list(c.plane_axes)] = r
    return reach


def _frame(packing: Packing, bounds: Bounds, pad) -> _Frame:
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
    return _Frame(origin, scale, length / scale)


# ---------------------------------------------------------------------------------------------- bond order
def _knn_tree(packing: Packing):
    """A cKDTree for k-nearest queries and its data: periodic on periodic axes; on the others a finite period
    so long that no image is nearer than any real grain. (cKDTree's k-NN query finds no neighbours at all
    when ``boxsize`` mixes finite and infinite periods, as ``Packing._tree`` does; scipy 1.17.)"""
    x = packing.positions - packing.box.lo
    per = np.asarray(packing.box.periodic)
    if not per.any():
        return cKDTree(x), x
    x = x - np.where(per, 0.0, x.min(axis=0))
    span = np.where(per, packing.box.lengths, x.max(axis=0))
    boxsize = np.where(per, packing.box.lengths, span + 2.0 * float(np.linalg.norm(span)) + 1.0)
    for a in np.flatnonzero(per):  # cKDTree needs 0 <= x < L
        x[(x[:, a] < 0) | (x[:, a] >= boxsize[a]), a] = 0.0
    return cKDTree(x, boxsize=boxsize), x


def nearest_neighbors(packing: Packing, k: int = N_NEIGHBORS):
    """The ``k`` nearest neighbours of every grain by centre distance, excluding itself (S2), periodic-aware.

    Computed in float64 with :class:`scipy.spatial.cKDTree` (minimum image on periodic axes).

    Returns
    -------
    neighbors : (N, k) int64 array
        Indices, nearest first.
    distance : (N, k) float64 array [m]
    vectors : (N, k, 3) float64 array [m]
        From the grain to each neighbour (minimum image).

    Examples
    --------
    >>> import netheat as nh
    >>> nb, dist, vec = nearest_neighbors(nh.gallery.fcc((2, 2, 2), 1e-3))
    >>> nb.shape, round(float(dist.max()), 12)
    ((32, 12), 0.002)
    """
    n = packing.n_grains
    if n <= k:
        raise InputError(f"S6 needs more than {k} grains (the {k} nearest neighbours of each), got {n}",
                         field="positions", value=n, path=packing.source)
    tree, x = _knn_tree(packing)
    dist, idx = tree.query(x, k=k + 1, workers=-1)
    if not np.all(np.isfinite(dist)):
        raise InputError(f"could not find {k} neighbours for every grain", field="positions", path=packing.source)
    # Column 0 is the grain itself unless another centre coincides with it; then drop self wherever it is.
    first = np.arange(n)
    if np.array_equal(idx[:, 0], first):
        idx, dist = idx[:, 1:].astype(np.int64), dist[:, 1:]
    else:
        self_col = idx == first[:, None]
        keep = ~self_col
        keep[self_col.sum(axis=1) == 0, -1] = False
        idx = idx[keep].reshape(n, k).astype(np.int64)
        dist = dist[keep].reshape(n, k)
    vec = packing.minimum_image(packing.positions[idx] - packing.positions[:, None, :])
    for a in np.flatnonzero(packing.box.periodic):
        half = 0.5 * packing.box.lengths[a]
        if dist[:, -1].max() >= half:
            i = int(np.argmax(dist[:, -1]))
            raise InputError(
                f"the periodic box is too short on {'xyz'[a]} ({packing.box.lengths[a]:.6g} m) for the {k} "
                f"nearest neighbours of grain {packing.ids[i]} (reach {dist[i, -1]:.6g} m >= half the period)",
                field="box", ids=[packing.ids[i]], value=float(packing.box.lengths[a]), path=packing.source)
    return idx, dist, vec


def _y6_polynomials():
    """Y_6m(r) = c_m P_6^(m)(z) (x + i y)^m for unit r and m >= 0: the associated Legendre function
    P_6^m(z) = (-1)^m (1 - z^2)^(m/2) d^m P_6/dz^m times e^(i m phi), with (1 - z^2)^(m/2) e^(i m phi) =
    (x + i y)^m, and c_m = (-1)^m sqrt(13/(4 pi) (6 - m)!/(6 + m)!) (orthonormal, Condon-Shortley, as SciPy)."""
    from math import factorial, pi, sqrt

    from numpy.polynomial import Legendre, Polynomial

    p6 = Legendre.basis(L_DEGREE).convert(kind=Polynomial)
    out = []
    for m in range(L_DEGREE + 1):
        c = (-1) ** m * sqrt((2 * L_DEGREE + 1) / (4 * pi) * factorial(L_DEGREE - m) / factorial(L_DEGREE + m))
        out.append(c * p6.deriv(m))
    return out


def q6_numpy(vectors, chunk: int = 1 << 15) -> np.ndarray:
    """q_6m(i) = (1/k) sum_k Y_6m(r_ik) (S2) in float64 from bond vectors, m = -6..6, without freud.

    Y_6m with m < 0 follow from Y_6,-m = (-1)^m Y*_6m. About 3-4 times faster than freud's Steinhardt here,
    and float64 throughout.

    Parameters
    ----------
    vectors : (N, k, 3) array [any length unit]
        Bond vectors from each grain to its k neighbours.

    Returns
    -------
    (N, 13) complex128 array, columns m = -6..6.

    Examples
    --------
    >>> import numpy as np
    >>> q = q6_numpy(np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]]))
    >>> round(float(q[0, 6].real), 6)  # Y_60 at the poles: sqrt(13 / (4 pi))
    1.017107
    """
    v = np.asarray(vectors, dtype=np.float64)
    n, k = v.shape[:2]
    polys = _y6_polynomials()
    out = np.empty((n, 2 * L_DEGREE + 1), dtype=np.complex128)
    for s in range(0, n, chunk):
        u = v[s:s + chunk].reshape(-1, 3)
        u = u / np.linalg.norm(u, axis=1)[:, None]
        w = u[:, 0] + 1j * u[:, 1]
        wm = np.ones(len(u), dtype=np.complex128)
        for m in range(L_DEGREE + 1):
            qm = (polys[m](u[:, 2]) * wm).reshape(-1, k).mean(axis=1)
            out[s:s + chunk, L_DEGREE + m] = qm
            if m:
                out[s:s + chunk, L_DEGREE - m] = (-1) ** m * np.conj(qm)
            wm = wm * w
    return out


def _q6_freud(packing: Packing, bounds: Bounds, nb, dist, vec) -> np.ndarray:
    """q_6m by :class:`freud.order.Steinhardt` on the given neighbour list, reordered to m = -6..6."""
    freud = import_freud()

    n = packing.n_grains
    # freud recomputes bond vectors from the points with its box: the padding must exceed every bond.
    pad = max(2.0 * float(dist[:, -1].max()), MIRROR_DEPTH * 2.0 * float(packing.radii.max()))
    frame = _frame(packing, bounds, pad)
    pts = frame.to_freud(packing.positions)
    qi = np.repeat(np.arange(n, dtype=np.uint32), N_NEIGHBORS)
    nlist = freud.locality.NeighborList.from_arrays(
        n, n, qi, nb.reshape(-1).astype(np.uint32), (vec.reshape(-1, 3) / frame.scale).astype(np.float32))
    st = freud.order.Steinhardt(l=L_DEGREE)
    st.compute((frame.box(), pts), neighbors=nlist)
    fsph = np.asarray(st.particle_harmonics)
    order = np.where(M_VALUES >= 0, M_VALUES, L_DEGREE - M_VALUES)  # fsph: m = 0..l, then -1..-l
    return fsph[:, order].astype(np.complex128)


HARMONICS = ("freud", "numpy")


def bond_order(packing: Packing, bounds: Bounds | None = None, harmonics: str = "freud"):
    """q6 per grain (S1)-(S3) and the normalised bond similarities with the 12 nearest neighbours (S3).

    q_6m(i) = (1/12) sum_k Y_6m(r_ik) with SciPy's orthonormal complex Y_lm (Condon-Shortley phase), evaluated
    by :class:`freud.order.Steinhardt` (float32; its fsph order m = 0..6, -1..-6 is reordered to m = -6..6) or,
    with ``harmonics='numpy'``, by :func:`q6_numpy` (float64, faster). The bond similarity
    CosSim(i, j) = Re[q6(i) . q6(j)*] / (|q6(i)| |q6(j)|) is summed in float64.

    Returns
    -------
    q6 : (N, 13) complex128 array
        Columns m = -6..6 (:data:`M_VALUES`).
    neighbors : (N, 12) int64 array
    bond_similarity : (N, 12) float64 array
        CosSim(i, neighbors[i, k]); S6_i (S4) is its row sum.
    nn_distance : (N, 12) float64 array [m]
    timings : dict [s]

    Examples
    --------
    >>> import netheat as nh
    >>> q6, nb, sim, dist, t = bond_order(nh.gallery.fcc((2, 2, 2), 1e-3))
    >>> round(float(sim.sum(axis=1).min()), 9)
    12.0
    """
    if harmonics not in HARMONICS:
        raise InputError(f"harmonics must be one of {', '.join(HARMONICS)}, got {harmonics!r}", field="harmonics",
                         value=harmonics)
    t0 = time.perf_counter()
    nb, dist, vec = nearest_neighbors(packing)
    t1 = time.perf_counter()
    if harmonics == "numpy":
        q6 = q6_numpy(vec)
    else:
        q6 = _q6_freud(packing, container_bounds(packing) if bounds is None else bounds, nb, dist, vec)
    t2 = time.perf_counter()
    sim = bond_similarity(q6, nb)
    t3 = time.perf_counter()
    return q6, nb, sim, dist, {"neighbors": t1 - t0, "q6": t2 - t1, "S6": t3 - t2}


def bond_similarity(q6, neighbors, chunk: int = 1 << 15) -> np.ndarray:
    """CosSim(i, j) = Re[sum_m q_6m(i) q*_6m(j)] / (|q6(i)| |q6(j)|) for each grain and neighbour (S3).

    Parameters
    ----------
    q6 : (N, 13) complex array
    neighbors : (N, k) int array
    chunk : int
        Rows per block (bounds the memory of the gathered neighbour vectors).

    Returns
    -------
    (N, k) float64 array in [-1, 1]; 0 where a q6 vector vanishes.

    Examples
    --------
    >>> import numpy as np
    >>> q = np.array([[1, 1j], [-1, -1j], [2, 2j]])
    >>> bond_similarity(q, np.array([[1], [2], [0]])).ravel().round(12).tolist()
    [-1.0, -1.0, 1.0]
    """
    q = np.asarray(q6, dtype=np.complex128)
    norm = np.linalg.norm(q, axis=1)
    unit = q / np.where(norm > 0, norm, np.inf)[:, None]
    # Re(a . b*) = a_r . b_r + a_i . b_i: one real dot product of 26-vectors.
    u = np.ascontiguousarray(np.concatenate([unit.real, unit.imag], axis=1))
    nbr = np.asarray(neighbors)
    out = np.empty(nbr.shape, dtype=np.float64)
    for s in range(0, len(u), chunk):
        e = min(s + chunk, len(u))
        out[s:e] = np.einsum("id,ikd->ik", u[s:e], u[nbr[s:e]])
    return out


# ---------------------------------------------------------------------------------------------- Voronoi
def voronoi_cells(packing: Packing, bounds: Bounds | None = None, mirror_depth: float | None = None,
                  cylinder_planes: int = 5):
    """Voronoi cell volume of every grain, bounded by the container (M27), with :class:`freud.locality.Voronoi`.

    The tessellation is the plain (unweighted) Voronoi one, as in the paper. For polydisperse packings a
    radical (Laguerre) tessellation would give big grains bigger cells (model.md M27); freud has none.

    Parameters
    ----------
    packing : Packing
    bounds : Bounds, optional
        Default :func:`container_bounds` (packing).
    mirror_depth : float, optional
        Grains closer than this [m] to a boundary are mirrored across it (default ``MIRROR_DEPTH`` = 3 largest
        grain diameters).
    cylinder_planes : int
        Tangent planes per grain at a cylinder wall, see :func:`mirror_images`.

    Returns
    -------
    volume : (N,) float64 array [m^3]
    on_boundary : (N,) bool array
        The cell has a face (larger than ``MIN_FACE_AREA`` d^2) on a boundary: a Voronoi neighbour is a mirror
        image.
    n_images : int
        Number of mirror images added.

    Examples
    --------
    >>> import numpy as np, netheat as nh
    >>> pk = nh.gallery.simple_cubic((3, 3, 3), 1e-3)
    >>> vol, on_b, m = voronoi_cells(pk)
    >>> round(float(vol.sum() / pk.box.volume), 6), int(on_b.sum())
    (1.0, 26)
    """
    freud = import_freud()

    if bounds is None:
        bounds = container_bounds(packing)
    depth = MIRROR_DEPTH * 2.0 * float(packing.radii.max()) if mirror_depth is None else float(mirror_depth)
    if not np.isfinite(depth) or depth <= 0:
        raise InputError(f"mirror_depth must be positive and finite, got {mirror_depth!r}", field="mirror_depth",
                         value=mirror_depth)
    n = packing.n_grains
    images, _ = mirror_images(packing.positions, bounds, depth, cylinder_planes, 2.0 * float(packing.radii.max()))
    frame = _frame(packing, bounds, _image_reach(images, bounds) + PAD_GAP * 2.0 * float(packing.radii.mean()))
    pts = frame.to_freud(np.concatenate([packing.positions, images]))
    vor = freud.locality.Voronoi()
    vor.compute((frame.box(), pts))
    vol = np.asarray(vor.volumes, dtype=np.float64)[:n] * frame.scale ** 3
    on_boundary = np.zeros(n, bool)
    if len(images):
        nl = vor.nlist
        qi, pj, area = nl.query_point_indices, nl.point_indices, nl.weights
        hit = (qi < n) & (pj >= n) & (area > MIN_FACE_AREA)
        on_boundary[qi[hit]] = True
    return vol, on_boundary, len(images)


# ---------------------------------------------------------------------------------------------- result
@dataclass(frozen=True, eq=False)
class Structure:
    """Per-grain structure of a packing and its whole-packing means. Arrays are indexed like the packing.

    Attributes
    ----------
    ids : (N,) int64
    positions : (N, 3) float64 [m]
    radii : (N,) float64 [m]
    q6 : (N, 13) complex128
        q_6m(i), m = -6..6 (S2)-(S3).
    neighbors : (N, 12) int64
        The 12 nearest neighbours (indices), nearest first.
    bond_similarity : (N, 12) float64
        CosSim(i, neighbors[i, k]) (S3), not clipped (U12).
    nn12_distance : (N,) float64 [m]
        Distance to the 12th nearest neighbour: the radius of the 12-NN shell.
    voronoi_volume : (N,) float64 [m^3]
        Cell volume, bounded by the container (M27).
    cell_on_boundary : (N,) bool
        The cell has a face on a wall, the cylinder or a free surface.
    boundary_distance : (N,) float64 [m]
        Centre distance to the nearest boundary (inf in a fully periodic packing).
    surface : (N,) bool
        Surface grains by ``surface_rule`` (excluded from the means).
    surface_rule : str
    bounds : Bounds
    volume_error : float
        sum(voronoi_volume) / bounds.volume - 1.
    n_mirror_images : int
        Mirror images added to close the cells at the boundaries.
    timings : dict [s]
        Wall-clock seconds of the stages: neighbors, q6, S6, voronoi, total.

    Examples
    --------
    >>> import netheat as nh
    >>> st = structure(nh.gallery.fcc((3, 3, 3), 1e-3))
    >>> st.q6.shape, round(float(st.q6_order[0]), 4)
    ((108, 13), 0.5745)
    """

    ids: np.ndarray
    positions: np.ndarray
    radii: np.ndarray
    q6: np.ndarray
    neighbors: np.ndarray
    bond_similarity: np.ndarray
    nn12_distance: np.ndarray
    voronoi_volume: np.ndarray
    cell_on_boundary: np.ndarray
    boundary_distance: np.ndarray
    surface: np.ndarray
    surface_rule: str
    bounds: Bounds
    volume_error: float
    n_mirror_images: int = 0
    timings: dict = field(default_factory=dict)

    # ------------------------------------------------------------------ per grain
    @property
    def n_grains(self) -> int:
        return int(len(self.ids))

    @property
    def S6(self) -> np.ndarray:
        """S6_i = sum over the 12 nearest neighbours of CosSim(i, j) (S4); 12 for perfect FCC and HCP."""
        return self.bond_similarity.sum(axis=1)

    @property
    def q6_norm(self) -> np.ndarray:
        """|q6(i)| = (sum_m |q_6m|^2)^(1/2) (S3)."""
        return np.linalg.norm(self.q6, axis=1)

    @property
    def q6_order(self) -> np.ndarray:
        """Steinhardt's rotational invariant q_6 = (4 pi / 13)^(1/2) |q6| (0.5745 for FCC, 0.4848 for HCP)."""
        return np.sqrt(4.0 * np.pi / (2 * L_DEGREE + 1)) * self.q6_norm

    @property
    def phi_V(self) -> np.ndarray:
        """Voronoi packing fraction V_sphere / V_Voronoi (M27)."""
        return 4.0 / 3.0 * np.pi * self.radii ** 3 / self.voronoi_volume

    @property
    def number_density(self) -> np.ndarray:
        """n_i = 1 / V_Voronoi [m^-3] (M27), the n of (M28)."""
        return 1.0 / self.voronoi_volume

    # ------------------------------------------------------------------ whole packing
    @property
    def n_surface(self) -> int:
        return int(self.surface.sum())

    @property
    def S6_mean(self) -> float:
        """Mean S6 over non-surface grains (NaN if every grain is a surface grain)."""
        return _mean(self.S6[~self.surface])

    @property
    def phi_V_mean(self) -> float:
        """Mean phi_V over non-surface grains (NaN if every grain is a surface grain)."""
        return _mean(self.phi_V[~self.surface])

    @property
    def negative_bond_fraction(self) -> float:
        """Fraction of the bonds of non-surface grains with CosSim < 0 (U12; ~0.4 in an ideal gas)."""
        b = self.bond_similarity[~self.surface]
        return float(np.mean(b < 0)) if b.size else float("nan")

    @property
    def volume_total(self) -> float:
        """Sum of the cell volumes [m^3]."""
        return float(self.voronoi_volume.sum())

    def columns(self) -> dict:
        """Per-grain columns for tables and OVITO files: id, x, y, z, radius, S6, q6, q6_norm, phi_V,
        voronoi_volume, surface (``q6`` is Steinhardt's invariant :attr:`q6_order`)."""
        return {"id": self.ids, "x": self.positions[:, 0], "y": self.positions[:, 1], "z": self.positions[:, 2],
                "radius": self.radii, "S6": self.S6, "q6": self.q6_order, "q6_norm": self.q6_norm,
                "phi_V": self.phi_V, "voronoi_volume": self.voronoi_volume, "surface": self.surface}

    def to_dict(self, per_grain: bool = False) -> dict:
        """A JSON-ready summary (NaN and inf as None); with ``per_grain`` also the :meth:`columns`."""
        d = {"n_grains": self.n_grains, "n_surface": self.n_surface, "S6_mean": self.S6_mean,
             "phi_V_mean": self.phi_V_mean, "negative_bond_fraction": self.negative_bond_fraction,
             "surface_rule": self.surface_rule, "volume_total": self.volume_total,
             "volume_container": self.bounds.volume, "volume_error": self.volume_error,
             "n_mirror_images": self.n_mirror_images,
             "bounds": self.bounds.to_dict(), "seconds": dict(self.timings)}
        if per_grain:
            d["grains"] = {k: np.asarray(v).tolist() for k, v in self.columns().items()}
        return _json_clean(d)

    def __repr__(self):
        return (f"Structure(n_grains={self.n_grains}, n_surface={self.n_surface} ({self.surface_rule}), "
                f"S6_mean={self.S6_mean:.4f}, phi_V_mean={self.phi_V_mean:.4f}, "
                f"negative_bond_fraction={self.negative_bond_fraction:.4f}, volume_error={self.volume_error:.1e})")

    def summary(self) -> str:
        """A few lines for people."""
        return (f"{self.n_grains} grains, {self.n_surface} surface grains ({self.surface_rule})\n"
                f"S6 mean (non-surface)    {self.S6_mean:.4f}  (0..12; 12 = perfect FCC/HCP)\n"
                f"phi_V mean (non-surface) {self.phi_V_mean:.4f}\n"
                f"negative bond fraction   {self.negative_bond_fraction:.4f}\n"
                f"Voronoi volume           {self.volume_total:.6g} m^3 = container x (1 {self.volume_error:+.2e})")


def _mean(x) -> float:
    return float(np.mean(x)) if len(x) else float("nan")


def _json_clean(o):
    if isinstance(o, dict):
        return {str(k): _json_clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_json_clean(v) for v in o]
    if isinstance(o, (np.floating, float)):
        return float(o) if np.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o


# ---------------------------------------------------------------------------------------------- entry point
def surface_grains(rule: str, cell_on_boundary, boundary_distance, nn12_distance, surface_distance: float,
                   neighbors=None):
    """Apply a surface-grain rule (U11 of model.md); see :func:`structure` for the rules.

    Examples
    --------
    >>> import numpy as np
    >>> surface_grains("shell", np.zeros(2, bool), np.array([1e-3, 5e-3]), np.array([2e-3, 2e-3]), 0.0).tolist()
    [True, False]
    """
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
    if rule == "distance":
        return np.asarray(boundary_distance) < surface_distance
    raise InputError(f"surface must be one of {', '.join(SURFACE_RULES)}, got {rule!r}", field="surface",
                     value=rule)


def structure(packing: Packing, surface: str = "either", surface_distance: float | None = None,
              free_surface: str = "auto", mirror_depth: float | None = None, cylinder_planes: int = 5,
              volume_rtol: float | None = None, on_volume_mismatch: str = "warn",
              harmonics: str = "freud") -> Structure:
    """q6, S6, Voronoi volume, phi_V and the surface flag of every grain (model.md (S1)-(S4), (M27)).

    Parameters
    ----------
    packing : Packing
    surface : {'either', 'cell', 'shell', 'distance'}
        Which grains are *surface grains*, excluded from ``S6_mean``, ``phi_V_mean`` and
        ``negative_bond_fraction``. A boundary is a stored wall, a box face on a non-periodic axis, a free
        surface (see ``free_surface``) or the cylinder wall; periodic axes have none, so a fully periodic
        packing has no surface grains under any rule.

        * ``'cell'``: the grain's Voronoi cell has a face on a boundary (its phi_V depends on the boundary);
        * ``'shell'``: its 12-NN shell is cut by a boundary, i.e. the centre is closer to a boundary than to
          its 12th nearest neighbour (its S6 depends on the boundary);
        * ``'either'`` (default): ``'cell'`` or ``'shell'`` (in a lattice against a flat wall, the first
          layer);
        * ``'neighbors'``: ``'either'``, or the shell of one of the 12 nearest neighbours is cut. S6_i uses
          the q6 of its neighbours (S4), so only this rule leaves S6 of every non-surface grain free of the
          boundary (in a lattice, the first two layers are surface grains);
        * ``'distance'``: the centre lies within ``surface_distance`` of a boundary.
    surface_distance : float, optional
        For ``surface='distance'`` [m]; default one mean grain diameter.
    free_surface : {'auto', 'none', 'all'}
        When a box face without a stored wall is a free surface, closed by a plane tangent to the outermost
        grain instead of the face; see :func:`container_bounds`.
    mirror_depth : float, optional
        Grains closer than this [m] to a boundary are mirrored across it (default 3 largest diameters).
    cylinder_planes : int
        Tangent planes per grain at a cylinder wall (odd; see :func:`mirror_images`).
    volume_rtol : float, optional
        Tolerance on |sum of cell volumes / container volume - 1|; default ``VOLUME_RTOL`` (1e-4), or
        ``CYLINDER_RTOL`` (5e-3) in a cylinder.
    on_volume_mismatch : {'warn', 'raise'}
        What a mismatch beyond ``volume_rtol`` does: a :class:`VoronoiVolumeWarning` or an InputError.
    harmonics : {'freud', 'numpy'}
        Who evaluates the spherical harmonics of q6: freud's Steinhardt (float32) or :func:`q6_numpy`
        (float64, 3-4 times faster). They agree to ~1e-5 in q6 (float32 in freud).

    Returns
    -------
    Structure

    Raises
    ------
    InputError
        Unknown options, fewer than 13 grains, a periodic box too short for the 12-NN shells, or (with
        ``on_volume_mismatch='raise'``) cells that do not fill the container.

    Examples
    --------
    >>> import netheat as nh
    >>> pk = nh.gallery.fcc((4, 4, 4), 1e-3, periodic=(True, True, False))
    >>> st = structure(pk)  # the wall layers are surface grains; the next layers' S6 still feels the walls
    >>> st.n_surface, round(st.S6_mean, 3), round(abs(st.volume_error), 5)
    (64, 11.916, 0.0)
    >>> st = structure(pk, surface="neighbors")
    >>> st.n_surface, round(st.S6_mean, 6)
    (128, 12.0)
    """
    if not isinstance(packing, Packing):
        raise InputError(f"structure() needs a netheat.Packing, got {type(packing).__name__}", field="packing")
    if surface not in SURFACE_RULES:
        raise InputError(f"surface must be one of {', '.join(SURFACE_RULES)}, got {surface!r}", field="surface",
                         value=surface)
    if on_volume_mismatch not in ("warn", "raise"):
        raise InputError(f"on_volume_mismatch must be 'warn' or 'raise', got {on_volume_mismatch!r}",
                         field="on_volume_mismatch", value=on_volume_mismatch)
    dmean = 2.0 * float(packing.radii.mean())
    sd = dmean if surface_distance is None else float(surface_distance)
    if not np.isfinite(sd) or sd < 0:
        raise InputError(f"surface_distance must be >= 0 and finite [m], got {surface_distance!r}",
                         field="surface_distance", value=surface_distance)
    t0 = time.perf_counter()
    bounds = container_bounds(packing, free_surface)
    q6, nb, sim, dist, timings = bond_order(packing, bounds=bounds, harmonics=harmonics)
    t1 = time.perf_counter()
    vol, on_boundary, n_images = voronoi_cells(packing, bounds, mirror_depth, cylinder_planes)
    timings["voronoi"] = time.perf_counter() - t1

    total, expected = float(vol.sum()), bounds.volume
    err = total / expected - 1.0
    rtol = (CYLINDER_RTOL if bounds.cylinder is not None else VOLUME_RTOL) if volume_rtol is None else volume_rtol
    if not abs(err) <= rtol:
        msg = (f"the Voronoi cells fill {total:.6g} m^3 but the container holds {expected:.6g} m^3 (relative "
               f"error {err:+.3e}, tolerance {rtol:.1e}); cells leak past a boundary or overlap it. Check that "
               "the walls and container enclose the grains, or raise mirror_depth")
        if on_volume_mismatch == "raise":
            raise InputError(msg, field="voronoi_volume", value=err, path=packing.source)
        warnings.warn(msg, VoronoiVolumeWarning, stacklevel=2)

    bdist = bounds.distance(packing.positions)
    surf = surface_grains(surface, on_boundary, bdist, dist[:, -1], sd, nb)
    timings["total"] = time.perf_counter() - t0
    return Structure(ids=packing.ids, positions=packing.positions, radii=packing.radii, q6=q6, neighbors=nb,
                     bond_similarity=sim, nn12_distance=dist[:, -1].copy(), voronoi_volume=vol,
                     cell_on_boundary=on_boundary, boundary_distance=bdist, surface=surf,
                     surface_rule=surface if surface != "distance" else f"distance<{sd:.6g} m",
                     bounds=bounds, volume_error=err, n_mirror_images=n_images, timings=timings)


# ---------------------------------------------------------------------------------------------- tables
def grain_columns(st: Structure, extra: dict | None = None) -> dict:
    """:meth:`Structure.columns` plus ``extra`` per-grain columns (e.g. k_zz, theta_z, Q_flow of a keff
    solve), each checked to have one value per grain.

    Examples
    --------
    >>> import numpy as np, netheat as nh
    >>> st = structure(nh.gallery.fcc((2, 2, 2), 1e-3))
    >>> list(grain_columns(st, {"T": np.zeros(32)}))[-1]
    'T'
    """
    cols = dict(st.columns())
    for name, arr in (extra or {}).items():
        a = np.asarray(arr)
        if a.shape != (st.n_grains,):
            raise InputError(f"extra column {name!r} has shape {a.shape}, expected ({st.n_grains},)", field=name,
                             value=a.shape)
        if name in cols:
            raise InputError(f"extra column {name!r} would replace a structure column", field=name, value=name)
        cols[name] = a
    return cols


def format_csv(columns: dict) -> str:
    """CSV text of per-grain columns: integers and booleans as integers, floats as %.17g (lossless).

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
    for name in names:
        if "," in name or "\n" in name or '"' in name:
            raise InputError(f"column name {name!r} cannot go into a CSV header", field="columns", value=name)
    arrays = [np.asarray(columns[k]) for k in names]
    fmt = ["%d" if a.dtype == bool or np.issubdtype(a.dtype, np.integer) else "%.17g" for a in arrays]
    buf = _io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, np.column_stack([a.astype(np.float64) for a in arrays]), fmt=fmt, delimiter=",")
    return buf.getvalue()


def write_grains_csv(st: Structure, path, overwrite: bool = False, extra: dict | None = None):
    """Write one row per grain (``id,x,y,z,radius,S6,q6,q6_norm,phi_V,voronoi_volume,surface`` and ``extra``)
    atomically; refuses to replace an existing file unless ``overwrite=True``.

    Examples
    --------
    >>> import os, tempfile, netheat as nh
    >>> st = structure(nh.gallery.fcc((2, 2, 2), 1e-3))
    >>> p = write_grains_csv(st, os.path.join(tempfile.mkdtemp(), "g.csv"))
    >>> read_grains_csv(p)["S6"].shape
    (32,)
    """
    return atomic_write_text(path, format_csv(grain_columns(st, extra)), overwrite=overwrite)


def read_grains_csv(path) -> dict:
    """Read a per-grain CSV written by :func:`write_grains_csv` into a dict of arrays (``id`` and ``surface``
    as int64 and bool).

    Examples
    --------
    >>> import os, tempfile, netheat as nh
    >>> st = structure(nh.gallery.fcc((2, 2, 2), 1e-3))
    >>> p = write_grains_csv(st, os.path.join(tempfile.mkdtemp(), "g.csv"))
    >>> bool((read_grains_csv(p)["id"] == st.ids).all())
    True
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


def write_structure_json(st: Structure, path, overwrite: bool = False, per_grain: bool = False):
    """Write :meth:`Structure.to_dict` as JSON, atomically."""
    return atomic_write_text(path, json.dumps(st.to_dict(per_grain), indent=2) + "\n", overwrite=overwrite)
