"""What every ``netheat`` command shares: the one-line-error parser, checked numeric options, the physics
options read from the registries, and JSON output.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from .._util import json_clean, mpi_rank
from ..conductance import CONTACT_MODELS
from ..materials import GASES, PRESETS, Gas, parse_material
from ..packing import DEFAULT_MAX_OVERLAP
from ..pipeline import model_choices
from ..solvers import SOLVERS


def one_line(text) -> str:
    """Error text on one line (a message with line breaks would break the one-line contract)."""
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2:
    ``netheat <command>: error: <message> (see netheat <command> --help)`` (no usage block).

    Used for the top parser and, through ``parser_class``, for every sub-command parser.
    """

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")

    def parse_args(self, args=None, namespace=None):
        # Unknown arguments are the chosen command's: let its parser name them (argparse's top parser would).
        ns, extra = self.parse_known_args(args, namespace)
        if extra:
            self._chosen(ns).error(f"unrecognized arguments: {' '.join(extra)}")
        return ns

    def _chosen(self, ns):
        """The parser of the (sub-)command selected in ``ns``."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                sub = action.choices.get(getattr(ns, action.dest, None) or "")
                if isinstance(sub, Parser):
                    return sub._chosen(ns)
        return self


def number(check=None, what=""):
    """An argparse type: a float, and if ``check`` is given, one with ``check(v)`` true (``what`` says which).
    argparse puts the option's name in front of the message."""
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if check is not None and not check(v):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return v
    return conv


def number_list(check=None, what=""):
    """An argparse type: one number or a comma-separated list of them (``10,100,1e3``), each checked as by
    :func:`number`; a tuple of floats."""
    one = number(check, what)

    def conv(text):
        items = text.split(",")
        if any(not t.strip() for t in items):
            raise argparse.ArgumentTypeError(f"must be a number or a comma-separated list of numbers, got {text!r}")
        out = []
        for t in items:
            try:
                out.append(one(t.strip()))
            except argparse.ArgumentTypeError as exc:
                raise argparse.ArgumentTypeError(f"{exc} (in {text!r})" if len(items) > 1 else str(exc)) from None
        return tuple(out)
    return conv


def integer(minimum=None, what="an integer"):
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        if minimum is not None and v < minimum:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return v
    return conv


def _finite(v):
    return math.isfinite(v)


def _fraction(v):
    return 0.0 < v < 1.0


PRESSURE = number_list(lambda v: _finite(v) and v >= 0, "non-negative and finite [Pa]")
TEMPERATURE = number_list(lambda v: _finite(v) and v > 0, "positive and finite [K]")
TOL = number(_fraction, "in (0, 1)")
DELTA_T = number(lambda v: _finite(v) and v > 0, "positive and finite [K]")
AUTO_TOLERANCE = number(_fraction, "in (0, 1)")
FRACTION_01 = number(lambda v: 0.0 <= v <= 1.0, "in [0, 1]")
#: Packing requires max_overlap < 1 (an overlap of a whole radius is no contact).
MAX_OVERLAP = number(_fraction, "a fraction of the smaller radius in (0, 1)")


def add_max_overlap_argument(p):
    """``--max-overlap F`` for every command that reads a packing (passed to ``read_packing``)."""
    p.add_argument("--max-overlap", type=MAX_OVERLAP, default=None, metavar="F",
                   help="largest accepted overlap of two grains (or a grain and a wall), as a fraction of the "
                        f"smaller radius (default: the packing file's sidecar, else {DEFAULT_MAX_OVERLAP})")


def add_engine_argument(p):
    """``--engine {serial,petsc}``: the in-process solve (default) or the distributed PETSc one
    (:mod:`netheat.distributed`, run under ``mpiexec -n N``; docs/petsc.md)."""
    p.add_argument("--engine", default="serial", choices=["serial", "petsc"],
                   help="serial: this process (default); petsc: one block of grains per MPI rank, CG with hypre "
                        "BoomerAMG (--solver auto/rs), GAMG (sa) or Jacobi (jacobi-cg), run as mpiexec -n N netheat "
                        "keff ... --engine petsc (walled scenes; needs petsc4py and mpi4py, docs/petsc.md)")
    p.add_argument("--grid", default=None, metavar="PXxPYxPZ",
                   help="--engine petsc: the ranks as px x py x pz blocks, e.g. 2x2x1 (default: the grid with the "
                        "smallest halo; slabs along the heat axis unless the bed is thin)")


def add_physics_arguments(p):
    """The material, gas and model options shared by ``keff`` and ``demo``; their choices come from the
    registries (solid presets, gases, contact models, solvers)."""
    p.add_argument("--solid", default="glass",
                   help=f"{' | '.join(PRESETS)} | k=..,E=..,nu=..,M=..[,eps=..] (SI: W/m/K, Pa, -, kg/mol) | a preset "
                        "with overrides (li4sio4,eps=0.8) | by atom type: 1=li4sio4,2=beryllium")
    p.add_argument("--gas", default="helium", choices=list(GASES))
    p.add_argument("--pressure", type=PRESSURE, default=(101325.0,),
                   help="gas pressure [Pa]; 0 = vacuum; a comma list (10,100,1e3) sweeps, reusing the geometry")
    p.add_argument("--temperature", type=TEMPERATURE, default=(293.15,),
                   help="temperature [K]; a comma list sweeps (every pressure at every temperature)")
    p.add_argument("--axis", default="z", choices=["x", "y", "z"], help="heat axis (hot wall at its upper end)")
    p.add_argument("--walls", default="box", choices=["box", "tangent", "none"],
                   help="box: stored walls or the box faces; tangent: tangent to the outermost grains; "
                        "none: fully periodic cell, full keff tensor")
    p.add_argument("--model", default="bob", choices=list(model_choices()),
                   help="; ".join(f"{k}: {v.help}" for k, v in CONTACT_MODELS.items())
                   + "; auto: the simplest model within --auto-tolerance of the full BOB keff (measured)")
    p.add_argument("--auto-tolerance", type=AUTO_TOLERANCE, default=0.01,
                   help="relative keff error accepted by --model auto, in (0, 1) (default 0.01)")
    p.add_argument("--audit", action="store_true",
                   help="also solve with each term switched off and report its effect on keff")
    p.add_argument("--no-smoluchowski", action="store_true", help="k_g' = k_g (paper Fig. 12)")
    p.add_argument("--radiation", action="store_true",
                   help="add radiation between grains and to the walls (needs the solid's emissivity, e.g. "
                        "--solid li4sio4,eps=0.8; model.md section 15); --model auto adds it whenever the "
                        "emissivity is known and drops it where it changes keff less than --auto-tolerance")
    p.add_argument("--wall-emissivity", type=FRACTION_01, default=None,
                   help="emissivity of the hot and cold walls for --radiation, in [0, 1] (default 1)")
    p.add_argument("--solver", default="auto", choices=list(SOLVERS),
                   help="; ".join(f"{k}: {v.help}" for k, v in SOLVERS.items()))
    p.add_argument("--tol", type=TOL, default=None,
                   help="relative residual target, in (0, 1) (default 1e-8 for walls, of A theta = g_hot with "
                        "theta = (T - T_cold)/dT, which gives keff to ~1e-14; 1e-10 for --walls none)")
    p.add_argument("--delta-t", type=DELTA_T, default=None,
                   help="wall temperature difference [K] (default 1; not for --walls none)")


def physics(args):
    """The Solid and the Gas of each condition that the physics options name (one unless --pressure or
    --temperature is a list: every pressure at every temperature, temperature-major)."""
    return parse_material(args.solid), Gas.grid(args.gas, args.pressure, args.temperature)


def print_result(out: dict, text: str, as_json: bool) -> None:
    """One JSON object (NaN and inf as null) or the human text, on stdout; under ``mpiexec -n K`` (``netheat
    pack`` on several LAMMPS ranks) only rank 0 prints."""
    if mpi_rank() != 0:
        return
    if as_json:
        print(json.dumps(json_clean(out), allow_nan=False))
    else:
        print(text)
    sys.stdout.flush()
