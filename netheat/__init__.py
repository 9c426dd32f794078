"""netheat: effective thermal conductivity of granular media from grain-scale structure.

The pipeline follows the data: packing -> units -> conductances -> network -> solution -> analysis.

Examples
--------
>>> import netheat as nh
>>> pk = nh.gallery.simple_cubic((3, 3, 4), radius=1e-3, gap=-1e-7)
>>> res = nh.effective_conductivity(pk, nh.materials.GLASS, nh.Gas.helium(1e5, 300.0))
>>> res.keff_inflow > 0
True
"""

from . import gallery, io, materials, plot
from .analysis import KeffResult, effective_conductivity
from .conductance import ContactModel
from .errors import InputError, NetheatError, SolverError
from .io import read_packing, write_packing
from .materials import Gas, Solid
from .packing import Box, Cylinder, Packing, PlaneWall
from .structure import Structure, structure  # noqa: E402  (nh.structure is the function)

__version__ = "0.1.0"

__all__ = ["effective_conductivity", "KeffResult", "ContactModel", "Packing", "Box", "Cylinder", "PlaneWall", "read_packing", "write_packing", "Solid", "Gas",
           "materials", "gallery", "io", "plot", "structure", "Structure", "InputError", "SolverError", "NetheatError"]
