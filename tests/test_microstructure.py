"""Tests of netheat.microstructure: q6, S6 (model.md S1-S4), Voronoi phi_V (M27), boundaries, surface grains, I/O
(netheat.io.grains, netheat.io.results) and the ``netheat structure`` command."""

from __future__ import annotations

import argparse
import io
import json
import math
import warnings
from contextlib import redirect_stdout

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.special import sph_harm_y

import netheat as nh
import netheat.microstructure.voronoi as voronoi_module
from netheat.errors import InputError, NetheatError
from netheat.io.grains import format_csv, read_grains_csv, write_structure_json
from netheat.io.results import write_structure_results
from netheat.microstructure import (M_VALUES, VoronoiVolumeWarning, container_bounds, nearest_neighbors, structure,
                                    voronoi_cells, voronoi_start)

R = 1e-3
PHI_FCC = math.pi / (3 * math.sqrt(2))


# ---------------------------------------------------------------------------------------------- helpers
def reference_bond_order(positions, period=None):
    """Independent (S1)-(S4): cKDTree 12-NN, scipy sph_harm_y, float64 throughout.

    ``period`` (3,) makes every axis periodic with that length (fully periodic packings only)."""
    x = np.asarray(positions, dtype=np.float64)
    if period is not None:
        x = np.mod(x, period)
        tree = cKDTree(x, boxsize=period)
    else:
        tree = cKDTree(x)
    _, idx = tree.query(x, k=13)
    nb = idx[:, 1:]
    v = x[nb] - x[:, None, :]
    if period is not None:
        v -= period * np.round(v / period)
    r = np.linalg.norm(v, axis=2)
    polar = np.arccos(np.clip(v[..., 2] / r, -1, 1))
    azimuth = np.arctan2(v[..., 1], v[..., 0])
    q = np.stack([sph_harm_y(6, m, polar, azimuth).mean(axis=1) for m in M_VALUES], axis=1)
    qn = q / np.linalg.norm(q, axis=1)[:, None]
    sim = np.real(np.einsum("im,ikm->ik", qn, np.conj(qn[nb])))
    return q, sim.sum(axis=1), sim


def periodic_fcc(cells=(3, 3, 3), **kw):
    kw.setdefault("max_overlap", 0.99)  # jittered lattices: overlaps are not the point here
    return nh.gallery.fcc(cells, R, periodic=(True, True, True), **kw)


def fcc_in_cylinder(radius_in_d=5.0, layers=6, jitter=0.01, seed=3):
    """A jittered FCC lattice cut by a z cylinder (grains fully inside), plates at the box faces on z."""
    Rc = radius_in_d * 2 * R
    a = (2 * R + 0.05 * R) * math.sqrt(2)
    side = int(np.ceil(2 * Rc / a)) + 1
    pk = nh.gallery.fcc((side, side, layers), R, gap=0.05 * R, periodic=(False,) * 3, jitter=jitter, seed=seed)
    c = 0.5 * (pk.box.lo + pk.box.hi)
    rho = np.hypot(pk.positions[:, 0] - c[0], pk.positions[:, 1] - c[1])
    keep = rho <= Rc - 1.05 * R
    box = nh.Box([c[0] - Rc, c[1] - Rc, pk.box.lo[2]], [c[0] + Rc, c[1] + Rc, pk.box.hi[2]])
    return nh.Packing(pk.positions[keep], pk.radii[keep], box=box, container=nh.Cylinder(Rc, (c[0], c[1]), 2))


# ---------------------------------------------------------------------------------------------- S6
def test_gallery_hcp_is_hcp():
    pk = nh.gallery.hcp((4, 3, 3), R)
    i, j, d = pk.pairs_within(2 * R * 1.2)
    assert np.allclose(d, 2 * R, rtol=1e-12, atol=0)
    assert np.all(np.bincount(np.r_[i, j], minlength=pk.n_grains) == 12)
    # HCP, not FCC: Steinhardt q6 = 0.48476 (FCC: 0.57452)
    assert structure(pk).q6_order == pytest.approx(np.full(pk.n_grains, 0.484762), abs=1e-5)


@pytest.mark.parametrize("make", [lambda p: nh.gallery.fcc((5, 5, 5), R, periodic=p),
                                  lambda p: nh.gallery.hcp((6, 4, 5), R, periodic=p)], ids=["fcc", "hcp"])
@pytest.mark.parametrize("periodic", [(True, True, True), (True, True, False), (False, False, False)])
def test_perfect_lattice_interior_S6_is_12(make, periodic):
    pk = make(periodic)
    st = structure(pk, surface="neighbors")
    inner = ~st.surface
    assert inner.sum() >= 16
    assert np.max(np.abs(st.S6[inner] - 12.0)) < 1e-6
    assert st.S6_mean == pytest.approx(12.0, abs=1e-6)
    assert st.negative_bond_fraction == 0.0


def test_q6_matches_scipy_convention():
    pk = periodic_fcc(jitter=0.05, seed=4)
    st = structure(pk)
    q_ref, _, _ = reference_bond_order(pk.positions, pk.box.lengths)
    assert np.max(np.abs(st.q6 - q_ref)) < 5e-5  # freud: float32
    assert st.q6_norm == pytest.approx(np.linalg.norm(q_ref, axis=1), abs=5e-5)
    assert structure(pk, harmonics="numpy").q6 == pytest.approx(q_ref, abs=1e-13)


def test_numpy_harmonics_match_scipy_and_freud():
    pk = nh.gallery.fcc((3, 3, 4), R, periodic=(True, True, False), jitter=0.03, gap=0.2 * R, seed=9)
    a = structure(pk, harmonics="numpy")
    b = structure(pk, harmonics="freud")
    # Reference on the same neighbour lists: scipy's sph_harm_y on the float64 bond vectors.
    _, _, vec = nearest_neighbors(pk)
    r = np.linalg.norm(vec, axis=2)
    polar, azimuth = np.arccos(vec[..., 2] / r), np.arctan2(vec[..., 1], vec[..., 0])
    q_ref = np.stack([sph_harm_y(6, m, polar, azimuth).mean(axis=1) for m in M_VALUES], axis=1)
    assert np.max(np.abs(a.q6 - q_ref)) < 1e-13
    assert np.max(np.abs(b.q6 - q_ref)) < 5e-5  # freud: float32 coordinates
    assert np.max(np.abs(a.S6 - b.S6)) < 1e-4
    assert np.array_equal(a.surface, b.surface)
    with pytest.raises(InputError) as e:
        structure(pk, harmonics="scipy")
    assert e.value.field == "harmonics"


def test_jittered_fcc_S6_falls_and_matches_reference():
    means = []
    for jitter in (0.0, 0.02, 0.05, 0.1, 0.2, 0.3):
        pk = periodic_fcc((3, 3, 3), gap=R, jitter=jitter, seed=7)
        st = structure(pk)
        _, S6_ref, sim_ref = reference_bond_order(pk.positions, pk.box.lengths)
        assert np.max(np.abs(st.S6 - S6_ref)) < 1e-4
        assert st.negative_bond_fraction == pytest.approx(np.mean(sim_ref < 0), abs=1e-12)
        means.append(st.S6_mean)
    assert means[0] == pytest.approx(12.0, abs=1e-9)
    assert np.all(np.diff(means) < 0), means
    assert means[-1] < 10.5


def test_ideal_gas_low_S6_and_40_percent_negative_bonds():
    rng = np.random.default_rng(11)
    L = 0.05
    pts = rng.random((3000, 3)) * L
    pk = nh.Packing(pts, np.full(3000, 1e-5), box=nh.Box([0] * 3, [L] * 3, (True,) * 3), max_overlap=0.99)
    st = structure(pk)
    _, S6_ref, sim_ref = reference_bond_order(pk.positions, pk.box.lengths)
    assert np.max(np.abs(st.S6 - S6_ref)) < 1e-3  # float32 in freud; small |q6| amplify it
    assert st.S6_mean < 2.0
    assert 0.36 < st.negative_bond_fraction < 0.44
    assert st.n_surface == 0


# ---------------------------------------------------------------------------------------------- Voronoi
@pytest.mark.parametrize("periodic", [(True, True, True), (True, True, False), (False, False, False)])
def test_fcc_cells_give_close_packed_fraction(periodic):
    pk = nh.gallery.fcc((4, 4, 4), R, periodic=periodic)
    st = structure(pk, surface="cell")
    inner = ~st.surface
    assert np.max(np.abs(st.phi_V[inner] - PHI_FCC)) < 1e-5
    a = 2 * R * math.sqrt(2)
    assert st.voronoi_volume[inner] == pytest.approx(np.full(inner.sum(), a ** 3 / 4), rel=1e-5)


def test_cells_fill_the_periodic_box():
    rng = np.random.default_rng(5)
    pts = rng.random((2000, 3)) * [0.02, 0.03, 0.04]
    pk = nh.Packing(pts, np.full(2000, 1e-5), box=nh.Box([0] * 3, [0.02, 0.03, 0.04], (True,) * 3))
    st = structure(pk)
    assert st.volume_total == pytest.approx(pk.box.volume, rel=1e-6)
    assert st.n_mirror_images == 0


def test_cells_fill_a_box_with_walls():
    pk = nh.gallery.random_dense(600, phi=0.45, seed=3, periodic=(True, False, False))
    lo, hi = pk.box.lo, pk.box.hi
    # Stored walls on z (slightly beyond the box faces), box faces on y.
    walls = (nh.PlaneWall(2, lo[2] - 1e-4, "lo"), nh.PlaneWall(2, hi[2] + 2e-4, "hi"))
    pk = nh.Packing(pk.positions, pk.radii, box=nh.Box(lo - [0, 0, 1e-4], hi + [0, 0, 2e-4], pk.box.periodic),
                    walls=walls)
    st = structure(pk, on_volume_mismatch="raise")
    b = st.bounds
    assert b.lo_kind == ("periodic", "box", "wall") and b.hi_kind == ("periodic", "box", "wall")
    expected = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2] + 3e-4)
    assert b.volume == pytest.approx(expected, rel=1e-12)
    assert st.volume_total == pytest.approx(expected, rel=1e-5)
    # Cells touch the walls only in the outer layers.
    assert np.all(st.boundary_distance[st.cell_on_boundary] < 2.5 * R)


def test_cells_fill_a_cylinder():
    pk = fcc_in_cylinder(radius_in_d=5.0)
    st = structure(pk, on_volume_mismatch="raise")
    c = pk.container
    expected = math.pi * c.radius ** 2 * pk.box.lengths[2]
    assert st.bounds.volume == pytest.approx(expected, rel=1e-12)
    assert abs(st.volume_total / expected - 1) < 1e-3
    # The surface grains include every grain whose cell reaches the cylinder.
    rho = c.radial_distance(pk.positions)
    assert np.all(st.surface[rho > c.radius - 1.5 * R])
    assert not np.any(st.surface[(rho < c.radius - 5 * R) & (st.boundary_distance > 5 * R)])


def test_plain_radial_mirror_overfills_the_cylinder_more():
    pk = fcc_in_cylinder(radius_in_d=5.0)
    with pytest.warns(VoronoiVolumeWarning):
        plain = structure(pk, cylinder_planes=1, volume_rtol=1e-3)
    fine = structure(pk, cylinder_planes=5)
    assert plain.volume_error > 3 * abs(fine.volume_error)


def test_free_surface_is_closed_at_the_top_grain():
    pk = nh.gallery.random_dense(500, phi=0.5, seed=2)  # periodic x, y; box faces tangent on z
    tall = nh.Box(pk.box.lo, pk.box.hi + [0, 0, 0.02], pk.box.periodic)  # a pour box, open far above
    pk = nh.Packing(pk.positions, pk.radii, box=tall)
    st = structure(pk, on_volume_mismatch="raise")
    top = float(np.max(pk.positions[:, 2] + pk.radii))
    assert st.bounds.hi_kind[2] == "free" and st.bounds.hi[2] == top
    assert st.bounds.lo_kind[2] == "box"
    assert st.volume_total == pytest.approx(pk.box.lengths[0] * pk.box.lengths[1] * (top - pk.box.lo[2]), rel=1e-5)
    assert st.surface[np.argmax(pk.positions[:, 2])]
    assert np.all(st.phi_V > 0.2)  # no cell leaks into the empty top of the box
    # With the box face as the lid the cells reach up to it and still add up.
    lid = structure(pk, free_surface="none", on_volume_mismatch="raise")
    assert lid.bounds.hi[2] == pk.box.hi[2]
    assert lid.volume_total == pytest.approx(pk.box.volume, rel=1e-5)


def test_leaking_cells_warn_or_raise():
    pk = nh.gallery.random_dense(400, phi=0.5, seed=4)
    with pytest.warns(VoronoiVolumeWarning, match="container"):
        st = structure(pk, mirror_depth=1e-9)
    assert abs(st.volume_error) > 1e-3
    with pytest.raises(InputError) as e:
        structure(pk, mirror_depth=1e-9, on_volume_mismatch="raise")
    assert e.value.field == "voronoi_volume"


# ---------------------------------------------------------------------------------------------- Voronoi slabs
def _walled(pk):
    return pk.replace(walls=(nh.PlaneWall(2, pk.box.lo[2], "lo"), nh.PlaneWall(2, pk.box.hi[2], "hi")))


@pytest.mark.parametrize("make", [
    lambda: _walled(nh.gallery.fcc((4, 4, 12), R, periodic=(True, True, False))),  # degenerate vertices
    lambda: _walled(nh.gallery.fcc((4, 4, 12), R, gap=0.05 * R, periodic=(True, True, False), jitter=0.015,
                                   seed=1)),
    lambda: nh.Packing(*(lambda p: (p.positions, p.radii))(nh.gallery.random_dense(3000, phi=0.5, seed=2)),
                       box=(lambda p: nh.Box(p.box.lo, p.box.hi + [0, 0, 0.02], p.box.periodic))(
                           nh.gallery.random_dense(3000, phi=0.5, seed=2))),  # free surface on top
    lambda: fcc_in_cylinder(radius_in_d=5.0, layers=16),
], ids=["fcc-walls", "jittered-walls", "free-surface", "cylinder"])
def test_voronoi_slabs_match_one_piece(make):
    pk = make()
    vol, on_b, m = voronoi_cells(pk, workers=1)
    job = voronoi_start(pk, workers=2)
    vol2, on_b2, m2 = job.result()
    assert job.workers == 2 and job.slabs == 2 and len(job.slab_seconds) == 2
    assert m2 == m
    np.testing.assert_array_equal(on_b2, on_b)
    np.testing.assert_allclose(vol2, vol, rtol=1e-12, atol=0)


def test_structure_with_workers_matches_one_process():
    pk = _walled(nh.gallery.fcc((4, 4, 12), R, gap=0.05 * R, periodic=(True, True, False), jitter=0.015, seed=3))
    one = structure(pk, workers=1, on_volume_mismatch="raise")
    two = structure(pk, workers=2, on_volume_mismatch="raise")
    np.testing.assert_array_equal(two.S6, one.S6)  # the bond order does not depend on the workers
    np.testing.assert_allclose(two.phi_V, one.phi_V, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(two.surface, one.surface)
    assert set(two.timings) == set(one.timings) >= {"neighbors", "q6", "S6", "voronoi", "voronoi_wait", "total"}
    assert one.timings["voronoi_wait"] == pytest.approx(one.timings["voronoi"], rel=0.1, abs=1e-3)


def test_slab_workers_take_pieces_one_after_the_other(monkeypatch):
    pk = _walled(nh.gallery.fcc((4, 4, 26), R, periodic=(True, True, False), jitter=0.01, gap=0.05 * R, seed=4))
    vol = voronoi_cells(pk, workers=1)[0]
    monkeypatch.setattr(voronoi_module, "SLAB_MAX_POINTS", 400)
    job = voronoi_start(pk, workers=2)
    np.testing.assert_allclose(job.result()[0], vol, rtol=1e-12, atol=0)
    assert job.workers == 2 and job.slabs in (4, 6) and len(job.slab_seconds) == job.slabs


def test_voronoi_workers_default_and_fallbacks():
    small = _walled(nh.gallery.fcc((4, 4, 12), R, periodic=(True, True, False)))
    assert voronoi_start(small).workers == 1  # below SLAB_MIN_GRAINS: in this process
    assert voronoi_start(periodic_fcc(), workers=2).workers == 1  # no padded axis to cut across
    assert voronoi_start(nh.gallery.fcc((4, 4, 2), R, periodic=(True, True, False)), workers=2).workers == 1  # thin
    with pytest.raises(InputError) as e:
        structure(small, workers=0)
    assert e.value.field == "workers"


def test_slab_worker_stderr_is_relayed_without_voro_chatter_and_failures_raise(monkeypatch, tmp_path, capfd):
    real = voronoi_module._WORKER
    chatty = tmp_path / "chatty.py"
    chatty.write_text("import runpy, sys\nsys.stderr.write('Vertex memory scaled up to 512\\nnot voro++ chatter\\n')\n"
                      f"runpy.run_path({real!r}, run_name='__main__')\n")
    pk = _walled(nh.gallery.fcc((4, 4, 12), R, periodic=(True, True, False)))
    vol = voronoi_cells(pk, workers=1)[0]
    monkeypatch.setattr(voronoi_module, "_WORKER", str(chatty))
    np.testing.assert_allclose(voronoi_cells(pk, workers=2)[0], vol, rtol=1e-12, atol=0)
    err = capfd.readouterr().err
    assert "not voro++ chatter" in err and "scaled up" not in err
    broken = tmp_path / "broken.py"
    broken.write_text("import sys\nsys.stderr.write('worker exploded\\n')\nsys.exit(3)\n")
    monkeypatch.setattr(voronoi_module, "_WORKER", str(broken))
    with pytest.raises(NetheatError, match="(?s)exit status 3.*worker exploded.*workers=1"):
        voronoi_cells(pk, workers=2)


# ---------------------------------------------------------------------------------------------- surface
@pytest.mark.parametrize("rule", ["cell", "shell", "either", "neighbors", "distance"])
def test_periodic_packing_has_no_surface_grains(rule):
    st = structure(periodic_fcc(jitter=0.05, seed=1), surface=rule)
    assert st.n_surface == 0
    assert not st.bounds.has_boundary
    assert np.all(np.isinf(st.boundary_distance))


def test_surface_rules_on_a_lattice_between_walls():
    pk = nh.gallery.fcc((3, 3, 5), R, periodic=(True, True, False))
    z = np.round((pk.positions[:, 2] - pk.positions[:, 2].min()) / (math.sqrt(2) * R)).astype(int)
    first = (z == 0) | (z == z.max())
    second = (z == 1) | (z == z.max() - 1)
    for rule in ("cell", "shell", "either"):
        assert np.array_equal(structure(pk, surface=rule).surface, first), rule
    assert np.array_equal(structure(pk, surface="neighbors").surface, first | second)
    assert np.array_equal(structure(pk, surface="distance", surface_distance=1.5 * R).surface, first)
    st = structure(pk, surface="distance", surface_distance=3 * R)
    assert np.array_equal(st.surface, first | second)
    assert st.S6_mean == pytest.approx(12.0, abs=1e-6)


# ---------------------------------------------------------------------------------------------- input checks
def test_bad_options_name_the_field():
    pk = periodic_fcc((2, 2, 2))
    for kw, field in (({"surface": "skin"}, "surface"), ({"free_surface": "open"}, "free_surface"),
                      ({"mirror_depth": -1.0}, "mirror_depth"), ({"surface_distance": float("nan")},
                                                                 "surface_distance"),
                      ({"cylinder_planes": 2}, "cylinder_planes"), ({"on_volume_mismatch": "ignore"},
                                                                    "on_volume_mismatch")):
        with pytest.raises(InputError) as e:
            structure(pk, **kw)
        assert e.value.field == field
        assert str(list(kw.values())[0]) in str(e.value)


def test_too_few_grains():
    with pytest.raises(InputError, match="more than 12 grains"):
        structure(nh.gallery.chain(5, R))


def test_too_short_period_for_the_shell():
    pk = nh.gallery.simple_cubic((2, 2, 6), R, periodic=(True, True, False))
    with pytest.raises(InputError, match="periodic box is too short"):
        structure(pk)


# ---------------------------------------------------------------------------------------------- output
def test_csv_round_trip_and_no_silent_overwrite(tmp_path):
    pk = nh.gallery.fcc((3, 3, 3), R, periodic=(True, True, False), jitter=0.03, gap=0.1 * R)
    st = structure(pk)
    path = tmp_path / "grains.csv"
    extra = {"k_zz": np.linspace(0, 1, pk.n_grains)}
    st.write_csv(path, extra=extra)
    back = read_grains_csv(path)
    assert list(back)[:11] == ["id", "x", "y", "z", "radius", "S6", "q6", "q6_norm", "phi_V", "voronoi_volume",
                               "surface"]
    assert np.array_equal(back["id"], pk.ids)
    assert np.array_equal(back["surface"], st.surface)
    for name in ("S6", "phi_V", "voronoi_volume", "q6_norm"):
        assert np.array_equal(back[name], getattr(st, name)), name
    assert np.array_equal(back["q6"], st.q6_order)
    assert np.array_equal(back["x"], pk.positions[:, 0])
    assert np.array_equal(back["k_zz"], extra["k_zz"])
    before = path.read_text()
    with pytest.raises(InputError, match="exists"):
        st.write_csv(path)
    assert path.read_text() == before
    st.write_csv(path, overwrite=True)
    with pytest.raises(InputError):
        st.write_csv(tmp_path / "b.csv", extra={"k_zz": np.zeros(3)})


def test_grain_tables_work_on_plain_dicts(tmp_path):
    """netheat.io.grains knows nothing of Structure: ragged columns, replaced structure columns and columns of
    another packing are refused; the JSON summary is strict."""
    with pytest.raises(InputError, match="'S6' has shape"):
        format_csv({"id": np.arange(3), "S6": np.zeros(2)})
    pk = nh.gallery.fcc((2, 2, 2), R)
    st = structure(pk)
    with pytest.raises(InputError, match="would replace a structure column"):
        st.columns({"S6": np.zeros(pk.n_grains)})
    assert format_csv(st.columns()) == st.write_csv(tmp_path / "g.csv").read_text()
    other = nh.gallery.fcc((2, 2, 3), R)
    with pytest.raises(InputError, match="another packing"):
        write_structure_results(other, st.columns(), tmp_path / "o.xyz")
    p = write_structure_json({**st.to_dict(), "nan": float("nan")}, tmp_path / "s.json")
    back = json.loads(p.read_text())
    assert back["nan"] is None and back["n_grains"] == 32
    assert json.loads(st.write_json(tmp_path / "t.json").read_text()) == st.to_dict()
    with pytest.raises(InputError, match="exists"):
        st.write_json(tmp_path / "t.json")


def test_to_dict_is_strict_json():
    st = structure(nh.gallery.fcc((3, 3, 3), R, periodic=(True, True, False)))
    d = st.to_dict()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    for key in ("n_grains", "n_surface", "S6_mean", "phi_V_mean", "negative_bond_fraction"):
        assert key in back
    assert back["n_grains"] == 108 and back["n_surface"] == st.n_surface
    full = json.loads(json.dumps(st.to_dict(per_grain=True), allow_nan=False))
    assert len(full["grains"]["S6"]) == 108


def test_ovito_files(tmp_path):
    pk = nh.gallery.fcc((3, 3, 3), R, periodic=(True, True, False), jitter=0.02, gap=0.1 * R)
    st = structure(pk)
    p = write_structure_results(pk, st.columns({"T": np.arange(pk.n_grains, dtype=float)}), tmp_path / "s.xyz")
    lines = p.read_text().splitlines()
    assert int(lines[0]) == pk.n_grains
    header = lines[1]
    assert 'pbc="T T F"' in header
    props = header.split("Properties=")[1].split()[0].split(":")
    names = props[0::3]
    widths = [int(w) for w in props[2::3]]
    assert names[:4] == ["species", "pos", "id", "radius"] and "S6" in names and "T" in names
    col = sum(widths[:names.index("S6")])
    s6 = np.array([float(line.split()[col]) for line in lines[2:]])
    assert np.array_equal(s6, st.S6)
    d = write_structure_results(pk, st.columns(), tmp_path / "s.dump")
    text = d.read_text()
    assert "ITEM: ATOMS id type x y z radius S6 q6 q6_norm phi_V voronoi_volume surface" in text
    assert nh.read_packing(d).n_grains == pk.n_grains
    with pytest.raises(InputError):
        write_structure_results(pk, st.columns(), tmp_path / "s.dump")


# ---------------------------------------------------------------------------------------------- CLI
def _run_cli(argv):
    """The contract of netheat.cli: parse, call func, get (dict, text)."""
    from netheat.cli.structure import add_commands  # here: the other tests need no netheat.cli

    parser = argparse.ArgumentParser(prog="netheat")
    add_commands(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_structure(tmp_path):
    pk = nh.gallery.fcc((3, 3, 3), R, periodic=(True, True, False), jitter=0.02, gap=0.1 * R)
    src = nh.write_packing(pk, tmp_path / "p.dump")
    out, text = _run_cli(["structure", str(src), "--out", str(tmp_path / "g.csv"), "--json"])
    st = structure(nh.read_packing(src))
    assert out["n_grains"] == 108 and out["n_surface"] == st.n_surface
    assert out["S6_mean"] == pytest.approx(st.S6_mean, rel=1e-12)
    assert out["phi_V_mean"] == pytest.approx(st.phi_V_mean, rel=1e-12)
    assert out["negative_bond_fraction"] == st.negative_bond_fraction
    assert "S6 mean" in text and "g.csv" in text
    assert np.array_equal(read_grains_csv(tmp_path / "g.csv")["S6"], st.S6)
    with pytest.raises(InputError, match="exists"):
        _run_cli(["structure", str(src), "--out", str(tmp_path / "g.csv")])
    out, _ = _run_cli(["structure", str(src), "--out", str(tmp_path / "g.csv"), "--overwrite", "--surface",
                       "distance", "--surface-distance", "1e-3", "--ovito", str(tmp_path / "g.xyz"),
                       "--harmonics", "numpy"])
    assert out["surface_rule"].startswith("distance") and (tmp_path / "g.xyz").exists()
    # An existing output stops the command before it writes anything.
    with pytest.raises(InputError, match="g.xyz exists"):
        _run_cli(["structure", str(src), "--out", str(tmp_path / "new.csv"), "--ovito", str(tmp_path / "g.xyz")])
    assert not (tmp_path / "new.csv").exists()


def test_cli_through_netheat_main(tmp_path):
    cli = pytest.importorskip("netheat.cli")
    src = nh.write_packing(nh.gallery.fcc((3, 3, 3), R, periodic=(True, True, False)), tmp_path / "p.dump")
    buf = io.StringIO()
    with redirect_stdout(buf), warnings.catch_warnings():
        rc = cli.main(["structure", str(src), "--json"])
    assert rc == 0
    d = json.loads(buf.getvalue())
    assert d["n_grains"] == 108 and d["n_surface"] == 36
    assert cli.main(["structure", str(tmp_path / "missing.dump")]) == 2


def test_container_bounds_of_a_cylinder_bed():
    pk = fcc_in_cylinder(radius_in_d=3.0, layers=3)
    b = container_bounds(pk)
    assert b.lo_kind == ("cylinder", "cylinder", "box")
    assert b.volume == pytest.approx(math.pi * pk.container.radius ** 2 * pk.box.lengths[2], rel=1e-12)
    d = b.distance(pk.positions)
    rho = pk.container.radial_distance(pk.positions)
    ref = np.minimum.reduce([pk.container.radius - rho, pk.positions[:, 2] - pk.box.lo[2],
                             pk.box.hi[2] - pk.positions[:, 2]])
    assert d == pytest.approx(ref, abs=1e-15)
