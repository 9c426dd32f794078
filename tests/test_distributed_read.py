"""The PETSc engine's decomposition without MPI or PETSc: slab cuts, pieces and the parallel dump reader, run on
1 to 5 ranks of threads (tests/threadcomm.py) against the serial reader and numpy."""

import numpy as np
import pytest

import netheat as nh
from netheat.contact_units import find_units
from netheat.distributed import (distributed_gradient_fit, distributed_median, kth_smallest, piece_from_packing,
                                 read_piece, slab_cuts, slab_owner)
from netheat.errors import NetheatError
from netheat.keff import gradient_fit

from threadcomm import run_ranks


def _split(values, size):
    n = len(values)
    return [values[r * n // size:(r + 1) * n // size] for r in range(size)]


@pytest.mark.parametrize("size", [1, 2, 3, 5])
def test_kth_smallest_and_median_exact(size):
    rng = np.random.default_rng(size)
    v = np.concatenate([rng.normal(size=200), np.full(30, 0.25), [-0.0, 0.0, -1e-300, 1e300]])
    rng.shuffle(v)
    ranks = [1, 2, 117, 118, v.size]
    got = run_ranks(size, lambda c: kth_smallest(c, _split(v, c.size)[c.rank], ranks))
    ref = np.sort(v)[np.array(ranks) - 1]
    for g in got:
        assert g.tolist() == ref.tolist()
    for w in (v, v[:-1]):  # even and odd counts
        med = run_ranks(size, lambda c: distributed_median(c, _split(w, c.size)[c.rank]))
        assert med == [float(np.median(w))] * size


@pytest.mark.parametrize("size", [2, 3, 4])
def test_slab_cuts_equal_counts(size):
    z = np.random.default_rng(0).uniform(size=1001)
    cuts = run_ranks(size, lambda c: slab_cuts(c, _split(z, c.size)[c.rank]))[0]
    counts = np.bincount(slab_owner(cuts, z), minlength=size)
    # ceil(k N / size) grains below cut k: the serial equal-count rule
    assert np.cumsum(counts)[:-1].tolist() == [(k * z.size + size - 1) // size for k in range(1, size)]


def test_gradient_fit_over_ranks():
    rng = np.random.default_rng(4)
    z = rng.uniform(0, 0.02, 500)
    T = 3.0 + 40.0 * z + rng.normal(scale=0.01, size=z.size)
    T[::37] = np.nan  # floating grains
    ref = gradient_fit(z, T, 1e-3, 0.0)[0]
    got = run_ranks(3, lambda c: distributed_gradient_fit(c, _split(z, 3)[c.rank], _split(T, 3)[c.rank], 1e-3, 0.0))
    assert all(abs(g - ref) <= 1e-12 * abs(ref) for g in got)


@pytest.fixture(scope="module")
def beds(tmp_path_factory):
    d = tmp_path_factory.mktemp("pieces")
    box = nh.gallery.random_dense(600, seed=3, phi=0.55, polydispersity=0.1)
    cyl = nh.gallery.cylinder_bed(400, seed=2)
    return {name: nh.write_packing(pk, d / f"{name}.dump") for name, pk in (("box", box), ("cyl", cyl))}


def _check_pieces(pk, pieces):
    n = pk.n_grains
    owned = np.concatenate([p.glob[p.is_owned] for p in pieces])
    assert np.sort(owned).tolist() == list(range(n))  # every grain owned once
    for p in pieces:
        g = p.glob
        assert np.all(np.diff(g) > 0) and p.n_grains == n
        assert np.array_equal(p.packing.positions, pk.positions[g])  # bit for bit (float64 end to end)
        assert np.array_equal(p.packing.radii, pk.radii[g])
        assert np.array_equal(p.packing.ids, pk.ids[g]) and np.array_equal(p.packing.types, pk.types[g])
        assert p.packing.container == pk.container and p.packing.walls == pk.walls
        assert p.radius_range == (pk.radii.min(), pk.radii.max())
    # every unit is seen whole by the rank owning each of its grains
    u = find_units(pk)
    gg = u.j >= 0
    for i, j in ((u.i[gg], u.j[gg]), (u.j[gg], u.i[gg])):
        for p in pieces:
            mine = np.isin(i, p.glob[p.is_owned])
            assert np.all(np.isin(j[mine], p.glob))


@pytest.mark.parametrize("size", [1, 2, 3, 5])
@pytest.mark.parametrize("name", ["box", "cyl"])
def test_read_piece_is_the_serial_packing_cut_in_slabs(beds, name, size):
    path = beds[name]
    pk = nh.read_packing(path)
    pieces = run_ranks(size, lambda c: read_piece(path, c))
    assert not any(isinstance(p, BaseException) for p in pieces), pieces
    _check_pieces(pk, pieces)
    table = path.read_bytes().split(b"ITEM: ATOMS", 1)[1].split(b"\n", 1)[1]
    assert sum(p.bytes_read for p in pieces) == len(table)  # each byte of the table parsed by one rank
    if size >= 3:
        assert max(p.packing.n_grains for p in pieces) < pk.n_grains  # no rank holds the whole packing
    # the same pieces as a packing held whole by every rank
    whole = run_ranks(size, lambda c: piece_from_packing(c, pk))
    for a, b in zip(pieces, whole):
        assert np.array_equal(a.glob, b.glob) and np.array_equal(a.owner, b.owner)
    assert pieces[0].describe() == repr(pk)


def _bad_files(path, tmp):
    lines = path.read_text().splitlines()
    k = lines.index(next(s for s in lines if s.startswith("ITEM: ATOMS"))) + 1
    n = len(lines) - k
    out = {"missing": tmp / "missing.dump"}

    def write(name, body):
        p = tmp / f"{name}.dump"
        p.write_text("\n".join(body) + "\n")
        out[name] = p

    m = k + (2 * n) // 3  # a row in the last third: not on rank 0
    write("field", lines[:m] + [lines[m].replace(" ", "x ", 1)] + lines[m + 1:])
    row = lines[m].split()
    row[0] = lines[k].split()[0]  # the id of the first grain, again
    write("duplicate", lines[:m] + [" ".join(row)] + lines[m + 1:])
    row = lines[m].split()
    row[4] = "nan"
    write("nan", lines[:m] + [" ".join(row)] + lines[m + 1:])
    row = lines[m].split()
    row[5] = "-1e-3"
    write("radius", lines[:m] + [" ".join(row)] + lines[m + 1:])
    g1, g2 = lines[m].split(), lines[m + 1].split()
    g2[2:5] = [repr(float(g1[2]) + 0.5 * float(g1[5])), g1[3], g1[4]]  # a grain deep inside another
    write("overlap", lines[:m + 1] + [" ".join(g2)] + lines[m + 2:])
    write("truncated", lines[:-3])
    write("extra", lines + [lines[-1]])
    write("notnumber", lines[:3] + ["12x"] + lines[4:])
    p = tmp / "utf.dump"
    p.write_bytes(path.read_bytes()[:-40] + b"\xff" + path.read_bytes()[-39:])
    out["utf"] = p
    return out


@pytest.mark.parametrize("size", [1, 3])
def test_bad_files_give_the_serial_error(beds, tmp_path, size):
    for name, path in _bad_files(beds["box"], tmp_path).items():
        with pytest.raises(nh.InputError) as exc:
            nh.read_packing(path)
        got = run_ranks(size, lambda c: read_piece(path, c))
        assert all(isinstance(g, NetheatError) for g in got), (name, got)
        assert str(got[0]) == str(exc.value), name
    # a sidecar that belongs to another version of the file: the signature combined from the ranks' parts
    src = beds["cyl"]
    edited = tmp_path / "edited.dump"
    edited.write_bytes(src.read_bytes().replace(b"ITEM: TIMESTEP\n0", b"ITEM: TIMESTEP\n1"))
    (tmp_path / "edited.dump.json").write_bytes(src.with_name(src.name + ".json").read_bytes())
    with pytest.raises(nh.InputError) as exc:
        nh.read_packing(edited)
    got = run_ranks(size, lambda c: read_piece(edited, c))
    assert str(got[0]) == str(exc.value) and "another version" in str(got[0])


@pytest.mark.parametrize("name,grid", [("box", "2x2x1"), ("box", "2x1x2"), ("box", "1x2x2"), ("cyl", "2x2x1"),
                                       ("cyl", "1x3x1"), ("cyl", "2x2x2")])
def test_grids_of_blocks(beds, name, grid):
    """Blocks instead of slabs, across periodic axes too (the box bed is periodic in x and y): the same checks."""
    path = beds[name]
    pk = nh.read_packing(path)
    size = int(np.prod([int(v) for v in grid.split("x")]))
    pieces = run_ranks(size, lambda c: read_piece(path, c, grid=grid))
    assert not any(isinstance(p, BaseException) for p in pieces), pieces
    assert pieces[0].grid.describe() == grid
    _check_pieces(pk, pieces)
    whole = run_ranks(size, lambda c: piece_from_packing(c, pk, grid=grid))
    for a, b in zip(pieces, whole):
        assert np.array_equal(a.glob, b.glob) and np.array_equal(a.owner, b.owner)


def test_grid_refusals(beds):
    got = run_ranks(3, lambda c: read_piece(beds["box"], c, grid="1x3x1"))  # periodic y, 3 blocks < 2 halos wide
    assert isinstance(got[0], nh.InputError) and "narrower than two halos" in str(got[0])
    got = run_ranks(2, lambda c: read_piece(beds["box"], c, grid="2x2x1"))
    assert isinstance(got[0], nh.InputError) and "does not have 2 ranks" in str(got[0])
    with pytest.raises(nh.InputError, match="needs --engine petsc"):
        from netheat.cli.keff import cmd_keff
        from netheat.cli import build_parser
        cmd_keff(build_parser().parse_args(["keff", str(beds["box"]), "--grid", "2x1x1"]))
