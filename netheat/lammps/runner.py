"""Run LAMMPS through its Python module: libmpi preload, log file, errors, float64 gather by atom id.

The ``lammps`` wheel links ``liblammps.so`` against ``libmpi.so.12`` from the ``mpich`` wheel, which is not
on the loader path of a plain virtual environment. :func:`load_libmpi` opens it with ``RTLD_GLOBAL`` before the
first LAMMPS instance exists, so users never set ``LD_LIBRARY_PATH``. ``import netheat.lammps`` calls it
(:func:`preload_libmpi`), so a plain ``import lammps; lammps.lammps()`` works after it too; if libmpi cannot be
found the import still succeeds and :class:`Lammps` raises the reason.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import os
import site
import sys
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, NetheatError
from ..microstructure import import_freud

LIBMPI = "libmpi.so.12"
_LIBMPI_HANDLE = None
#: Why ``import netheat.lammps`` could not load libmpi (a LammpsError), or None.
_LIBMPI_ERROR = None


class LammpsError(NetheatError, RuntimeError):
    """LAMMPS refused a command or failed during a run.

    Attributes
    ----------
    command : str
        The command (or ``include`` / ``run``) that failed.
    log_tail : str
        The last lines of the LAMMPS log.
    log_path : str or None
        The log file.
    """

    def __init__(self, message, *, command="", log_tail="", log_path=None):
        text = f"LAMMPS failed on `{command}`: {message}"
        if log_path:
            text += f"\n(log: {log_path})"
        if log_tail:
            text += "\nlast lines of the log:\n" + log_tail
        super().__init__(text)
        self.command = command
        self.log_tail = log_tail
        self.log_path = None if log_path is None else str(log_path)


def libmpi_candidates() -> list[Path]:
    """Places where the mpich wheel may have put ``libmpi.so.12``, most likely first.

    Examples
    --------
    >>> any(p.name == "libmpi.so.12" for p in libmpi_candidates())
    True
    """
    out = []
    env = os.environ.get("NETHEAT_LIBMPI")
    if env:
        out.append(Path(env))
    for prefix in (sys.prefix, sys.base_prefix):
        out.append(Path(prefix) / "lib" / LIBMPI)
    try:
        dist = importlib.metadata.distribution("mpich")
        for f in dist.files or ():
            if Path(str(f)).name == LIBMPI:
                out.append(Path(dist.locate_file(f)).resolve())
    except importlib.metadata.PackageNotFoundError:
        pass
    sp = list(site.getsitepackages()) if hasattr(site, "getsitepackages") else []
    for d in sp + [p for p in sys.path if p.endswith("site-packages")]:
        out.append(Path(d) / "mpich" / "lib" / LIBMPI)
        out.append(Path(d).parents[2] / "lib" / LIBMPI)  # <prefix>/lib/pythonX.Y/site-packages -> <prefix>/lib
    seen, uniq = set(), []
    for p in out:
        if str(p) not in seen:
            seen.add(str(p))
            uniq.append(p)
    return uniq


def _libmpi_missing(tried, when="") -> str:
    return (f"libmpi.so.12 (from the mpich wheel) was not found{when}; pip install mpich, or set NETHEAT_LIBMPI to "
            "its path. Looked in: " + ", ".join(str(p) for p in tried))


def load_libmpi():
    """Open ``libmpi.so.12`` with RTLD_GLOBAL (once per process) and return its path.

    Raises
    ------
    LammpsError
        If no candidate exists; the message lists where it looked.

    Examples
    --------
    >>> load_libmpi().name
    'libmpi.so.12'
    """
    global _LIBMPI_HANDLE
    if _LIBMPI_HANDLE is not None:
        return _LIBMPI_HANDLE[1]
    tried = libmpi_candidates()
    for p in tried:
        if p.is_file():
            _LIBMPI_HANDLE = (ctypes.CDLL(str(p), mode=ctypes.RTLD_GLOBAL), p)
            return p
    raise LammpsError(_libmpi_missing(tried), command="load libmpi")


def preload_skipped() -> str | None:
    """Why :func:`preload_libmpi` leaves libmpi alone in this process, or None.

    A process started by another MPI's launcher (Open MPI's ``mpiexec`` sets ``OMPI_COMM_WORLD_SIZE``), such as
    ``mpiexec -n N netheat keff ... --engine petsc`` with petsc4py on Open MPI, must not get the mpich wheel's
    ``libmpi.so.12`` with RTLD_GLOBAL: its symbols would take over that MPI's ``MPI_Init``. So one environment can
    hold the lammps and mpich wheels and the PETSc engine. ``NETHEAT_LIBMPI_PRELOAD=0`` skips the preload
    anywhere, ``=1`` forces it. A :class:`Lammps` instance still loads libmpi when it is created.

    Examples
    --------
    >>> import os
    >>> preload_skipped() is None or "OMPI_COMM_WORLD_SIZE" in os.environ or "NETHEAT_LIBMPI_PRELOAD" in os.environ
    True
    """
    forced = os.environ.get("NETHEAT_LIBMPI_PRELOAD")
    if forced == "1":
        return None
    if forced == "0":
        return "NETHEAT_LIBMPI_PRELOAD=0"
    if "OMPI_COMM_WORLD_SIZE" in os.environ:
        return "started by Open MPI's mpiexec (OMPI_COMM_WORLD_SIZE is set)"
    return None


def preload_libmpi():
    """:func:`load_libmpi` at ``import netheat.lammps``; on failure keep the error instead of raising it.

    The import must not fail on a machine without the mpich wheel (the rest of netheat works there); the kept
    error is raised when a :class:`Lammps` instance is created. Returns the path, or None. Skipped where
    :func:`preload_skipped` says why.
    """
    global _LIBMPI_ERROR
    if preload_skipped():
        return None
    try:
        path = load_libmpi()
    except LammpsError as exc:
        _LIBMPI_ERROR = exc
        return None
    _LIBMPI_ERROR = None
    return path


def inputs_dir() -> Path:
    """The ``lammps_inputs/`` folder at the top of the repository (netheat is installed editable).

    Examples
    --------
    >>> (inputs_dir() / "common.in").is_file()
    True
    """
    d = Path(__file__).resolve().parents[2] / "lammps_inputs"  # netheat/lammps/runner.py -> the checkout
    if not (d / "common.in").is_file():
        raise LammpsError(f"the LAMMPS input scripts are missing: expected {d}/common.in. netheat.lammps needs "
                          "the repository checkout (pip install -e .), whose top level holds lammps_inputs/",
                          command="locate lammps_inputs")
    return d


@dataclass(frozen=True)
class Gathered:
    """Per-grain state gathered from LAMMPS, ordered by atom id, float64.

    ids (N,) int64; positions (N, 3) [m]; velocities (N, 3) [m/s]; radii (N,) [m]; masses (N,) [kg].
    """

    ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    masses: np.ndarray


def _tail(path, n=25) -> str:
    try:
        with open(path, errors="replace") as fh:
            return "".join(deque(fh, maxlen=n)).rstrip()
    except OSError:
        return ""


class Lammps:
    """One LAMMPS instance with its log in a file and no screen output.

    Parameters
    ----------
    log : str or Path
        LAMMPS log file (appended to when ``append=True``).
    variables : dict, optional
        ``-var NAME VALUE`` pairs; the input scripts' index variables take these values.
    append : bool
        Append to the log instead of replacing it (a resumed run keeps its history).

    Examples
    --------
    >>> import tempfile, os
    >>> with Lammps(os.path.join(tempfile.mkdtemp(), "log.lammps")) as lmp:
    ...     lmp.command("units si")
    ...     lmp.version > 20240000
    True
    """

    def __init__(self, log, variables=None, append=False):
        try:
            load_libmpi()  # tried again: NETHEAT_LIBMPI may have been set since the import
        except LammpsError:
            when = " (neither now nor at `import netheat.lammps`)" if _LIBMPI_ERROR is not None else ""
            raise LammpsError("cannot start LAMMPS: " + _libmpi_missing(libmpi_candidates(), when),
                              command="load libmpi") from None
        # freud must bind its own voro++ before liblammps (which exports another copy) goes RTLD_GLOBAL.
        import_freud()
        from lammps import lammps  # imported late: it needs libmpi already loaded

        self.log_path = Path(log)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        args = ["-screen", "none", "-nocite", "-log", "none" if append else str(self.log_path)]
        for k, v in (variables or {}).items():
            if isinstance(v, str) and (not v or any(c.isspace() for c in v)):
                raise InputError(f"LAMMPS variable {k}={v!r} must be a non-empty word without spaces", field=k,
                                 value=v)
            args += ["-var", str(k), _fmt(v)]
        try:
            self._lmp = lammps(cmdargs=args)
        except Exception as exc:  # LAMMPS raises plain Exception
            raise LammpsError(str(exc), command="lammps " + " ".join(args), log_tail=_tail(self.log_path),
                              log_path=self.log_path) from None
        if append:  # a resumed run continues its log
            self.command(f"log {self.log_path} append")

    # ------------------------------------------------------------------ commands
    def command(self, cmd: str):
        """Run one LAMMPS command; a LAMMPS error becomes :class:`LammpsError`."""
        self.ran = False  # any command may change the set-up; the next run does its full set-up
        try:
            self._lmp.command(cmd)
        except Exception as exc:
            raise LammpsError(str(exc).strip(), command=cmd, log_tail=_tail(self.log_path),
                              log_path=self.log_path) from None

    def include(self, path):
        """``include`` an input script (its failing line appears in the log tail)."""
        p = Path(path)
        if not p.is_file():
            raise LammpsError(f"no such input script {p}", command=f"include {p}")
        self.command(f"include {p}")

    def run(self, nsteps: int, pre: bool = True):
        """``run N``; ``pre=False`` (``pre no post no``) skips the set-up of a run that continues the previous
        one with nothing changed in between (chunked runs)."""
        self.command(f"run {int(nsteps)}" + ("" if pre else " pre no post no"))
        self.ran = True  # set after command(), which clears it

    ran = False  # whether a run has been made since the last change of set-up

    # ------------------------------------------------------------------ queries
    @property
    def version(self) -> int:
        return int(self._lmp.version())

    @property
    def rank(self) -> int:
        return int(self._lmp.extract_setting("world_rank"))

    @property
    def nprocs(self) -> int:
        return int(self._lmp.extract_setting("world_size"))

    @property
    def natoms(self) -> int:
        return int(self._lmp.get_natoms())

    @property
    def step(self) -> int:
        return int(self._lmp.get_thermo("step"))

    def thermo(self) -> dict:
        """The last thermo output line as a dict (keys as in ``thermo_style``, e.g. ``v_ekin``)."""
        t = self._lmp.last_thermo()
        return {} if t is None else {k: float(v) for k, v in t.items()}

    def variable(self, name: str) -> float:
        """Evaluate an equal-style variable."""
        try:
            return float(self._lmp.extract_variable(name))
        except Exception as exc:
            raise LammpsError(str(exc), command=f"extract_variable {name}", log_tail=_tail(self.log_path),
                              log_path=self.log_path) from None

    def gather(self) -> Gathered:
        """Positions, velocities, radii and masses of every atom, ordered by id, float64 (all ranks)."""
        n = self.natoms
        try:
            x = np.ctypeslib.as_array(self._lmp.gather_atoms("x", 1, 3), shape=(n * 3,)).astype(np.float64)
            v = np.ctypeslib.as_array(self._lmp.gather_atoms("v", 1, 3), shape=(n * 3,)).astype(np.float64)
            r = np.ctypeslib.as_array(self._lmp.gather_atoms("radius", 1, 1), shape=(n,)).astype(np.float64)
            m = np.ctypeslib.as_array(self._lmp.gather_atoms("rmass", 1, 1), shape=(n,)).astype(np.float64)
        except Exception as exc:
            raise LammpsError(str(exc), command="gather_atoms", log_tail=_tail(self.log_path),
                              log_path=self.log_path) from None
        # gather_atoms orders by atom id 1..N (the scripts set atom_modify map array).
        return Gathered(np.arange(1, n + 1, dtype=np.int64), x.reshape(n, 3), v.reshape(n, 3), r, m)

    def barrier(self):
        """Return on every rank only when all ranks have called it (an MPI_Allreduce inside LAMMPS, through an
        equal-style ``count(all)``; netheat needs no mpi4py). Rank 0 writes files, and the others must not read
        them before it has: under ``mpiexec -n 2`` a vibrated bed was read by rank 1 before rank 0 had written
        it. A no-op cost on one rank."""
        if self.nprocs > 1:
            if not getattr(self, "_barrier", False):  # defined once: a command makes the next run redo its set-up
                self.command("variable netheat_barrier equal count(all)")
                self._barrier = True
            self.variable("netheat_barrier")

    def log_tail(self, n=25) -> str:
        return _tail(self.log_path, n)

    # ------------------------------------------------------------------ lifetime
    def close(self):
        if getattr(self, "_lmp", None) is not None:
            self._lmp.close()  # not finalize(): MPI may serve later instances in this process
            self._lmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)
