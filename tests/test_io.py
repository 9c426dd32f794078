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


def test_tilted_box_needs_three_periodic_axes(tmp_path):
    p = tmp_path / "tri.dump"
    p.write_text(HEADER.format(step=0, n=1, flags="xy xz yz pp pp ff", cols="id type x y z radius")
                 .replace("0 0.01\n0 0.01\n0 0.02\n", "0 0.011 0.001\n0 0.01 0\n0 0.02 0\n")
                 + "1 1 0.005 0.005 0.005 0.001\n")
    with pytest.raises(nh.InputError, match="periodic on all three axes") as e:
        nh.read_packing(p)
    assert str(p) in str(e.value) and e.value.field == "BOX BOUNDS"


def test_tilt_bound_lines_need_three_numbers(tmp_path):
    p = write_dump_text(tmp_path / "tri.dump", [(1, 1, 0.005, 0.005, 0.005, 0.001)], flags="xy xz yz pp pp pp")
    with pytest.raises(nh.InputError, match="must be 3 numbers 'lo_bound hi_bound tilt'"):
        nh.read_packing(p)


def test_general_triclinic_refused(tmp_path):
    p = write_dump_text(tmp_path / "tri.dump", [(1, 1, 0.005, 0.005, 0.005, 0.001)], flags="abc origin pp pp pp")
    with pytest.raises(nh.InputError, match="general triclinic"):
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


# ---------------------------------------------------------------- issue 11: malformed values, integers, sidecars
GOOD_ROWS = [(1, 1, 0.0025, 0.0025, 0.0025, 0.001), (2, 1, 0.0025, 0.0025, 0.0075, 0.001),
             (3, 1, 0.0075, 0.0025, 0.0025, 0.001)]


@pytest.mark.parametrize("bad, column", [("1.5e", "x"), ("3x", "x"), ("0.00#25", "x"), ("1,5", "x")])
def test_malformed_number_names_file_line_column_and_text(tmp_path, bad, column):
    rows = [list(r) for r in GOOD_ROWS]
    rows[1][2] = bad
    p = write_dump_text(tmp_path / "m.dump", rows)
    with pytest.raises(nh.InputError) as e:
        nh.read_packing(p)
    msg = str(e.value)
    assert e.value.path == str(p) and e.value.line == 11 and e.value.field == column
    assert f"line 11" in msg and f"({column})" in msg and repr(bad) in msg and "column 3" in msg


def test_stray_character_inside_a_line(tmp_path):
    p = write_dump_text(tmp_path / "s.dump", GOOD_ROWS)
    lines = p.read_text().split("\n")
    lines[11] = lines[11].replace(" 0.0025 ", " 0.0025 ~ ", 1)
    p.write_text("\n".join(lines))
    with pytest.raises(nh.InputError, match=r"line 12: .*row 3: 7 values, the header names 6 columns") as e:
        nh.read_packing(p)
    assert e.value.line == 12


@pytest.mark.parametrize("bad", ["inf", "1e300", "nan", "2.5", "1.0", "-3", "0", "99999999999999999999"])
@pytest.mark.parametrize("column", ["id", "type"])
def test_integer_columns_are_positive_integers_written_as_integers(tmp_path, bad, column):
    rows = [list(r) for r in GOOD_ROWS]
    rows[2][0 if column == "id" else 1] = bad
    p = write_dump_text(tmp_path / "i.dump", rows)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from a cast either
        with pytest.raises(nh.InputError) as e:
            nh.read_packing(p)
    assert e.value.line == 12 and e.value.field == column and "np." not in str(e.value)


@pytest.mark.parametrize("bad", ["inf", "1e300", "nan", "2.5", "0"])
def test_data_file_atom_ids_are_integers(tmp_path, bad):
    pk = nh.gallery.chain(3, 1e-3)
    p = nh.write_packing(pk, tmp_path / "a.data", density=2500.0)
    nio.sidecar_path(p).unlink()
    lines = p.read_text().split("\n")
    k = next(i for i, ln in enumerate(lines) if ln.startswith("2 1 "))
    lines[k] = bad + lines[k][1:]
    p.write_text("\n".join(lines))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(nh.InputError) as e:
            nh.read_packing(p)
    assert e.value.line == k + 1 and e.value.field == "id"


def test_messages_show_plain_values(tmp_path):
    with pytest.raises(nh.InputError) as e:
        nh.Packing(np.array([[0, 0, 1e-3]]), np.array([np.float64(-2.5)]))
    assert "np.float64" not in str(e.value) and "-2.5" in str(e.value) and type(e.value.value) is float
    with pytest.raises(nh.InputError) as e:
        nh.Packing(np.array([[0, 0, 1e-3]]), [1e-3], types=np.array([2.5]))
    assert "np." not in str(e.value) and "2.5" in str(e.value)


def test_validation_errors_name_the_file_lines_of_the_grains(tmp_path):
    rows = [list(r) for r in GOOD_ROWS]
    rows[2][3] = 0.0026  # grain 3 now overlaps grain 1 deeply
    rows[2][2] = 0.0030
    p = write_dump_text(tmp_path / "o.dump", rows, flags="ff ff ff")
    with pytest.raises(nh.InputError, match=r"overlap.*file lines 10, 12") as e:
        nh.read_packing(p)
    assert e.value.line == 10 and set(e.value.ids) == {1, 3}


def test_dump_units_and_time_items_and_extra_columns(tmp_path):
    text = ("ITEM: UNITS\nsi\nITEM: TIME\n0.25\n" + HEADER.format(step=5, n=2, flags="pp pp ff",
                                                                  cols="element vx id z x y type diameter")
            + "Fe 0.5 4 0.005 0.001 0.002 2 0.002\nO -1e3 9 0.009 0.004 0.002 1 0.0021\n")
    p = tmp_path / "u.dump"
    p.write_text(text * 2)
    pk = nh.read_packing(p)
    assert pk.ids.tolist() == [4, 9] and pk.types.tolist() == [2, 1]
    assert pk.positions[1].tolist() == [0.004, 0.002, 0.009] and pk.radii.tolist() == [0.001, 0.00105]
    assert nio.dump_frames(p) == [5, 5]


def test_sidecar_of_another_version_is_refused(tmp_path):
    a = nh.gallery.simple_cubic((2, 2, 2), 1e-3).replace(metadata={"E_sim": 63e6})
    p = nh.write_packing(a, tmp_path / "a.dump")
    side = nio.sidecar_path(p).read_text()
    nh.write_packing(nh.gallery.simple_cubic((2, 2, 3), 1e-3), p, overwrite=True)
    nio.sidecar_path(p).write_text(side)  # as after a kill between the two writes, or an edit of the file
    with pytest.raises(nh.InputError, match="another version") as e:
        nh.read_packing(p)
    assert e.value.path == str(nio.sidecar_path(p))
    assert nh.read_packing(p, sidecar=False).n_grains == 12


@pytest.mark.parametrize("key, value", [("periodic", "ttt"), ("periodic", [1, 0, 0]), ("metadata", [1, 2]),
                                        ("walls", {"axis": "z"}), ("max_overlap", "0.2"), ("max_overlap", 1.5),
                                        ("version", 99), ("wals", []), ("container", {"kind": "box"})])
def test_sidecar_values_of_the_wrong_type_are_refused(tmp_path, key, value):
    p = nh.write_packing(nh.gallery.simple_cubic((2, 2, 2), 1e-3), tmp_path / "a.dump")
    sp = nio.sidecar_path(p)
    d = json.loads(sp.read_text())
    d[key] = value
    sp.write_text(json.dumps(d))
    with pytest.raises(nh.InputError) as e:
        nh.read_packing(p)
    assert e.value.path == str(sp) and e.value.field is not None


def test_sidecar_json_error_has_its_line(tmp_path):
    p = nh.write_packing(nh.gallery.simple_cubic((2, 2, 2), 1e-3), tmp_path / "a.dump")
    sp = nio.sidecar_path(p)
    lines = sp.read_text().split("\n")
    lines[3] = lines[3] + " oops"
    sp.write_text("\n".join(lines))
    with pytest.raises(nh.InputError, match="not valid JSON") as e:
        nh.read_packing(p)
    assert e.value.line == 4


def test_metadata_that_json_cannot_hold_is_refused_before_writing(tmp_path):
    pk = nh.gallery.chain(2, 1e-3).replace(metadata={"solid": {"k_of_T": len}})
    with pytest.raises(nh.InputError, match=r"metadata.solid.k_of_T"):
        nh.write_packing(pk, tmp_path / "a.dump")
    assert not (tmp_path / "a.dump").exists()


def test_item_scanner_matches_the_regular_expression_it_replaced():
    """lammps_dump._item_lines (str.find) finds exactly what ^ITEM: ?(.*?)[ \\t\\r]*$ (MULTILINE) matched."""
    import random
    import re
    from netheat.io.lammps_dump import _item_lines
    rx = re.compile(r"^ITEM: ?(.*?)[ \t\r]*$", re.MULTILINE)
    rng = random.Random(7)
    parts = ["ITEM:", "ITEM: ", "\n", "\r", " ", "\t", "A", "1", "ITEM:X", "\r\n", "BOX BOUNDS", "\nITEM:", "x ITEM:"]
    for _ in range(20000):
        t = "".join(rng.choice(parts) for _ in range(rng.randint(0, 14)))
        assert list(_item_lines(t)) == [(m.start(), m.end(), m.group(1)) for m in rx.finditer(t)], repr(t)
