"""``netheat keff --engine petsc`` under ``mpiexec -n 1`` and ``-n 2`` against the serial engine (netheat.distributed).

Skipped where petsc4py (and mpi4py) are not installed: the default suite does not need them. ``.ci/petsc`` builds
an environment that has them and runs this file. The launcher is the ``mpiexec`` beside the MPI that mpi4py was
built with (``NETHEAT_MPIEXEC`` overrides it, e.g. ``"srun"``).
"""

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

petsc4py = pytest.importorskip("petsc4py")
mpi4py = pytest.importorskip("mpi4py")

import netheat as nh  # noqa: E402
from netheat.cli import main  # noqa: E402

#: keff of the PETSc engine against the serial one (relative): the issue's accuracy target.
RTOL = 1e-8


def _launcher() -> list:
    """The mpiexec of the MPI library mpi4py loads (found from the library's path, without initialising MPI)."""
    env = os.environ.get("NETHEAT_MPIEXEC")
    if env:
        return shlex.split(env)
    mpi4py.rc.initialize = False
    from mpi4py import MPI
    with open("/proc/self/maps") as f:
        libs = sorted({Path(line.split()[-1]) for line in f if "/libmpi.so" in line})
    exe = next((d / "bin" / "mpiexec" for lib in libs for d in lib.parents if (d / "bin" / "mpiexec").is_file()),
               Path("mpiexec"))
    # Open MPI: -q keeps the launcher's own notice of a non-zero exit off stderr; 2 ranks on a small machine
    return [str(exe), "-q", "--oversubscribe"] if "Open MPI" in MPI.Get_library_version() else [str(exe)]


MPIEXEC = _launcher()
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1")


def run_mpi(n: int, *args, timeout=300):
    """(returncode, stdout, stderr) of ``mpiexec -n n python -m netheat.cli keff ... --engine petsc``."""
    cmd = MPIEXEC + ["-n", str(n), sys.executable, "-m", "netheat.cli", "keff", *map(str, args), "--engine", "petsc"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=ENV)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def bed(tmp_path_factory):
    """A random dense bed of 1500 polydisperse grains between the box faces (periodic x, y), as a dump file."""
    pk = nh.gallery.random_dense(1500, seed=11, polydispersity=0.1, iterations=4000)
    path = tmp_path_factory.mktemp("petsc") / "bed.dump"
    nh.write_packing(pk, path)
    return path


def serial(path, **kw):
    pk = nh.read_packing(path)
    return nh.effective_conductivity(pk, nh.materials.GLASS, nh.Gas.helium(101325.0, 293.15), **kw)


def close(a, b, rtol=RTOL):
    return abs(a - b) <= rtol * abs(b)


@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_keff_equals_serial(bed, ranks, capsys):
    rc, out, err = run_mpi(ranks, bed, "--json")
    assert rc == 0, err
    d = json.loads(out)
    ref = serial(bed)
    assert main(["keff", str(bed), "--json"]) == 0
    assert d["warnings"] == json.loads(capsys.readouterr().out)["warnings"]
    # each rank parsed its own part of the file and holds its slab and halo only
    table = bed.read_bytes().split(b"ITEM: ATOMS", 1)[1].split(b"\n", 1)[1]
    assert sum(d["table_bytes_read"]) == len(table)
    held = [a + b for a, b in zip(d["owned_grains"], d["halo_grains"])]
    assert sum(d["owned_grains"]) == d["n_grains"] and (ranks < 3 or max(held) < d["n_grains"])
    assert close(d["keff_inflow"], ref.keff_inflow), (d["keff_inflow"], ref.keff_inflow)
    assert close(d["keff_gradient"], ref.keff_gradient), (d["keff_gradient"], ref.keff_gradient)
    # the energy balance of the distributed solve, and the heat itself
    assert d["energy_imbalance"] <= 1e-6
    assert close(d["heat_inflow"], ref.heat_inflow) and close(d["heat_outflow"], ref.heat_outflow, 1e-6)
    r = ref.to_dict()
    assert set(r) <= set(d), set(r) - set(d)  # every key of the serial JSON
    for k in ("n_grains", "n_units", "n_contacts", "n_gaps", "n_wall_units", "n_floating", "n_alpha_clamped",
              "axis", "length", "area", "delta_T", "model"):
        assert d[k] == r[k], k
    assert d["ranks"] == ranks and d["solver"] == "petsc:cg+hypre" and d["residual"] <= 10 * d["tol"]
    assert (d["halo_fraction"] > 0) == (ranks > 1) and len(d["peak_memory_mb"]) == ranks
    assert close(d["lambda_median"], r["lambda_median"], 1e-12)
    for k, v in r["pathways"].items():
        assert close(d["pathways"][k], v, 1e-6), k


@pytest.mark.parametrize("grid", ["2x1x1", "2x2x1", "1x2x2"])
def test_blocks_across_periodic_axes(bed, grid):
    """Blocks instead of slabs (the bed is periodic in x and y): the same keff, floating grains and counts."""
    ranks = 1
    for v in grid.split("x"):
        ranks *= int(v)
    ref = serial(bed, model="contact-radius")
    rc, out, err = run_mpi(ranks, bed, "--grid", grid, "--model", "contact-radius", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["grid"] == grid and d["ranks"] == ranks
    assert close(d["keff_inflow"], ref.keff_inflow) and close(d["keff_gradient"], ref.keff_gradient)
    assert d["n_floating"] == ref.n_floating and d["floating_ids"] == ref.floating_ids[:50].tolist()
    assert d["n_units"] == ref.n_units and d["n_floating_clusters"] == ref.network.n_floating_clusters


def test_floating_clusters_as_serial(bed):
    """contact-radius: only overlapping grains conduct, so some grains join neither wall."""
    ref = serial(bed, model="contact-radius")
    assert ref.n_floating > 0
    for ranks in (1, 2):
        rc, out, err = run_mpi(ranks, bed, "--model", "contact-radius", "--json")
        assert rc == 0, err
        d = json.loads(out)
        assert d["n_floating"] == ref.n_floating
        assert d["n_floating_clusters"] == ref.network.n_floating_clusters
        assert d["floating_ids"] == ref.floating_ids[:50].tolist()
        assert close(d["keff_inflow"], ref.keff_inflow) and close(d["keff_gradient"], ref.keff_gradient)


def test_solvers_and_tangent_walls(bed):
    ref = serial(bed, walls="tangent")
    for solver, name in (("sa", "petsc:cg+gamg"), ("jacobi-cg", "petsc:cg+jacobi")):
        rc, out, err = run_mpi(2, bed, "--walls", "tangent", "--solver", solver, "--json")
        assert rc == 0, err
        d = json.loads(out)
        assert d["solver"] == name
        assert close(d["keff_inflow"], ref.keff_inflow) and close(d["keff_gradient"], ref.keff_gradient)
        assert d["length"] == ref.length


def test_text_output(bed):
    rc, out, err = run_mpi(2, bed)
    assert rc == 0, err
    assert out.count("keff (inflow [2-16])") == 1 and "petsc:cg+hypre on 2 ranks" in out


def _serial_error(capsys, *args) -> str:
    assert main(["keff", *map(str, args)]) == 2
    return capsys.readouterr().err


@pytest.mark.parametrize("ranks", [1, 2])
def test_bad_input_one_line_status_2(bed, tmp_path, capsys, ranks):
    lines = bed.read_text().splitlines()
    k = lines.index(next(s for s in lines if s.startswith("ITEM: ATOMS"))) + 1  # the row of grain 1
    bad_field = tmp_path / "bad_field.dump"
    bad_field.write_text("\n".join(lines[:k + 2] + [lines[k + 2].replace(" ", "x ", 1)] + lines[k + 3:]) + "\n")
    g1, g2 = lines[k].split(), lines[k + 1].split()
    g2[2:5] = [repr(float(g1[2]) + 0.5 * float(g1[5])), g1[3], g1[4]]  # grain 2 deep inside grain 1
    overlap = tmp_path / "overlap.dump"
    overlap.write_text("\n".join(lines[:k + 1] + [" ".join(g2)] + lines[k + 2:]) + "\n")
    for path in (tmp_path / "missing.dump", bad_field, overlap):
        rc, out, err = run_mpi(ranks, path, "--json", timeout=120)
        assert rc == 2 and out == ""
        assert err.splitlines() == [_serial_error(capsys, path, "--json").strip()], err
    assert "overlap" in err
    rc, out, err = run_mpi(ranks, bed, "--walls", "none", timeout=120)
    assert rc == 2 and len(err.splitlines()) == 1 and "periodic" in err


COLLECTIVE = """
from netheat.distributed import collective, petsc_world, RankError, PeerError
from netheat.errors import InputError
comm = petsc_world()
def step():
    if comm.rank == 1:
        raise InputError("only rank 1 fails")
    return comm.rank
try:
    collective(comm, step)
except RankError as e:
    assert comm.rank == 0 and str(e) == "only rank 1 fails", e
except InputError as e:
    assert comm.rank == 1
total = collective(comm, lambda: comm.allreduce(1))  # the ranks go on together afterwards
seen = comm.gather((comm.rank, total))
if comm.rank == 0:
    print(seen)
"""


def test_an_error_on_one_rank_reaches_every_rank():
    p = subprocess.run(MPIEXEC + ["-n", "2", sys.executable, "-c", COLLECTIVE], capture_output=True, text=True,
                       timeout=120, env=ENV)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[(0, 2), (1, 2)]"


def test_binary_rows_read_by_ranges(bed, tmp_path):
    """netheat's .npy rows: each rank reads the bytes of its rows only; the same keff as the dump's."""
    npy = tmp_path / "bed.npy"
    nh.write_packing(nh.read_packing(bed), npy)
    ref = serial(bed)
    rc, out, err = run_mpi(2, npy, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert sum(d["table_bytes_read"]) == 48 * d["n_grains"]
    assert close(d["keff_inflow"], ref.keff_inflow) and close(d["keff_gradient"], ref.keff_gradient)
