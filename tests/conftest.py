import numpy as np
import pytest

import netheat as nh


def printed_digits_ok(value, printed: str) -> bool:
    """True if ``value`` rounds to ``printed`` (a number as printed in model.md): |value - printed| is at most
    half a unit in the last printed digit."""
    s = printed.strip().lower()
    mant, _, exp = s.partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    ulp = 10.0 ** (-decimals) * (10.0 ** int(exp) if exp else 1.0)
    return abs(float(value) - float(s)) <= 0.5 * ulp * (1 + 1e-9)


def kill_at_checkpoint(child, state, ready, timeout, kill=None):
    """Poll a child run's checkpoint ``state`` (state.json) until ``ready(dict)`` returns a value, then kill the
    child (SIGKILL, or ``kill(child)``) and return that value; None if the child ended or ``timeout`` [s] ran out
    first. A state file caught half-written is read again at the next poll."""
    import json
    import signal
    import time
    t0 = time.time()
    try:
        while child.poll() is None and time.time() - t0 < timeout:
            if state.exists():
                try:
                    got = ready(json.loads(state.read_text()))
                except json.JSONDecodeError:
                    got = None
                if got is not None:
                    (kill or (lambda c: c.send_signal(signal.SIGKILL)))(child)
                    return got
            time.sleep(0.01)
        return None
    finally:
        child.wait()


@pytest.fixture
def glass():
    return nh.materials.GLASS


@pytest.fixture
def helium_1atm_300():
    return nh.Gas.helium(1e5, 300.0)


@pytest.fixture(scope="session")
def random_bed():
    """A random dense bed (x, y periodic, walls on z) with contacts and gaps."""
    return nh.gallery.random_dense(600, radius=1.15e-3, phi=0.58, seed=3, periodic=(True, True, False))


# ------------------------------------------------------------------------------- LAMMPS behind a marker
#: Test files that need a working LAMMPS (the `lammps` wheel with libmpi from `mpich`).
LAMMPS_TEST_FILES = ("test_lammps.py", "test_lammps_files.py", "test_lammps_heat.py", "test_lammps_similarity.py",
                     "test_study_smoke.py", "test_freud_after_lammps.py",
                     "test_lammps_mpi.py", "test_lammps_compress_fast.py")


def _lammps_starts() -> bool:
    """True if a LAMMPS instance starts here (checked once, in a subprocess, so a crash cannot take pytest)."""
    import subprocess
    import sys
    code = ("import netheat.lammps as L, lammps; "
            "lammps.lammps(cmdargs=['-nocite', '-log', 'none', '-screen', 'none']).close()")
    try:
        return subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def pytest_collection_modifyitems(config, items):
    """Mark the LAMMPS tests and the doctests of netheat/lammps with ``lammps``; skip them, with the reason, on a
    machine where LAMMPS does not start, so that a plain ``pytest`` still runs everything else there.
    ``pytest -m "not lammps"`` leaves them out anywhere."""
    marked = [it for it in items if it.path.name in LAMMPS_TEST_FILES or "lammps" in it.path.parts[-2:-1]
              and "netheat" in it.path.parts]
    for it in marked:
        it.add_marker(pytest.mark.lammps)
    if marked and not _lammps_starts():
        skip = pytest.mark.skip(reason="LAMMPS does not start on this machine (pip install lammps mpich)")
        for it in marked:
            it.add_marker(skip)
