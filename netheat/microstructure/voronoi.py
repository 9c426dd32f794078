"""Voronoi cells bounded by the container (M27), with :class:`freud.locality.Voronoi`, and the check that they
fill it.

The grains near each boundary are mirrored across it (:func:`~netheat.microstructure.boundaries.mirror_images`)
and freud tessellates grains and images in a padded periodic box; the sum of the cell volumes is then checked
against the container volume (:func:`check_volume`).

freud's Voronoi (voro++) is serial and holds the GIL, so a large packing is cut into slabs along a padded axis
and each slab is tessellated by its own Python process (:func:`voronoi_start`). A slab carries a halo of the
grains and images within the mirror depth beyond each cut, the same reach the mirror images already assume for
the cells, and keeps freud's float32 coordinates unchanged (the slab box is only shorter on the cut axis), so
its cells are the one-piece cells up to the rounding of voro++'s double arithmetic (volumes measured equal to
3e-14 relative at 1e6 grains in 4 slabs, 1.2e-12 in 2).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import warnings

import numpy as np

from .._util import positive
from ..errors import InputError, NetheatError
from ..packing import Packing
from ._freud import freud_frame
from ._voro import MIN_FACE_AREA, tessellate
from .boundaries import MIRROR_DEPTH, Bounds, container_bounds, mirror_images

#: Empty space [mean diameters] between the mirror layers of opposite boundaries in the padded freud box.
PAD_GAP = 2.0
#: Default tolerance on |sum of cell volumes / container volume - 1|. Planar boundaries are exact up to
#: float32 rounding (~1e-7). At a cylinder wall the cells end at tangent planes instead of the curved wall
#: and overfill the container a little (~1e-4 at R = 10 d, ~2e-3 at R = 3 d; see :func:`mirror_images`).
VOLUME_RTOL = 1e-4
CYLINDER_RTOL = 5e-3
#: What a volume mismatch beyond the tolerance does (see :func:`check_volume`).
ON_VOLUME_MISMATCH = ("warn", "raise")
#: ``workers=None`` starts one worker process per usable CPU, but gives each at least this many grains: a
#: worker costs about 1 s of CPU to start (Python, numpy and freud), which pays only behind a long
#: tessellation.
SLAB_MIN_GRAINS = 100_000
#: A worker tessellates its share in slabs of at most this many points, one after the other: freud's Voronoi
#: holds about 2 kB per cell (vertices and faces), so a slab costs at most ~0.6 GB.
SLAB_MAX_POINTS = 300_000
#: voro++ lines on stderr that only report its own memory growth (VOROPP_VERBOSE); workers drop them.
VOROPP_CHATTER = ("memory scaled up to",)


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
                  cylinder_planes: int = 5, workers: int | None = None):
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
    workers : int, optional
        Processes that tessellate slabs of the packing side by side (see :func:`voronoi_start`). Default: one
        per usable CPU, but at most one per ``SLAB_MIN_GRAINS`` (1e5) grains; 1 tessellates in this process.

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
    >>> bool(np.allclose(voronoi_cells(pk, workers=2)[0], vol, rtol=1e-12, atol=0))  # two slabs, two processes
    True
    """
    return voronoi_start(packing, bounds, mirror_depth, cylinder_planes, workers).result()


def voronoi_start(packing: Packing, bounds: Bounds | None = None, mirror_depth: float | None = None,
                  cylinder_planes: int = 5, workers: int | None = None) -> "VoronoiJob":
    """Start :func:`voronoi_cells`; ``.result()`` of the returned job gives its ``(volume, on_boundary,
    n_images)``.

    With one worker the cells are computed here, before this returns. With ``k > 1``, the packing is cut into
    slabs and ``k`` Python processes tessellate them while the caller goes on
    (:func:`~netheat.microstructure.structure` computes the bond order meanwhile); each process takes
    consecutive slabs of at most ``SLAB_MAX_POINTS`` points, one after the other, which bounds its memory.
    The slabs are cut across the padded axis (one without a period: a wall, a box face, a free surface or the
    cylinder) with the longest run of grains, at quantiles of the grain coordinate, so that they hold equal
    numbers of grains. Each slab keeps the points (grains and images) within the halo
    ``h = max(mirror_depth, MIRROR_DEPTH * largest diameter)`` beyond its cuts, the reach the mirror images
    already assume for the cells, and the exact float32 coordinates of the one-piece tessellation: its freud
    box differs only on the cut axis, shortened to the slab and halo plus one more ``h``, so no image across
    that period comes nearer than ``h`` to the slab's own grains. A fully periodic packing has no padded axis
    and is tessellated here in one piece, as is one whose slabs would be thinner than ``2 h``.

    Parameters
    ----------
    packing, bounds, mirror_depth, cylinder_planes
        As :func:`voronoi_cells`.
    workers : int, optional
        Worker processes; default one per usable CPU, at most one per ``SLAB_MIN_GRAINS`` grains; 1 computes
        the cells in this process.

    Returns
    -------
    VoronoiJob
        ``.result()`` waits and returns ``(volume, on_boundary, n_images)``; ``.workers`` and ``.slabs`` say
        how the work was cut.

    Examples
    --------
    >>> import netheat as nh
    >>> pk = nh.gallery.fcc((4, 4, 12), 1e-3, periodic=(True, True, False))  # 33 d tall: two slabs fit
    >>> job = voronoi_start(pk, workers=2)
    >>> vol, on_b, m = job.result()
    >>> job.workers, job.slabs, round(float(vol.sum() / pk.box.volume), 6)
    (2, 2, 1.0)
    """
    if bounds is None:
        bounds = container_bounds(packing)
    dmax = 2.0 * float(packing.radii.max())
    if mirror_depth is None:
        depth = MIRROR_DEPTH * dmax
    else:
        depth = positive("mirror_depth", mirror_depth)
    n = packing.n_grains
    if workers is None:
        k = max(1, min(usable_cpus(), n // SLAB_MIN_GRAINS))
    else:
        k = positive("workers", workers, integer=True)
    if not sys.executable:  # an embedded interpreter cannot start workers
        k = 1
    images, _ = mirror_images(packing.positions, bounds, depth, cylinder_planes, dmax)
    frame = freud_frame(packing, bounds, _image_reach(images, bounds) + PAD_GAP * 2.0 * float(packing.radii.mean()))
    pts = frame.to_freud(np.concatenate([packing.positions, images]))
    job = VoronoiJob(n, frame.scale ** 3, len(images))
    padded = [a for a in range(3) if not bounds.periodic[a]]
    pieces = -(-len(pts) // (k * SLAB_MAX_POINTS))
    slabs = _slabs(pts, n, frame.lengths, padded, max(depth, MIRROR_DEPTH * dmax) / frame.scale, k, pieces)
    if slabs is None:
        job._done.append((np.arange(n), tessellate(frame.params, pts, n, n)))
    else:
        for share in slabs:
            job._running.append(_SlabProcess(share))
    job.slabs = 1 if slabs is None else sum(len(share) for share in slabs)
    job.workers = 1 if slabs is None else len(slabs)
    return job


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the platform has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def _slabs(pts, n: int, lengths, padded, halo: float, k: int, pieces: int):
    """Cut ``pts`` (grains first, then images) across a padded axis into ``k`` shares of ``pieces``
    consecutive slabs each (fewer where slabs would be thinner than ``2 * halo``), or None for one piece.

    Each slab is ``(own, lengths, sub, n_real)``: the indices of its own grains, its freud box, its points
    (own grains, halo grains, then the images of both) and the number of grains among them.
    """
    if k < 2 or not padded:
        return None
    x = pts[:n]
    a = max(padded, key=lambda ax: float(x[:, ax].max()) - float(x[:, ax].min()))
    u = pts[:, a].astype(np.float64)
    fit = int((u[:n].max() - u[:n].min()) // (2.0 * halo))
    pieces = max(1, min(pieces, fit // k))
    k = min(k, fit)
    if k < 2:
        return None
    m = k * pieces
    edges = np.concatenate([[-np.inf], np.quantile(u[:n], np.arange(1, m) / m), [np.inf]])
    grain = np.arange(len(u)) < n
    slabs = []
    for j in range(m):
        lo, hi = edges[j], edges[j + 1]
        own = (u >= lo) & (u < hi)
        near = ((u >= lo - halo) & (u < lo)) | ((u >= hi) & (u < hi + halo))
        idx = np.concatenate([np.flatnonzero(own & grain), np.flatnonzero(near & grain),
                              np.flatnonzero((own | near) & ~grain)])
        n_own, n_real = int((own & grain).sum()), int(((own | near) & grain).sum())
        sub = pts[idx]
        box = np.array(lengths, dtype=np.float64)
        box[a] = min(box[a], float(sub[:, a].max()) - float(sub[:, a].min()) + halo)
        slabs.append((idx[:n_own], box, sub, n_real))
    return [slabs[w * pieces:(w + 1) * pieces] for w in range(k)]


class VoronoiJob:
    """Cells being computed by :func:`voronoi_start`; :meth:`result` collects them.

    Attributes
    ----------
    workers : int
        Processes tessellating (1: the cells were computed in this process).
    slabs : int
        Slabs the packing was cut into (1: one piece).
    slab_seconds : list of float
        Wall-clock seconds of each slab's tessellation in its worker, filled by :meth:`result`.
    """

    def __init__(self, n: int, scale3: float, n_images: int):
        self._n, self._scale3, self.n_images = n, scale3, n_images
        self._done, self._running = [], []
        self.workers = self.slabs = 1
        self.slab_seconds = []

    def result(self):
        """Wait for the workers; ``(volume [m^3], on_boundary, n_images)`` as :func:`voronoi_cells` returns."""
        try:
            while self._running:
                for own, cells, seconds in self._running.pop(0).wait():
                    self._done.append((own, cells))
                    self.slab_seconds.append(seconds)
        except BaseException:
            self.cancel()
            raise
        vol = np.empty(self._n)
        on_boundary = np.zeros(self._n, bool)
        for own, (v, b) in self._done:
            vol[own], on_boundary[own] = v, b
        return vol * self._scale3, on_boundary, self.n_images

    def cancel(self):
        """Stop the workers that are still running (after an error elsewhere) and remove their files."""
        while self._running:
            self._running.pop().cancel()


#: The slab worker: a script that imports numpy and freud, not netheat.
_WORKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_voro.py")


class _SlabProcess:
    """Slabs tessellated one after the other by the script ``_voro.py`` in a fresh Python process (not a fork:
    freud's TBB threads, numpy's BLAS threads and the caller's ``__main__`` stay out of it), data through .npy
    files in a private directory."""

    def __init__(self, share):
        self._dir = tempfile.TemporaryDirectory(prefix="netheat-voronoi-")
        self._owns, dirs = [], []
        for i, (own, lengths, sub, n_real) in enumerate(share):
            d = os.path.join(self._dir.name, str(i))
            os.mkdir(d)
            np.save(os.path.join(d, "points.npy"), sub)
            np.save(os.path.join(d, "meta.npy"), np.array([*lengths, len(own), n_real], dtype=np.float64))
            self._owns.append(own)
            dirs.append(d)
        # -P: the script's own directory (netheat/microstructure) stays off sys.path.
        self._proc = subprocess.Popen([sys.executable, "-P", _WORKER, *dirs], stdin=subprocess.DEVNULL,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def cancel(self):
        """Stop the worker (if still running) and remove its files."""
        if self._proc.poll() is None:
            self._proc.kill()
        self._proc.wait()
        self._proc.stderr.close()
        self._dir.cleanup()

    def wait(self):
        """``[(own, (volume, on_boundary), seconds)]`` per slab; relays the worker's stderr except voro++'s
        memory chatter."""
        try:
            _, err = self._proc.communicate()
            keep = "".join(line for line in err.decode(errors="replace").splitlines(keepends=True)
                           if not any(c in line for c in VOROPP_CHATTER))
            outs = [os.path.join(self._dir.name, str(i), "cells.npz") for i in range(len(self._owns))]
            if self._proc.returncode != 0 or not all(os.path.exists(o) for o in outs):
                raise NetheatError(f"a Voronoi slab worker failed (exit status {self._proc.returncode}):\n"
                                   f"{keep.strip()[-2000:]}\nPass workers=1 to tessellate in this process.")
            if keep:
                sys.stderr.write(keep)
            res = []
            for own, o in zip(self._owns, outs):
                with np.load(o) as f:
                    res.append((own, (f["volume"], f["on_boundary"]), float(f["seconds"])))
            return res
        finally:
            self._dir.cleanup()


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
