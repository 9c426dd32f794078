"""Packings from LAMMPS: pour, vibrate and compress with the GRANULAR package (paper Sec. 4.1-4.2).

``netheat.lammps`` runs the parameterised scripts of ``lammps_inputs/`` with the log in a file, checkpoints
long runs, and writes every result through :func:`netheat.write_packing`. A softened Young's modulus buys time
steps; the packing's metadata records it (``E_sim``, ``nu_sim``) beside the real one (``E_real``, ``nu_real``)
and the Hertz factor ``contact_radius_scale`` = (E*_sim / E*_real)^(1/3) by which a contact radius measured in
the packing must be multiplied at the same force. The metadata also records the whole solid
(:meth:`netheat.Solid.to_dict`, k(T) included), which ``vibrate`` and ``compress`` read back.

One module per job: :mod:`~netheat.lammps.pouring`, :mod:`~netheat.lammps.vibration` and
:mod:`~netheat.lammps.compression` hold one protocol each (named as nouns, so that ``netheat.lammps.pour`` is
only the function); :mod:`~netheat.lammps.session` the checkpointed run of one call and the ending all three
share (:class:`PackResult`); :mod:`~netheat.lammps.model` the :class:`GrainModel` and the stiffness record;
:mod:`~netheat.lammps.geometry` the :class:`Container`, LAMMPS's frame and the export to a Packing;
:mod:`~netheat.lammps.runner` the :class:`Lammps` instance; ``periodic_cell`` the isotropically pressed periodic
cell and ``heat`` LAMMPS's transient heat reference.

Importing ``netheat.lammps`` loads ``libmpi.so.12`` of the mpich wheel with ``RTLD_GLOBAL``
(:func:`load_libmpi`), so the ``lammps`` module itself works after it without ``LD_LIBRARY_PATH``:
``import netheat.lammps, lammps; lammps.lammps()``. If libmpi cannot be found the import still succeeds (the
rest of netheat does not need it), and creating a :class:`Lammps` raises a :class:`LammpsError` that says where
it looked. In a process started by Open MPI's ``mpiexec`` (the PETSc engine's), the import does not preload
(:func:`~netheat.lammps.runner.preload_skipped`); a :class:`Lammps` instance still loads libmpi when created.

Examples
--------
>>> from netheat.lammps import contact_radius_scale, reduced_modulus
>>> round(contact_radius_scale(reduced_modulus(63e6, 0.2), reduced_modulus(63e9, 0.2)), 6)
0.1
"""

from ..hertz import contact_radius_scale, real_contact_radius, reduced_modulus
from .compression import COMPRESS_SAFETY, COMPRESS_SOFTENING, compress
from .geometry import Container
from .model import DEFAULT_SOFTENING, GrainModel
from .pouring import pour
from .runner import Gathered, Lammps, LammpsError, inputs_dir, load_libmpi, preload_libmpi
from .session import CHECKPOINT_SECONDS, SETTLE_TOL, PackResult
from .sizes import SizeDistribution
from .stiffness import RAYLEIGH_SAFETY, hertz_contact_radius, hertz_force, rayleigh_time, time_step
from .vibration import settle, vibrate

# liblammps.so needs libmpi.so.12 already loaded: the lammps module works once netheat.lammps is imported.
preload_libmpi()

__all__ = ["pour", "vibrate", "settle", "compress", "PackResult", "GrainModel", "Container", "SizeDistribution", "Lammps",
           "LammpsError", "Gathered", "load_libmpi", "inputs_dir", "contact_radius_scale", "real_contact_radius",
           "hertz_contact_radius", "hertz_force", "reduced_modulus", "rayleigh_time", "time_step",
           "RAYLEIGH_SAFETY", "DEFAULT_SOFTENING", "COMPRESS_SOFTENING", "COMPRESS_SAFETY", "SETTLE_TOL",
           "CHECKPOINT_SECONDS"]
