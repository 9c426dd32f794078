"""Figures of grain-scale quantities: axisymmetric intensity maps (paper Figs 7 and 9) and correlation
scatter plots with the Pearson coefficient (paper Figs 10 and 11).

Every figure function returns a :class:`matplotlib.figure.Figure` built without pyplot, so nothing leaks into
pyplot's global state and any backend (Agg included) can save it: ``fig.savefig("map.png")``. The map itself
is computed by :func:`axisymmetric_map`, which returns plain arrays.

Examples
--------
>>> import netheat as nh
>>> from netheat.microstructure import structure
>>> pk = nh.gallery.fcc((4, 4, 4), 1e-3, periodic=(False, False, False))
>>> st = structure(pk)
>>> m = packing_map(pk, st.S6, name="S6")
>>> fig = map_figure(m, label="S6", unit="-")
>>> fig.axes[0].get_xlabel()
'x_radial (mm)'
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .packing import axis_index

#: Lengths on figure axes are shown in millimetres (grains of a few mm).
LENGTH_UNITS = {"m": 1.0, "mm": 1e3, "um": 1e6}


@dataclass(frozen=True)
class AxisymmetricMap:
    """Bin means of a per-grain quantity over (radial distance, height), as in the paper's Figs 7 and 9.

    Attributes
    ----------
    r_edges : (nr + 1,) float array [m]
        Radial bin edges (distance from the map axis), from 0.
    z_edges : (nz + 1,) float array [m]
        Bin edges along the map axis.
    mean : (nr, nz) float array
        Mean of the quantity over the grains whose centre falls in each bin; NaN where a bin is empty.
    count : (nr, nz) int array
        Grains per bin.
    axis : int
        The map axis (0, 1, 2).
    name : str
        What was mapped.

    Examples
    --------
    >>> import numpy as np
    >>> m = axisymmetric_map([[0.5, 0, 0.5], [1.5, 0, 0.5]], [1.0, 3.0], bin_width=1.0)
    >>> m.mean.tolist(), m.count.tolist()
    ([[1.0], [3.0]], [[1], [1]])
    """

    r_edges: np.ndarray
    z_edges: np.ndarray
    mean: np.ndarray
    count: np.ndarray
    axis: int = 2
    name: str = ""

    @property
    def r_centers(self) -> np.ndarray:
        """Bin centres in x_radial [m]."""
        return 0.5 * (self.r_edges[1:] + self.r_edges[:-1])

    @property
    def z_centers(self) -> np.ndarray:
        """Bin centres along the axis [m]."""
        return 0.5 * (self.z_edges[1:] + self.z_edges[:-1])

    @property
    def filled(self) -> np.ndarray:
        """(nr, nz) bool: bins with at least one grain."""
        return self.count > 0


def axisymmetric_map(positions, values, bin_width: float, axis="z", center=(0.0, 0.0), r_max: float | None = None,
                     z_range=None, mask=None, name: str = "") -> AxisymmetricMap:
    """Map a per-grain quantity onto a grid over (x_radial, z) by averaging the grains in each bin.

    Following the paper (section 4.1), the cylinder is swept by a radial section: each grain falls in the bin
    of its radial distance from the axis, x_radial, and its height z, and each bin holds the mean over its
    grains. The paper uses bins one grain diameter wide in both directions.

    Parameters
    ----------
    positions : (N, 3) array_like [m]
    values : (N,) array_like
        Any per-grain quantity (S6, phi_V, k_zz / k_s, theta_z, Q_flow, temperature, ...). Grains with a NaN
        value are left out.
    bin_width : float [m]
        Bin width in x_radial and z (one grain diameter in the paper).
    axis : {'x', 'y', 'z'} or int
        The symmetry axis.
    center : (2,) floats [m]
        The axis position in the plane normal to it (in axis order, as :class:`~netheat.Cylinder`).
    r_max : float, optional
        Outer radial edge [m] (default: the largest x_radial, rounded up to whole bins).
    z_range : (2,) floats, optional
        Range along the axis [m] (default: the grain centres' range, lower end on the first grain).
    mask : (N,) bool array, optional
        Grains to include (e.g. ``~structure.surface``).
    name : str
        Label stored with the map.

    Returns
    -------
    AxisymmetricMap

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> p = rng.random((1000, 3)) * 2 - 1
    >>> m = axisymmetric_map(p, np.ones(1000), bin_width=0.5)
    >>> float(np.nanmax(np.abs(m.mean - 1.0))), int(m.count.sum())
    (0.0, 1000)
    """
    pos = np.asarray(positions, dtype=np.float64)
    val = np.asarray(values, dtype=np.float64).reshape(-1)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise InputError(f"positions must have shape (N, 3), got {pos.shape}", field="positions", value=pos.shape)
    if val.shape[0] != pos.shape[0]:
        raise InputError(f"values has {val.shape[0]} entries for {pos.shape[0]} grains", field="values",
                         value=val.shape)
    w = float(bin_width)
    if not np.isfinite(w) or w <= 0:
        raise InputError(f"bin_width must be positive and finite [m], got {bin_width!r}", field="bin_width",
                         value=bin_width)
    a = axis_index(axis)
    pa, pb = [k for k in range(3) if k != a]
    c = np.asarray(center, dtype=np.float64).reshape(2)
    rho = np.hypot(pos[:, pa] - c[0], pos[:, pb] - c[1])
    z = pos[:, a]
    keep = np.isfinite(val)
    if mask is not None:
        m = np.asarray(mask, bool).reshape(-1)
        if m.shape != keep.shape:
            raise InputError(f"mask has {m.shape[0]} entries for {pos.shape[0]} grains", field="mask",
                             value=m.shape)
        keep &= m
    if not keep.any():
        raise InputError("no grain left to map (all masked or NaN)", field="values")
    if r_max is None:
        r_max = w * max(1, int(np.ceil(rho[keep].max() / w)))
    if z_range is None:
        z_lo = float(z[keep].min())
        z_range = (z_lo, z_lo + w * max(1, int(np.ceil((z[keep].max() - z_lo) / w + 1e-12))))
    z_lo, z_hi = (float(v) for v in z_range)
    if not (r_max > 0 and z_hi > z_lo):
        raise InputError(f"empty map range: r_max={r_max!r}, z_range={z_range!r}", field="z_range",
                         value=(r_max, z_range))
    r_edges = np.arange(0.0, r_max + 0.5 * w, w)
    if r_edges[-1] < r_max - 1e-12 * w:
        r_edges = np.append(r_edges, r_edges[-1] + w)
    nz = max(1, int(np.ceil((z_hi - z_lo) / w - 1e-9)))
    z_edges = z_lo + w * np.arange(nz + 1)
    # Points on the last edge belong to the last bin (np.histogram2d's convention).
    total, _, _ = np.histogram2d(rho[keep], z[keep], bins=(r_edges, z_edges), weights=val[keep])
    count, _, _ = np.histogram2d(rho[keep], z[keep], bins=(r_edges, z_edges))
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.where(count > 0, count, 1.0), np.nan)
    return AxisymmetricMap(r_edges, z_edges, mean, count.astype(np.int64), a, name)


def packing_map(packing, values, bin_width: float | None = None, mask=None, name: str = "",
                axis=None) -> AxisymmetricMap:
    """:func:`axisymmetric_map` about the packing's own axis: the cylinder axis of a cylinder container, else
    the vertical line through the box centre; bins one mean grain diameter wide by default, the radial range
    out to the cylinder wall and the rows from the floor (lower wall or box face) up to the highest grain.

    Examples
    --------
    >>> import numpy as np, netheat as nh
    >>> pk = nh.gallery.simple_cubic((4, 4, 4), 1e-3)
    >>> m = packing_map(pk, pk.positions[:, 2])
    >>> m.mean.shape
    (3, 4)
    """
    w = 2.0 * float(np.mean(packing.radii)) if bin_width is None else bin_width
    c = packing.container
    if c is not None:
        a = c.axis if axis is None else axis_index(axis)
        center, r_max = c.center, c.radius
        if a != c.axis:
            raise InputError(f"a map about {'xyz'[a]} in a cylinder along {'xyz'[c.axis]} is not axisymmetric",
                             field="axis", value="xyz"[a])
    else:
        a = 2 if axis is None else axis_index(axis)
        mid = 0.5 * (packing.box.lo + packing.box.hi)
        center, r_max = tuple(mid[k] for k in range(3) if k != a), None
    # Rows start at the floor (the lower wall or box face), so that bins are layers above it.
    wall = packing.wall(a, "lo")
    z_lo = wall.position if wall is not None else float(packing.box.lo[a])
    z_top = float(packing.positions[:, a].max())
    z_hi = z_lo + w * max(1, int(np.ceil((z_top - z_lo) / w + 1e-12)))
    return axisymmetric_map(packing.positions, values, w, axis=a, center=center, r_max=r_max, z_range=(z_lo, z_hi),
                            mask=mask, name=name)


def _axis_label(name: str, unit: str) -> str:
    return f"{name} ({unit})" if unit else name


def map_figure(m: AxisymmetricMap, label: str = "", unit: str = "-", length_unit: str = "mm", cmap="viridis",
               vmin=None, vmax=None, mirror: bool = False, title: str | None = None, figsize=(4.0, 5.0)):
    """An intensity map of an :class:`AxisymmetricMap` (paper Figs 7, 9): x_radial across, z up.

    Parameters
    ----------
    m : AxisymmetricMap
    label, unit : str
        Colour-bar label and unit of the mapped quantity (``'-'`` for dimensionless).
    length_unit : {'mm', 'm', 'um'}
        Unit of the x_radial and z axes.
    cmap, vmin, vmax
        Passed to ``pcolormesh``.
    mirror : bool
        Draw the section from -R to R (the map reflected about the axis), like a cut through the cylinder.
    title : str, optional
    figsize : (2,) floats [inch]

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> m = axisymmetric_map(np.random.default_rng(1).random((100, 3)) * 1e-2, np.ones(100), 2e-3)
    >>> fig = map_figure(m, label="phi_V", unit="-")
    >>> fig.axes[0].get_ylabel()
    'z (mm)'
    """
    from matplotlib.figure import Figure

    if length_unit not in LENGTH_UNITS:
        raise InputError(f"length_unit must be one of {', '.join(LENGTH_UNITS)}, got {length_unit!r}",
                         field="length_unit", value=length_unit)
    s = LENGTH_UNITS[length_unit]
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot()
    r_edges, data = m.r_edges * s, np.ma.masked_invalid(m.mean)
    if mirror:
        r_edges = np.concatenate([-r_edges[:0:-1], r_edges])
        data = np.ma.concatenate([data[::-1], data], axis=0)
    mesh = ax.pcolormesh(r_edges, m.z_edges * s, data.T, cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
    ax.set_aspect("equal")
    ax.set_xlabel(_axis_label("x_radial", length_unit))
    ax.set_ylabel(_axis_label("xyz"[m.axis], length_unit))
    cb = fig.colorbar(mesh, ax=ax)
    cb.set_label(_axis_label(label or m.name, unit))
    if title:
        ax.set_title(title)
    return fig


def maps_figure(maps, label: str = "", unit: str = "-", titles=None, length_unit: str = "mm", cmap="viridis",
                vmin=None, vmax=None, panel_size=(3.0, 4.5)):
    """Several maps side by side on one colour scale, e.g. the evolution of S6 with vibration (Fig 7).

    Examples
    --------
    >>> import numpy as np
    >>> p = np.random.default_rng(2).random((200, 3)) * 1e-2
    >>> fig = maps_figure([axisymmetric_map(p, p[:, 2], 2e-3), axisymmetric_map(p, 2 * p[:, 2], 2e-3)],
    ...                   label="z", unit="m", titles=["a", "b"])
    >>> len(fig.axes)
    3
    """
    from matplotlib.figure import Figure

    maps = list(maps)
    if not maps:
        raise InputError("maps_figure needs at least one map", field="maps")
    s = LENGTH_UNITS.get(length_unit)
    if s is None:
        raise InputError(f"length_unit must be one of {', '.join(LENGTH_UNITS)}, got {length_unit!r}",
                         field="length_unit", value=length_unit)
    allv = np.concatenate([mm.mean[np.isfinite(mm.mean)] for mm in maps])
    vmin = float(allv.min()) if vmin is None and allv.size else vmin
    vmax = float(allv.max()) if vmax is None and allv.size else vmax
    fig = Figure(figsize=(panel_size[0] * len(maps) + 1.0, panel_size[1]), layout="constrained")
    axes = fig.subplots(1, len(maps), squeeze=False)[0]
    mesh = None
    for k, (ax, mm) in enumerate(zip(axes, maps)):
        mesh = ax.pcolormesh(mm.r_edges * s, mm.z_edges * s, np.ma.masked_invalid(mm.mean).T, cmap=cmap,
                             vmin=vmin, vmax=vmax, shading="flat")
        ax.set_aspect("equal")
        ax.set_xlabel(_axis_label("x_radial", length_unit))
        if k == 0:
            ax.set_ylabel(_axis_label("xyz"[mm.axis], length_unit))
        if titles is not None:
            ax.set_title(str(titles[k]))
    cb = fig.colorbar(mesh, ax=list(axes))
    cb.set_label(_axis_label(label or maps[0].name, unit))
    return fig


def pearson(x, y) -> float:
    """Pearson correlation coefficient of the finite pairs (NaN if fewer than 2, or one side is constant).

    Examples
    --------
    >>> round(pearson([1, 2, 3, 4], [2, 4, 5, 9]), 6)
    0.964764
    """
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    y = np.asarray(y, dtype=np.float64).reshape(-1)
    if x.shape != y.shape:
        raise InputError(f"x and y differ in length ({x.size} and {y.size})", field="y", value=(x.size, y.size))
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 2 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    from scipy.stats import pearsonr
    return float(pearsonr(x, y).statistic)


def map_pairs(a: AxisymmetricMap, b: AxisymmetricMap):
    """The bin means of two maps on the same grid, where both are filled: the points of Fig 10.

    Examples
    --------
    >>> import numpy as np
    >>> p = np.random.default_rng(3).random((300, 3))
    >>> x, y = map_pairs(axisymmetric_map(p, p[:, 2], 0.25), axisymmetric_map(p, -p[:, 2], 0.25))
    >>> round(pearson(x, y), 6)
    -1.0
    """
    if a.mean.shape != b.mean.shape or not (np.allclose(a.r_edges, b.r_edges) and np.allclose(a.z_edges, b.z_edges)):
        raise InputError("the two maps have different grids; build them with the same bin_width, r_max and "
                         "z_range", field="maps")
    ok = a.filled & b.filled & np.isfinite(a.mean) & np.isfinite(b.mean)
    return a.mean[ok], b.mean[ok]


def scatter_figure(x, y, xlabel: str, ylabel: str, xunit: str = "-", yunit: str = "-", title: str | None = None,
                   label: str | None = None, figsize=(4.0, 3.5), **scatter_kw):
    """A scatter plot of two quantities with their Pearson coefficient r in the legend (paper Figs 10, 11).

    ``x`` and ``y`` are per-grain arrays, or the bin means of two maps (:func:`map_pairs`) as in the paper.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0, 12, 50)
    >>> fig = scatter_figure(x, 2 * x + 1, "S6", "k_zz / k_s")
    >>> fig.axes[0].get_legend().get_texts()[0].get_text()
    'r = 1.000 (n = 50)'
    """
    from matplotlib.figure import Figure

    x = np.asarray(x, dtype=np.float64).reshape(-1)
    y = np.asarray(y, dtype=np.float64).reshape(-1)
    r = pearson(x, y)
    ok = np.isfinite(x) & np.isfinite(y)
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot()
    kw = {"s": 12, "alpha": 0.7}
    kw.update(scatter_kw)
    text = f"r = {r:.3f} (n = {int(ok.sum())})"
    ax.scatter(x[ok], y[ok], label=text if label is None else f"{label}: {text}", **kw)
    ax.set_xlabel(_axis_label(xlabel, xunit))
    ax.set_ylabel(_axis_label(ylabel, yunit))
    ax.legend(loc="best", frameon=False)
    if title:
        ax.set_title(title)
    return fig
