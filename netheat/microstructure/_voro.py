"""freud without netheat: the freud loader and one Voronoi tessellation, importable on their own.

Run as a script (``python -P _voro.py DIR [DIR ...]``) this is the Voronoi slab worker of
:func:`~netheat.microstructure.voronoi.voronoi_start`: for each DIR it reads ``points.npy`` and ``meta.npy``,
tessellates and writes ``cells.npz``. It imports nothing from netheat, so that a worker starts with numpy
and freud alone.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

#: Voronoi faces smaller than this [mean diameter^2] are rounding noise, not contacts with a boundary.
MIN_FACE_AREA = 1e-6


def import_freud():
    """Import freud so that its voro++ cannot be interposed by another copy in the process.

    LAMMPS's library (VORONOI package) exports its own voro++ and is opened with RTLD_GLOBAL by the lammps
    module; a freud loaded after it would bind its voro++ calls to LAMMPS's copy and crash in Voronoi. Loading
    freud's extensions with RTLD_DEEPBIND makes them prefer their own symbols, whatever was loaded first.
    netheat.lammps also imports freud before it creates a LAMMPS instance.
    """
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


def tessellate(lengths, pts, n_own: int, n_real: int):
    """freud's Voronoi of ``pts`` (float32, freud units) in the periodic box ``lengths`` (Lx, Ly, Lz, and
    optionally freud's tilt factors xy, xz, yz).

    Returns the cell volumes [freud units^3] of the first ``n_own`` points, and whether each of those cells has
    a face larger than ``MIN_FACE_AREA`` on a point from index ``n_real`` on (a mirror image).

    Examples
    --------
    >>> import numpy as np
    >>> g = np.arange(4, dtype=np.float32) - 1.5
    >>> pts = np.stack(np.meshgrid(g, g, g), -1).reshape(-1, 3)
    >>> vol, on_b = tessellate([4.0, 4.0, 4.0], pts, 64, 64)
    >>> round(float(vol.sum()), 9), bool(on_b.any())
    (64.0, False)
    """
    freud = import_freud()
    vor = freud.locality.Voronoi()
    vor.compute((freud.box.Box(*[float(v) for v in lengths]), pts))
    vol = np.asarray(vor.volumes, dtype=np.float64)[:n_own].copy()
    on_boundary = np.zeros(n_own, bool)
    if n_real < len(pts):
        nl = vor.nlist
        qi, pj, area = nl.query_point_indices, nl.point_indices, nl.weights
        hit = (qi < n_own) & (pj >= n_real) & (area > MIN_FACE_AREA)
        on_boundary[qi[hit]] = True
    return vol, on_boundary


def main(directories) -> int:
    """The slab worker: for each directory, tessellate its points.npy (box and counts in meta.npy) and write
    cells.npz there, one directory after the other."""
    for d in directories:
        pts = np.load(os.path.join(d, "points.npy"))
        meta = np.load(os.path.join(d, "meta.npy"))
        t0 = time.perf_counter()
        vol, on_boundary = tessellate(meta[:3], pts, int(meta[3]), int(meta[4]))
        seconds = time.perf_counter() - t0
        tmp = os.path.join(d, "cells.tmp.npz")
        np.savez(tmp, volume=vol, on_boundary=on_boundary, seconds=seconds)
        os.replace(tmp, os.path.join(d, "cells.npz"))
    return 0


if __name__ == "__main__":
    # freud imports matplotlib for freud.plot when it finds it (about half of its import time); a worker never
    # plots, and find_spec reports a module set to None in sys.modules as absent.
    sys.modules.setdefault("matplotlib", None)
    import_freud()
    sys.exit(main(sys.argv[1:]))
