"""The walled steady solve on PETSc over MPI ranks: one block of grains per rank (``netheat keff --engine petsc``).

Each rank reads its part of the packing file (:func:`read_piece`; a LAMMPS dump in 1/size parts, see
:mod:`netheat.io.dump_parts`, or a ``.npy`` by row ranges, :mod:`netheat.io.npy`), keeps the grains of its block
plus a halo of width (2 r_max)(1 + eta) (:class:`Piece`), finds the contact units of those grains with netheat's
own :func:`~netheat.contact_units.find_units` and :func:`~netheat.conductance.conductances`, and fills its own rows
of one PETSc MPIAIJ matrix: the system A theta = g_hot of :func:`netheat.keff.walled_from_units`, with the
Dirichlet walls on the right-hand side as :func:`netheat.network.assemble` puts them. CG with hypre BoomerAMG (or
GAMG, or Jacobi) solves it. docs/petsc.md describes the decomposition, the measurements and what is not done yet.

Decomposition (:class:`Grid`, :func:`choose_grid`): the ranks form a px x py x pz grid, slabs along the heat axis
unless the bed is better cut otherwise; each cut axis is cut at equal-count coordinates (:func:`slab_cuts`: cut k
is the ceil(k N / p)-th smallest coordinate). Rows are numbered rank by rank, and within a rank in file order,
so each rank owns a contiguous block of rows: the matrix is the serial one with its rows and columns permuted. A
unit belongs to the rank owning its lower-index grain (in file order), a wall unit to its grain's owner, so each
unit is counted once; a rank also finds the units of its grains owned by its neighbours, because a row needs them.
Floating clusters (grains joined to neither wall) are found from each rank's local connected components, merged on
rank 0 through the labels of the halo grains. Nothing with one entry per grain or unit is gathered on one rank.

petsc4py and mpi4py are imported inside the functions that need them: importing this module needs neither.
"""

from __future__ import annotations

import contextlib
import dataclasses
import re
import resource
import time
import types
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ._mpi import PeerError, RankError, SelfComm, allreduce, collective
from ._util import reuse_freed_memory
from .conductance import ALPHA_LAMBDA_RANGE, AlphaRangeWarning, ContactModel, Conductances, conductances
from .contact_units import COLD, ETA, HOT, ThermalWalls, Units, find_units, thermal_walls
from .errors import InputError, SolverError, format_ids
from .hertz import hertz_radius_scale, sim_modulus
from .io import read_packing, sniff_format
from .io._common import grain_lines
from .io.dump_parts import read_dump_part
from .io.npy import read_npy_part
from .keff import (DEFAULT_TOL, bin_sums, check_delta_T, fit_bin_sums, gradient_bins, linear_start, unit_heat,
                   walled_summary_head)
from .materials import Gas, Mixture, Solid
from .packing import MAX_COORDINATE, Packing, axis_index
from .pathways import pathway_shares
from .radiation import damkoehler_kr, grain_emissivity, has_emissivity, warn_if_radiation_matters
from .result import Result

#: The serial solver names and the PETSc preconditioner each maps to (always with CG): BoomerAMG is classical
#: (Ruge-Stuben) AMG, GAMG smoothed aggregation.
PRECONDITIONERS = {"auto": "hypre", "rs": "hypre", "sa": "gamg", "jacobi-cg": "jacobi"}

#: BoomerAMG options set unless PETSC_OPTIONS names them: HMIS coarsening and extended+i interpolation truncated to
#: 4 entries per row with strength threshold 0.5, and one level of aggressive coarsening: the hypre manual's
#: advice for 3-D diffusion problems. On a 968000-grain bed against PETSc's defaults (Falgout coarsening,
#: classical interpolation, threshold 0.25), the first four took a 2-rank set-up from 9.7 s to 3.2 s and the
#: solve from 4.3 s to 1.5 s (6 CG iterations instead of 5). Aggressive coarsening then took the set-up from
#: 3.5 s to 1.5 s (2 ranks) and from 5.2 s to 2.2 s (1 rank), with 11 iterations at the same solve time and 5-7 %
#: less memory.
HYPRE_OPTIONS = {"pc_hypre_boomeramg_coarsen_type": "HMIS", "pc_hypre_boomeramg_interp_type": "ext+i",
                 "pc_hypre_boomeramg_strong_threshold": "0.5", "pc_hypre_boomeramg_P_max": "4",
                 "pc_hypre_boomeramg_agg_nl": "1"}

#: Accepted true relative residual, in units of tol (the serial AMG solvers' slack, netheat.solvers).
RESIDUAL_SLACK = 10.0

INSTALL_HINT = ("the PETSc engine needs petsc4py and mpi4py built against one MPI (docs/petsc.md: apt-get install "
                "petsc-dev, then pip install petsc4py==<its version> mpi4py with PETSC_DIR set; .ci/petsc does it)")


# ------------------------------------------------------------------------------------------ decomposition
def halo_width(r_max: float, eta: float = ETA) -> float:
    """(2 r_max)(1 + eta) [m], with a relative margin of 1e-9: a unit joins centres at most
    r_i + r_j + eta r_ij <= (2 + eta) r_max apart, so every partner of a grain lies within this of it.

    Examples
    --------
    >>> round(halo_width(1e-3) / 1e-3, 6)
    3.0
    """
    return 2.0 * float(r_max) * (1.0 + float(eta)) * (1.0 + 1e-9)


def _key(x) -> int:
    """An integer that orders float64 values as the floats (the bits, with negatives mirrored)."""
    b = int(np.float64(x).view(np.int64))
    return b if b >= 0 else -(b & 0x7FFF_FFFF_FFFF_FFFF)


def _value(k: int) -> float:
    b = k if k >= 0 else (-k) | -(1 << 63)
    return float(np.int64(b).view(np.float64))


def kth_smallest(comm, values, ranks) -> np.ndarray:
    """The ranks[k]-th smallest (1-based) of the values of all ranks, exactly, each rank passing its own: a
    bisection over the float64 values by their bits, about 64 reductions of len(ranks) counts, no gathering.

    Examples
    --------
    >>> kth_smallest(SelfComm(), np.array([0.3, -0.1, 0.2, 0.4]), [1, 3]).tolist()
    [-0.1, 0.3]
    """
    v = np.sort(np.asarray(values, np.float64))
    t = np.asarray(ranks, np.int64)
    lo = allreduce(comm, float(v[0]) if v.size else np.inf, "min")
    hi = allreduce(comm, float(v[-1]) if v.size else -np.inf, "max")
    a = [_key(lo) - 1] * t.size  # count(v <= value(a)) < t <= count(v <= value(b))
    b = [_key(hi)] * t.size
    while any(bk - ak > 1 for ak, bk in zip(a, b)):
        mid = [ak + (bk - ak) // 2 for ak, bk in zip(a, b)]
        c = allreduce(comm, np.searchsorted(v, [_value(m) for m in mid], side="right").astype(np.int64))
        for k in range(t.size):
            if c[k] >= t[k]:
                b[k] = mid[k]
            else:
                a[k] = mid[k]
    return np.array([_value(k) for k in b])


def distributed_median(comm, values):
    """np.median of the values of all ranks (each passes its own; None when there are none).

    Examples
    --------
    >>> distributed_median(SelfComm(), np.array([4.0, 1.0, 3.0, 2.0]))
    2.5
    """
    n = int(allreduce(comm, int(np.size(values))))
    if n == 0:
        return None
    m = kth_smallest(comm, values, [(n - 1) // 2 + 1, n // 2 + 1])
    return float(np.mean(m))


def slab_cuts(comm, z, size: int | None = None) -> np.ndarray:
    """The (size - 1) coordinates that cut the grains into slabs of equal count along an axis.

    Each rank passes the coordinates of its own share of the grains (every grain on exactly one rank, in any
    order). Cut k is the ceil(k N / size)-th smallest coordinate (:func:`kth_smallest`): rank r then owns the
    grains with cuts[r - 1] < z <= cuts[r] (:func:`slab_owner`), N / size of them up to ties at a cut.

    Examples
    --------
    >>> slab_cuts(SelfComm(), np.array([0.3, 0.1, 0.2, 0.4]), 2).tolist()
    [0.2]
    """
    size = comm.size if size is None else int(size)
    z = np.asarray(z, np.float64)
    z = z[np.isfinite(z)]
    n = int(allreduce(comm, int(z.size)))
    if size <= 1 or n == 0:
        return np.zeros(0)
    return kth_smallest(comm, z, [(k * n + size - 1) // size for k in range(1, size)])


def slab_owner(cuts, z) -> np.ndarray:
    """The block along one axis holding each coordinate: k with cuts[k - 1] < z <= cuts[k]; NaN goes to block 0
    (rank 0 then reports it).

    Examples
    --------
    >>> slab_owner([0.2, 0.5], [0.1, 0.2, 0.3, 0.9, np.nan]).tolist()
    [0, 0, 1, 2, 0]
    """
    z = np.asarray(z, np.float64)
    return np.where(np.isnan(z), 0, np.searchsorted(cuts, z, side="left")).astype(np.int64)


def _halo_cost(shape, lengths, periodic, halo) -> float:
    """Halo grains per owned grain of a grid of blocks (a homogeneous bed): each cut axis adds 2 h p / L (periodic)
    or 2 h (p - 1) / L (walled: the end blocks have one neighbour); products of the terms add the edges."""
    f = 1.0
    for p, L, per in zip(shape, lengths, periodic):
        f *= 1.0 + (2.0 * halo * (p if per else p - 1) / L if p > 1 else 0.0)
    return f - 1.0


def choose_grid(size: int, lengths, periodic, heat_axis: int, halo: float) -> tuple:
    """The (px, py, pz) grid of ``size`` ranks with the smallest halo (:func:`_halo_cost`) over a box of edge
    ``lengths`` [m]; a periodic axis is cut only into blocks at least 2.5 halos wide (its halo then reaches one
    block each side). Ties go to the most blocks along the heat axis (slabs).

    Examples
    --------
    >>> choose_grid(4, [0.1, 0.1, 0.01], (True, True, False), 2, 0.003)   # a thin bed: cut across the plane
    (1, 4, 1)
    >>> choose_grid(16, [0.1, 0.1, 0.01], (True, True, False), 2, 0.003)
    (4, 4, 1)
    >>> choose_grid(2, [0.1, 0.1, 0.1], (True, True, False), 2, 0.003)    # a cube: slabs along the heat axis
    (1, 1, 2)
    """
    best = None
    for px in range(1, size + 1):
        if size % px:
            continue
        for py in range(1, size // px + 1):
            if (size // px) % py:
                continue
            shape = (px, py, size // px // py)
            if any(per and p > 1 and L / p < 2.5 * halo for p, L, per in zip(shape, lengths, periodic)):
                continue
            key = (round(_halo_cost(shape, lengths, periodic, halo), 12), -shape[heat_axis])
            if best is None or key < best[0]:
                best = (key, shape)
    if best is None:
        raise InputError(f"no grid of {size} ranks fits this bed (periodic axes need blocks at least 2.5 halos "
                         f"= {2.5 * halo:.4g} m wide): run on fewer ranks", field="ranks", value=size)
    return best[1]


@dataclass(frozen=True, eq=False)
class Grid:
    """The ranks as a px x py x pz grid of blocks: each axis cut at equal-count coordinates of the grains.

    Rank (ix * py + iy) * pz + iz owns the grains with cuts[a][i_a - 1] < x_a <= cuts[a][i_a] on every axis a.
    ``shape`` (1, 1, size) with the heat axis z are slabs. On a periodic axis coordinates are taken in [lo, hi)
    and the blocks at both ends are neighbours.

    Examples
    --------
    >>> g = Grid((2, 1, 1), (np.array([0.5]), np.zeros(0), np.zeros(0)), (True, False, False), np.zeros(3),
    ...          np.ones(3))
    >>> g.owner([[0.2, 0.5, 0.5], [0.7, 0.5, 0.5]]).tolist()
    [0, 1]
    >>> row, rank = g.destinations([[0.05, 0.5, 0.5]], halo=0.1)   # near x = 0: in block 1's halo too (periodic)
    >>> rank.tolist()
    [1, 0]
    """

    shape: tuple
    cuts: tuple
    periodic: tuple
    lo: np.ndarray
    hi: np.ndarray

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def _wrap(self, x, a: int):
        """Coordinates outside [lo, hi) of a periodic axis wrapped into it exactly as :class:`Packing` wraps
        them (the ones inside are left as they are: a rewrap would move them by a rounding)."""
        if not self.periodic[a]:
            return x
        x = np.asarray(x, np.float64)
        lo, hi = self.lo[a], self.hi[a]
        out = (x < lo) | (x >= hi)
        if not np.any(out):
            return x
        w = x.copy()
        w[out] = lo + np.mod(x[out] - lo, hi - lo)
        w[out & (w >= hi)] = lo
        return w

    def owner(self, positions) -> np.ndarray:
        """The rank owning each position."""
        pos = np.asarray(positions, np.float64).reshape(-1, 3)
        r = np.zeros(pos.shape[0], np.int64)
        for a in range(3):
            r = r * self.shape[a] + slab_owner(self.cuts[a], self._wrap(pos[:, a], a))
        return r

    def reach(self, positions, halo: float):
        """(first block, number of blocks) per axis, (n, 3) each: the blocks holding a grain in their halo; on a
        periodic axis they run on modulo the block count."""
        pos = np.asarray(positions, np.float64).reshape(-1, 3)
        first = np.zeros(pos.shape, np.int64)
        count = np.ones(pos.shape, np.int64)
        for a, p in enumerate(self.shape):
            if p == 1:
                continue
            s = slab_owner(self.cuts[a], self._wrap(pos[:, a] - halo, a))
            e = slab_owner(self.cuts[a], self._wrap(pos[:, a] + halo, a))
            first[:, a] = s
            count[:, a] = (e - s) % p + 1 if self.periodic[a] else e - s + 1
        return first, count

    def destinations(self, positions, halo: float):
        """(row, rank): every (grain, rank) pair such that the grain lies in the rank's block or halo."""
        first, count = self.reach(positions, halo)
        total = np.prod(count, axis=1)
        row = np.repeat(np.arange(total.size), total)
        t = np.arange(row.size) - np.repeat(np.cumsum(total) - total, total)
        cy, cz = count[row, 1], count[row, 2]
        steps = (t // (cy * cz), (t // cz) % cy, t % cz)
        rank = np.zeros(row.size, np.int64)
        for a in range(3):
            b = first[row, a] + steps[a]
            rank = rank * self.shape[a] + (b % self.shape[a] if self.periodic[a] else b)
        return row, rank

    def check(self, halo: float, path=None):
        """A periodic axis must be cut into blocks wider than two halos (a halo then reaches one block each side)."""
        for a, p in enumerate(self.shape):
            if self.periodic[a] and p > 1:
                edges = np.concatenate([[self.lo[a]], self.cuts[a], [self.hi[a]]])
                w = np.diff(edges)
                w[0] += w[-1]  # the first and last blocks join across the period
                if float(w[:-1].min()) <= 2.0 * halo:
                    raise InputError(f"{p} blocks along the periodic axis {'xyz'[a]} are narrower than two halos "
                                     f"({2.0 * halo:.4g} m): use fewer ranks along it (--grid)", field="grid",
                                     value="x".join(map(str, self.shape)), path=path)

    def describe(self) -> str:
        return "x".join(map(str, self.shape))


def make_grid(comm, positions, box, heat_axis: int, halo: float, shape=None, lengths=None) -> Grid:
    """The :class:`Grid` of ``comm``'s ranks: ``shape`` (px, py, pz), or the one :func:`choose_grid` picks; the
    cuts of each axis from the coordinates each rank passes (its own share of the grains, periodic coordinates in
    the box).

    Examples
    --------
    >>> import netheat as nh
    >>> pk = nh.gallery.simple_cubic((2, 2, 6), radius=1e-3)
    >>> make_grid(SelfComm(), pk.positions, pk.box, 2, halo_width(1e-3)).describe()
    '1x1x1'
    """
    size = comm.size
    lengths = box.lengths if lengths is None else lengths
    if shape is None:
        shape = choose_grid(size, lengths, box.periodic, heat_axis, halo)
    shape = tuple(int(p) for p in shape)
    if len(shape) != 3 or any(p < 1 for p in shape) or int(np.prod(shape)) != size:
        raise InputError(f"grid {shape} does not have {size} ranks: give px x py x pz with px py pz = {size}",
                         field="grid", value="x".join(map(str, shape)))
    pos = np.asarray(positions, np.float64).reshape(-1, 3)
    g0 = Grid(shape, (np.zeros(0),) * 3, tuple(box.periodic), np.asarray(box.lo, float), np.asarray(box.hi, float))
    cuts = tuple(slab_cuts(comm, g0._wrap(pos[:, a], a), shape[a]) for a in range(3))
    return dataclasses.replace(g0, cuts=cuts)


@dataclass(frozen=True, eq=False)
class Piece:
    """One rank's share of a packing: the grains of its slab along the heat axis and the halo around it.

    Attributes
    ----------
    packing : Packing
        The owned and halo grains, in file order, in the whole packing's box and container, with its walls and
        metadata (a Packing of their own, validated).
    glob : (n,) int64
        File-order index of each grain of ``packing`` in the whole packing (sorted).
    owner : (n,) int64
        Rank owning each grain.
    grid : Grid
        The blocks of the ranks (slabs along the heat axis unless the bed is better cut otherwise).
    halo : float
        Halo width [m] (:func:`halo_width`).
    axis, rank, n_grains
        Heat axis, this rank, grains of the whole packing.
    radius_range : (float, float)
        Smallest and largest radius of the whole packing [m].
    bytes_read : int
        Bytes of the file's atom table this rank parsed (0: the file was read whole).
    """

    packing: Packing
    glob: np.ndarray
    owner: np.ndarray
    grid: Grid
    halo: float
    axis: int
    rank: int
    n_grains: int
    radius_range: tuple
    bytes_read: int = 0

    @property
    def is_owned(self) -> np.ndarray:
        return self.owner == self.rank

    @property
    def n_owned(self) -> int:
        return int(np.count_nonzero(self.is_owned))

    def describe(self) -> str:
        """The whole packing's ``repr``, from this piece and the global figures."""
        pk = self.packing
        kind = "cylinder" if pk.container is not None else "box"
        per = "".join("p" if p else "f" for p in pk.box.periodic)
        return (f"Packing(n_grains={self.n_grains}, container={kind}, periodic={per}, walls={len(pk.walls)}, "
                f"r=[{self.radius_range[0]:.4g}, {self.radius_range[1]:.4g}] m)")


def _check_ranks(size: int, n: int, path=None):
    if size > n:
        raise InputError(f"{size} ranks for {n} grains: run on at most {n} ranks", field="ranks", value=size,
                         path=path)


def _check_heat_axis(box, a: int, path):
    if box.periodic[a]:  # the message of netheat.contact_units.thermal_walls
        raise InputError(f"the heat axis {'xyz'[a]} is periodic; hot and cold walls need a non-periodic axis "
                         "(use --walls none for a fully periodic cell)", field="axis", value="xyz"[a], path=path)


def piece_from_packing(comm, packing: Packing, axis="z", grid=None) -> Piece:
    """This rank's :class:`Piece` of a packing that every rank holds whole (read from a file that is not a
    LAMMPS dump, or made in Python). Rank r passes rows [r N / size, (r + 1) N / size) to :func:`slab_cuts`;
    ``grid`` (px, py, pz) as in :func:`read_piece`.

    Examples
    --------
    >>> import netheat as nh
    >>> pc = piece_from_packing(SelfComm(), nh.gallery.simple_cubic((2, 2, 6), radius=1e-3, gap=1e-6))
    >>> pc.n_owned, pc.n_grains, round(pc.halo / 1e-3, 6), pc.grid.describe()
    (24, 24, 3.0, '1x1x1')
    """
    a = axis_index(axis)
    n, rank, size = packing.n_grains, comm.rank, comm.size
    _check_ranks(size, n, packing.source)
    _check_heat_axis(packing.box, a, packing.source)
    _check_orthogonal(packing.box, size, packing.source)
    halo = halo_width(packing.radii.max())
    g = make_grid(comm, packing.positions[rank * n // size:(rank + 1) * n // size], packing.box, a, halo,
                  _grid_shape(grid), _bed_lengths(packing.box, packing.container))
    g.check(halo, packing.source)
    row, dest = g.destinations(packing.positions, halo)
    glob = np.unique(row[dest == rank])
    if glob.size == n:
        local = packing
    else:
        local = Packing(packing.positions[glob], packing.radii[glob], box=packing.box, ids=packing.ids[glob],
                        container=packing.container, walls=packing.walls, types=packing.types[glob],
                        metadata=packing.metadata, max_overlap=packing.max_overlap, source=packing.source)
    return Piece(local, glob, g.owner(packing.positions[glob]), g, halo, a, rank, n,
                 (float(packing.radii.min()), float(packing.radii.max())))


def _grid_shape(grid):
    """(px, py, pz) from None (choose), a tuple, or text such as '2x2x1'."""
    if grid is None or isinstance(grid, tuple):
        return grid
    try:
        shape = tuple(int(v) for v in str(grid).lower().split("x"))
    except ValueError:
        shape = ()
    if len(shape) != 3:
        raise InputError(f"grid must be PXxPYxPZ, e.g. 2x2x1, got {grid!r}", field="grid", value=str(grid))
    return shape


def _bed_lengths(box, container):
    """The bed's extent on each axis [m]: the box, or the cylinder's diameter across its axis."""
    L = np.array(box.lengths, float)
    if container is not None:
        for a in container.plane_axes:
            L[a] = min(L[a], 2.0 * container.radius)
    return L


def _check_orthogonal(box, size: int, path):
    if box.triclinic and size > 1:
        raise InputError("--engine petsc does not cut tilted (triclinic) boxes yet; use the serial engine",
                         field="BOX BOUNDS", value="triclinic", path=path)


def _file_lines(part, ids, line_of_row):
    """:func:`netheat.io._common.grain_lines` for a part with file lines (a text dump); nothing for a binary one."""
    if part.lines is None:
        return contextlib.nullcontext()
    return grain_lines(ids, line_of_row, part.path, part.atoms_line)


def _duplicate_ids(comm, part, path):
    """The serial reader's duplicate-id error, over all ranks: each id is checked on rank id % size."""
    size = comm.size
    dest = part.ids % size
    order = np.argsort(dest, kind="stable")
    cuts = np.searchsorted(dest[order], np.arange(size + 1))
    lines = part.line_numbers()
    got = comm.alltoall([(part.ids[order[cuts[r]:cuts[r + 1]]], lines[order[cuts[r]:cuts[r + 1]]])
                         for r in range(size)])
    ids = np.concatenate([g[0] for g in got])
    lines = np.concatenate([g[1] for g in got])
    uniq, counts = np.unique(ids, return_counts=True)
    dup = uniq[counts > 1]
    k = np.isin(ids, dup)
    found = comm.allgather((ids[k], lines[k]))
    ids = np.concatenate([f[0] for f in found])
    if ids.size:
        lines = np.concatenate([f[1] for f in found])
        dup = np.unique(ids)
        with _file_lines(part, ids, lambda row: int(lines[row])):
            raise InputError(f"duplicate grain ids: {format_ids(dup)}", field="id", ids=dup, value=dup[0],
                             path=str(path))


def _bad_grains(part, path):
    """The serial reader's error for grains that no slab can place (a coordinate or radius that is not finite,
    a coordinate beyond MAX_COORDINATE, a radius <= 0), raised by a Packing of those grains alone."""
    pos, rad = part.positions, part.radii
    bad = ~np.all(np.isfinite(pos), axis=1) | np.any(np.abs(pos) > MAX_COORDINATE, axis=1) \
        | ~np.isfinite(rad) | ~(rad > 0)
    k = np.flatnonzero(bad)
    if k.size:
        with _file_lines(part, part.ids[k], lambda row: int(part.lines[k[row]])):
            Packing(pos[k], rad[k], box=part.box, ids=part.ids[k], types=part.types[k], source=str(path),
                    **part.options)


def piece_from_part(comm, part, axis="z", grid=None) -> Piece:
    """This rank's :class:`Piece` from the rows it read (:func:`netheat.io.dump_parts.read_dump_part`): the ids
    checked for duplicates across ranks, the slab cuts found, and every row sent to each rank whose slab or halo
    holds it (one all-to-all exchange); then the rank's grains become a validated Packing (with file lines in
    its errors).

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> from netheat.io.dump_parts import read_dump_part
    >>> p = nh.write_packing(nh.gallery.chain(4, 1e-3, gap=1e-6), os.path.join(tempfile.mkdtemp(), "c.dump"))
    >>> pc = piece_from_part(SelfComm(), read_dump_part(p, SelfComm()))
    >>> pc.n_owned, pc.glob.tolist()
    (4, [0, 1, 2, 3])
    """
    a = axis_index(axis)
    path = part.path
    size, rank = comm.size, comm.rank
    types = np.ones(part.n, np.int64) if part.types is None else part.types
    part.types = types

    def checks():
        _check_ranks(size, part.n_atoms, path)
        _check_heat_axis(part.box, a, path)
        _check_orthogonal(part.box, size, path)
        _bad_grains(part, path)

    collective(comm, _duplicate_ids, comm, part, path)
    collective(comm, checks)
    r_lo = allreduce(comm, float(part.radii.min()) if part.n else np.inf, "min")
    r_hi = allreduce(comm, float(part.radii.max()) if part.n else -np.inf, "max")
    halo = halo_width(r_hi)
    container = part.options.get("container")
    g = collective(comm, make_grid, comm, part.positions, part.box, a, halo, _grid_shape(grid),
                   _bed_lengths(part.box, container))
    collective(comm, g.check, halo, path)
    src, dest = g.destinations(part.positions, halo)
    order = np.argsort(dest, kind="stable")
    src, dest = src[order], dest[order]
    bounds = np.searchsorted(dest, np.arange(size + 1))
    ints = np.column_stack([part.first_row + np.arange(part.n), part.ids, types, part.line_numbers()])
    flts = np.column_stack([part.positions, part.radii])
    got = comm.alltoall([(ints[src[bounds[r]:bounds[r + 1]]], flts[src[bounds[r]:bounds[r + 1]]])
                         for r in range(size)])
    del ints, flts, src, dest
    ints = np.concatenate([g[0] for g in got])
    flts = np.concatenate([g[1] for g in got])
    del got
    order = np.argsort(ints[:, 0], kind="stable")
    ints, flts = ints[order], flts[order]

    def build():
        ids = ints[:, 1]
        with _file_lines(part, ids, lambda row: int(ints[row, 3])):
            return Packing(flts[:, :3], flts[:, 3], box=part.box, ids=ids, types=ints[:, 2], source=str(path),
                           **part.options)

    local = collective(comm, build)
    glob = ints[:, 0].copy()
    return Piece(local, glob, g.owner(local.positions), g, halo, a, rank, part.n_atoms, (r_lo, r_hi),
                 part.bytes_read)


@reuse_freed_memory
def read_piece(path, comm, axis="z", frame: int = -1, max_overlap=None, grid=None) -> Piece:
    """This rank's :class:`Piece` of a packing file; every rank of ``comm`` calls it.

    A LAMMPS text dump is read in parts (:func:`netheat.io.dump_parts.read_dump_part`): each rank parses
    1/size of the atom table and keeps only its block and halo, so no rank holds the whole packing; a ``.npy``
    packing likewise, by row ranges without parsing (:func:`netheat.io.npy.read_npy_part`). Other formats
    are read whole by every rank (:func:`netheat.read_packing`), then cut (:func:`piece_from_packing`). The
    errors are the serial reader's, on every rank.

    ``grid``: the ranks as px x py x pz blocks ('2x2x1' or a tuple); by default :func:`choose_grid` picks the
    grid with the smallest halo, slabs along the heat axis unless the bed is thin or periodic across it.

    Examples
    --------
    >>> import tempfile, os, netheat as nh
    >>> from netheat._mpi import SelfComm
    >>> p = nh.write_packing(nh.gallery.simple_cubic((2, 2, 3), 1e-3), os.path.join(tempfile.mkdtemp(), "c.dump"))
    >>> read_piece(p, SelfComm()).describe()
    'Packing(n_grains=12, container=box, periodic=fff, walls=0, r=[0.001, 0.001] m)'
    """
    fmt = collective(comm, sniff_format, path)
    if fmt in ("dump", "npy"):
        part = read_dump_part(path, comm, frame=frame, max_overlap=max_overlap) if fmt == "dump" else \
            read_npy_part(path, comm, max_overlap=max_overlap)
        return piece_from_part(comm, part, axis, grid)
    pk = collective(comm, read_packing, path, frame=frame, max_overlap=max_overlap)
    return piece_from_packing(comm, pk, axis, grid)


def _members(n: int, *index_arrays) -> np.ndarray:
    """np.union1d of index arrays into range(n), by a mask (linear time; numpy's hash-based unique is slower)."""
    m = np.zeros(n, bool)
    for a in index_arrays:
        m[a] = True
    return np.flatnonzero(m)


def _everything(k, m: int) -> bool:
    k = np.asarray(k)
    return bool(k.dtype == bool and k.shape == (m,) and k.all()) or bool(k.dtype != bool and k.size == m
                                                                          and np.array_equal(k, np.arange(m)))


def take_units(units: Units, k) -> Units:
    """The units ``k`` (indices or a mask) of ``units``, over the same grains (``units`` itself when ``k``
    takes them all)."""
    if _everything(k, units.n_units):
        return units
    per_unit = {f.name: getattr(units, f.name)[k] for f in dataclasses.fields(units)
                if f.name in ("i", "j", "wall", "distance", "overlap", "r_i", "r_j", "r_ij", "r_eff", "r_cont",
                              "normal", "x_contact")}
    if units.radiative is not None:
        per_unit["radiative"] = units.radiative[k]
    return dataclasses.replace(units, **per_unit)


def take_conductances(cond: Conductances, k, m: int) -> Conductances:
    """The units ``k`` of the per-unit arrays (length m) of ``cond`` (``cond`` itself when ``k`` takes them all)."""
    if _everything(k, m):
        return cond
    out = {}
    for f in dataclasses.fields(cond):
        v = getattr(cond, f.name)
        if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == m:
            out[f.name] = v[k]
    return dataclasses.replace(cond, **out)


@dataclass(frozen=True, eq=False)
class LocalScene:
    """One rank's share: its piece, the units it needs and which of them it owns.

    ``glob[l]`` is the global index of local grain l; ``units`` are the units with an owned grain (local grain
    indices), ``owned`` marks the ones this rank counts, ``cond`` their conductances.
    """

    rank: int
    glob: np.ndarray
    is_owned: np.ndarray
    n_halo: int
    units: Units
    owned: np.ndarray
    cond: Conductances
    caught: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)  # 'units' (find_units), 'conductances'


def piece_walls(comm, piece: Piece, walls: str = "box") -> ThermalWalls:
    """The thermal walls of the whole packing (tangent walls at its outermost grain surfaces, found across
    ranks), checked against this rank's grains as :func:`netheat.contact_units.thermal_walls` checks them.

    Examples
    --------
    >>> import netheat as nh
    >>> pc = piece_from_packing(SelfComm(), nh.gallery.chain(3, 1e-3, gap=0.0))
    >>> tw = piece_walls(SelfComm(), pc, "tangent")
    >>> round(tw.cold, 9), round(tw.hot, 9)
    (0.0, 0.006)
    """
    a = piece.axis
    extent = None
    if walls == "tangent":
        own = piece.is_owned
        z, r = piece.packing.positions[own, a], piece.packing.radii[own]
        extent = (allreduce(comm, float(np.min(z - r)) if z.size else np.inf, "min"),
                  allreduce(comm, float(np.max(z + r)) if z.size else -np.inf, "max"))
    return collective(comm, thermal_walls, piece.packing, "xyz"[a], walls, extent=extent)


def local_scene(piece: Piece, walls: ThermalWalls, model: ContactModel) -> LocalScene:
    """Units and conductances of one rank's piece (no communication): every unit with an owned grain.

    Examples
    --------
    >>> import netheat as nh
    >>> from netheat._mpi import SelfComm
    >>> from netheat.contact_units import find_units, thermal_walls
    >>> pk = nh.gallery.random_dense(300, seed=2)
    >>> cm = nh.ContactModel(nh.materials.GLASS, nh.Gas.helium())
    >>> sc = local_scene(piece_from_packing(SelfComm(), pk), thermal_walls(pk), cm)
    >>> int(sc.owned.sum()) == find_units(pk).n_units
    True
    """
    t0 = time.perf_counter()
    pk = piece.packing
    is_owned = piece.is_owned
    u = find_units(pk, "xyz"[walls.axis], walls)
    own_i = is_owned[u.i]
    own_j = (u.j >= 0) & is_owned[np.maximum(u.j, 0)]
    need = own_i | own_j
    # i < j locally is i < j globally (the piece is in file order): grain i is the lower-index grain of a pair
    units = take_units(u, need)
    owned = own_i[need]
    t1 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cond = conductances(units, model)
    return LocalScene(piece.rank, piece.glob, is_owned, int(piece.glob.size - np.count_nonzero(is_owned)), units,
                      owned, cond, list(caught), {"units": t1 - t0, "conductances": time.perf_counter() - t1})


def engine_model(packing: Packing, solid, gas: Gas | None = None, model: str = "bob", real_contact_radius=True,
                 **options) -> ContactModel:
    """The ContactModel of a scene, as :func:`netheat.effective_conductivity` builds it (the real Hertz contact
    radius of a softened packing; a dict of atom type -> Solid is a Mixture). Not ``model='auto'``.

    Examples
    --------
    >>> import netheat as nh
    >>> pk = nh.gallery.chain(2, 1e-3, gap=-1e-7, metadata={"E_sim": 63e6})
    >>> round(engine_model(pk, nh.materials.GLASS).contact_radius_scale, 6)
    0.1
    """
    if model == "auto":
        raise InputError("--model auto is not available with --engine petsc yet (it solves several models): "
                         "name the model", field="model", value=model)
    if isinstance(solid, dict):
        solid = Mixture(solid)
    if not isinstance(solid, (Solid, Mixture)):
        raise InputError(f"solid must be a netheat.Solid, a Mixture or a dict of atom type -> Solid, got {solid!r}",
                         field="solid", value=repr(solid))
    gas = Gas.helium() if gas is None else gas
    opts = dict(options)
    extra = float(opts.pop("contact_radius_scale", 1.0))
    if isinstance(solid, Mixture):
        solid.check_types(packing.types, packing.ids, packing.source)
        sim = sim_modulus(packing) if real_contact_radius else None
        return ContactModel(solid, gas, model=model, contact_radius_scale=extra, sim_modulus=sim, **opts)
    scale = (hertz_radius_scale(packing, solid) if real_contact_radius else 1.0) * extra
    return ContactModel(solid, gas, model=model, contact_radius_scale=scale, **opts)


# ------------------------------------------------------------------------------------------ MPI
def petsc_world():
    """The mpi4py communicator of PETSC_COMM_WORLD (petsc4py initialised without command-line options; PETSc
    reads ``PETSC_OPTIONS`` from the environment). InputError with the install recipe if either is missing."""
    try:
        from petsc4py import PETSc
        comm = PETSc.COMM_WORLD.tompi4py()
    except ImportError as exc:
        raise InputError(f"--engine petsc: cannot import {exc.name or 'petsc4py'}; {INSTALL_HINT}",
                         field="--engine", value="petsc") from None
    _check_one_mpi()
    return comm


def _check_one_mpi():
    """Refuse a process that holds two MPI libraries (netheat.lammps preloads the mpich wheel's libmpi.so.12
    with RTLD_GLOBAL; petsc4py built on another MPI then fails with 'Invalid communicator')."""
    try:
        with open("/proc/self/maps") as f:
            libs = {line.split()[-1] for line in f if "/libmpi.so" in line}
    except OSError:
        return
    majors = {re.search(r"libmpi\.so\.(\d+)", p).group(1) for p in libs if re.search(r"libmpi\.so\.(\d+)", p)}
    if len(majors) > 1:
        raise InputError(f"two MPI libraries are loaded ({', '.join(sorted(libs))}): the PETSc engine needs the one "
                         "petsc4py was built with; use an environment without the mpich wheel (docs/petsc.md)",
                         field="--engine", value="petsc")


def fetch(comm, dest, wanted, mine, values):
    """Values of the grains ``wanted`` (global indices) from the ranks that own them (``dest``, one per wanted
    grain); each rank serves ``values[k]`` for its grain ``mine[k]`` (``mine`` sorted). Two all-to-all exchanges.

    Examples
    --------
    >>> fetch(SelfComm(), [0, 0], [4, 1], np.array([0, 1, 2, 3, 4]), np.array([10, 11, 12, 13, 14]))
    array([14, 11])
    """
    wanted = np.asarray(wanted, np.int64)
    dest = np.asarray(dest, np.int64)
    order = np.argsort(dest, kind="stable")
    cuts = np.searchsorted(dest[order], np.arange(comm.size + 1))
    asked = comm.alltoall([wanted[order[cuts[r]:cuts[r + 1]]] for r in range(comm.size)])
    replies = comm.alltoall([values[np.searchsorted(mine, g)] for g in asked])
    out = np.empty(wanted.size, dtype=np.asarray(values).dtype)
    out[order] = np.concatenate(replies) if replies else np.zeros(0)
    return out


# ------------------------------------------------------------------------------------------ floating clusters
@dataclass(frozen=True, eq=False)
class Floating:
    """Floating grains of one rank's sub-packing, found across ranks (:func:`floating_grains`)."""

    local: np.ndarray  # (n_sub,) bool: local grains in clusters that touch neither wall (owned and touched halo)
    n_clusters: int  # floating clusters of the whole packing
    n_floating: int  # floating grains of the whole packing


def floating_grains(comm, scene: LocalScene, piece: Piece) -> Floating:
    """Grains in connected components that touch no wall, as :func:`netheat.network.assembly_plan` finds them,
    over all ranks: each rank labels the components of its own grains and the halo grains they touch through
    conducting units, asks each halo grain's owner for its label, and rank 0 joins the labels (one node per local
    component, one edge per distinct pair of joined components) and tells each rank which of its components
    float."""
    u, G = scene.units, scene.cond.G
    n_sub = scene.glob.size
    conducting = G > 0
    gg = np.flatnonzero((u.wall < 0) & conducting)
    i, j = u.i[gg], u.j[gg]
    n_lab, lab = connected_components(sp.coo_matrix((np.ones(i.size), (i, j)), shape=(n_sub, n_sub)), directed=False)
    mine = np.flatnonzero(scene.is_owned)
    comps, node = np.unique(lab[mine], return_inverse=True)  # one node per local component holding an owned grain
    node_of = np.full(n_lab, -1, np.int64)
    node_of[comps] = np.arange(comps.size)
    walls = (u.wall >= 0) & conducting  # wall units of owned grains (every needed wall unit is owned)
    touches = np.zeros(comps.size, bool)
    touches[node_of[lab[u.i[walls]]]] = True
    ends = _members(n_sub, i, j)
    halo = ends[~scene.is_owned[ends]]  # halo grains joined to an owned grain
    their = fetch(comm, piece.owner[halo], scene.glob[halo], scene.glob[mine], node_of[lab[mine]])
    # one edge per distinct (local component, owner, owner's component): a few per rank, not one per halo grain
    edges = np.unique(np.stack([node_of[lab[halo]], piece.owner[halo], their]).astype(np.int64), axis=1)
    gathered = comm.gather((comps.size, touches, edges[0], edges[1], edges[2]), root=0)
    if comm.rank == 0:
        sizes = np.array([g[0] for g in gathered], np.int64)
        off = np.concatenate([[0], np.cumsum(sizes)])
        a = np.concatenate([off[r] + g[2] for r, g in enumerate(gathered)]).astype(np.int64)
        b = np.concatenate([off[g[3]] + g[4] for g in gathered]).astype(np.int64)
        n_nodes = int(off[-1])
        _, glab = connected_components(sp.coo_matrix((np.ones(a.size), (a, b)), shape=(n_nodes, n_nodes)),
                                       directed=False)
        hit = np.zeros(glab.max() + 1 if n_nodes else 0, bool)
        hit[glab[np.flatnonzero(np.concatenate([g[1] for g in gathered]))]] = True
        float_node = ~hit[glab]
        n_clusters = int(np.count_nonzero(~hit))
        parts = [float_node[off[r]:off[r + 1]] for r in range(comm.size)]
    else:
        parts, n_clusters = None, 0
    float_mine = comm.scatter(parts, root=0)
    n_clusters = comm.bcast(n_clusters, root=0)
    local = np.zeros(n_sub, bool)
    relevant = _members(n_sub, mine, halo)
    local[relevant] = float_mine[node_of[lab[relevant]]]
    n_floating = allreduce(comm, int(np.count_nonzero(local[mine])))
    return Floating(local, n_clusters, n_floating)


# ------------------------------------------------------------------------------------------ result
@dataclass
class DistributedResult(Result):
    """keff of a walled scene solved on PETSc: the global figures (the same on every rank) and this rank's share.

    Grain temperatures are held by the rank that owns them (``temperature`` over ``owned_grains``, global
    indices); ``to_dict()`` has the keys of :meth:`netheat.KeffResult.to_dict` that a distributed solve can give,
    plus the engine's own (docs/petsc.md).
    """

    keff_inflow: float
    keff_gradient: float
    heat_inflow: float
    heat_outflow: float
    energy_imbalance: float
    gradient: float
    axis: int
    length: float
    area: float
    delta_T: float
    model: ContactModel
    counts: dict
    stats: dict
    engine: dict
    packing: Packing = field(repr=False)
    owned_grains: np.ndarray = field(repr=False)
    temperature: np.ndarray = field(repr=False)
    seconds: float = 0.0
    timings: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    @property
    def keff(self) -> float:
        """keff by inflow [2-16] [W/m/K]."""
        return self.keff_inflow

    def to_dict(self) -> dict:
        st, c = self.stats, self.counts
        return {
            "keff_inflow": self.keff_inflow, "keff_gradient": self.keff_gradient, "heat_inflow": self.heat_inflow,
            "heat_outflow": self.heat_outflow, "energy_imbalance": self.energy_imbalance,
            **{k: c[k] for k in ("n_grains", "n_units", "n_contacts", "n_gaps", "n_wall_units", "n_floating",
                                 "n_floating_clusters", "floating_ids")},
            "solver": st["solver"], "iterations": st["iterations"], "residual": st["residual"], "tol": st["tol"],
            "seconds": self.seconds, "solve_seconds": st["solve_seconds"], "setup_seconds": st["setup_seconds"],
            "timings": self.timings, "axis": "xyz"[self.axis], "length": self.length, "area": self.area,
            "delta_T": self.delta_T, "gradient": self.gradient, "model": self.model.describe(),
            "contact_radius_scale": self.model.contact_radius_scale, "n_alpha_clamped": c["n_alpha_clamped"],
            "lambda_median": c["lambda_median"], "pathways": c["pathways"],
            "engine": "petsc", **self.engine,
        }

    def summary(self) -> str:
        d = self.to_dict()
        return "\n".join(walled_summary_head(d) + [
            f"solver {d['solver']} on {d['ranks']} ranks (grid {d['grid']}): {d['iterations']} iterations, residual "
            f"{d['residual']:.2e}, {d['solve_seconds']:.3f} s + set-up {d['setup_seconds']:.3f} s (total "
            f"{d['seconds']:.3f} s); halo {d['halo_fraction']:.1%} of the owned grains",
        ])


# ------------------------------------------------------------------------------------------ the solve
def _petsc_solve(rows, cols, vals, n_loc, n_glob, rhs, x0, pc_name, tol, maxiter):
    """CG on the MPIAIJ matrix of the local CSR rows; (theta, stats dict, true residual) on the owned rows."""
    from petsc4py import PETSc
    pcomm = PETSc.COMM_WORLD
    IT = PETSc.IntType
    if n_glob >= np.iinfo(IT).max:
        raise InputError(f"{n_glob} unknowns exceed the PETSc integer type ({np.dtype(IT).name})", field="grains")
    csr = sp.csr_matrix((vals, (rows, cols)), shape=(n_loc, n_glob))
    csr.sum_duplicates()
    csr.sort_indices()
    A = PETSc.Mat().createAIJ(size=((n_loc, n_glob), (n_loc, n_glob)),
                              csr=(csr.indptr.astype(IT), csr.indices.astype(IT), csr.data), comm=pcomm)
    A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
    A.setOption(PETSc.Mat.Option.SPD, True)
    b = A.createVecLeft()
    b.setArray(rhs)
    x = A.createVecRight()
    x.setArray(x0)
    ksp = PETSc.KSP().create(pcomm)
    ksp.setOperators(A)
    ksp.setType("cg")
    pc = ksp.getPC()
    pc.setType(pc_name)
    if pc_name == "hypre":
        opts = PETSc.Options()
        for k, v in HYPRE_OPTIONS.items():
            if not opts.hasName(k):
                opts[k] = v
        pc.setHYPREType("boomeramg")
    elif pc_name == "gamg":
        pc.setGAMGType("agg")
    ksp.setNormType(PETSc.KSP.NormType.UNPRECONDITIONED)  # stop on ||b - A x|| <= tol ||b||, as the serial CG
    ksp.setInitialGuessNonzero(True)
    ksp.setTolerances(rtol=tol, atol=0.0, max_it=maxiter)
    ksp.setFromOptions()  # PETSC_OPTIONS may tune it (e.g. -pc_hypre_boomeramg_strong_threshold 0.5)
    t0 = time.perf_counter()
    ksp.setUp()
    setup = time.perf_counter() - t0
    ksp.solve(b, x)
    seconds = time.perf_counter() - t0
    kind = pc.getType() + (f":{pc.getHYPREType()}" if pc.getType() == "hypre" else "")
    name = f"petsc:{ksp.getType()}+{pc.getType()}"
    its, reason = ksp.getIterationNumber(), ksp.getConvergedReason()
    r = b.duplicate()
    A.mult(x, r)
    r.aypx(-1.0, b)  # r = b - A x
    nb = b.norm()
    residual = float(r.norm() / nb) if nb > 0 else float(r.norm())
    if reason < 0 or not np.isfinite(residual) or residual > RESIDUAL_SLACK * tol:
        raise SolverError(f"PETSc {name} did not converge (KSP reason {reason})", residual=residual,
                          iterations=its, solver=name)
    # (netheat.keff.energy_rescale) x scaled by b.x / x.A.x: the wall heat exact to the square of the error
    A.mult(x, r)
    xAx = x.dot(r)
    if xAx > 0:
        x.scale(b.dot(x) / xAx)
    theta = x.getArray().copy()
    stats = {"solver": name, "preconditioner": kind, "iterations": int(its), "residual": residual, "tol": float(tol),
             "solve_seconds": seconds - setup, "setup_seconds": setup, "ksp_reason": int(reason)}
    for obj in (ksp, A, b, x, r):
        obj.destroy()
    return theta, stats


@reuse_freed_memory
def distributed_conductivity(packing, model: ContactModel, axis="z", walls: str = "box",
                             delta_T: float = 1.0, solver: str = "auto", tol: float | None = None,
                             balance_tol: float | None = None, bin_width: float | None = None, comm=None,
                             maxiter: int = 10000) -> DistributedResult:
    """keff of a walled scene on PETSc over the ranks of ``comm`` (default PETSC_COMM_WORLD): the figures of
    :func:`netheat.keff.walled_conductivity`, with CG preconditioned as ``solver`` maps in
    :data:`PRECONDITIONERS` ('auto' and 'rs': hypre BoomerAMG; 'sa': GAMG; 'jacobi-cg': Jacobi).

    ``packing`` is this rank's :class:`Piece` (:func:`read_piece`: no rank holds the whole packing), or a
    Packing that every rank holds whole. Every rank must call it with the same arguments (``mpiexec -n N``);
    every rank returns the same global figures. Errors are raised on every rank (:func:`collective`).

    Examples
    --------
    >>> import pytest; _ = pytest.importorskip("petsc4py"); _ = pytest.importorskip("mpi4py")
    >>> import netheat as nh
    >>> pk = nh.gallery.simple_cubic((3, 3, 5), radius=1.15e-3, gap=1e-6)
    >>> cm = nh.ContactModel(nh.materials.GLASS, nh.Gas.helium(1e5, 300.0))
    >>> round(distributed_conductivity(pk, cm).keff_inflow, 4)
    0.4212
    """
    t0 = time.perf_counter()
    comm = petsc_world() if comm is None else comm
    rank, size = comm.rank, comm.size
    timings = {}

    def setup():
        check_delta_T(delta_T, model.gas.temperature)
        if walls == "none":
            raise InputError("--engine petsc does not do periodic cells (--walls none) yet; use the serial engine",
                             field="walls", value=walls)
        if solver not in PRECONDITIONERS:
            raise InputError(f"solver {solver!r} is not available with --engine petsc; use one of "
                             f"{', '.join(PRECONDITIONERS)} (auto and rs: hypre BoomerAMG, sa: GAMG)",
                             field="solver", value=solver)
        if model.radiation:
            raise InputError("--engine petsc does not do radiation yet (its links reach beyond the halo)",
                             field="radiation", value=True)
        if isinstance(packing, Piece) and packing.axis != axis_index(axis):
            raise InputError(f"the piece is cut along {'xyz'[packing.axis]}, the heat axis is {axis}: read it with "
                             f"axis={axis!r}", field="axis", value=axis)

    collective(comm, setup)
    piece = packing if isinstance(packing, Piece) else collective(comm, piece_from_packing, comm, packing, axis)
    tw = piece_walls(comm, piece, walls)
    scene = collective(comm, local_scene, piece, tw, model)
    pk = piece.packing
    t1 = time.perf_counter()
    timings["units"] = t1 - t0 - scene.seconds["conductances"]  # decomposition, find_units
    timings["conductances"] = scene.seconds["conductances"]
    fl = collective(comm, floating_grains, comm, scene, piece)
    t2 = time.perf_counter()
    timings["components"] = t2 - t1

    u, G = scene.units, scene.cond.G
    mine = np.flatnonzero(scene.is_owned)
    glob = scene.glob

    def numbering():
        active_mine = mine[~fl.local[mine]]
        n_loc = int(active_mine.size)
        counts = comm.allgather(n_loc)
        start = int(sum(counts[:rank]))
        row = np.full(glob.size, -1, np.int64)
        row[active_mine] = start + np.arange(n_loc)
        conducting = G > 0
        gg = np.flatnonzero((u.wall < 0) & conducting & ~fl.local[u.i])
        ends = _members(glob.size, u.i[gg], u.j[gg])
        halo = ends[~scene.is_owned[ends]]
        row[halo] = fetch(comm, piece.owner[halo], glob[halo], glob[mine], row[mine])
        return n_loc, int(sum(counts)), start, row, gg

    n_loc, n_glob, start, row, gg = collective(comm, numbering)

    def assembly():
        a, b, Ge = row[u.i[gg]], row[u.j[gg]], G[gg]
        own_a, own_b = scene.is_owned[u.i[gg]], scene.is_owned[u.j[gg]]
        wu = np.flatnonzero((u.wall >= 0) & (G > 0) & ~fl.local[u.i])
        hot = u.wall[wu] == HOT
        rw = row[u.i[wu]] - start
        g_hot = np.bincount(rw[hot], G[wu][hot], n_loc)
        g_cold = np.bincount(rw[~hot], G[wu][~hot], n_loc)
        diag = (np.bincount(a[own_a] - start, Ge[own_a], n_loc) + np.bincount(b[own_b] - start, Ge[own_b], n_loc)
                + g_hot + g_cold)
        rows = np.concatenate([a[own_a] - start, b[own_b] - start, np.arange(n_loc)])
        cols = np.concatenate([b[own_a], a[own_b], start + np.arange(n_loc)])
        vals = np.concatenate([-Ge[own_a], -Ge[own_b], diag])
        hot_ok = allreduce(comm, bool(np.any(hot)), "lor")
        cold_ok = allreduce(comm, bool(np.any(~hot)), "lor")
        if n_glob == 0 or not (hot_ok and cold_ok):
            raise SolverError(
                f"no conducting path joins the hot and cold walls ({fl.n_floating} of {piece.n_grains} grains "
                f"float, hot wall reached: {bool(hot_ok)}, cold wall reached: {bool(cold_ok)}); keff = 0 for this "
                "scene (in vacuum only overlapping contacts conduct)", solver=f"petsc:cg+{PRECONDITIONERS[solver]}")
        return rows, cols, vals, g_hot

    rows, cols, vals, g_hot = collective(comm, assembly)
    t3 = time.perf_counter()
    timings["assembly"] = t3 - t2
    tol = DEFAULT_TOL if tol is None else float(tol)
    active_mine = mine[row[mine] >= 0]
    theta0 = linear_start(pk.positions[active_mine, tw.axis], tw)
    theta, stats = collective(comm, _petsc_solve, rows, cols, vals, n_loc, n_glob, g_hot, theta0,
                              PRECONDITIONERS[solver], tol, maxiter)
    t4 = time.perf_counter()
    timings["solve"] = t4 - t3

    def analysis():
        T_cold = model.gas.temperature - delta_T / 2.0
        T_hot = model.gas.temperature + delta_T / 2.0
        th_mine = np.full(mine.size, np.nan)
        th_mine[row[mine] >= 0] = theta
        T = np.full(glob.size, np.nan)
        T[mine] = T_cold + delta_T * th_mine
        ends = _members(glob.size, u.i, u.j[u.j >= 0])
        halo = ends[~scene.is_owned[ends]]
        T[halo] = fetch(comm, piece.owner[halo], glob[halo], glob[mine], T[mine])
        # the heat of the units this rank counts; its other units (owned by a neighbour) carry 0 here
        q = np.where(scene.owned, unit_heat(u, G, T, T_cold, T_hot), 0.0)
        Q_in = allreduce(comm, float(-np.sum(q[u.wall == HOT])))
        Q_out = allreduce(comm, float(np.sum(q[u.wall == COLD])))
        imbalance = abs(Q_in - Q_out) / abs(Q_in) if Q_in != 0 else float("inf")
        btol = max(1e-6, 1e2 * tol) if balance_tol is None else balance_tol
        if not imbalance <= btol:
            raise SolverError(f"energy balance failed: |Q_in - Q_out| / Q_in = {imbalance:.3e} > {btol:g}",
                              residual=stats["residual"], energy_imbalance=imbalance, iterations=stats["iterations"],
                              solver=stats["solver"])
        area = pk.cross_section(tw.axis)
        keff_in = Q_in * tw.length / (area * delta_T)  # [2-16] (M25)
        w = allreduce(comm, float(np.sum(2.0 * pk.radii[mine]))) / piece.n_grains if bin_width is None \
            else float(bin_width)
        slope = distributed_gradient_fit(comm, pk.positions[mine, tw.axis], T[mine], w, tw.cold)
        keff_grad = Q_in / (area * slope) if slope > 0 else float("nan")  # [2-17] (M26)
        return T[mine], q, Q_in, Q_out, imbalance, area, keff_in, slope, keff_grad

    T_mine, q, Q_in, Q_out, imbalance, area, keff_in, slope, keff_grad = collective(comm, analysis)
    counts, caught = collective(comm, _global_counts, comm, piece, scene, fl, q)
    est = _radiation_estimate(comm, piece, model)
    t5 = time.perf_counter()
    timings["analysis"] = t5 - t4
    timings = {k: allreduce(comm, v, "max") for k, v in timings.items()}
    n_owned = comm.allgather(int(mine.size))
    n_halo = comm.allgather(scene.n_halo)
    mem = comm.allgather(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    z_own = pk.positions[mine, tw.axis]
    ranges = comm.allgather([float(z_own.min()), float(z_own.max())] if z_own.size else [None, None])
    engine = {"ranks": size, "halo_fraction": float(sum(n_halo)) / float(sum(n_owned)), "owned_grains": n_owned,
              "halo_grains": n_halo, "peak_memory_mb": [round(m, 1) for m in mem],
              "table_bytes_read": comm.allgather(int(piece.bytes_read)),
              "grid": piece.grid.describe(), "grid_cuts": [c.tolist() for c in piece.grid.cuts],
              "slabs": ranges, "halo_width": piece.halo,
              "preconditioner": stats["preconditioner"], "ksp_reason": stats["ksp_reason"],
              "row_order": "by rank (slab), then file order"}
    if rank == 0:
        with warnings.catch_warnings(record=True) as late:
            warnings.simplefilter("always")
            warn_if_radiation_matters(None, model, keff_in, estimate=est)
        caught = caught + [str(w.message) for w in late]
    return DistributedResult(keff_in, keff_grad, Q_in, Q_out, imbalance, slope, tw.axis, tw.length, area, delta_T,
                             model, counts, stats, engine, pk, glob[mine], T_mine, time.perf_counter() - t0,
                             timings, caught)


def distributed_gradient_fit(comm, z, T, bin_width: float, lo: float) -> float:
    """(M26) :func:`netheat.keff.gradient_fit` over the grains of all ranks (each passes its own): the bin sums
    are added across ranks, then every rank fits the same bin means. The slope [K/m] (NaN with fewer than two
    occupied bins).

    Examples
    --------
    >>> z = np.array([0.5, 0.6, 1.5, 2.5])
    >>> round(distributed_gradient_fit(SelfComm(), z, 2 * z, 1.0, 0.0), 12)
    2.0
    """
    k, z, T = gradient_bins(z, T, bin_width, lo)
    k_lo = allreduce(comm, int(k.min()) if k.size else np.iinfo(np.int64).max, "min")
    k_hi = allreduce(comm, int(k.max()) if k.size else np.iinfo(np.int64).min, "max")
    if k_hi < k_lo:
        return float("nan")
    sums = allreduce(comm, bin_sums(k - k_lo, z, T, k_hi - k_lo + 1))
    slope = fit_bin_sums(sums)[0]
    return comm.bcast(slope, root=0)  # one value on every rank, whatever the reductions' rounding


def _radiation_estimate(comm, piece: Piece, model: ContactModel):
    """(M46) of the whole packing from the ranks' owned grains (None where no warning can be due)."""
    if model.radiation or not has_emissivity(model.solid):
        return None
    own = piece.is_owned
    r = piece.packing.radii[own]
    eps = grain_emissivity(model, piece.packing.types[own])
    s = allreduce(comm, np.array([np.sum(eps * r ** 2), np.sum(r ** 2), np.sum(2.0 * r)]))
    return damkoehler_kr(model.gas.temperature, s[2] / piece.n_grains, s[0] / s[1])


def _global_counts(comm, piece: Piece, scene: LocalScene, fl: Floating, q):
    """The counts, pathway shares and lambda median of the whole scene from each rank's owned units (``q``: their
    heat, 0 on the rank's other units), and the warnings of the conductances (the alpha-range one counted over
    the whole scene, as the serial path words it)."""
    u, c, own = scene.units, scene.cond, scene.owned
    gg = u.wall < 0
    con = u.contacting
    local = np.array([np.count_nonzero(own), np.count_nonzero(own & gg & con), np.count_nonzero(own & gg & ~con),
                      np.count_nonzero(own & ~gg)], np.int64)
    n_units, n_contacts, n_gaps, n_wall = (int(v) for v in allreduce(comm, local))
    lam = c.lam[own]
    outside = (lam < ALPHA_LAMBDA_RANGE[0]) | (lam > ALPHA_LAMBDA_RANGE[1])
    n_out = int(np.count_nonzero(outside & (c.H_cont[own] > 0))) if c.n_alpha_clamped else 0
    n_alpha = allreduce(comm, n_out)
    # heat shares: each rank's shares of its own units' heat, weighted by that heat
    total = float(np.sum(np.abs(q)))
    shares = pathway_shares(types.SimpleNamespace(units=u, conductance=c, unit_heat=q))
    summed = {k: allreduce(comm, v * total) for k, v in shares.items()}
    total = allreduce(comm, total)
    pathways = ({k: v / total for k, v in summed.items()} if total != 0 else {k: 0.0 for k in summed})
    if not np.isfinite(total):
        pathways = {k: float("nan") for k in summed}
    mine = np.flatnonzero(scene.is_owned)
    fm = mine[fl.local[mine]][:50]  # the first 50 floating grains of this rank, in file order
    lam_lo = allreduce(comm, float(lam.min()) if lam.size else np.inf, "min")
    lam_hi = allreduce(comm, float(lam.max()) if lam.size else -np.inf, "max")
    median = distributed_median(comm, lam[np.isfinite(lam)])
    gathered = comm.gather((scene.glob[fm], piece.packing.ids[fm]), root=0)
    notes = comm.gather([str(w.message) for w in scene.caught if not issubclass(w.category, AlphaRangeWarning)],
                        root=0)
    alpha_warned = allreduce(comm, any(issubclass(w.category, AlphaRangeWarning) for w in scene.caught), "lor")
    ids, caught = [], []
    if comm.rank == 0:
        g = np.concatenate([x[0] for x in gathered])
        ids = np.concatenate([x[1] for x in gathered])[np.argsort(g, kind="stable")][:50].tolist()
        if alpha_warned and n_alpha:
            caught.append(f"{n_alpha} of {n_units} units have lambda outside the alpha fit's calibrated range "
                          f"[{ALPHA_LAMBDA_RANGE[0]:g}, {ALPHA_LAMBDA_RANGE[1]:g}] (lambda from {lam_lo:.3g} to "
                          f"{lam_hi:.3g}); alpha uses lambda clipped to that range, capped at 1")
        for msgs in notes:
            caught += [m for m in msgs if m not in caught]
    ids = comm.bcast(ids, root=0)
    counts = {"n_grains": piece.n_grains, "n_units": n_units, "n_contacts": n_contacts, "n_gaps": n_gaps,
              "n_wall_units": n_wall, "n_floating": fl.n_floating, "n_floating_clusters": fl.n_clusters,
              "floating_ids": ids, "n_alpha_clamped": n_alpha, "lambda_median": median, "pathways": pathways}
    return counts, caught


__all__ = ["distributed_conductivity", "DistributedResult", "read_piece", "Piece", "piece_from_packing",
           "piece_from_part", "piece_walls", "slab_cuts", "slab_owner", "Grid", "make_grid", "choose_grid", "halo_width", "kth_smallest",
           "distributed_median", "distributed_gradient_fit", "local_scene", "LocalScene", "take_units",
           "take_conductances", "floating_grains", "Floating", "engine_model", "petsc_world", "collective", "fetch",
           "RankError", "PeerError", "SelfComm", "PRECONDITIONERS"]
