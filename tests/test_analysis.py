"""keff against analytic networks, conservation, floating clusters, solvers and their failures."""

import json
import warnings

import numpy as np
import pytest

import netheat as nh
from netheat import conductance as C
from netheat.network import assemble
from netheat.solve import solve_linear
from netheat.units import find_units

R = 1.15e-3
KS = 1.2


def test_contact_radius_chain_is_series_of_analytic_resistors(glass):
    """Chain of n grains with overlap d, walls with overlap dw: 1/G = 1/(2 k_s a) per unit, a from (M4)."""
    n, d, dw = 6, 2e-6, 1e-6
    pk = nh.gallery.chain(n, R, gap=-d, wall_gap=-dw)
    res = nh.effective_conductivity(pk, glass, nh.Gas.helium(1e5, 300.0), model="contact-radius", solver="direct")
    G_gg = 2 * KS * np.sqrt(R * d / 2)
    G_gw = 2 * KS * np.sqrt(R * dw)
    R_tot = 2 / G_gw + (n - 1) / G_gg
    L = n * 2 * R - (n - 1) * d - 2 * dw
    A = (2 * R - 2 * dw) ** 2  # gallery box: faces dw inside the grain extents on every axis
    assert res.heat_inflow == pytest.approx(1.0 / R_tot, rel=1e-10)
    assert res.keff_inflow == pytest.approx(L / (A * R_tot), rel=1e-10)
    # Interior grains: T linear in position, slope dT G_gg^-1 / (R_tot spacing)
    assert res.keff_gradient == pytest.approx(G_gg * (2 * R - d) / A, rel=1e-9)


@pytest.mark.parametrize("solver", ["rs", "sa", "jacobi-cg", "direct"])
def test_simple_cubic_bob_lattice(solver, glass, helium_1atm_300):
    """SC lattice: each column is a series chain of BOB units; keff_gradient = G_gg / spacing exactly."""
    h = 1e-6
    shape = (3, 4, 6)
    pk = nh.gallery.simple_cubic(shape, R, gap=h)
    res = nh.effective_conductivity(pk, glass, helium_1atm_300, solver=solver, tol=1e-12)
    # G of the units from the scalar model functions (model.md section 11, cases A and C)
    G_gg = 1 / (1 / float(C.bob_separated(0.1510318, 7.94534662, R, h)) + 2 * 294.54133655)
    u = find_units(pk)
    c = C.conductances(u, C.ContactModel(glass, helium_1atm_300))
    assert np.allclose(c.G[u.wall < 0], G_gg, rtol=1e-6)
    G_gw = c.G[u.wall >= 0][0]
    nz = shape[2]
    R_col = 2 / G_gw + (nz - 1) / c.G[u.wall < 0][0]
    s = 2 * R + h
    A = shape[0] * shape[1] * s ** 2
    assert res.heat_inflow == pytest.approx(shape[0] * shape[1] / R_col, rel=1e-9)
    assert res.keff_inflow == pytest.approx(res.heat_inflow * (nz * s) / A, rel=1e-12)
    assert res.keff_gradient == pytest.approx(c.G[u.wall < 0][0] / s, rel=1e-8)
    assert res.energy_imbalance < 1e-9


def test_periodic_simple_cubic_lateral_neighbours_carry_nothing(glass, helium_1atm_300):
    a = nh.effective_conductivity(nh.gallery.simple_cubic((3, 3, 5), R, gap=1e-6), glass, helium_1atm_300,
                                  solver="direct")
    b = nh.effective_conductivity(nh.gallery.simple_cubic((3, 3, 5), R, gap=1e-6, periodic=(True, True, False)),
                                  glass, helium_1atm_300, solver="direct")
    assert b.n_units > a.n_units  # periodic images add lateral units ...
    assert b.keff_inflow == pytest.approx(a.keff_inflow, rel=1e-9)  # ... which carry no heat


def test_periodic_shift_invariance(glass, helium_1atm_300):
    """Translating a laterally periodic packing through its boundary changes nothing."""
    pk = nh.gallery.fcc((3, 3, 4), R, jitter=0.02, seed=5, periodic=(True, True, False))
    shifted = pk.replace(positions=pk.positions + [0.37 * pk.box.lengths[0], 0.81 * pk.box.lengths[1], 0])
    a = nh.effective_conductivity(pk, glass, helium_1atm_300, tol=1e-12)
    b = nh.effective_conductivity(shifted, glass, helium_1atm_300, tol=1e-12)
    assert b.n_units == a.n_units and b.n_contacts == a.n_contacts
    assert b.keff_inflow == pytest.approx(a.keff_inflow, rel=1e-9)


def test_energy_balance_and_grain_conservation(random_bed, glass):
    res = nh.effective_conductivity(random_bed, glass, nh.Gas.helium(1e3, 293.15), tol=1e-12)
    assert res.energy_imbalance < 1e-9
    assert res.heat_outflow == pytest.approx(res.heat_inflow, rel=1e-9)
    u, q = res.units, res.unit_heat
    net = np.bincount(u.i, -q, u.n_grains) + np.bincount(u.j[u.wall < 0], q[u.wall < 0], u.n_grains)
    assert np.max(np.abs(net)) < 1e-9 * res.heat_inflow  # each grain's heat balance sums to zero
    assert np.nanmin(res.temperature) >= 293.15 - 0.5 - 1e-9 and np.nanmax(res.temperature) <= 293.15 + 0.5 + 1e-9
    assert 0.05 < res.keff_inflow < 1.2  # between gas and solid
    assert res.n_contacts > 0 and res.n_gaps > 0


def test_solvers_agree_on_a_random_bed(random_bed, glass, helium_1atm_300):
    ref = nh.effective_conductivity(random_bed, glass, helium_1atm_300, solver="direct")
    for s in ("rs", "sa", "jacobi-cg"):
        r = nh.effective_conductivity(random_bed, glass, helium_1atm_300, solver=s, tol=1e-12)
        assert r.keff_inflow == pytest.approx(ref.keff_inflow, rel=1e-9)
        assert np.allclose(r.temperature, ref.temperature, rtol=0, atol=1e-9)


def test_floating_grains_are_found_and_reported(glass, helium_1atm_300):
    pk = nh.gallery.chain(4, R, gap=1e-6)
    pos = np.vstack([pk.positions, [[20 * R, 0, 4 * R], [22.2 * R, 0, 4 * R]]])  # a floating pair off the side
    box = nh.Box(pk.box.lo, [24 * R, pk.box.hi[1], pk.box.hi[2]])
    pk2 = nh.Packing(pos, np.full(6, R), box=box)
    res = nh.effective_conductivity(pk2, glass, helium_1atm_300)
    assert res.n_floating == 2 and res.network.n_floating_clusters == 1
    assert res.floating_ids.tolist() == [5, 6] and np.all(np.isnan(res.temperature[4:]))
    ref = nh.effective_conductivity(pk.replace(box=box), glass, helium_1atm_300)
    assert res.heat_inflow == pytest.approx(ref.heat_inflow, rel=1e-10)


def test_vacuum_point_contacts_have_no_path(glass):
    pk = nh.gallery.chain(3, R, gap=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", C.AlphaRangeWarning)
        with pytest.raises(nh.SolverError, match="no conducting path"):
            nh.effective_conductivity(pk, glass, nh.Gas.helium(0.0))


def test_vacuum_contacts_conduct_through_solid_only(glass):
    d = 2e-6
    pk = nh.gallery.chain(4, R, gap=-d, wall_gap=-d / 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", C.AlphaRangeWarning)
        res = nh.effective_conductivity(pk, glass, nh.Gas.helium(0.0), solver="direct")
    assert np.isfinite(res.keff_inflow) and res.keff_inflow > 0
    c = res.conductance
    gg = res.units.wall < 0
    a = C.alpha(np.inf)
    expect = 1 / (1 / (2 * KS * res.units.r_cont[gg]) + 2 / (KS * np.pi * (a * R) ** 2 / R))
    assert np.allclose(c.G[gg], expect, rtol=1e-12)


def test_solver_error_carries_figures():
    import scipy.sparse as sp
    n = 400
    A = sp.diags([-np.ones(n - 1), 2.0001 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csr")
    with pytest.raises(nh.SolverError) as e:
        solve_linear(A, np.ones(n), "jacobi-cg", tol=1e-14, maxiter=3)
    assert e.value.iterations == 3 and e.value.residual > 1e-14 and "jacobi-cg" in str(e.value)
    with pytest.raises(nh.InputError, match="solver must be"):
        solve_linear(A, np.ones(n), "magic")


def test_network_is_spd_and_symmetric(random_bed, glass, helium_1atm_300):
    u = find_units(random_bed)
    c = C.conductances(u, C.ContactModel(glass, helium_1atm_300))
    net = assemble(u, c.G)
    A = net.A
    assert abs(A - A.T).max() == 0
    # Gershgorin: weakly diagonally dominant with positive diagonal, strictly in rows touching a wall
    off = np.asarray(abs(A).sum(axis=1)).ravel() - A.diagonal()
    assert np.all(A.diagonal() >= off - 1e-15)


def test_softened_modulus_scales_contact_radius(glass, helium_1atm_300):
    d = 2e-6
    pk = nh.gallery.chain(4, R, gap=-d, wall_gap=-d)
    soft = pk.replace(metadata={"E_sim": 63e6, "nu_sim": 0.2})
    a = nh.effective_conductivity(soft, glass, helium_1atm_300, model="contact-radius")
    b = nh.effective_conductivity(soft, glass, helium_1atm_300, model="contact-radius", real_contact_radius=False)
    assert a.conductance.model.contact_radius_scale == pytest.approx(0.1, rel=1e-12)  # (1e-3)^(1/3)
    assert a.heat_inflow == pytest.approx(0.1 * b.heat_inflow, rel=1e-12)  # G proportional to a in this model


def test_result_json_keys(random_bed, glass, helium_1atm_300):
    d = nh.effective_conductivity(random_bed, glass, helium_1atm_300).to_dict()
    for key in ("keff_inflow", "keff_gradient", "heat_inflow", "heat_outflow", "n_grains", "n_units", "n_contacts",
                "n_gaps", "n_wall_units", "n_floating", "solver", "iterations", "energy_imbalance", "seconds",
                "solve_seconds"):
        assert key in d
    json.dumps(d)


def test_grain_conductivity_simple_cubic(glass, helium_1atm_300):
    """SC between walls: interior grains have k_z = (0, 0, G_gg / s) with V = s^3, theta_z = 0."""
    h = 1e-6
    pk = nh.gallery.simple_cubic((3, 3, 5), R, gap=h, periodic=(True, True, False))
    res = nh.effective_conductivity(pk, glass, helium_1atm_300, tol=1e-13)
    s = 2 * R + h
    kz = res.grain_conductivity(np.full(pk.n_grains, s ** 3))
    G_gg = res.conductance.G[res.units.wall < 0].max()
    zc = pk.positions[:, 2]
    interior = (zc > zc.min() + 1e-9) & (zc < zc.max() - 1e-9)
    assert np.allclose(kz[interior, 2], G_gg / s, rtol=1e-8)
    assert np.allclose(kz[interior, :2], 0, atol=1e-10 * G_gg / s)
    assert np.allclose(res.anisotropy(kz[interior]), 0, atol=1e-6)
    # Q_flow (M31): every interior grain passes the column heat
    assert np.allclose(res.heat_flow[interior], res.heat_inflow / 9, rtol=1e-8)


def test_periodic_simple_cubic_tensor_is_analytic(glass, helium_1atm_300):
    """Fully periodic SC: K = (G_gg / s) I exactly."""
    h = 1e-6
    pk = nh.gallery.simple_cubic((3, 4, 5), R, gap=h, periodic=(True, True, True))
    res = nh.effective_conductivity(pk, glass, helium_1atm_300, walls="none", tol=1e-12)
    G = res.conductance.G.max()
    assert np.allclose(res.keff_tensor, np.eye(3) * G / (2 * R + h), rtol=1e-9, atol=1e-12 * G / R)


def test_periodic_random_tensor_symmetric_and_matches_walled(glass, helium_1atm_300):
    """A random periodic cell: symmetric tensor; its zz entry agrees with the walled bulk value (gradient
    keff of the same cell between walls, which leaves out the wall resistances)."""
    cell = nh.gallery.random_dense(1200, R, phi=0.58, seed=11, periodic=(True, True, True))
    per = nh.effective_conductivity(cell, glass, helium_1atm_300, walls="none", tol=1e-12)
    assert per.asymmetry < 1e-8
    K = per.keff_tensor
    assert np.all(np.linalg.eigvalsh((K + K.T) / 2) > 0)
    # Walled: stack the periodic cell 3 times along z, and cut the middle copy's ends free of walls.
    L = cell.box.lengths
    pos = np.vstack([cell.positions + [0, 0, k * L[2]] for k in range(3)])
    box = nh.Box([0, 0, -0.0], [L[0], L[1], 3 * L[2]], (True, True, False))
    rad = np.tile(cell.radii, 3)
    keep = (pos[:, 2] > rad) & (pos[:, 2] < 3 * L[2] - rad)
    walled = nh.Packing(pos[keep], rad[keep], box=box)
    w = nh.effective_conductivity(walled, glass, helium_1atm_300, tol=1e-12)
    # The fitted gradient of a walled bed still sees the less dense layers next to the walls (cut grains)
    assert w.keff_gradient == pytest.approx(K[2, 2], rel=0.02)
    assert w.keff_inflow < w.keff_gradient  # wall resistances lower the inflow value


def test_periodic_needs_all_axes_periodic(random_bed, glass, helium_1atm_300):
    with pytest.raises(nh.InputError, match="periodic on all three"):
        nh.effective_conductivity(random_bed, glass, helium_1atm_300, walls="none")


def test_grain_transport_with_voronoi_volumes(glass, helium_1atm_300):
    """k_z from netheat.structure's Voronoi cells: interior simple-cubic cells are s^3, so k_zz = G_gg / s."""
    h = 1e-6
    pk = nh.gallery.simple_cubic((4, 4, 5), R, gap=h, periodic=(True, True, False))
    res = nh.effective_conductivity(pk, glass, helium_1atm_300, tol=1e-13)
    tr = res.grain_transport()
    s = 2 * R + h
    G_gg = res.conductance.G[res.units.wall < 0].max()
    zc = pk.positions[:, 2]
    interior = (zc > zc.min() + 1e-9) & (zc < zc.max() - 1e-9)
    assert np.allclose(tr["structure"].voronoi_volume[interior], s ** 3, rtol=1e-6)
    assert np.allclose(tr["k_z"][interior, 2], G_gg / s, rtol=1e-6)
    assert np.allclose(tr["k_zz_over_ks"][interior], G_gg / s / 1.2, rtol=1e-6)
    assert np.allclose(tr["theta_z"][interior], 0.0, atol=1e-6)
