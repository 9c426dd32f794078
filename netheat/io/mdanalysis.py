"""Other packing formats through MDAnalysis (XYZ, PDB, GRO, ...).

MDAnalysis holds coordinates in float32, which loses Hertzian overlaps of ~1e-8 m on millimetre grains, so
every read through it warns. Use LAMMPS dumps or data files (netheat's own float64 parsers) for contact
geometry that matters.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import InputError
from ..packing import Box, Packing


class Float32Warning(UserWarning):
    """Coordinates came through a float32 reader."""


def read_mdanalysis(path, format=None, radius=None, length_scale=1.0, periodic=None, max_overlap=None) -> Packing:
    """Read a packing through MDAnalysis (float32 coordinates; warns).

    Parameters
    ----------
    path : str or Path
    format : str, optional
        MDAnalysis format name (default: from the file extension).
    radius : float or (N,) array, optional
        Grain radii [m] if the file carries none (MDAnalysis' ``radii`` topology attribute is used otherwise).
    length_scale : float
        Metres per file length unit (MDAnalysis reports lengths in its own unit, usually Angstrom;
        set 1e-10 for atomistic files, 1.0 if the file's numbers are metres).
    periodic : (3,) bools, optional
        Periodic axes (default: periodic where the file gives a box, else none).
    """
    try:
        import MDAnalysis as mda
    except ImportError:  # pragma: no cover
        raise InputError("MDAnalysis is not installed; pip install MDAnalysis", field="format", path=path) from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            u = mda.Universe(str(path), format=format) if format else mda.Universe(str(path))
        except FileNotFoundError:
            raise InputError("no such file", field="path", path=path) from None
        except Exception as exc:  # MDAnalysis raises many types for unknown or broken files
            raise InputError(f"MDAnalysis cannot read this file ({type(exc).__name__}: {exc}); supported here: "
                             "LAMMPS dump (.dump, .lammpstrj), LAMMPS data (.data) and MDAnalysis formats",
                             field="format", path=path) from None
    warnings.warn(f"{path}: read through MDAnalysis, which stores coordinates as float32 (~7 digits); contact "
                  "overlaps below ~1e-7 of the box size are lost. Prefer a LAMMPS dump for contact geometry.",
                  Float32Warning, stacklevel=2)
    atoms = u.atoms
    pos = atoms.positions.astype(np.float64) * float(length_scale)
    if radius is not None:
        rad = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(atoms),)).copy()
    elif hasattr(atoms, "radii"):
        rad = np.asarray(atoms.radii, dtype=np.float64) * float(length_scale)
    else:
        raise InputError("the file holds no grain radii; pass radius=... (CLI: --radius)", field="radius",
                         path=path)
    ids = np.asarray(atoms.ids, dtype=np.int64) if hasattr(atoms, "ids") else None
    dims = u.dimensions
    if dims is not None and np.all(np.asarray(dims[:3]) > 0):
        if not np.allclose(dims[3:], 90.0):
            raise InputError(f"only orthogonal boxes are supported, got angles {dims[3:].tolist()}",
                             field="dimensions", path=path)
        lo = np.zeros(3)
        hi = np.asarray(dims[:3], dtype=np.float64) * float(length_scale)
        box = Box(lo, hi, periodic if periodic is not None else (True, True, True))
    else:
        box = None
        if periodic is not None and any(periodic):
            raise InputError("periodic axes need a box, and the file gives none", field="periodic", path=path)
    kw = {} if max_overlap is None else {"max_overlap": max_overlap}
    return Packing(pos, rad, box=box, ids=ids, source=str(path), metadata={"reader": "MDAnalysis (float32)"}, **kw)
