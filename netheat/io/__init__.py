"""Readers and writers of packings and results.

``read_packing`` picks the reader from the extension or the first line: LAMMPS dumps and data files use
netheat's own float64 parsers, ``.npy`` files are netheat's binary rows (:mod:`netheat.io.npy`); anything else
goes through MDAnalysis (float32, with a warning).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ._common import atomic_write_bytes, atomic_write_text, check_writable, read_sidecar, sidecar_path, write_sidecar
from .lammps_data import read_data, write_data
from .lammps_dump import dump_frames, format_dump, read_dump, write_dump
from .mdanalysis import Float32Warning, read_mdanalysis
from .npy import read_npy, write_npy
from .._util import reuse_freed_memory

DUMP_EXT = (".dump", ".lammpstrj", ".lammpsdump")
DATA_EXT = (".data", ".lmp", ".lammps")
NPY_EXT = (".npy",)


def sniff_format(path) -> str:
    """'dump', 'data' or 'mdanalysis' for a file, from its extension or its first line."""
    p = Path(path)
    suf = p.suffix.lower()
    if suf in DUMP_EXT:
        return "dump"
    if suf in DATA_EXT:
        return "data"
    if suf in NPY_EXT:
        return "npy"
    try:
        with open(p) as fh:
            first = fh.readline()
            second = fh.readline() + fh.readline() + fh.readline()
    except FileNotFoundError:
        raise InputError("no such file", field="path", path=p) from None
    except (OSError, UnicodeDecodeError):
        return "mdanalysis"
    if first.startswith("ITEM:"):  # TIMESTEP, or UNITS / TIME with dump_modify units yes / time yes
        return "dump"
    if "atoms" in second and "LAMMPS" in first.upper():
        return "data"
    return "mdanalysis"


@reuse_freed_memory
def read_packing(path, format=None, frame=-1, max_overlap=None, sidecar=True, **kwargs):
    """Read a packing file.

    Parameters
    ----------
    path : str or Path
    format : {'dump', 'data', 'npy'} or an MDAnalysis format name, optional
        Default: from the extension or the first line.
    frame : int
        Dump frame (default the last).
    max_overlap : float, optional
        Overlap bound for :class:`~netheat.Packing` validation.
    sidecar : bool
        Use the JSON sidecar ``PATH.json`` of a LAMMPS dump or data file if there is one (default; it must
        describe this very file). ``False`` reads the file alone.
    **kwargs
        Passed to the MDAnalysis reader (``radius``, ``length_scale``, ``periodic``).

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> p = nh.write_packing(nh.gallery.simple_cubic((3, 3, 3), 1e-3), os.path.join(tempfile.mkdtemp(), "c.dump"))
    >>> nh.read_packing(p).n_grains
    27
    """
    fmt = format or sniff_format(path)
    if fmt == "dump":
        return read_dump(path, frame=frame, max_overlap=max_overlap, sidecar=sidecar)
    if fmt == "npy":
        return read_npy(path, max_overlap=max_overlap)
    if fmt == "data":
        return read_data(path, periodic=kwargs.pop("periodic", None), max_overlap=max_overlap, sidecar=sidecar)
    return read_mdanalysis(path, format=None if fmt == "mdanalysis" else fmt, max_overlap=max_overlap, **kwargs)


def write_packing(packing, path, overwrite=False, **kwargs):
    """Write a packing losslessly: a LAMMPS data file for .data/.lmp, netheat's binary rows for .npy (48 bytes per
    grain, read by row ranges on MPI ranks), otherwise a LAMMPS dump (%.17g).

    The container, walls and metadata go into the JSON sidecar ``PATH.json``. Writes are atomic and refuse to
    replace an existing file unless ``overwrite=True``.
    """
    if Path(path).suffix.lower() in DATA_EXT:
        return write_data(packing, path, overwrite=overwrite, **kwargs)
    if Path(path).suffix.lower() in NPY_EXT:
        return write_npy(packing, path, overwrite=overwrite, **kwargs)
    return write_dump(packing, path, overwrite=overwrite, **kwargs)


__all__ = ["read_packing", "write_packing", "read_dump", "write_dump", "read_data", "write_data", "read_npy", "write_npy",
           "read_mdanalysis", "dump_frames", "format_dump", "sniff_format", "sidecar_path", "read_sidecar",
           "write_sidecar", "atomic_write_text", "atomic_write_bytes", "check_writable", "Float32Warning"]
