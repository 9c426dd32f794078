"""Tilted (restricted-triclinic) periodic cells: geometry against brute force over images, and invariance.

A tilted cell whose tilt is a lattice translation describes the same infinite crystal as the orthogonal cell:
its pairs, keff tensor and structure must be those of the orthogonal cell. An affine tilt of a lattice changes
the bonds, and pair distances and k nearest neighbours are checked against the minimum over all 125 images.
"""

import itertools

import numpy as np
import pytest

import netheat as nh
from netheat.microstructure.neighbors import nearest_neighbors
from netheat.periodic import periodic_conductivity


def _brute(pk, reach=2):
    """Minimum-image distance matrix over the images n in [-reach, reach]^3 (the grain itself: inf)."""
    H, x = pk.box.matrix, pk.positions
    best = np.full((pk.n_grains, pk.n_grains), np.inf)
    for n in itertools.product(range(-reach, reach + 1), repeat=3):
        d = np.linalg.norm(x[None, :, :] + H @ np.array(n, float) - x[:, None, :], axis=2)
        np.minimum(best, d, out=best)
    np.fill_diagonal(best, np.inf)
    return best


@pytest.fixture(scope="module")
def sheared():
    """An FCC cell of 256 grains (r = 0.75 of touching) sheared affinely by xy = 0.2 Lx, xz = 0.1 Lx, yz = -0.15 Ly."""
    pk0 = nh.gallery.fcc((4, 4, 4), 1e-3, periodic=(True, True, True))
    b = pk0.box
    L = b.lengths
    tb = nh.Box(b.lo, b.hi, (True, True, True), tilt=(0.2 * L[0], 0.1 * L[0], -0.15 * L[1]))
    return nh.Packing(tb.cartesian(b.fractional(pk0.positions)), 0.75 * pk0.radii, box=tb)


def test_box_fractional_round_trip_and_matrix():
    b = nh.Box([-1e-3, 2e-3, 0], [4e-3, 8e-3, 5e-3], (True, True, True), tilt=(1e-3, -2e-3, 2.5e-3))
    s = np.random.default_rng(0).random((50, 3))
    np.testing.assert_allclose(b.fractional(b.cartesian(s)), s, rtol=0, atol=1e-15)
    H = b.matrix
    assert np.allclose(np.triu(H), H) and b.volume == pytest.approx(abs(np.linalg.det(H)), rel=1e-15)
    # distance between faces = volume / face area; for the z faces that is Lz
    assert b.widths[2] == pytest.approx(5e-3, rel=1e-15) and np.all(b.widths <= b.lengths)


@pytest.mark.parametrize("kw, match", [
    (dict(periodic=(True, True, False), tilt=(1e-4, 0, 0)), "periodic on all three axes"),
    (dict(periodic=(True, True, True), tilt=(6e-3, 0, 0)), "exceeds half the box length"),
    (dict(periodic=(True, True, True), tilt=(0, 0, np.nan)), "finite"),
    (dict(periodic=(True, True, True), tilt=(0, 0)), "three numbers"),
])
def test_bad_tilt_is_refused(kw, match):
    with pytest.raises(nh.InputError, match=match):
        nh.Box([0, 0, 0], [1e-2, 1e-2, 1e-2], **kw)


def test_pairs_within_match_brute_force(sheared):
    best = _brute(sheared)
    cut = 2.3e-3
    i, j, dist = sheared.pairs_within(cut)
    iu = np.triu_indices(sheared.n_grains, 1)
    assert i.size == np.count_nonzero(best[iu] <= cut) > 0
    np.testing.assert_allclose(dist, best[i, j], rtol=0, atol=1e-17)
    _, _, _, sep = sheared.pairs_within(cut, vectors=True)
    np.testing.assert_allclose(np.linalg.norm(sep, axis=1), dist, rtol=1e-15)


def test_nearest_neighbours_match_brute_force(sheared):
    best = _brute(sheared)
    _, dist, vec = nearest_neighbors(sheared)
    np.testing.assert_allclose(dist, np.sort(best, axis=1)[:, :12], rtol=0, atol=1e-17)
    np.testing.assert_allclose(np.linalg.norm(vec, axis=2), dist, rtol=1e-15)


def test_wrapping_into_the_tilted_cell(sheared):
    b = sheared.box
    moved = sheared.positions + b.matrix @ np.array([2.0, -1.0, 3.0])  # whole cell vectors away
    pk = nh.Packing(moved, sheared.radii, box=b)
    s = b.fractional(pk.positions)
    assert np.all((s >= 0) & (s < 1))
    np.testing.assert_allclose(pk.positions, sheared.positions, rtol=0, atol=1e-17)


def test_tilt_by_a_lattice_translation_changes_nothing():
    """FCC in an orthogonal cell and in a cell tilted by whole lattice spacings: same keff tensor, phi_V, S6."""
    pk = nh.gallery.fcc((4, 4, 4), 1e-3, periodic=(True, True, True))
    b = pk.box
    a = b.lengths[0] / 4
    pt = nh.Packing(pk.positions, pk.radii, box=nh.Box(b.lo, b.hi, (True, True, True), tilt=(a, -a, 2 * a)))
    assert pt.box.triclinic and pt.pairs_within(2.1e-3)[0].size == pk.pairs_within(2.1e-3)[0].size
    cm = nh.ContactModel(nh.materials.GLASS, nh.Gas.helium(1e5, 300.0))
    k0 = periodic_conductivity(pk, cm).keff_tensor
    k1 = periodic_conductivity(pt, cm).keff_tensor
    np.testing.assert_allclose(k1, k0, rtol=0, atol=1e-10 * k0.max())
    s0, s1 = nh.structure(pk), nh.structure(pt)
    assert s1.phi_V_mean == pytest.approx(s0.phi_V_mean, rel=1e-12) and s1.S6_mean == s0.S6_mean == 12.0


@pytest.mark.parametrize("name", ["a.dump", "a.data"])
def test_tilted_round_trip(sheared, tmp_path, name):
    p = nh.write_packing(sheared, tmp_path / name) if name.endswith("dump") else \
        nh.io.write_data(sheared, tmp_path / name, density=2500.0)
    q = nh.read_packing(p)
    assert q.box.tilt == sheared.box.tilt and q.box.periodic == (True, True, True)
    np.testing.assert_allclose(q.box.lo, sheared.box.lo, rtol=0, atol=1e-18)
    np.testing.assert_allclose(q.box.hi, sheared.box.hi, rtol=0, atol=1e-18)
    np.testing.assert_array_equal(q.positions, sheared.positions)


def test_extxyz_lattice_holds_the_edge_vectors(sheared):
    from netheat.io.results import format_extxyz
    line = format_extxyz(sheared, {}).splitlines()[1]
    lat = np.array(line.split('Lattice="')[1].split('"')[0].split(), dtype=float).reshape(3, 3)
    np.testing.assert_array_equal(lat, sheared.box.matrix.T)
