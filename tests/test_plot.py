"""Tests of netheat.plot: axisymmetric maps (paper Figs 7, 9) and Pearson scatter plots (Fig 10)."""

from __future__ import annotations

import io

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import netheat as nh
from netheat.errors import InputError
from netheat.plot import (axisymmetric_map, map_figure, map_pairs, maps_figure, packing_map, pearson,
                          scatter_figure)

R = 1e-3


def points_in_cylinder(n, radius, height, seed=0, center=(0.0, 0.0)):
    rng = np.random.default_rng(seed)
    rho = radius * np.sqrt(rng.random(n))
    th = 2 * np.pi * rng.random(n)
    return np.column_stack([center[0] + rho * np.cos(th), center[1] + rho * np.sin(th), height * rng.random(n)])


def test_map_of_a_known_field():
    """Bin means of f = 3 x_radial + 2 z + 1 against a brute-force loop over the bins."""
    p = points_in_cylinder(5000, 10e-3, 20e-3, seed=1, center=(1e-3, -2e-3))
    rho = np.hypot(p[:, 0] - 1e-3, p[:, 1] + 2e-3)
    f = 3 * rho + 2 * p[:, 2] + 1
    w = 2e-3
    m = axisymmetric_map(p, f, bin_width=w, center=(1e-3, -2e-3), r_max=10e-3, z_range=(0.0, 20e-3))
    assert m.mean.shape == (5, 10)
    assert np.allclose(np.diff(m.r_edges), w) and np.allclose(np.diff(m.z_edges), w)
    for i in range(5):
        for k in range(10):
            inside = (rho >= i * w) & (rho < (i + 1) * w) & (p[:, 2] >= k * w) & (p[:, 2] < (k + 1) * w)
            assert m.count[i, k] == inside.sum()
            assert m.mean[i, k] == pytest.approx(f[inside].mean(), rel=1e-12)
            # A linear field's bin mean is the field at the bin's mean grain position.
            assert m.mean[i, k] == pytest.approx(3 * rho[inside].mean() + 2 * p[inside, 2].mean() + 1, rel=1e-12)
    assert m.count.sum() == 5000


def test_constant_field_empty_bins_and_mask():
    p = points_in_cylinder(400, 5e-3, 6e-3, seed=2)
    m = axisymmetric_map(p, np.full(400, 0.64), bin_width=2e-3, r_max=12e-3)
    assert np.all(m.mean[m.filled] == pytest.approx(0.64))
    assert np.all(np.isnan(m.mean[~m.filled]))
    assert not m.filled[-1].any()  # beyond the grains
    mask = p[:, 2] < 3e-3
    vals = np.where(mask, 1.0, np.nan)
    mm = axisymmetric_map(p, vals, bin_width=2e-3, z_range=(0, 6e-3))
    assert mm.count.sum() == mask.sum()
    assert np.all(mm.count[:, 2] == 0)
    m2 = axisymmetric_map(p, np.ones(400), bin_width=2e-3, z_range=(0, 6e-3), mask=mask)
    assert np.array_equal(m2.count, mm.count)


def test_packing_map_uses_the_cylinder_and_one_diameter_bins():
    pk = nh.gallery.cylinder_bed(300, radius=R, cylinder_radius=6e-3, phi=0.5, seed=1)
    m = packing_map(pk, pk.positions[:, 2])
    d = 2 * pk.radii.mean()
    assert np.allclose(np.diff(m.r_edges), d) and np.allclose(np.diff(m.z_edges), d)
    assert pk.container.radius <= m.r_edges[-1] < pk.container.radius + d
    assert m.z_edges[0] == pk.box.lo[2]  # rows are layers above the floor
    assert m.count.sum() == pk.n_grains
    # mean height per bin lies inside the bin
    zc = m.z_centers[None, :].repeat(len(m.r_centers), 0)
    assert np.all(np.abs(m.mean[m.filled] - zc[m.filled]) <= d / 2 + 1e-12)


def test_map_figure_labels_units_and_no_pyplot_state():
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    p = points_in_cylinder(500, 5e-3, 10e-3, seed=3)
    m = axisymmetric_map(p, p[:, 2] * 1e3, bin_width=1e-3)
    fig = map_figure(m, label="k_zz / k_s", unit="-", title="t")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x_radial (mm)" and ax.get_ylabel() == "z (mm)"
    assert fig.axes[1].get_ylabel() == "k_zz / k_s (-)"
    mesh = ax.collections[0]
    assert np.ma.getdata(mesh.get_array()).size == m.mean.size
    assert ax.get_xlim()[1] == pytest.approx(m.r_edges[-1] * 1e3)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.getvalue()[:4] == b"\x89PNG"
    fm = map_figure(m, label="z", unit="m", mirror=True, length_unit="m")
    assert fm.axes[0].get_xlim() == pytest.approx((-m.r_edges[-1], m.r_edges[-1]))
    assert fm.axes[0].get_xlabel() == "x_radial (m)"
    arr = np.ma.getdata(fm.axes[0].collections[0].get_array()).reshape(len(m.z_centers), -1)
    assert np.allclose(arr[:, ::-1], arr, equal_nan=True)  # the mirrored section is symmetric
    f3 = maps_figure([m, m], label="S6", unit="-", titles=["0 s", "10 s"])
    assert [a.get_title() for a in f3.axes[:2]] == ["0 s", "10 s"]
    assert plt.get_fignums() == before
    assert matplotlib.get_backend()  # any backend: the figures above never touched pyplot


def test_scatter_pearson_matches_numpy():
    rng = np.random.default_rng(4)
    x = rng.random(200) * 12
    y = 0.3 * x + rng.normal(0, 1, 200)
    r = np.corrcoef(x, y)[0, 1]
    assert pearson(x, y) == pytest.approx(r, rel=1e-12)
    fig = scatter_figure(x, y, "S6", "k_zz", yunit="W/(m K)")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "S6 (-)" and ax.get_ylabel() == "k_zz (W/(m K))"
    assert ax.get_legend().get_texts()[0].get_text() == f"r = {r:.3f} (n = 200)"
    y2 = y.copy()
    y2[:5] = np.nan
    assert pearson(x, y2) == pytest.approx(np.corrcoef(x[5:], y2[5:])[0, 1], rel=1e-12)
    assert np.isnan(pearson(x, np.ones(200)))


def test_map_pairs_for_fig10():
    p = points_in_cylinder(3000, 8e-3, 8e-3, seed=5)
    a = axisymmetric_map(p, p[:, 2], 2e-3)
    b = axisymmetric_map(p, 5 - 2 * p[:, 2], 2e-3)
    x, y = map_pairs(a, b)
    assert x.size == a.filled.sum()
    assert pearson(x, y) == pytest.approx(-1.0, abs=1e-12)
    with pytest.raises(InputError):
        map_pairs(a, axisymmetric_map(p, p[:, 2], 1e-3))


def test_bad_input():
    p = np.zeros((3, 3))
    with pytest.raises(InputError) as e:
        axisymmetric_map(p, [1, 2, 3], bin_width=0.0)
    assert e.value.field == "bin_width"
    with pytest.raises(InputError) as e:
        axisymmetric_map(p, [1, 2], bin_width=1.0)
    assert e.value.field == "values"
    with pytest.raises(InputError):
        axisymmetric_map(p, [np.nan] * 3, bin_width=1.0)
    m = axisymmetric_map(p + [[1, 0, 0]], [1, 2, 3], bin_width=1.0)
    with pytest.raises(InputError) as e:
        map_figure(m, length_unit="furlong")
    assert e.value.field == "length_unit"
