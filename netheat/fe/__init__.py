"""Continuum checks of the contact-network model: finite elements (scikit-fem, meshes from gmsh).

- :func:`contact_unit` / :class:`ContactUnitFE`: the paper's axisymmetric contact unit (Sec. 2.4, Fig. 3;
  model.md (M22)) and the grain-wall unit, with alpha recomputed by [2-13];
- :func:`lattice_keff`: k_eff / k_g of an infinite lattice of spheres with flat contacts, from its symmetry cell;
- :func:`richardson`: observed order and extrapolated value of a refinement sequence.

scikit-fem and gmsh are optional: ``import netheat`` works without them, and the first call here that needs them
raises an ImportError naming ``pip install netheat[fe]``. See docs/fe.md.
"""

from ._backend import FE_EXTRA
from .convergence import Richardson, richardson
from .lattice import LATTICES, LatticeCell, lattice_cell, lattice_keff, prism_keff
from .unit import ContactUnitFE, UnitMeshOptions, UnitResult, alpha_from_heat, bob_unit_heat, contact_unit

__all__ = ["FE_EXTRA", "Richardson", "richardson", "LATTICES", "LatticeCell", "lattice_cell", "lattice_keff",
           "prism_keff", "ContactUnitFE", "UnitMeshOptions", "UnitResult", "alpha_from_heat", "bob_unit_heat",
           "contact_unit"]
