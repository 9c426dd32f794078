"""k_eff of infinite lattices of spheres with flat contacts, from their symmetry cell (3-D FE, scikit-fem + gmsh).

Spheres of radius R (R = 1 in the mesh: k_eff / k_g depends on shape only) whose nearest neighbours overlap so
that each contact is a flat disc of radius a = contact_ratio R: the spheres are truncated at the mid-planes
between touching neighbours, the solid is their union and the gas fills the rest; centre distance
2 c, c = sqrt(R^2 - a^2). Heat flows along z under continuum Fourier conduction, solid k_s, gas k_g.

Symmetry cells (each lattice is invariant under the reflections x -> -x, y -> -y about the planes used, so those
are adiabatic, and under z -> -z about planes through sphere centres, so those are isotherms of a macroscopic
gradient along z):

- ``'sc'``: the cube [0, c]^3 with a sphere centred at the origin; z = 0 (centres) and z = c (the contact
  plane, an isotherm by the reflection through it) carry the temperatures; x = 0, c and y = 0, c are adiabatic.
  It holds 1/8 of a sphere, 1/4 of the top contact and 1/4 of each of the two lateral contacts.
- ``'bcc'`` (cube side L = 4 c / sqrt 3): the cube [0, L/2]^3 with spheres at the origin and at (L/2, L/2, L/2)
  and their contact at the cube centre; z = 0 and z = L/2 (both through centres) isotherms.
- ``'fcc'`` (cube side L = 2 sqrt 2 c): the cube [0, L/2]^3 with spheres at (0, 0, 0), (L/2, L/2, 0),
  (L/2, 0, L/2), (0, L/2, L/2) and their six contacts; z = 0 and z = L/2 isotherms.

k_eff = Q Z / (A dT) with the cell's height Z and cross-section A; the value is returned as k_eff / k_g. In vacuum
(kappa = inf) only the solid is meshed and :func:`lattice_keff` returns k_eff / k_s instead (k_eff / k_g is
infinite there); :class:`LatticeCell` carries both.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InputError
from ._backend import Assembled, CellMesh, check_kappa, gmsh_session, mesh_from_gmsh
from .convergence import Richardson, richardson


@dataclass(frozen=True)
class Contact:
    """A contact disc: centre p, unit normal n, radius a (lengths in units of R)."""

    p: tuple
    n: tuple
    a: float


@dataclass(frozen=True)
class CellGeometry:
    """A symmetry cell: the box [0, X] x [0, Y] x [0, Z], the sphere centres, the contacts, c = half the centre
    distance (lengths in units of R)."""

    lattice: str
    box: tuple
    centres: tuple
    contacts: tuple
    c: float


def _sc(a: float) -> CellGeometry:
    c = math.sqrt(1.0 - a * a)
    cts = (Contact((0.0, 0.0, c), (0.0, 0.0, 1.0), a), Contact((c, 0.0, 0.0), (1.0, 0.0, 0.0), a),
           Contact((0.0, c, 0.0), (0.0, 1.0, 0.0), a))
    return CellGeometry("sc", (c, c, c), ((0.0, 0.0, 0.0),), cts, c)


def _bcc(a: float) -> CellGeometry:
    c = math.sqrt(1.0 - a * a)
    h = 2.0 * c / math.sqrt(3.0)  # L / 2
    n = (1 / math.sqrt(3.0),) * 3
    return CellGeometry("bcc", (h, h, h), ((0.0, 0.0, 0.0), (h, h, h)), (Contact((h / 2,) * 3, n, a),), c)


def _fcc(a: float) -> CellGeometry:
    c = math.sqrt(1.0 - a * a)
    h = math.sqrt(2.0) * c  # L / 2
    cen = ((0.0, 0.0, 0.0), (h, h, 0.0), (h, 0.0, h), (0.0, h, h))
    cts = []
    for i in range(4):
        for j in range(i + 1, 4):
            pi, pj = np.array(cen[i]), np.array(cen[j])
            d = pj - pi
            cts.append(Contact(tuple((pi + pj) / 2), tuple(d / np.linalg.norm(d)), a))
    return CellGeometry("fcc", (h, h, h), cen, tuple(cts), c)


#: lattice name -> builder of its symmetry cell from a = contact_ratio (R = 1).
LATTICES = {"sc": _sc, "bcc": _bcc, "fcc": _fcc}


def check_lattice(lattice) -> str:
    if not isinstance(lattice, str) or lattice.lower() not in LATTICES:
        raise InputError(f"lattice must be one of {', '.join(LATTICES)}, got {lattice!r}", field="lattice",
                         value=str(lattice))
    return lattice.lower()


def check_contact_ratio(contact_ratio) -> float:
    try:
        v = float(contact_ratio)
    except (TypeError, ValueError):
        raise InputError(f"contact_ratio = a / R must be a number in (0, 1), got {contact_ratio!r}",
                         field="contact_ratio", value=str(contact_ratio)) from None
    if not 0.0 < v < 1.0:
        raise InputError(f"contact_ratio = a / R must lie in (0, 1), got {contact_ratio!r}", field="contact_ratio",
                         value=v)
    return v


@dataclass(frozen=True)
class CellMeshOptions:
    """Element sizes of a lattice cell (units of R): size = clip(refine * min over contacts of
    min(grade * d_rim, film / n_film + grade * depth), h_min, h_max), with d_rim the distance to a contact's rim,
    film the gas half-thickness between the sphere and the contact plane at the point's distance from the
    contact axis, and depth how far the point lies inside the solid beyond that film."""

    refine: float = 1.0
    grade: float = 0.3
    n_film: float = 1.0
    h_max: float = 0.15
    h_min_rel: float = 0.03  # h_min = h_min_rel * a * refine^2: the rim core shrinks faster than the rest

    def size(self, geom: CellGeometry):
        cts = [(ct.p, ct.n) for ct in geom.contacts]
        a, c = geom.contacts[0].a, geom.c
        ref, grade, n_film = self.refine, self.grade, self.n_film
        # The contact rim is a line singularity (T ~ sqrt(distance) in vacuum); the energy error of its core
        # of size h_min is of order h_min, so h_min shrinks as refine^2 to keep the observed order near 2.
        h_max, h_min = self.h_max * ref, min(self.h_min_rel * a * ref * ref, self.h_max * ref)
        sqrt, hypot = math.sqrt, math.hypot

        def f(x, y, z):  # plain floats: gmsh calls this for every mesh vertex and curve sample
            s = math.inf
            for (px, py, pz), (nx, ny, nz) in cts:
                dx, dy, dz = x - px, y - py, z - pz
                zeta = abs(dx * nx + dy * ny + dz * nz)
                rho = sqrt(max(dx * dx + dy * dy + dz * dz - zeta * zeta, 0.0))
                s = min(s, grade * hypot(rho - a, zeta))
                if a < rho < 1.0:
                    film = c - sqrt(1.0 - rho * rho)
                    s = min(s, film / n_film + grade * max(zeta - film, 0.0))
            return min(h_max, max(h_min, s * ref))
        return f


def cell_mesh(geom: CellGeometry, vacuum: bool = False, options: CellMeshOptions = CellMeshOptions(),
              solid_box: tuple | None = None, curved: bool = True) -> CellMesh:
    """Tetrahedral mesh of a symmetry cell: solid = (union of the unit balls at ``geom.centres``) within the box,
    gas = the rest of the box (omitted with ``vacuum``). ``solid_box`` (X, Y, Z) replaces the balls by the box
    [0, X] x [0, Y] x [0, Z] (the prism check). ``curved``: quadratic tetrahedra with their edge nodes on the
    spheres (for order-2 elements)."""
    X, Y, Z = geom.box
    t0 = time.perf_counter()
    with gmsh_session("netheat-cell") as gmsh:
        occ = gmsh.model.occ
        box = occ.addBox(0.0, 0.0, 0.0, X, Y, Z)
        if solid_box is not None:
            tools = [(3, occ.addBox(0.0, 0.0, 0.0, *solid_box))]
        else:
            tools = [(3, occ.addSphere(*p, 1.0)) for p in geom.centres]
            if len(tools) > 1:
                tools, _ = occ.fuse(tools[:1], tools[1:])
        out, parents = occ.fragment([(3, box)], tools)
        occ.synchronize()
        # fragment's map: parents[0] = the pieces of the box, parents[1:] = those of the tool(s); a piece of
        # both is solid in the cell, of the box only gas, of a tool only outside the cell.
        in_box = {t for _, t in parents[0]}
        in_tool = {t for p in parents[1:] for _, t in p}
        solid = sorted(in_box & in_tool)
        gas = sorted(in_box - in_tool)
        drop = [(3, t) for t in sorted(in_tool - in_box)]
        if drop:
            occ.remove(drop, recursive=True)
        if vacuum and gas:
            occ.remove([(3, t) for t in gas], recursive=False)
            gas = []
        occ.synchronize()
        if len(solid) != 1 or (not vacuum and len(gas) != 1):
            raise RuntimeError(f"cell geometry of {geom.lattice}: {len(solid)} solid and {len(gas)} gas volumes")
        groups = {0: gmsh.model.addPhysicalGroup(3, solid)}
        if gas:
            groups[1] = gmsh.model.addPhysicalGroup(3, gas)
        if solid_box is None:
            size = options.size(geom)
            gmsh.model.mesh.setSizeCallback(lambda dim, tag, x, y, z, lc: size(x, y, z))
        else:
            gmsh.option.setNumber("Mesh.MeshSizeMax", options.h_max * options.refine)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        gmsh.option.setNumber("Mesh.Optimize", 1)
        gmsh.model.mesh.generate(3)
        if curved:
            gmsh.option.setNumber("Mesh.HighOrderOptimize", 2)
            gmsh.model.mesh.setOrder(2)
        mesh = mesh_from_gmsh(gmsh, 3, groups, 0.0, Z, axisymmetric=False)
    mesh.seconds = time.perf_counter() - t0
    mesh.info.update(lattice=geom.lattice, refine=options.refine, vacuum=vacuum)
    return mesh


@dataclass(frozen=True)
class LatticeCell:
    """One solved symmetry cell: ``keff_gas`` = k_eff / k_g (inf in vacuum), ``keff_solid`` = k_eff / k_s, the
    discretisation and timings."""

    lattice: str
    kappa: float
    contact_ratio: float
    keff_gas: float
    keff_solid: float
    n_dofs: int
    n_cells: int
    order: int
    refine: float
    mesh_seconds: float
    solve_seconds: float

    @property
    def size(self) -> float:
        """A characteristic mesh size for convergence studies: n_dofs^(-1/3)."""
        return self.n_dofs ** (-1.0 / 3.0)

    def to_dict(self) -> dict:
        return asdict(self)


def _solve_cell(mesh: CellMesh, geom: CellGeometry, kappa: float, order: int, solver: str, tol: float,
                assembled: Assembled | None = None, lattice: str = "", ratio: float = float("nan")) -> LatticeCell:
    asm = Assembled(mesh, order) if assembled is None else assembled
    t0 = time.perf_counter()
    X, Y, Z = geom.box
    vac = math.isinf(kappa)
    k_s, k_g = (1.0, 0.0) if vac else (kappa, 1.0)
    con = asm.solve(k_s, k_g, dT=1.0, solver=solver, tol=tol)
    k = con.Q * Z / (X * Y)  # Q for dT = 1 K over the height Z through the section X Y
    keff_gas = math.inf if vac else k / k_g
    keff_solid = k / k_s
    return LatticeCell(lattice or geom.lattice, kappa, ratio, keff_gas, keff_solid, con.n_dofs, con.n_cells, order,
                       float(mesh.info.get("refine", 1.0)), mesh.seconds + asm.seconds,
                       time.perf_counter() - t0)


def lattice_cell(lattice: str, kappa, contact_ratio: float, refine: float = 1.0, order: int = 2,
                 solver: str = "auto", tol: float = 1e-10, options: CellMeshOptions | None = None) -> LatticeCell:
    """Solve the symmetry cell of ``lattice`` (see the module docstring) and return the full record.

    Parameters are those of :func:`lattice_keff`; ``refine`` scales every element size (< 1 refines),
    ``options`` replaces the whole size recipe, ``solver`` is a :data:`netheat.solvers.SOLVERS` name.

    Examples
    --------
    >>> r = lattice_cell("sc", 1.0, 0.2, refine=3.0)
    >>> round(r.keff_gas, 9)
    1.0
    """
    lattice = check_lattice(lattice)
    kappa = check_kappa("kappa", kappa)
    ratio = check_contact_ratio(contact_ratio)
    geom = LATTICES[lattice](ratio)
    opts = CellMeshOptions(refine=float(refine)) if options is None else options
    mesh = cell_mesh(geom, math.isinf(kappa), opts, curved=order == 2)
    return _solve_cell(mesh, geom, kappa, order, solver, tol, lattice=lattice, ratio=ratio)


def lattice_keff(lattice: str, kappa, contact_ratio: float, refine: float = 1.0, order: int = 2) -> float:
    """k_eff / k_g along z of an infinite lattice of spheres with flat contacts of radius a = contact_ratio R.

    Parameters
    ----------
    lattice : {'sc', 'bcc', 'fcc'}
    kappa : float
        k_s / k_g > 0. ``inf``, ``None`` or ``'vacuum'``: no gas; then k_eff / k_s is returned.
    contact_ratio : float
        a / R in (0, 1).
    refine : float
        Mesh size factor (< 1 refines; 1 is the default recipe, see :class:`CellMeshOptions`).
    order : {1, 2}
        Element order.

    Returns
    -------
    float
        k_eff / k_g (k_eff / k_s in vacuum).

    Raises
    ------
    InputError
        kappa <= 0, contact_ratio outside (0, 1), an unknown lattice.

    Examples
    --------
    >>> round(lattice_keff("sc", 1.0, 0.2, refine=4.0), 9)
    1.0
    >>> 10 < lattice_keff("sc", 100.0, 0.2, refine=4.0) < 1 + 99 * math.pi / 4
    True
    """
    r = lattice_cell(lattice, kappa, contact_ratio, refine, order)
    return r.keff_solid if math.isinf(r.kappa) else r.keff_gas


def prism_keff(kappa, area_fraction: float, refine: float = 1.0, order: int = 2) -> float:
    """k_eff / k_g of the unit cube with a solid square prism of area fraction f along z (the rest gas), through
    the same mesh, assembly and flux path as the lattice cells: exactly 1 + (kappa - 1) f.

    Examples
    --------
    >>> round(prism_keff(10.0, 0.25, refine=3.0), 9)
    3.25
    """
    kappa = check_kappa("kappa", kappa)
    f = check_contact_ratio(area_fraction)
    geom = CellGeometry("prism", (1.0, 1.0, 1.0), (), (), 1.0)
    side = math.sqrt(f)
    mesh = cell_mesh(geom, math.isinf(kappa), CellMeshOptions(refine=float(refine)), solid_box=(side, side, 1.0),
                     curved=order == 2)
    r = _solve_cell(mesh, geom, kappa, order, "direct", 1e-12, ratio=f)
    return r.keff_solid if math.isinf(kappa) else r.keff_gas


def lattice_convergence(lattice: str, kappa, contact_ratio: float, refines=(2.0, 1.41421356, 1.0),
                        order: int = 2, solver: str = "auto") -> tuple:
    """:func:`lattice_cell` on a sequence of meshes and the :func:`richardson` extrapolation of its k_eff / k_g
    (k_eff / k_s in vacuum), in terms of the size n_dofs^(-1/3). Returns (cells, Richardson).

    Examples
    --------
    >>> cells, rich = lattice_convergence("sc", 1.0, 0.2, refines=(6.0, 5.0, 4.0))
    >>> round(rich.value, 9)
    1.0
    """
    cells = [lattice_cell(lattice, kappa, contact_ratio, r, order, solver) for r in refines]
    vals = [c.keff_solid if math.isinf(c.kappa) else c.keff_gas for c in cells]
    return cells, richardson(vals, [c.size for c in cells])


__all__ = ["LATTICES", "LatticeCell", "lattice_cell", "lattice_keff", "prism_keff", "lattice_convergence",
           "Richardson"]
