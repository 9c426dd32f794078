"""Writes survive SIGKILL and races: the old file or the new one, never a part; of two writers one wins.

Subprocesses write large packings and grain tables while the test kills them at random moments, or start
two writers of the same path at the same instant.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import netheat as nh
from netheat.io import format_dump


def _start(code, *args):
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _packings(n):
    a = nh.gallery.simple_cubic((n, 50, 40), 1e-3)
    b = nh.gallery.simple_cubic((n, 50, 40), 1.01e-3)
    return a, b


WRITER = """
    import sys, time, netheat as nh
    n, path = int(sys.argv[1]), sys.argv[2]
    a = nh.gallery.simple_cubic((n, 50, 40), 1e-3)
    b = nh.gallery.simple_cubic((n, 50, 40), 1.01e-3)
    k = 0
    while True:
        t = time.perf_counter()
        nh.write_packing(a if k % 2 else b, path, overwrite=True)
        print(time.perf_counter() - t, flush=True)
        k += 1
"""


def test_write_packing_killed_mid_write_leaves_a_whole_file(tmp_path):
    n = 30  # 60,000 grains: each write takes ~0.2-0.5 s
    a, b = _packings(n)
    texts = {format_dump(a).encode(), format_dump(b).encode()}
    path = tmp_path / "p.dump"
    rng = np.random.default_rng(11)
    for _ in range(3):
        proc = _start(WRITER, n, path)
        line = proc.stdout.readline()  # one whole write done: the next one is under way
        assert line.strip(), proc.stderr.read()
        time.sleep(float(rng.uniform(0.0, 1.0)) * float(line))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        data = path.read_bytes()
        assert data in texts, f"a killed write left a partial file of {len(data)} bytes"
        try:
            pk = nh.read_packing(path)
        except nh.InputError as exc:  # killed between the sidecar and the file: the pair is refused, not mixed
            assert "another version" in str(exc)
        else:
            assert pk.n_grains == a.n_grains and float(pk.radii[0]) in (1e-3, 1.01e-3)
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    assert all(name.startswith(".p.dump") for name in leftovers)  # temporaries are hidden, never the target


def test_keff_grains_csv_killed_leaves_old_or_complete_file(tmp_path):
    pk = nh.gallery.random_dense(1500, radius=1.15e-3, phi=0.55, seed=2, periodic=(True, True, False))
    src = nh.write_packing(pk, tmp_path / "bed.dump")
    out = tmp_path / "grains.csv"
    old = "old file\n"
    rng = np.random.default_rng(5)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "netheat.cli", "keff", str(src), "--grains", str(out), "--json"],
                       capture_output=True, text=True)
    full = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr
    complete = out.read_text()
    for _ in range(3):
        out.write_text(old)
        proc = subprocess.Popen([sys.executable, "-m", "netheat.cli", "keff", str(src), "--grains", str(out),
                                 "--overwrite"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(float(rng.uniform(0.5, 1.0)) * full)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        now = out.read_text()
        assert now in (old, complete), f"a killed keff left a partial grains file ({len(now)} chars)"
    assert len(complete.splitlines()) == pk.n_grains + 1


RACER = """
    import sys, time, netheat as nh
    path, radius, start = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    pk = nh.gallery.simple_cubic((40, 40, 20), radius)
    while time.time() < start:
        pass
    try:
        nh.write_packing(pk, path)
    except nh.InputError as exc:
        print("refused", exc)
        sys.exit(2)
    print("wrote")
"""


@pytest.mark.parametrize("trial", range(2))
def test_two_writers_one_wins(tmp_path, trial):
    path = tmp_path / "same.dump"
    start = time.time() + 2.0
    procs = [_start(RACER, path, r, start) for r in (1e-3, 1.02e-3)]
    outs = [p.communicate(timeout=120) for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes == [0, 2], outs
    loser = outs[[p.returncode for p in procs].index(2)]
    assert "exists" in loser[0]
    winner_r = (1e-3, 1.02e-3)[[p.returncode for p in procs].index(0)]
    pk = nh.read_packing(path)  # the sidecar belongs to the file: its signature matches
    assert float(pk.radii[0]) == winner_r
    assert path.read_bytes() == format_dump(nh.gallery.simple_cubic((40, 40, 20), winner_r)).encode()
    side = json.loads((tmp_path / "same.dump.json").read_text())
    assert side["data"]["bytes"] == os.path.getsize(path)
