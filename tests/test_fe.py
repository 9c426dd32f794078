"""netheat.fe: the continuum checks (contact unit, lattice cells) on small meshes.

Exact checks: kappa = 1 gives k_eff = k_g; a solid prism of area fraction f gives 1 + (kappa - 1) f; the Holm
limit 2 k_s a of a small contact in vacuum; the mid-plane isotherm of the symmetry cell (a cell two sphere
layers high gives the same k_eff); mesh convergence with its observed order. Sweeps are in validation/fe_*.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("skfem")
pytest.importorskip("gmsh")

from netheat.errors import InputError  # noqa: E402
from netheat import fe  # noqa: E402
from netheat.fe import lattice as fe_lattice  # noqa: E402


def test_kappa_one_is_exactly_one():
    for lat in ("sc", "bcc"):
        assert fe.lattice_keff(lat, 1.0, 0.2, refine=3.0) == pytest.approx(1.0, abs=1e-9)
    u = fe.ContactUnitFE(r_cont=0.02, options=fe.UnitMeshOptions(refine=4.0))
    # lambda = 1: a homogeneous cylinder, conductance k pi r_c^2 / (2 H)
    H = math.sqrt(1 - 0.02 ** 2)
    assert u.solve(1.0).Q_fe == pytest.approx(100.0 * math.pi / (2 * H), rel=1e-9)


@pytest.mark.parametrize("kappa", [10.0, 1e4])
def test_prism_is_the_parallel_bound(kappa):
    f = 0.3
    assert fe.prism_keff(kappa, f, refine=3.0) == pytest.approx(1 + (kappa - 1) * f, rel=1e-9)


def test_prism_in_vacuum_is_area_fraction():
    assert fe.prism_keff("vacuum", 0.3, refine=3.0) == pytest.approx(0.3, rel=1e-9)


def test_holm_limit_in_vacuum():
    """A contact of radius a << r_c in vacuum conducts 2 k_s a (Holm), less the sphere bulk: within 1 %."""
    a = 0.002
    r = fe.contact_unit(math.inf, r_cont=a, refine=2.0)
    ratio = r.Q_fe / (2 * r.k_s * a)
    assert 0.99 < ratio < 1.0
    # netheat's H_cont in vacuum is exactly Holm
    assert r.Q_bob == pytest.approx(2 * r.k_s * a, rel=1e-12)


def test_unit_convergence_order():
    """Three refinements of a contacting unit: monotone, observed order above 1 in n_dofs^-1/2 (about 3.5 on
    finer meshes, validation/fe_unit_alpha.md), and the finest mesh within 1e-4 of the extrapolated value."""
    units = [fe.ContactUnitFE(r_cont=0.02, options=fe.UnitMeshOptions(refine=r)) for r in (2.83, 2.0, 1.41)]
    res = [u.solve(100.0) for u in units]
    rich = fe.richardson([r.Q_fe for r in res], [r.n_dofs ** -0.5 for r in res])
    assert rich.monotone and rich.order > 1.0
    assert abs(res[-1].Q_fe / rich.value - 1) < 1e-4
    assert rich.uncertainty / rich.value < 1e-4


def test_wall_unit_is_half_unit_at_double_gap():
    """A grain-grain unit with gap h is two grain-wall units with gap h/2 in series (mid-plane isotherm)."""
    g = fe.contact_unit(100.0, gap=0.02, refine=3.0)
    w = fe.contact_unit(100.0, gap=0.01, wall=True, refine=3.0)
    assert g.Q_fe == pytest.approx(w.Q_fe / 2, rel=1e-3)
    # alpha by [2-13] is finite and BOB's wall unit uses r_iw = 2 r
    assert np.isfinite(g.alpha) and w.Q_bob != g.Q_bob


def test_symmetry_cell_mid_plane_is_an_isotherm():
    """The SC cell [0, c]^3 against a cell two layers high [0, c]^2 x [0, 2c] with the contact inside it, where
    nothing is imposed on the contact plane."""
    a, kappa = 0.2, 30.0
    one = fe.lattice_cell("sc", kappa, a, refine=3.0)
    g = fe_lattice.LATTICES["sc"](a)
    c = g.c
    two = fe_lattice.CellGeometry("sc2", (c, c, 2 * c), ((0.0, 0.0, 0.0), (0.0, 0.0, 2 * c)),
                                  g.contacts + (fe_lattice.Contact((c, 0.0, 2 * c), (1.0, 0.0, 0.0), a),
                                                fe_lattice.Contact((0.0, c, 2 * c), (0.0, 1.0, 0.0), a)), c)
    mesh = fe_lattice.cell_mesh(two, False, fe_lattice.CellMeshOptions(refine=3.0))
    k2 = fe_lattice._solve_cell(mesh, two, kappa, 2, "direct", 1e-12).keff_gas
    assert k2 == pytest.approx(one.keff_gas, rel=3e-3)


def test_sc_lattice_between_bounds_and_below_holm_in_vacuum():
    a = 0.2
    k = fe.lattice_keff("sc", 100.0, a, refine=3.0)
    c = math.sqrt(1 - a * a)
    f_solid = math.pi / 4 / c ** 2 * 1.0  # largest solid area fraction (at the sphere's equator)
    assert 1.0 < k < 1 + 99 * f_solid
    kv = fe.lattice_keff("sc", math.inf, a, refine=3.0)  # k_eff / k_s in vacuum
    holm = 2 * a / (2 * c) / 1.0  # 2 k_s a per contact, one contact per (2c)^2, spacing 2c
    assert 0.7 * holm < kv < holm


@pytest.mark.parametrize("kw, field", [
    (dict(lattice="sc", kappa=0.0, contact_ratio=0.1), "kappa"),
    (dict(lattice="sc", kappa=-3.0, contact_ratio=0.1), "kappa"),
    (dict(lattice="sc", kappa=10.0, contact_ratio=0.0), "contact_ratio"),
    (dict(lattice="sc", kappa=10.0, contact_ratio=1.0), "contact_ratio"),
    (dict(lattice="sc", kappa=10.0, contact_ratio=1.5), "contact_ratio"),
    (dict(lattice="hcp", kappa=10.0, contact_ratio=0.1), "lattice"),
    (dict(lattice="sc", kappa="steel", contact_ratio=0.1), "kappa"),
])
def test_bad_input(kw, field):
    with pytest.raises(InputError) as e:
        fe.lattice_keff(**kw)
    assert e.value.field == field
    assert str(kw[field]) in str(e.value)


def test_unit_bad_input():
    with pytest.raises(InputError):
        fe.contact_unit(100.0, r_cont=0.01, gap=0.01)
    with pytest.raises(InputError):
        fe.contact_unit(100.0)
    with pytest.raises(InputError):
        fe.contact_unit(0.5, r_cont=0.01)
    with pytest.raises(InputError):
        fe.contact_unit(math.inf, gap=0.01)


def test_richardson_recovers_a_known_sequence():
    h = np.array([0.3, 0.2, 0.1])
    r = fe.richardson(2.0 - 0.7 * h ** 1.5, h)
    assert r.order == pytest.approx(1.5, abs=1e-6)
    assert r.value == pytest.approx(2.0, abs=1e-9)
    bad = fe.richardson([1.0, 1.1, 1.05], [0.3, 0.2, 0.1])
    assert not bad.monotone and bad.uncertainty > 0
