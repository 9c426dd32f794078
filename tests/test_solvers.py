"""The solver registry: every entry solves SPD systems to its tolerance, fails with figures, and a new solver is
one entry (no other edits: solve_linear and the CLI read the registry)."""

import numpy as np
import pytest
import scipy.sparse as sp

import netheat as nh
from netheat import solvers
from netheat.contact_units import find_units
from netheat.network import assemble
from netheat.solvers import SOLVERS, Attempt, Solver, solve_linear


def laplacian_1d(n=200):
    return sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csr")


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_every_solver_solves_a_known_system(name):
    """1-D Laplacian with Dirichlet ends: x_k = k (k = 1..n) for b = e_n (n + 1)."""
    n = 200
    A = laplacian_1d(n)
    x_true = np.arange(1, n + 1, dtype=float)
    x, st = solve_linear(A, A @ x_true, name, tol=1e-12)
    assert st.residual <= 1e-9 and np.allclose(x, x_true, rtol=1e-6)
    assert st.solver.startswith(name)


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_every_solver_agrees_with_direct_on_a_bed(name, random_bed):
    u = find_units(random_bed)
    G = 1e-3 * (1 + np.random.default_rng(2).random(u.n_units))
    net = assemble(u, G)
    ref, _ = solve_linear(net.A, net.b, "direct")
    x, st = solve_linear(net.A, net.b, name, tol=1e-11)
    assert np.max(np.abs(x - ref)) <= 1e-8 * np.max(np.abs(ref))


def test_a_new_solver_is_one_registry_entry(monkeypatch, tmp_path, capsys):
    """Register a solver (scipy's MINRES) and use it from Python and from the CLI without touching anything
    else."""
    import scipy.sparse.linalg as spla

    def minres(A, b, tol, maxiter, x0):
        x, info = spla.minres(A, b, x0=x0, rtol=tol, maxiter=maxiter or 5000)
        return Attempt(x, -1, 10.0)

    monkeypatch.setitem(SOLVERS, "minres", Solver(minres, "scipy MINRES (test)"))
    A = laplacian_1d(50)
    x, st = solve_linear(A, np.ones(50), "minres", tol=1e-12)
    assert st.solver == "minres" and st.residual < 1e-10
    from netheat.cli import main
    p = nh.write_packing(nh.gallery.simple_cubic((2, 2, 3), 1e-3, gap=-1e-7), tmp_path / "sc.dump")
    assert main(["keff", str(p), "--solver", "minres", "--json"]) == 0
    assert '"solver": "minres"' in capsys.readouterr().out


def test_unknown_solver_is_an_input_error():
    with pytest.raises(nh.InputError, match="solver must be one of rs, sa, jacobi-cg, direct, auto"):
        solve_linear(laplacian_1d(5), np.ones(5), "cholesky")


def test_a_solver_that_stops_short_raises_with_its_figures():
    A = laplacian_1d(400)
    with pytest.raises(nh.SolverError) as e:
        solve_linear(A, np.ones(400), "jacobi-cg", tol=1e-12, maxiter=5)
    assert e.value.solver == "jacobi-cg" and e.value.residual > 1e-12 and e.value.x.shape == (400,)


def test_extreme_scales_are_solved_exactly():
    """k ~ 1e300 must not overflow inside AMG: A and b are rescaled by a power of two (x is unchanged)."""
    A = laplacian_1d(100)
    b = np.ones(100)
    x, _ = solve_linear(A, b, "rs", tol=1e-12)
    for s in (2.0 ** 900, 2.0 ** -900):
        xs, st = solve_linear(A * s, b * s, "rs", tol=1e-12)
        assert np.array_equal(xs, x) and st.residual < 1e-11
    assert solvers.AUTO_JACOBI_MAXITER == 300
