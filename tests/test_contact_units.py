"""Unit finding: cutoff, walls, periodic images and float64 precision of contact geometry."""

import numpy as np
import pytest

import netheat as nh
from netheat import Box, Packing
from netheat.contact_units import ETA, find_units, thermal_walls

R = 1e-3


def test_cutoff_h_half_r_ij():
    # Pair gaps just inside and just outside 0.5 r_ij (= 0.5 R for equal grains)
    for h, kept in ((0.5 * R * (1 - 1e-9), True), (0.5 * R * (1 + 1e-9), False)):
        u = find_units(nh.gallery.chain(2, R, gap=h, wall_gap=0.0))
        assert bool(np.any(u.wall < 0)) is kept


def test_wall_cutoff_uses_r_iw():
    # Grain-wall cutoff: h <= 0.5 r_iw = r_i (model.md U7)
    pk = Packing([[0, 0, 1.9 * R], [0, 0, 10 * R]], [R, R], box=Box([-R, -R, 0], [R, R, 11.5 * R]))
    u = find_units(pk)
    w = u.wall >= 0
    assert sorted(u.i[w].tolist()) == [0, 1]  # 0.9 R from the cold wall and 0.5 R from the hot one: both kept
    pk2 = Packing([[0, 0, 2.1 * R], [0, 0, 10 * R]], [R, R], box=Box([-R, -R, 0], [R, R, 11.5 * R]))
    assert np.count_nonzero(find_units(pk2).wall == 0) == 0


def test_geometry_of_a_pair():
    r1, r2, D = 1e-3, 0.5e-3, 1.499e-3
    pk = Packing([[0, 0, 5e-3], [0, 0, 5e-3 + D]], [r1, r2], box=Box([-2e-3] * 2 + [0], [2e-3] * 2 + [12e-3]))
    u = find_units(pk)
    k = int(np.flatnonzero(u.wall < 0)[0])
    d = r1 + r2 - D
    r_ij = 2 * r1 * r2 / (r1 + r2)
    assert u.overlap[k] == pytest.approx(d, rel=1e-9)
    assert u.r_ij[k] == pytest.approx(r_ij) and u.r_eff[k] == r2
    assert u.r_cont[k] == pytest.approx(np.sqrt(r_ij * d / 2), rel=1e-9)
    # Radical-plane contact point: (D^2 + r1^2 - r2^2) / (2 D) from grain 0
    assert u.x_contact[k, 2] == pytest.approx((D ** 2 + r1 ** 2 - r2 ** 2) / (2 * D))


def test_periodic_image_pair():
    L = 10e-3
    box = Box([0, 0, 0], [L, L, 4e-3], (True, True, False))
    pk = Packing([[0.2e-3, 5e-3, 2e-3], [L - 1.8e-3 + 1e-8, 5e-3, 2e-3]], [R, R], box=box)
    u = find_units(pk)
    gg = np.flatnonzero(u.wall < 0)
    assert gg.size == 1
    assert u.distance[gg[0]] == pytest.approx(2e-3 - 1e-8, abs=1e-15)
    assert u.normal[gg[0], 0] == pytest.approx(-1.0)  # from grain 0 through the x = 0 boundary


def test_non_periodic_axis_is_not_wrapped():
    box = Box([0, 0, 0], [10e-3, 10e-3, 10e-3], (False, False, False))
    pk = Packing([[0.5e-3, 5e-3, 5e-3], [9.5e-3, 5e-3, 5e-3]], [R * 0.5, R * 0.5], box=box)
    assert np.count_nonzero(find_units(pk, axis="x").wall < 0) == 0


def test_overlap_of_1e9_m_survives_a_dump_round_trip(tmp_path):
    """Contact geometry is float64 end to end: a 1e-9 m overlap at 0.1 m coordinates keeps its r_cont."""
    d = 1e-9
    z0 = 0.1
    pk = Packing([[0.1, 0.1, z0], [0.1, 0.1, z0 + 2 * R - d]], [R, R],
                 box=Box([0.098, 0.098, z0 - R], [0.102, 0.102, z0 + 3 * R]))
    p = nh.write_packing(pk, tmp_path / "p.dump")
    u = find_units(nh.read_packing(p))
    k = int(np.flatnonzero(u.wall < 0)[0])
    exact = np.sqrt(R * d / 2)
    assert u.r_cont[k] == pytest.approx(exact, rel=1e-6)
    # The same geometry in float32 loses the overlap entirely: the test can fail for the right reason.
    z32 = np.float32(z0 + 2 * R - d) - np.float32(z0)
    assert abs(2 * R - float(z32) - d) > 0.5 * d


def test_tangent_walls_and_heat_axis_checks():
    pk = nh.gallery.chain(3, R, gap=0.0, wall_gap=2e-4)
    tw = thermal_walls(pk, "z", "tangent")
    assert tw.length == pytest.approx(6 * R)
    with pytest.raises(nh.InputError, match="periodic"):
        thermal_walls(nh.gallery.fcc((2, 2, 2), R), "z", "box")
    with pytest.raises(nh.InputError, match="walls must be"):
        thermal_walls(pk, "z", "sideways")


def test_box_wall_overlap_too_deep():
    pk = Packing([[0, 0, 0.5 * R]], [R], box=Box([-R, -R, 0], [R, R, 3 * R]), max_overlap=0.4)
    with pytest.raises(nh.InputError, match="cold wall"):
        find_units(pk)


def test_eta_is_paper_value():
    assert ETA == 0.5
