"""Grain-scale structure: bond order q6 and S6, Voronoi packing fraction phi_V, surface grains.

model.md section 10 (S1)-(S4) defines q6 and S6; section 9 (M27) defines phi_V. freud does the heavy lifting
(spherical harmonics in :class:`freud.order.Steinhardt`, Voronoi cells in :class:`freud.locality.Voronoi`);
this package supplies what freud lacks, one module per job:

* ``boundaries``: walls, box faces, free surfaces and the cylinder that close the cells; mirror images;
  the surface-grain rules (U11 of model.md: the paper does not define them).
* ``neighbors``: the 12 nearest neighbours in float64, periodic-aware (S2).
* ``bond_order``: q6 (freud's Steinhardt in float32 on scaled coordinates, or :func:`q6_numpy` in float64),
  the bond similarities and S6 (S3)-(S4), summed in float64 so that S6 of a perfect lattice is 12 to ~1e-10.
* ``voronoi``: cells bounded by the container, and the check that their volumes fill it; a large packing is
  tessellated in slabs by worker processes (:func:`voronoi_start`), exactly.
* ``_freud``: the scaled float32 frame freud computes in.
* ``_voro``: the freud loader (:func:`import_freud`) and one tessellation, free of netheat imports; run as a
  script, the slab worker.
* ``_compute``: the :class:`Structure` result and :func:`structure`, which runs the stages.

Per-grain tables and the JSON summary are written by :mod:`netheat.io.grains` (``st.write_csv(path)``).

Examples
--------
>>> import netheat as nh
>>> st = structure(nh.gallery.fcc((3, 3, 3), 1e-3))
>>> round(st.S6_mean, 6), round(st.phi_V_mean, 5), st.n_surface
(12.0, 0.74048, 0)
"""

from ._compute import Structure, structure
from ._freud import import_freud
from .bond_order import HARMONICS, L_DEGREE, M_VALUES, bond_order, bond_similarity, q6_freud, q6_numpy
from .boundaries import (FREE_SURFACE_GAP, FREE_SURFACE_MODES, MIRROR_DEPTH, SURFACE_RULES, Bounds,
                         container_bounds, mirror_images, surface_grains)
from .neighbors import N_NEIGHBORS, nearest_neighbors
from .voronoi import (CYLINDER_RTOL, SLAB_MAX_POINTS, SLAB_MIN_GRAINS, VOLUME_RTOL, VoronoiJob, VoronoiVolumeWarning,
                      check_volume, voronoi_cells, voronoi_start)

__all__ = ["structure", "Structure", "Bounds", "container_bounds", "mirror_images", "surface_grains",
           "nearest_neighbors", "bond_order", "bond_similarity", "q6_numpy", "q6_freud", "voronoi_cells",
           "voronoi_start", "VoronoiJob", "SLAB_MIN_GRAINS", "SLAB_MAX_POINTS",
           "check_volume", "import_freud", "VoronoiVolumeWarning", "M_VALUES", "L_DEGREE", "N_NEIGHBORS",
           "HARMONICS", "SURFACE_RULES", "FREE_SURFACE_MODES", "FREE_SURFACE_GAP", "MIRROR_DEPTH",
           "VOLUME_RTOL", "CYLINDER_RTOL"]
