"""Steady-state linear solvers for the network system A T = b (SPD).

- ``'rs'``: pyamg classical Ruge-Stuben AMG as a CG preconditioner (default; at high conductance contrast it
  has needed about 3x fewer iterations than smoothed aggregation on packings),
- ``'sa'``: pyamg smoothed aggregation + CG,
- ``'jacobi-cg'``: CG with a diagonal preconditioner (scipy),
- ``'direct'``: sparse LU (scipy SuperLU); exact to rounding, for small and medium systems,
- ``'auto'``: Jacobi-CG capped at ``AUTO_JACOBI_MAXITER`` iterations, then Ruge-Stuben AMG-CG from where it
  stopped. On packings at moderate contrast Jacobi-CG was the fastest method at every size (no set-up; see
  benchmarks/speed_accuracy.md); at high contrast it needs hundreds of iterations and AMG takes over, so the
  cap bounds the loss to about the cost of the AMG set-up.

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
#: Iterations of Jacobi-CG that ``solver='auto'`` tries before it switches to Ruge-Stuben AMG-CG.
AUTO_JACOBI_MAXITER = 300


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


def _splu(A):
    """SuperLU of an SPD matrix: minimum-degree ordering on A + A^T and symmetric mode (diagonal pivots),
    which on packings was 10x faster than SuperLU's defaults and made half the fill."""
    return spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})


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
        t_auto = time.perf_counter()
        try:
            x, st = solve_linear(A, b, "jacobi-cg", tol=tol, maxiter=AUTO_JACOBI_MAXITER, x0=x0)
            st.solver = "auto:jacobi-cg"
            return x, st
        except SolverError as exc:
            x_j = getattr(exc, "x", None)
            x, st = solve_linear(A, b, "rs", tol=tol, maxiter=maxiter, x0=x_j)
            st.solver = "auto:jacobi-cg>rs"
            st.iterations += AUTO_JACOBI_MAXITER
            st.seconds = time.perf_counter() - t_auto
            return x, st
    if n == 0:
        return np.zeros(0), SolveStats(solver, 0, 0.0, 0.0, tol=tol)
    if not (np.all(np.isfinite(A.data)) and np.all(np.isfinite(b))):
        raise SolverError("the system holds NaN or inf", solver=solver)
    amax = float(np.max(np.abs(A.data))) if A.nnz else 0.0
    if amax > 0 and not 2.0 ** -400 < amax < 2.0 ** 400:
        # Extreme conductances (k ~ 1e300) would overflow inside AMG set-up and CG; x is unchanged by scaling
        # A and b with the same power of two, and so is every relative residual.
        s = 2.0 ** -float(np.round(np.log2(amax)))
        return solve_linear(A * s, b * s, solver=solver, tol=tol, maxiter=maxiter, x0=x0)
    t0 = time.perf_counter()
    history = []
    hierarchy = ""
    setup = 0.0
    if solver == "direct":
        x = _splu(A).solve(b)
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
        err = SolverError(f"no convergence to relative residual {tol:g}", residual=res, iterations=its,
                          solver=solver)
        err.x = x  # the last iterate, e.g. a warm start for another method
        raise err
    return x, st


# ---------------------------------------------------------------------------------------------- transient
@dataclass
class TransientStats:
    """What a transient reference run did."""

    method: str
    steps: int
    dt: float
    simulated_time: float
    seconds: float
    energy_imbalance: float
    dt_max: float = float("nan")
    history: list = field(default_factory=list, repr=False)
    snapshots: dict = field(default_factory=dict, repr=False)


def heat_capacity(packing, solid, active=None) -> np.ndarray:
    """m c_p of each grain [J/K] (M24): (4/3) pi r^3 rho c_p."""
    C = 4.0 / 3.0 * np.pi * packing.radii ** 3 * solid.density * solid.heat_capacity
    return C if active is None else C[active]


def explicit_step_limit(A, C) -> float:
    """Largest stable explicit-Euler step 2 / lambda_max(C^-1 A) [s] (lambda_max of the symmetric
    C^-1/2 A C^-1/2, by Lanczos).

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> A = sp.diags([-np.ones(9), 2 * np.ones(10), -np.ones(9)], [-1, 0, 1], format="csr")
    >>> round(explicit_step_limit(A, np.ones(10)), 4)  # 2 / (2 + 2 cos(pi/11))
    0.5103
    """
    s = 1.0 / np.sqrt(np.asarray(C, dtype=np.float64))
    S = sp.diags(s)
    B = (S @ A @ S).tocsr()
    n = B.shape[0]
    if n <= 200:
        lam = float(np.linalg.eigvalsh(B.toarray()).max())
    else:
        lam = float(spla.eigsh(B, k=1, which="LA", return_eigenvectors=False, tol=1e-6)[0])
    # Lanczos converges to lambda_max from below; a 1 % margin keeps the bound safe.
    return 2.0 / (lam * (1.0 + 1e-2 if n > 200 else 1.0))


def _lambda_min(A, C) -> float:
    """Smallest eigenvalue of C^-1 A (the slowest thermal relaxation rate) [1/s], by LOBPCG with an AMG
    preconditioner (dense for small systems)."""
    s = 1.0 / np.sqrt(np.asarray(C, dtype=np.float64))
    B = (sp.diags(s) @ A @ sp.diags(s)).tocsr()
    n = B.shape[0]
    if n <= 400:
        return float(np.linalg.eigvalsh(B.toarray()).min())
    import pyamg
    ml = pyamg.smoothed_aggregation_solver(B)
    X = np.random.default_rng(0).random((n, 1))
    vals, _ = spla.lobpcg(B, X, M=ml.aspreconditioner(), largest=False, tol=1e-6, maxiter=200)
    return float(vals[0])


def transient(network, C, method: str = "implicit", balance_tol: float = 1e-6, dt: float | None = None,
              max_steps: int = 10_000_000, T0=None, force: bool = False, check_every: int = 10,
              max_seconds: float | None = None, inner: str = "lu", record=()):
    """Integrate m c_p dT/dt = b - A T (M24) from T0 (default: the cold-wall temperature) until the energy
    balance |Q_in - Q_out| / Q_in falls below ``balance_tol``, as the paper's LIGGGHTS code did.

    This is a reference for the speed-against-accuracy chart, not the product: the steady state is one solve.

    Parameters
    ----------
    network : Network
    C : (n,) heat capacities of the active grains [J/K]
    method : {'explicit', 'implicit'}
        'explicit': forward Euler at ``dt`` (default 0.9 x the stability limit 2/lambda_max(C^-1 A)); a larger
        step is refused unless ``force=True``, and a forced run that diverges raises SolverError.
        'implicit': backward Euler (unconditionally stable; default dt = 0.05 / lambda_min(C^-1 A), a
        twentieth of the slowest relaxation time), each step solved by a sparse LU factorisation made once
        (``inner='lu'``) or by Ruge-Stuben AMG-CG at relative residual 1e-12 (``inner='amg'``, for systems
        too large to factorise).

    record : iterable of float
        Balance tolerances (above ``balance_tol``) at which to keep a snapshot: ``stats.snapshots[tol]`` =
        (T, seconds, steps) when the imbalance first fell below ``tol`` (one run serves several stopping rules).

    Returns
    -------
    T : (n,) temperatures of the active grains [K]
    stats : TransientStats
    """
    A = network.A
    C = np.asarray(C, dtype=np.float64)
    b = network.b
    n = A.shape[0]
    t0 = time.perf_counter()
    T = np.full(n, network.T_cold) if T0 is None else np.array(T0, dtype=np.float64)
    if method == "explicit":
        dt_max = explicit_step_limit(A, C)
        if dt is None:
            dt = 0.9 * dt_max
        elif dt > dt_max and not force:
            raise InputError(f"explicit step {dt:.4g} s exceeds the stability limit 2/lambda_max(C^-1 A) = "
                             f"{dt_max:.4g} s; use a smaller dt or method='implicit'", field="dt", value=dt)
        invC = dt / C

        def step(T):
            return T + invC * (b - A @ T)
    elif method == "implicit":
        dt_max = float("inf")
        if dt is None:
            dt = 0.05 / _lambda_min(A, C)
        M = (sp.diags(C / dt) + A).tocsr()
        if inner == "lu":
            lu = _splu(M)

            def step(T):
                return lu.solve(C / dt * T + b)
        elif inner == "amg":
            import pyamg
            ml = pyamg.ruge_stuben_solver(M)

            def step(T):
                return ml.solve(C / dt * T + b, x0=T, tol=1e-12, accel="cg", maxiter=200)
        else:
            raise InputError(f"inner must be 'lu' or 'amg', got {inner!r}", field="inner", value=inner)
    else:
        raise InputError(f"method must be 'explicit' or 'implicit', got {method!r}", field="method", value=method)
    history = []
    snaps = {}
    pending = sorted((float(r) for r in record), reverse=True)
    imb = float("inf")
    amp = max(abs(network.T_hot), abs(network.T_cold), 1.0) * 10.0
    k = 0
    for k in range(1, max_steps + 1):
        T = step(T)
        if k % check_every == 0 or k == max_steps:
            if not np.all(np.isfinite(T)) or np.max(np.abs(T)) > amp:
                raise SolverError(f"{method} integration diverged at step {k} (dt = {dt:.4g} s, limit "
                                  f"{dt_max:.4g} s)", iterations=k, solver=f"transient-{method}")
            q_in, q_out = network.wall_heat(T)
            imb = abs(q_in - q_out) / abs(q_in) if q_in else float("inf")
            history.append((k * dt, imb))
            while pending and imb < pending[0]:
                snaps[pending.pop(0)] = (T.copy(), time.perf_counter() - t0, k)
            if imb < balance_tol:
                break
            if max_seconds is not None and time.perf_counter() - t0 > max_seconds:
                break
    return T, TransientStats(method, k, float(dt), k * float(dt), time.perf_counter() - t0, imb, dt_max, history,
                             snaps)
