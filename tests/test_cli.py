"""The command line: the demo, keff on a file, --json, and errors without tracebacks."""

import json
import subprocess
import sys

import numpy as np
import pytest

import netheat as nh
from netheat.cli import main


def run(argv, capsys):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_demo_json(capsys):
    rc, out, err = run(["demo", "--grains", "300", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert d["n_grains"] == 300 and d["n_floating"] == 0
    assert d["energy_imbalance"] < 1e-8 and d["keff_inflow"] > 0 and d["keff_gradient"] > 0
    assert d["heat_inflow"] == pytest.approx(d["heat_outflow"], rel=1e-8)


def test_demo_human(capsys):
    rc, out, err = run(["demo", "--grains", "200", "--pressure", "0"], capsys)
    assert rc == 0 and "keff (inflow [2-16])" in out and "imbalance" in out


def test_keff_on_a_file_and_grains_csv(tmp_path, capsys):
    pk = nh.gallery.simple_cubic((3, 3, 4), 1.15e-3, gap=-1e-7)
    p = nh.write_packing(pk, tmp_path / "sc.dump")
    csv = tmp_path / "g.csv"
    rc, out, err = run(["keff", str(p), "--json", "--solid", "steel304", "--gas", "air", "--grains", str(csv)], capsys)
    assert rc == 0, err
    d = json.loads(out)
    res = nh.effective_conductivity(pk, nh.materials.STEEL304, nh.Gas.air())
    assert d["keff_inflow"] == pytest.approx(res.keff_inflow, rel=1e-8)
    rows = np.genfromtxt(csv, delimiter=",", names=True)
    assert len(rows) == 36 and np.allclose(np.sort(rows["temperature"]), np.sort(res.temperature), atol=1e-8)
    rc, out, err = run(["keff", str(p), "--grains", str(csv)], capsys)
    assert rc == 2 and "exists" in err


@pytest.mark.parametrize("argv,msg", [
    (["keff", "missing.dump"], "no such file"),
    (["keff", "{sc}", "--solid", "k=1"], "missing"),
    (["keff", "{sc}", "--pressure", "-5"], "pressure"),
    (["keff", "{sc}", "--axis", "x", "--walls", "box"], None),
])
def test_errors_are_one_line(argv, msg, tmp_path, capsys):
    sc = nh.write_packing(nh.gallery.simple_cubic((2, 2, 2), 1e-3, gap=-1e-8), tmp_path / "sc.dump")
    argv = [a.replace("{sc}", str(sc)) for a in argv]
    rc, out, err = run(argv, capsys)
    if msg is None:
        assert rc == 0
        return
    assert rc == 2 and msg in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_console_script_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.dump"
    bad.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
                   "ITEM: ATOMS id type x y z radius\n1 1 0.5 0.5 0.5 0.1\n")
    p = subprocess.run([sys.executable, "-m", "netheat.cli", "keff", str(bad)], capture_output=True, text=True)
    assert p.returncode == 2 and "truncated" in p.stderr and "Traceback" not in p.stderr


def test_keff_periodic_tensor_json(tmp_path, capsys):
    pk = nh.gallery.simple_cubic((3, 3, 3), 1.15e-3, gap=1e-6, periodic=(True, True, True))
    p = nh.write_packing(pk, tmp_path / "cell.dump")
    rc, out, err = run(["keff", str(p), "--walls", "none", "--json"], capsys)
    assert rc == 0, err
    d = json.loads(out)
    K = np.array(d["keff_tensor"])
    assert K.shape == (3, 3) and np.allclose(K, K[2, 2] * np.eye(3), atol=1e-9 * K[2, 2])
    assert d["keff_inflow"] == pytest.approx(K[2, 2]) and d["n_wall_units"] == 0


def test_keff_auto_and_audit(tmp_path, capsys):
    pk = nh.gallery.simple_cubic((3, 3, 4), 1.15e-3, gap=-1e-7)
    p = nh.write_packing(pk, tmp_path / "sc.dump")
    rc, out, err = run(["keff", str(p), "--model", "auto", "--pressure", "0", "--json"], capsys)
    assert rc == 0, err
    d = json.loads(out)
    assert d["auto"]["chosen"] == "contact-only" and d["auto"]["error"] == pytest.approx(0.0, abs=1e-12)
    rc, out, err = run(["keff", str(p), "--audit"], capsys)
    assert rc == 0 and "no-cylinders" in out and "heat shares" in out
