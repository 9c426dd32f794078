"""Voronoi cells bounded by the container (M27), with :class:`freud.locality.Voronoi`, and the check that they
fill it.

The grains near each boundary are mirrored across it (:func:`~netheat.microstructure.boundaries.mirror_images`)
and freud tessellates grains and images in a padded periodic box; the sum of the cell volumes is then checked
against the container volume (:func:`check_volume`).
"""

from __future__ import annotations

import warnings

import numpy as np

from .._util import positive
from ..errors import InputError
from ..packing import Packing
from ._freud import freud_frame, import_freud
from .boundaries import MIRROR_DEPTH, Bounds, container_bounds, mirror_images

#: Empty space [mean diameters] between the mirror layers of opposite boundaries in the padded freud box.
PAD_GAP = 2.0
#: Voronoi faces smaller than this [mean diameter^2] are rounding noise, not contacts with a boundary.
MIN_FACE_AREA = 1e-6
#: Default tolerance on |sum of cell volumes / container volume - 1|. Planar boundaries are exact up to
#: float32 rounding (~1e-7). At a cylinder wall the cells end at tangent planes instead of the curved wall
#: and overfill the container a little (~1e-4 at R = 10 d, ~2e-3 at R = 3 d; see :func:`mirror_images`).
VOLUME_RTOL = 1e-4
CYLINDER_RTOL = 5e-3
#: What a volume mismatch beyond the tolerance does (see :func:`check_volume`).
ON_VOLUME_MISMATCH = ("warn", "raise")


class VoronoiVolumeWarning(UserWarning):
    """The Voronoi cell volumes do not add up to the container volume."""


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
    if mirror_depth is None:
        depth = MIRROR_DEPTH * 2.0 * float(packing.radii.max())
    else:
        depth = positive("mirror_depth", mirror_depth)
    n = packing.n_grains
    images, _ = mirror_images(packing.positions, bounds, depth, cylinder_planes, 2.0 * float(packing.radii.max()))
    frame = freud_frame(packing, bounds, _image_reach(images, bounds) + PAD_GAP * 2.0 * float(packing.radii.mean()))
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


def check_volume(volume, bounds: Bounds, volume_rtol: float | None = None, on_volume_mismatch: str = "warn",
                 path=None, stacklevel: int = 2) -> float:
    """sum(volume) / bounds.volume - 1, checked against ``volume_rtol``.

    Parameters
    ----------
    volume : (N,) array [m^3]
        Cell volumes from :func:`voronoi_cells`.
    bounds : Bounds
    volume_rtol : float, optional
        Default ``VOLUME_RTOL`` (1e-4), or ``CYLINDER_RTOL`` (5e-3) in a cylinder.
    on_volume_mismatch : {'warn', 'raise'}
        A :class:`VoronoiVolumeWarning` (at ``stacklevel`` above this call) or an InputError.
    path : optional
        The packing's file, for the error.

    Examples
    --------
    >>> import netheat as nh
    >>> pk = nh.gallery.simple_cubic((3, 3, 3), 1e-3)
    >>> b = container_bounds(pk)
    >>> abs(check_volume(voronoi_cells(pk, b)[0], b)) < 1e-6
    True
    """
    total, expected = float(np.sum(volume)), bounds.volume
    err = total / expected - 1.0
    rtol = (CYLINDER_RTOL if bounds.cylinder is not None else VOLUME_RTOL) if volume_rtol is None else volume_rtol
    if not abs(err) <= rtol:
        msg = (f"the Voronoi cells fill {total:.6g} m^3 but the container holds {expected:.6g} m^3 (relative "
               f"error {err:+.3e}, tolerance {rtol:.1e}); cells leak past a boundary or overlap it. Check that "
               "the walls and container enclose the grains, or raise mirror_depth")
        if on_volume_mismatch == "raise":
            raise InputError(msg, field="voronoi_volume", value=err, path=path)
        warnings.warn(msg, VoronoiVolumeWarning, stacklevel=stacklevel + 1)
    return err
