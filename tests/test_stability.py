"""Stability where methods fail: each edge either copes (with the right answer) or refuses clearly."""

import warnings

import numpy as np
import pytest

import netheat as nh
from netheat import conductance as C
from netheat.network import assemble
from netheat.solvers import solve_linear
from netheat.transient import explicit_step_limit, heat_capacity, transient
from netheat.contact_units import find_units

R = 1.15e-3


@pytest.fixture(scope="module")
def bed():
    return nh.gallery.random_dense(800, R, phi=0.57, seed=5, periodic=(True, True, False))


@pytest.fixture(scope="module")
def bed_solution(bed):
    return nh.effective_conductivity(bed, nh.materials.GLASS, nh.Gas.helium(1e4, 293.15), solver="direct")


# ------------------------------------------------------------------------------------------ explicit step
def test_explicit_step_limit_is_the_stability_bound(bed, bed_solution):
    """Forward Euler is stable below dt = 2/lambda_max(C^-1 A) and diverges above it; netheat refuses the
    larger step unless forced, and a forced run is caught diverging."""
    net = bed_solution.network
    Cg = heat_capacity(bed, nh.materials.GLASS, net.active)
    dt_max = explicit_step_limit(net.A, Cg)
    # the bound from a dense eigen-solve of the same operator
    s = 1 / np.sqrt(Cg)
    lam = np.linalg.eigvalsh((net.A.toarray() * s[:, None]) * s[None, :]).max()
    assert dt_max == pytest.approx(2 / lam, rel=2e-2) and dt_max <= 2 / lam
    T, st = transient(net, Cg, "explicit", dt=0.98 * dt_max, balance_tol=1e-6)
    assert st.energy_imbalance < 1e-6
    assert np.max(np.abs(T - bed_solution.temperature[net.active])) < 1e-5
    with pytest.raises(nh.InputError, match="stability limit"):
        transient(net, Cg, "explicit", dt=1.5 * 2 / lam)
    with pytest.raises(nh.SolverError, match="diverged"):
        transient(net, Cg, "explicit", dt=1.5 * 2 / lam, force=True, max_steps=20000)


def test_implicit_transient_reaches_the_steady_state(bed, bed_solution):
    net = bed_solution.network
    Cg = heat_capacity(bed, nh.materials.GLASS, net.active)
    T, st = transient(net, Cg, "implicit", balance_tol=1e-8)
    assert st.energy_imbalance < 1e-8
    assert np.max(np.abs(T - bed_solution.temperature[net.active])) < 1e-6


# ------------------------------------------------------------------------------------------ contrast
@pytest.mark.parametrize("contrast", [1.0, 1e4, 1e10])
@pytest.mark.parametrize("solver", ["rs", "sa"])
def test_amg_under_conductance_contrast(bed, contrast, solver):
    """Log-uniform random G over `contrast` decades: AMG-CG converges to the direct answer (or would raise
    SolverError with its figures: see test_solver_error_carries_figures)."""
    u = find_units(bed)
    G = 1e-3 * 10 ** (np.random.default_rng(1).random(u.n_units) * np.log10(contrast))
    net = assemble(u, G)
    xd, _ = solve_linear(net.A, net.b, "direct")
    x, st = solve_linear(net.A, net.b, solver, tol=1e-10, maxiter=1000)
    assert st.residual < 1e-9
    assert np.max(np.abs(x - xd)) < 1e-7


def test_amg_refuses_with_figures_when_capped(bed):
    u = find_units(bed)
    G = 1e-3 * 10 ** (np.random.default_rng(1).random(u.n_units) * 10)
    net = assemble(u, G)
    with pytest.raises(nh.SolverError) as e:
        solve_linear(net.A, net.b, "sa", tol=1e-12, maxiter=3)
    assert e.value.iterations == 3 and e.value.residual > 1e-12


# ------------------------------------------------------------------------------------------ lambda
def test_lambda_from_1_to_1e6(bed):
    """keff rises with k_s at fixed gas; below lambda = 4 the alpha fit is clamped and warned about, and at
    lambda = 1 the BOB unit (built for lambda >> 1: H ~ ln lambda^2) collapses, so keff falls far below the
    exact k_g of a medium whose grains conduct like the gas. netheat warns rather than hiding it."""
    gas = nh.Gas.helium(1e9, 293.15)  # continuum: k_g' = k_g
    keffs = {}
    for lam in (1.0, 2.0, 4.0, 10.0, 1e2, 1e4, 1e6):
        solid = nh.Solid(k=lam * gas.k, E=63e9, nu=0.2, molar_mass=60.08e-3)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            res = nh.effective_conductivity(bed, solid, gas, solver="direct", smoluchowski=False)
        warned = any(issubclass(x.category, C.AlphaRangeWarning) for x in w)
        assert warned == (lam < 4.0)
        assert np.isfinite(res.keff_inflow) and res.keff_inflow >= 0
        keffs[lam] = res.keff_inflow
    vals = [keffs[k] for k in sorted(keffs)]
    assert all(b > a for a, b in zip(vals, vals[1:]))
    assert keffs[1.0] < 0.5 * gas.k  # the model's invalid range: a uniform medium would give exactly k_g


def test_vacuum_and_continuum_limits(bed):
    glass = nh.materials.GLASS
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", C.AlphaRangeWarning)
        vac = nh.effective_conductivity(bed, glass, nh.Gas.helium(0.0), solver="direct")
        cr = nh.effective_conductivity(bed, glass, nh.Gas.helium(0.0), solver="direct", model="contact-radius")
    assert np.all(np.isfinite(vac.conductance.G))
    # In vacuum only contacts conduct: 2 k_s a in series with the clamped cylinders, so keff is below the
    # cylinder-free contact-radius model.
    assert 0 < vac.keff_inflow < cr.keff_inflow
    assert np.all(vac.conductance.G[~vac.units.contacting] == 0)
    big = nh.effective_conductivity(bed, glass, nh.Gas.helium(1e10), solver="direct")
    off = nh.effective_conductivity(bed, glass, nh.Gas.helium(1e10), solver="direct", smoluchowski=False)
    assert big.keff_inflow == pytest.approx(off.keff_inflow, rel=1e-5)
    low = nh.effective_conductivity(bed, glass, nh.Gas.helium(1.0), solver="direct")
    assert vac.keff_inflow < low.keff_inflow < big.keff_inflow


# ------------------------------------------------------------------------------------------ geometry
@pytest.mark.parametrize("gap", [1e-12, 1e-10, 1e-8])
def test_tiny_gaps_approach_the_point_contact(gap):
    glass, gas = nh.materials.GLASS, nh.Gas.helium(1e5, 300.0)
    near = nh.effective_conductivity(nh.gallery.chain(4, R, gap=gap), glass, gas, solver="direct")
    touch = nh.effective_conductivity(nh.gallery.chain(4, R, gap=0.0), glass, gas, solver="direct")
    assert np.isfinite(near.keff_inflow)
    assert near.heat_inflow == pytest.approx(touch.heat_inflow, rel=1e-3)


def test_overlaps_up_to_the_bound_and_beyond():
    glass, gas = nh.materials.GLASS, nh.Gas.helium(1e5, 300.0)
    d = 0.1 * R  # the default bound
    res = nh.effective_conductivity(nh.gallery.chain(4, R, gap=-d * (1 - 1e-9)), glass, gas, solver="direct")
    assert np.isfinite(res.keff_inflow) and res.n_contacts == 3
    with pytest.raises(nh.InputError, match="overlap by more than"):
        nh.gallery.chain(4, R, gap=-d * 1.01)


def test_most_grains_float():
    """A 3-grain bridge plus 200 isolated grains: the 200 are reported, the bridge alone carries the heat."""
    bridge = nh.gallery.chain(3, R, gap=-1e-7, wall_gap=-1e-7)
    rng = np.random.default_rng(0)
    g = np.stack(np.meshgrid(np.arange(10), np.arange(20), indexing="ij"), -1).reshape(-1, 2)
    iso = np.column_stack([(g[:, 0] + 2) * 3 * R, (g[:, 1] - 10) * 3 * R, np.full(200, 3 * R)])
    iso[:, 2] += rng.uniform(-0.2, 0.2, 200) * R
    pos = np.vstack([bridge.positions, iso])
    box = nh.Box([-R, -31 * R, bridge.box.lo[2]], [36 * R, 31 * R, bridge.box.hi[2]])
    pk = nh.Packing(pos, np.full(len(pos), R), box=box)
    glass, gas = nh.materials.GLASS, nh.Gas.helium(0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", C.AlphaRangeWarning)
        res = nh.effective_conductivity(pk, glass, gas, solver="direct")
        ref = nh.effective_conductivity(bridge.replace(box=box), glass, gas, solver="direct")
    assert res.n_floating == 200 and res.network.n_floating_clusters == 200
    assert res.heat_inflow == pytest.approx(ref.heat_inflow, rel=1e-12)


def test_single_grain_bridging_the_walls():
    glass, gas = nh.materials.GLASS, nh.Gas.helium(1e5, 300.0)
    dw = 1e-6
    pk = nh.gallery.chain(1, R, wall_gap=-dw)
    res = nh.effective_conductivity(pk, glass, gas, solver="rs")
    Gw = res.conductance.G
    assert Gw.size == 2 and Gw[0] == pytest.approx(Gw[1])
    assert res.heat_inflow == pytest.approx(Gw[0] / 2, rel=1e-12)
    assert res.temperature[0] == pytest.approx(gas.temperature, abs=1e-12)
    assert np.isnan(res.keff_gradient)  # one bin: no gradient to fit, said as NaN (null in JSON)


def test_degenerate_planar_packing():
    """Every grain in one plane: heat along the plane is a 2-D network; heat across it sees one layer of
    wall-bridging grains, each a parallel path."""
    glass, gas = nh.materials.GLASS, nh.Gas.helium(1e5, 300.0)
    pk = nh.gallery.simple_cubic((6, 5, 1), R, gap=-1e-7)
    along = nh.effective_conductivity(pk, glass, gas, axis="x", solver="direct")
    assert along.n_floating == 0 and np.isfinite(along.keff_gradient)
    across = nh.effective_conductivity(pk, glass, gas, axis="z", solver="direct")
    G = across.conductance.G
    assert across.heat_inflow == pytest.approx(30 * G[across.units.wall >= 0][0] / 2, rel=1e-9)


@pytest.mark.parametrize("contrast", [1.0, 1e10])
def test_auto_solver_falls_back_to_amg_at_high_contrast(bed, contrast):
    u = find_units(bed)
    G = 1e-3 * 10 ** (np.random.default_rng(1).random(u.n_units) * np.log10(contrast))
    net = assemble(u, G)
    xd, _ = solve_linear(net.A, net.b, "direct")
    x, st = solve_linear(net.A, net.b, "auto", tol=1e-10)
    assert np.max(np.abs(x - xd)) < 1e-7 and st.residual < 1e-9
    assert st.solver == ("auto:jacobi-cg" if contrast == 1.0 else "auto:jacobi-cg>rs")
