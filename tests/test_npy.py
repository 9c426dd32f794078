"""netheat's binary packing (.npy rows + sidecar with the box): lossless round trip, bad files refused with the
file and field, and the row-range reader of the PETSc engine against the serial reader on 1-4 thread ranks."""

import json
import os

import numpy as np
import pytest

import netheat as nh
from netheat.distributed import read_piece
from netheat.errors import NetheatError

from test_distributed_read import _check_pieces
from threadcomm import run_ranks


@pytest.fixture(scope="module")
def packs(tmp_path_factory):
    d = tmp_path_factory.mktemp("npy")
    cyl = nh.gallery.cylinder_bed(400, seed=2)
    box = nh.gallery.random_dense(500, seed=4, phi=0.55, polydispersity=0.1)
    box = nh.Packing(box.positions, box.radii, box=box.box, ids=np.arange(500) * 3 + 7,
                     types=1 + np.arange(500) % 2, metadata={"E_sim": 63e6, "note": "ids not 1..N"})
    return {name: (pk, nh.write_packing(pk, d / f"{name}.npy")) for name, pk in (("cyl", cyl), ("box", box))}


@pytest.mark.parametrize("name", ["cyl", "box"])
def test_round_trip_is_lossless(packs, name):
    pk, path = packs[name]
    back = nh.read_packing(path)
    for f in ("positions", "radii", "ids", "types"):
        assert np.array_equal(getattr(back, f), getattr(pk, f)), f
    assert back.container == pk.container and back.walls == pk.walls
    assert np.array_equal(back.box.lo, pk.box.lo) and np.array_equal(back.box.hi, pk.box.hi)
    assert back.box.periodic == pk.box.periodic
    assert {k: v for k, v in back.metadata.items() if k != "timestep"} == pk.metadata
    assert 0 < path.stat().st_size - 48 * pk.n_grains <= 256  # a short .npy header and 48 bytes per grain
    with pytest.raises(nh.InputError, match="exists"):
        nh.write_packing(pk, path)


def _bad(path, tmp):
    raw = path.read_bytes()
    side = path.with_name(path.name + ".json").read_text()
    out = {"missing": tmp / "missing.npy"}

    def write(name, data, sidecar=True, rewrite_signature=True):
        p = tmp / f"{name}.npy"
        p.write_bytes(data)
        if sidecar:
            d = json.loads(side)
            if rewrite_signature:
                import zlib
                d["data"] = {"bytes": len(data), "crc32": zlib.crc32(data)}
            p.with_name(p.name + ".json").write_text(json.dumps(d))
        out[name] = p

    write("truncated", raw[:-20])
    write("nosidecar", raw, sidecar=False)
    write("stale", raw[:-8] + np.float64(1.0).tobytes(), rewrite_signature=False)  # sidecar of another version
    rows = np.load(path)
    k = (2 * rows.size) // 3
    bad = rows.copy()
    bad["z"][k] = np.nan
    write("nan", _npy(bad))
    bad = rows.copy()
    bad["id"][k] = bad["id"][0]
    write("duplicate", _npy(bad))
    bad = rows.copy()
    bad["radius"][k] = -1e-3
    write("radius", _npy(bad))
    write("plain", _npy(np.zeros((4, 6))))
    write("nofield", _npy(rows[["id", "x", "y", "z"]].copy()))
    return out


def _npy(arr) -> bytes:
    import io
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(arr), allow_pickle=False)
    return buf.getvalue()


@pytest.mark.parametrize("size", [1, 3])
def test_bad_files_give_the_serial_error(packs, tmp_path, size):
    for name, path in _bad(packs["box"][1], tmp_path).items():
        with pytest.raises(nh.InputError) as exc:
            nh.read_packing(path)
        got = run_ranks(size, lambda c: read_piece(path, c))
        assert all(isinstance(g, NetheatError) for g in got), (name, got)
        assert str(got[0]) == str(exc.value), name
        assert str(path.name) in str(exc.value) or str(path.name) + ".json" in str(exc.value), name


@pytest.mark.parametrize("size", [1, 2, 4])
@pytest.mark.parametrize("name", ["cyl", "box"])
def test_row_range_reader_is_the_serial_packing_cut(packs, name, size):
    pk, path = packs[name]
    pieces = run_ranks(size, lambda c: read_piece(path, c))
    assert not any(isinstance(p, BaseException) for p in pieces), pieces
    _check_pieces(nh.read_packing(path), pieces)
    assert sum(p.bytes_read for p in pieces) == 48 * pk.n_grains  # each row read by one rank


def test_keff_of_npy_equals_the_dump(packs, tmp_path):
    pk, path = packs["cyl"]
    dump = nh.write_packing(pk, tmp_path / "cyl.dump")
    a = nh.effective_conductivity(nh.read_packing(path), nh.materials.GLASS)
    b = nh.effective_conductivity(nh.read_packing(dump), nh.materials.GLASS)
    assert a.keff_inflow == b.keff_inflow  # the same float64 grains, bit for bit


def test_convert_command(packs, tmp_path, capsys):
    from netheat.cli import main
    pk, path = packs["box"]
    dump, back = tmp_path / "b.dump", tmp_path / "b.npy"
    assert main(["convert", str(path), str(dump)]) == 0
    assert main(["convert", str(dump), str(back), "--json"]) == 0
    d = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert d["n_grains"] == pk.n_grains and d["bytes"] == back.stat().st_size
    assert np.array_equal(nh.read_packing(back).positions, pk.positions)  # .npy -> dump -> .npy, bit for bit
    before = back.read_bytes()
    assert main(["convert", str(dump), str(back)]) == 2  # never replaced without --overwrite
    assert "exists" in capsys.readouterr().err and back.read_bytes() == before


def test_fuzz_binary_rows(tmp_path_factory):
    """Random byte edits of a .npy packing (the sidecar's signature rewritten so the edits reach the parser):
    a valid Packing or an InputError naming the file, on 1 and 2 ranks alike; nothing else."""
    import io
    import zlib
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    d = tmp_path_factory.mktemp("npyfuzz")
    src = nh.write_packing(nh.gallery.simple_cubic((2, 2, 3), 1e-3, gap=1e-6), d / "src.npy")
    raw, side = src.read_bytes(), json.loads((d / "src.npy.json").read_text())
    counter = iter(range(10 ** 6))

    @settings(max_examples=int(os.environ.get("NETHEAT_FUZZ_EXAMPLES", "150")), deadline=None,
              derandomize=not os.environ.get("NETHEAT_FUZZ_RANDOM"), database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(st.lists(st.tuples(st.sampled_from(["flip", "cut", "append", "set"]), st.integers(0, len(raw) - 1),
                              st.integers(0, 255)), min_size=1, max_size=4))
    def run(edits):
        data = bytearray(raw)
        for op, at, val in edits:
            at = min(at, max(len(data) - 1, 0))
            if op == "flip" and data:
                data[at] ^= 1 << (val % 8)
            elif op == "cut":
                del data[at:]
            elif op == "append":
                data += bytes([val]) * (1 + val % 48)
            elif data:
                data[at] = val
        p = d / f"f{next(counter)}.npy"
        p.write_bytes(bytes(data))
        (d / (p.name + ".json")).write_text(json.dumps(dict(side, data={"bytes": len(data),
                                                                         "crc32": zlib.crc32(bytes(data))})))
        try:
            serial = nh.read_packing(p)
        except nh.InputError as exc:
            assert p.name in str(exc) and "Traceback" not in str(exc)
            serial = exc
        got = run_ranks(2, lambda c: read_piece(p, c))
        if isinstance(serial, nh.InputError):
            assert all(isinstance(g, NetheatError) for g in got), got
        else:
            assert not any(isinstance(g, BaseException) for g in got), got
            assert sum(g.n_owned for g in got) == serial.n_grains

    run()
