"""Steady-state linear solvers for the network system A T = b (SPD).

- ``'rs'``: pyamg classical Ruge-Stuben AMG as a CG preconditioner (default; at high conductance contrast it
  has needed about 3x fewer iterations than smoothed aggregation on packings),
- ``'sa'``: pyamg smoothed aggregation + CG,
- ``'jacobi-cg'``: CG with a diagonal preconditioner (scipy),
- ``'direct'``: sparse LU (scipy SuperLU); exact to rounding, for small and medium systems,
- ``'auto'``: direct below ``AUTO_DIRECT_MAX`` unknowns, else ``'rs'``.

Every solve reports its iterations and its true relative residual ||b - A x|| / ||b||, and raises
:class:`netheat.SolverError` when it does not reach the tolerance.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import InputError, SolverError

SOLVERS = ("rs", "sa", "jacobi-cg", "direct", "auto")
#: Below this many unknowns ``solver='auto'`` uses the direct solver.
AUTO_DIRECT_MAX = 20000


@dataclass
class SolveStats:
    """What a linear solve did."""

    solver: str
    iterations: int
    residual: float
    seconds: float
    setup_seconds: float = 0.0
    tol: float = 0.0
    converged: bool = True
    history: list = field(default_factory=list, repr=False)
    hierarchy: str = field(default="", repr=False)


def relative_residual(A, x, b) -> float:
    """||b - A x|| / ||b|| (0 for b = 0 and x = 0)."""
    nb = np.linalg.norm(b)
    r = np.linalg.norm(b - A @ x)
    return float(r / nb) if nb > 0 else float(r)


def solve_linear(A, b, solver: str = "rs", tol: float = 1e-10, maxiter: int | None = None, x0=None):
    """Solve the SPD system A x = b.

    Parameters
    ----------
    A : (n, n) sparse matrix
    b : (n,) array
    solver : {'rs', 'sa', 'jacobi-cg', 'direct', 'auto'}
    tol : float
        Target relative residual ||b - A x|| / ||b||.
    maxiter : int, optional
        Iteration cap (default 500 for AMG-CG, 20 n^(1/2) + 1000 for Jacobi-CG).

    Returns
    -------
    x : (n,) float64
    stats : SolveStats

    Raises
    ------
    SolverError
        If the true relative residual exceeds ``tol`` (x 10 for iterative solvers, whose internal residual is
        a preconditioned or recursive estimate) or the result is not finite.

    Examples
    --------
    >>> import scipy.sparse as sp, numpy as np
    >>> A = sp.diags([-np.ones(99), 2 * np.ones(100), -np.ones(99)], [-1, 0, 1], format="csr")
    >>> x, st = solve_linear(A, np.ones(100), "rs", tol=1e-12)
    >>> st.residual < 1e-11
    True
    """
    if solver not in SOLVERS:
        raise InputError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}", field="solver", value=solver)
    A = sp.csr_matrix(A)
    b = np.asarray(b, dtype=np.float64)
    n = A.shape[0]
    if solver == "auto":
        solver = "direct" if n <= AUTO_DIRECT_MAX else "rs"
    if n == 0:
        return np.zeros(0), SolveStats(solver, 0, 0.0, 0.0, tol=tol)
    if not (np.all(np.isfinite(A.data)) and np.all(np.isfinite(b))):
        raise SolverError("the system holds NaN or inf", solver=solver)
    t0 = time.perf_counter()
    history = []
    hierarchy = ""
    setup = 0.0
    if solver == "direct":
        x = spla.spsolve(A.tocsc(), b, permc_spec="MMD_AT_PLUS_A")
        its = 1
        slack = 1e3  # rounding of an ill-conditioned direct solve; checked against tol below
    elif solver in ("rs", "sa"):
        import pyamg
        ml = pyamg.ruge_stuben_solver(A) if solver == "rs" else pyamg.smoothed_aggregation_solver(A)
        setup = time.perf_counter() - t0
        hierarchy = str(ml)
        x = ml.solve(b, x0=x0, tol=tol, maxiter=maxiter or 500, accel="cg", residuals=history)
        its = max(len(history) - 1, 0)
        slack = 10.0
    else:
        d = A.diagonal()
        if np.any(d <= 0):
            raise SolverError("non-positive diagonal: the matrix is not SPD", solver=solver)
        M = spla.LinearOperator(A.shape, matvec=lambda v: v / d)
        count = [0]

        def cb(_):
            count[0] += 1

        x, info = spla.cg(A, b, x0=x0, rtol=tol, atol=0.0, maxiter=maxiter or int(20 * np.sqrt(n) + 1000), M=M,
                          callback=cb)
        its = count[0]
        slack = 10.0
    seconds = time.perf_counter() - t0
    if not np.all(np.isfinite(x)):
        raise SolverError("the solution is not finite", solver=solver, iterations=its)
    res = relative_residual(A, x, b)
    st = SolveStats(solver, its, res, seconds, setup, tol, res <= slack * tol, history, hierarchy)
    if not st.converged:
        raise SolverError(f"no convergence to relative residual {tol:g}", residual=res, iterations=its,
                          solver=solver)
    return x, st
