"""netheat: effective thermal conductivity of granular media from grain-scale structure.

The pipeline follows the data: packing -> contact units -> conductances -> network -> solution -> keff and the
grain-scale picture (README "Layout"; the equations are in docs/model.md).

Examples
--------
>>> import netheat as nh
>>> pk = nh.gallery.simple_cubic((3, 3, 4), radius=1e-3, gap=-1e-7)
>>> res = nh.effective_conductivity(pk, nh.materials.GLASS, nh.Gas.helium(1e5, 300.0))
>>> res.keff_inflow > 0
True
"""

from . import gallery, io, materials, plot
from ._version import __version__
from .conductance import ContactModel
from .errors import InputError, NetheatError, SolverError
from .io import read_packing, write_packing
from .keff import KeffResult
from .materials import Gas, Solid
from .microstructure import Structure, structure
from .packing import Box, Cylinder, Packing, PlaneWall
from .periodic import PeriodicResult
from .pipeline import effective_conductivity, sweep
from .result import Result
from .sweeps import SweepResult

__all__ = ["effective_conductivity", "sweep", "SweepResult", "KeffResult", "PeriodicResult", "Result", "ContactModel", "Packing", "Box",
           "Cylinder", "PlaneWall", "read_packing", "write_packing", "Solid", "Gas", "materials", "gallery", "io",
           "plot", "structure", "Structure", "InputError", "SolverError", "NetheatError", "__version__"]
