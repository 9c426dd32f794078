"""The conductance network: weighted graph Laplacian with the Dirichlet walls eliminated (model.md (M23)-(M24)).

Steady state: for every grain i, sum_j G_ij (T_j - T_i) + sum_w G_iw (T_w - T_i) = 0. With the wall nodes
eliminated the system A T = b is symmetric; it is positive-definite once every component touches a wall.
Components that touch no wall ("floating clusters") make A singular: they are found with
scipy.sparse.csgraph, reported, and left out of the solve (their temperature is NaN).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .contact_units import HOT


def components(n: int, i, j):
    """Connected components of the graph of n grains joined by the units (i, j): (count, label per grain).

    Floating clusters (walled cells) and the constant null space of each cluster (periodic cells) are found
    with it.

    Examples
    --------
    >>> components(4, np.array([0, 2]), np.array([1, 3]))[0]
    2
    """
    i, j = np.asarray(i), np.asarray(j)
    return connected_components(sp.coo_matrix((np.ones(i.size), (i, j)), shape=(n, n)), directed=False)


@dataclass(frozen=True, eq=False)
class Network:
    """The reduced linear system over the active (non-floating) grains.

    Attributes
    ----------
    A : (n, n) scipy.sparse.csr_matrix
        Symmetric positive-definite matrix over the active grains [W/K].
    b : (n,) float64
        Right-hand side, sum of G_iw T_w [W].
    active : (N,) bool
        Grains in the solve.
    index : (N,) int64
        Position of each grain in the reduced system, -1 for floating grains.
    floating : (N,) bool
        Grains in components that touch neither wall.
    n_floating_clusters : int
    T_cold, T_hot : float
        Wall temperatures [K].
    g_cold, g_hot : (n,) float64
        Each active grain's total conductance to the cold and to the hot wall [W/K].
    """

    A: sp.csr_matrix
    b: np.ndarray
    active: np.ndarray
    index: np.ndarray
    floating: np.ndarray
    n_floating_clusters: int
    T_cold: float
    T_hot: float
    g_cold: np.ndarray
    g_hot: np.ndarray

    def wall_heat(self, x):
        """(Q_in, Q_out) [W]: heat from the hot wall into the grains and from the grains into the cold wall,
        for reduced temperatures x."""
        return float(np.dot(self.g_hot, self.T_hot - x)), float(np.dot(self.g_cold, x - self.T_cold))

    @property
    def n_floating(self) -> int:
        """Number of floating grains."""
        return int(np.count_nonzero(self.floating))

    def full_temperature(self, x) -> np.ndarray:
        """Scatter a reduced solution back to all N grains (NaN for floating grains)."""
        T = np.full(self.active.shape[0], np.nan)
        T[self.active] = x
        return T


def laplacian(n: int, i, j, G) -> sp.csr_matrix:
    """Weighted graph Laplacian L = D - W of the grain-grain edges (i, j, G) [W/K].

    Examples
    --------
    >>> L = laplacian(3, [0, 1], [1, 2], [1.0, 2.0])
    >>> L.toarray()
    array([[ 1., -1.,  0.],
           [-1.,  3., -2.],
           [ 0., -2.,  2.]])
    """
    i = np.asarray(i, np.int64)
    j = np.asarray(j, np.int64)
    G = np.asarray(G, np.float64)
    W = sp.coo_matrix((np.concatenate([G, G]), (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n))
    deg = (np.bincount(i, G, n) + np.bincount(j, G, n)).astype(np.float64)
    return (sp.diags(deg) - W).tocsr()


def assemble(units, G, T_cold: float = 0.0, T_hot: float = 1.0) -> Network:
    """Assemble A T = b with Dirichlet walls at T_cold (lo) and T_hot (hi) eliminated.

    Units with G = 0 (e.g. separated units of the contact-radius model, or vacuum gaps) carry no heat and
    do not connect their grains.

    Examples
    --------
    >>> import netheat as nh
    >>> from netheat.contact_units import find_units
    >>> u = find_units(nh.gallery.chain(3, 1e-3, gap=1e-6))
    >>> net = assemble(u, np.ones(u.n_units))
    >>> net.A.toarray()
    array([[ 2., -1.,  0.],
           [-1.,  2., -1.],
           [ 0., -1.,  2.]])
    """
    n = units.n_grains
    G = np.asarray(G, np.float64)
    gg = (units.wall < 0) & (G > 0)
    gw = (units.wall >= 0) & (G > 0)
    i, j, Ggg = units.i[gg], units.j[gg], G[gg]
    iw, Gw, role = units.i[gw], G[gw], units.wall[gw]

    n_comp, label = components(n, i, j)
    touches = np.zeros(n_comp, bool)
    touches[label[iw]] = True
    floating = ~touches[label]
    n_float_clusters = int(np.count_nonzero(~touches))
    active = ~floating
    index = np.full(n, -1, np.int64)
    index[active] = np.arange(np.count_nonzero(active))

    # Edges between active grains only (a floating grain's edges stay inside its own component).
    keep = active[i]
    na = int(np.count_nonzero(active))
    L = laplacian(na, index[i[keep]], index[j[keep]], Ggg[keep])
    hot = role == HOT
    g_hot = np.bincount(index[iw[hot]], Gw[hot], na).astype(np.float64)
    g_cold = np.bincount(index[iw[~hot]], Gw[~hot], na).astype(np.float64)
    b = g_hot * T_hot + g_cold * T_cold
    A = (L + sp.diags(g_hot + g_cold)).tocsr()
    A.sum_duplicates()
    A.sort_indices()
    return Network(A, b, active, index, floating, n_float_clusters, float(T_cold), float(T_hot), g_cold, g_hot)
