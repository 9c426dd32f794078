"""Readers and writers: lossless float64 round trips, any column order, frames, flags, and clear errors."""

import json
import warnings

import numpy as np
import pytest

import netheat as nh
from netheat import io as nio

HEADER = """ITEM: TIMESTEP
{step}
ITEM: NUMBER OF ATOMS
{n}
ITEM: BOX BOUNDS {flags}
0 0.01
0 0.01
0 0.02
ITEM: ATOMS {cols}
"""


def write_dump_text(path, rows, cols="id type x y z radius", flags="pp pp ff", step=0, frames=1):
    text = ""
    for f in range(frames):
        text += HEADER.format(step=step + f, n=len(rows), flags=flags, cols=cols)
        text += "".join(" ".join(str(v) for v in r) + "\n" for r in rows)
    path.write_text(text)
    return path


def test_round_trip_is_lossless(tmp_path):
    pk = nh.gallery.fcc((2, 2, 2), 1e-3, jitter=0.03, seed=4, periodic=(True, True, False))
    pk = pk.replace(metadata={"E_sim": 63e6, "note": "x"})
    p = nh.write_packing(pk, tmp_path / "a.dump")
    q = nh.read_packing(p)
    assert np.array_equal(q.positions, pk.positions) and np.array_equal(q.radii, pk.radii)
    assert np.array_equal(q.ids, pk.ids) and q.box.periodic == pk.box.periodic
    assert np.array_equal(q.box.lo, pk.box.lo) and q.metadata["E_sim"] == 63e6
    d = nh.write_packing(pk, tmp_path / "a.data", density=2500.0)
    r = nh.read_packing(d)
    assert np.array_equal(r.positions, pk.positions) and np.array_equal(r.radii, pk.radii)
    assert r.box.periodic == pk.box.periodic  # from the sidecar


def test_container_and_walls_stored(tmp_path):
    pk = nh.gallery.cylinder_bed(40, radius=1e-3, cylinder_radius=4e-3, phi=0.4, seed=2)
    pk = pk.replace(walls=(nh.PlaneWall(2, 0.0, "lo"), nh.PlaneWall(2, float(pk.box.hi[2]), "hi")))
    q = nh.read_packing(nh.write_packing(pk, tmp_path / "c.dump"))
    assert q.container == pk.container and q.walls == pk.walls


def test_refuses_to_overwrite(tmp_path):
    pk = nh.gallery.chain(2, 1e-3)
    p = nh.write_packing(pk, tmp_path / "a.dump")
    with pytest.raises(nh.InputError, match="exists"):
        nh.write_packing(pk, p)
    nh.write_packing(pk, p, overwrite=True)
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".tmp")]


def test_any_column_order_diameter_and_flags(tmp_path):
    rows = [(2.0e-3, 0.005, 1, 0.005, 2, 0.001), (2.0e-3, 0.005, 1, 0.005, 1, 0.003)]
    p = write_dump_text(tmp_path / "d.dump", rows, cols="diameter x type y id z", flags="pp ff fm")
    pk = nh.read_packing(p)
    assert pk.ids.tolist() == [2, 1] and np.allclose(pk.radii, 1e-3)
    assert np.allclose(pk.positions[:, 2], [0.001, 0.003]) and pk.box.periodic == (True, False, False)


def test_scaled_coordinates(tmp_path):
    p = write_dump_text(tmp_path / "s.dump", [(1, 1, 0.5, 0.5, 0.25, 0.001)], cols="id type xs ys zs radius")
    assert np.allclose(nh.read_packing(p).positions, [[0.005, 0.005, 0.005]])


def test_frames(tmp_path):
    p = write_dump_text(tmp_path / "f.dump", [(1, 1, 0.005, 0.005, 0.005, 0.001)], step=100, frames=3)
    assert nio.dump_frames(p) == [100, 101, 102]
    assert nh.read_packing(p).metadata["timestep"] == 102
    assert nh.read_packing(p, frame=0).metadata["timestep"] == 100
    with pytest.raises(nh.InputError, match="frame 5 does not exist; the file has 3"):
        nh.read_packing(p, frame=5)


def test_truncated_dump(tmp_path):
    p = write_dump_text(tmp_path / "t.dump", [(1, 1, 0.005, 0.005, 0.005, 0.001), (2, 1, 0.005, 0.005, 0.01, 0.001)])
    p.write_text(p.read_text()[:-12])
    with pytest.raises(nh.InputError, match="truncated") as e:
        nh.read_packing(p)
    assert str(p) in str(e.value)


def test_missing_radius_column(tmp_path):
    p = write_dump_text(tmp_path / "m.dump", [(1, 1, 0.005, 0.005, 0.005)], cols="id type x y z")
    with pytest.raises(nh.InputError, match="missing column radius") as e:
        nh.read_packing(p)
    assert e.value.field == "radius"


def test_non_integer_id(tmp_path):
    p = write_dump_text(tmp_path / "i.dump", [(1.5, 1, 0.005, 0.005, 0.005, 0.001)])
    with pytest.raises(nh.InputError, match="integers"):
        nh.read_packing(p)


def test_bad_value_names_grain(tmp_path):
    p = write_dump_text(tmp_path / "b.dump", [(7, 1, 0.005, 0.005, 0.005, -0.001)])
    with pytest.raises(nh.InputError, match="grain 7: radius") as e:
        nh.read_packing(p)
    assert str(p) in str(e.value) and e.value.ids == (7,)


def test_triclinic_refused(tmp_path):
    p = write_dump_text(tmp_path / "tri.dump", [(1, 1, 0.005, 0.005, 0.005, 0.001)], flags="xy xz yz pp pp ff")
    with pytest.raises(nh.InputError, match="triclinic"):
        nh.read_packing(p)


def test_unknown_format(tmp_path):
    p = tmp_path / "junk.xyzq"
    p.write_text("this is not a packing\n")
    with pytest.raises(nh.InputError, match="MDAnalysis cannot read"):
        nh.read_packing(p)


def test_missing_file(tmp_path):
    with pytest.raises(nh.InputError, match="no such file"):
        nh.read_packing(tmp_path / "nope.dump")


def test_data_file_errors(tmp_path):
    pk = nh.gallery.chain(3, 1e-3)
    p = nh.write_packing(pk, tmp_path / "a.data", density=2500.0)
    lines = p.read_text().splitlines()
    (tmp_path / "short.data").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(nh.InputError, match="promises 3 atoms"):
        nh.read_packing(tmp_path / "short.data")
    with pytest.raises(nh.InputError, match="density"):
        nh.write_packing(pk, tmp_path / "b.data")


def test_mdanalysis_reader_warns_float32(tmp_path):
    p = tmp_path / "g.xyz"
    p.write_text("2\nglass\nC 0.001 0.001 0.001\nC 0.001 0.001 0.003\n")
    with pytest.warns(nio.Float32Warning, match="float32"):
        pk = nh.read_packing(p, radius=1e-3)
    assert pk.n_grains == 2 and pk.positions.dtype == np.float64
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(nh.InputError, match="radius"):
            nh.read_packing(p)


def test_sidecar_is_json(tmp_path):
    p = nh.write_packing(nh.gallery.chain(2, 1e-3), tmp_path / "s.dump")
    d = json.loads(nio.sidecar_path(p).read_text())
    assert d["format"] == "netheat-packing" and d["periodic"] == [False, False, False]


def test_refuses_to_replace_a_foreign_sidecar(tmp_path):
    side = tmp_path / "x.dump.json"
    side.write_text("{}")
    with pytest.raises(nh.InputError, match="x.dump.json exists"):
        nh.write_packing(nh.gallery.chain(2, 1e-3), tmp_path / "x.dump")
    assert side.read_text() == "{}" and not (tmp_path / "x.dump").exists()
