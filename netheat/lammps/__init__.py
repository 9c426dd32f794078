"""Packings from LAMMPS: pour, vibrate and compress with the GRANULAR package (paper Sec. 4.1-4.2).

``netheat.lammps`` preloads ``libmpi.so.12`` from the mpich wheel, runs the parameterised scripts of
``lammps_inputs/`` with the log in a file, checkpoints long runs, and writes every result through
:func:`netheat.write_packing`. A softened Young's modulus buys time steps; the packing's metadata records it
(``E_sim``, ``nu_sim``) beside the real one (``E_real``, ``nu_real``) and the Hertz factor
``contact_radius_scale`` = (E*_sim / E*_real)^(1/3) by which a contact radius measured in the packing must be
multiplied at the same force.

Examples
--------
>>> from netheat.lammps import contact_radius_scale, reduced_modulus
>>> round(contact_radius_scale(reduced_modulus(63e6, 0.2), reduced_modulus(63e9, 0.2)), 6)
0.1
"""

from .protocols import (COMPRESS_SAFETY, COMPRESS_SOFTENING, DEFAULT_SOFTENING, SETTLE_TOL, Container,
                        GrainModel, PackResult, compress, pour, vibrate)
from .runner import Gathered, Lammps, LammpsError, inputs_dir, load_libmpi
from .sizes import SizeDistribution
from .stiffness import (RAYLEIGH_SAFETY, contact_radius_scale, hertz_contact_radius, hertz_force, rayleigh_time,
                        real_contact_radius, reduced_modulus, time_step)

__all__ = ["pour", "vibrate", "compress", "PackResult", "GrainModel", "Container", "SizeDistribution", "Lammps",
           "LammpsError", "Gathered", "load_libmpi", "inputs_dir", "contact_radius_scale", "real_contact_radius",
           "hertz_contact_radius", "hertz_force", "reduced_modulus", "rayleigh_time", "time_step",
           "RAYLEIGH_SAFETY", "DEFAULT_SOFTENING", "COMPRESS_SOFTENING", "COMPRESS_SAFETY", "SETTLE_TOL"]
