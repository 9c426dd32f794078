"""The paper's packing protocols in LAMMPS: pour, vibrate, compress (Sec. 4.1-4.2).

Each protocol writes a LAMMPS data file of its starting grains, runs one stage script of ``lammps_inputs/``
in chunks of steps, and ends when its physical criterion holds (kinetic energy decayed after a minimum time;
a number of vibration periods; the lid stress at its target). Every output goes through
:func:`netheat.write_packing`, so ``netheat keff`` and :func:`netheat.read_packing` read it directly; the
simulated and the real modulus travel in its metadata (``E_sim``, ``nu_sim``, ``E_real``, ``nu_real``,
``contact_radius_scale``).

Long runs write LAMMPS restart files to ``OUT.ckpt/`` every ``checkpoint_seconds`` of wall time, and
``resume=True`` continues a killed run to the same end. Under ``mpiexec -n K`` every rank runs the same
protocol; the gathered grains are written by rank 0.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ..errors import InputError
from ..io import read_packing, write_packing
from ..io._common import atomic_write_text
from ..materials import GLASS, Solid
from ..packing import Box, Cylinder, Packing, PlaneWall
from .runner import Lammps, LammpsError, inputs_dir
from .sizes import SizeDistribution
from .stiffness import RAYLEIGH_SAFETY, contact_radius_scale, rayleigh_time, reduced_modulus

#: Default softening: E_sim = E_real / 1000 (63 MPa for glass), the stiffness that made the paper's
#: 1000-period protocol take 30-45 min for 5000 grains here.
DEFAULT_SOFTENING = 1000.0
#: Wall time between restart files [s].
CHECKPOINT_SECONDS = 300.0
#: Settled when the translational kinetic energy E_kin / (N m g d) falls below this (after the minimum time).
#: Rotation is left out: a few grains can keep spinning in place (~1e-8 F d under a lid) without moving the
#: structure, and held the compress stage for seconds of simulated time. Measured on a 150-grain pour: at
#: 2e-6 the instantaneous bottom-wall force was still 5 % off the weight, at 1e-9 within 0.1 %.
SETTLE_TOL = 1e-8
#: Compression is done when the chunk-averaged lid force is within this fraction of its target ...
FORCE_TOL = 0.01
#: ... and E_kin / (F_target d) is below this (the lid's work over one diameter sets the energy scale).
COMPRESS_KE_TOL = 1e-9
#: Default softening of the compress stage: E_sim = E_real / 100 (630 MPa for glass). At E/1000 a 1 MPa press
#: gave overlaps up to 0.3-0.4 r on 2.3 mm grains, beyond Hertz; at E/100 they are a few per cent of r.
COMPRESS_SOFTENING = 100.0
#: Time-step safety of the compress stage. At 0.2 of the Rayleigh time a 1 MPa press at E/1000 let single
#: grains with many deep contacts spin up (rotational energy ~1e6 m g d); 0.1 was stable.
COMPRESS_SAFETY = 0.1
#: Free speed of the compress lid [m/s]; the servo slows it in proportion to the remaining force error.
LID_SPEED = 0.2
GRAVITY = 9.81
STATE = "state.json"


# ---------------------------------------------------------------------------------------------------- data
@dataclass(frozen=True)
class GrainModel:
    """Contact law of a LAMMPS run: simulated modulus E_sim [Pa], Poisson's ratio, restitution, friction.

    The solid keeps its real E; only LAMMPS sees ``E_sim``.

    Examples
    --------
    >>> m = GrainModel.for_solid(GLASS)
    >>> m.E_sim
    63000000.0
    """

    E_sim: float
    nu: float
    density: float
    restitution: float = 0.5
    friction: float = 0.3
    wall_friction: float = 0.3

    def __post_init__(self):
        for name in ("E_sim", "density"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"{name} must be positive and finite, got {v!r}",
                                 field="modulus" if name == "E_sim" else name, value=v)
        if not 0.0 < self.restitution <= 1.0:
            raise InputError(f"restitution must lie in (0, 1], got {self.restitution}", field="restitution",
                             value=self.restitution)
        for name in ("friction", "wall_friction"):
            if not 0.0 <= getattr(self, name) < 10.0:
                raise InputError(f"{name} must lie in [0, 10), got {getattr(self, name)}", field=name,
                                 value=getattr(self, name))
        if not -1.0 < self.nu < 0.5:
            raise InputError(f"nu must lie in (-1, 0.5), got {self.nu}", field="nu", value=self.nu)

    @classmethod
    def for_solid(cls, solid: Solid, modulus=None, **kw) -> "GrainModel":
        """The model of ``solid`` at ``modulus`` (default its E / 1000)."""
        E = solid.E / DEFAULT_SOFTENING if modulus is None else float(modulus)
        return cls(E_sim=E, nu=solid.nu, density=solid.density, **kw)

    def lammps_vars(self) -> dict:
        return {"E": self.E_sim, "nu": self.nu, "e_rest": self.restitution, "mu": self.friction,
                "mu_wall": self.wall_friction}


@dataclass(frozen=True)
class Container:
    """A z cylinder of ``radius`` centred on the z axis, or a box periodic in x and y of ``lx`` by ``ly`` [m].

    Examples
    --------
    >>> f"{Container(radius=0.015).area:.6e}"
    '7.068583e-04'
    """

    radius: float | None = None
    lx: float | None = None
    ly: float | None = None

    def __post_init__(self):
        if (self.radius is None) == (self.lx is None):
            raise InputError("give either a cylinder radius or a box LX,LY", field="container")
        for name in ("radius", "lx", "ly"):
            v = getattr(self, name)
            if v is not None and (not np.isfinite(v) or v <= 0):
                raise InputError(f"container {name} must be positive, got {v!r}",
                                 field="cylinder" if name == "radius" else "box", value=v)
        if self.lx is not None and self.ly is None:
            raise InputError("a box needs LX and LY", field="box")

    @property
    def is_cylinder(self) -> bool:
        return self.radius is not None

    @property
    def area(self) -> float:
        """Cross-section [m^2]: pi R^2 or LX LY."""
        return float(np.pi * self.radius ** 2) if self.is_cylinder else float(self.lx * self.ly)

    def check_fits(self, d_max: float):
        """InputError if a grain of diameter ``d_max`` cannot fit (or a periodic box is narrower than 2 d)."""
        if self.is_cylinder and 2.0 * self.radius <= d_max:
            raise InputError(f"the cylinder (radius {self.radius:g} m, diameter {2 * self.radius:g} m) is not "
                             f"wider than a grain (diameter {d_max:g} m)", field="cylinder", value=self.radius)
        if not self.is_cylinder:
            for name, v in (("LX", self.lx), ("LY", self.ly)):
                if v < 2.0 * d_max:
                    raise InputError(f"the periodic box {name}={v:g} m must be at least two grain diameters "
                                     f"({2 * d_max:g} m)", field="box", value=v)

    def lateral_box(self, d_max: float):
        """LAMMPS box bounds in x and y."""
        if self.is_cylinder:
            h = self.radius + 0.5 * d_max
            return (-h, -h), (h, h)
        return (0.0, 0.0), (self.lx, self.ly)

    def lammps_vars(self) -> dict:
        return {"cyl_R": self.radius if self.is_cylinder else 0}

    def to_dict(self) -> dict:
        return {"kind": "cylinder", "radius": self.radius} if self.is_cylinder else \
            {"kind": "box", "lx": self.lx, "ly": self.ly}

    @classmethod
    def of_packing(cls, pk: Packing) -> tuple["Container", tuple]:
        """The container of a packing written by ``pour`` (and the shift that centres a cylinder on z)."""
        c = pk.container
        if c is not None:
            if c.axis != 2:
                raise InputError("the packing's cylinder must stand along z", field="container", path=pk.source)
            return cls(radius=c.radius), (c.center[0], c.center[1])
        if pk.box.periodic[0] and pk.box.periodic[1] and not pk.box.periodic[2]:
            L = pk.box.lengths
            return cls(lx=float(L[0]), ly=float(L[1])), (float(pk.box.lo[0]), float(pk.box.lo[1]))
        raise InputError("vibrate and compress need a packing in a z cylinder or in a box periodic in x and y "
                         "(as `netheat pack pour` writes)", field="container", path=pk.source)


@dataclass(frozen=True)
class PackResult:
    """What a protocol made and measured.

    packing : the final Packing; path : where it was written (None if ``out`` was None); snapshots : paths of
    snapshot files; steps : LAMMPS steps of this stage; final_step : LAMMPS step at the end; sim_time [s];
    seconds : wall time of this call; settled : whether the stopping criterion was met; resumed : continued
    from a checkpoint; measured : LAMMPS-measured values (forces [N], stress [Pa], kinetic-energy ratio, ...).
    """

    stage: str
    packing: Packing
    path: Path | None
    snapshots: tuple
    steps: int
    final_step: int
    sim_time: float
    seconds: float
    settled: bool
    resumed: bool
    measured: dict = field(default_factory=dict)
    steps_run: int = -1

    @property
    def atom_steps_per_second(self) -> float:
        """Grains x steps run by this call / its wall time (a resumed call counts only its own steps)."""
        n = self.steps if self.steps_run < 0 else self.steps_run
        return self.packing.n_grains * n / self.seconds if self.seconds > 0 else float("nan")

    def to_dict(self) -> dict:
        return {"stage": self.stage, "out": None if self.path is None else str(self.path),
                "snapshots": [str(p) for p in self.snapshots], "n_grains": int(self.packing.n_grains),
                "steps": int(self.steps), "final_step": int(self.final_step), "sim_time": self.sim_time,
                "seconds": self.seconds, "atom_steps_per_second": self.atom_steps_per_second,
                "settled": bool(self.settled), "resumed": bool(self.resumed),
                "E_sim": self.packing.metadata.get("E_sim"), "E_real": self.packing.metadata.get("E_real"),
                "contact_radius_scale": self.packing.metadata.get("contact_radius_scale"),
                "dt": self.packing.metadata.get("dt"), **{k: _plain(v) for k, v in self.measured.items()}}


def _plain(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v


# ---------------------------------------------------------------------------------------------------- session
class _Session:
    """Files, checkpoints and the LAMMPS instance of one protocol call."""

    def __init__(self, stage, out, params, resume, overwrite, checkpoint_seconds, progress):
        self.stage = stage
        self.out = None if out is None else Path(out)
        self.params = json.loads(json.dumps(params, default=_plain))
        self.checkpoint_seconds = float(checkpoint_seconds)
        self.progress = progress
        self.t0 = time.perf_counter()
        self.last_ckpt = self.t0
        self.rank = int(os.environ.get("PMI_RANK", os.environ.get("OMPI_COMM_WORLD_RANK", "0")))
        if self.out is None:
            self.dir = Path(tempfile.mkdtemp(prefix=f"netheat-{stage}-"))
            self.log = self.dir / "log.lammps"
            self.temporary = True
        else:
            self.dir = Path(str(self.out) + ".ckpt")
            self.log = Path(str(self.out) + ".lammps.log")
            self.temporary = False
        self.state = None
        st = self.dir / STATE
        if st.exists() and not self.temporary:
            if resume:
                self.state = json.loads(st.read_text())
                diff = sorted(k for k in set(self.params) | set(self.state["params"])
                              if self.params.get(k) != self.state["params"].get(k))
                if self.state.get("stage") != stage or diff:
                    raise InputError(f"the checkpoint in {self.dir} was made by `{self.state.get('stage')}` with "
                                     f"other parameters ({', '.join(diff) or 'stage'}); resume with the same "
                                     "arguments, or pass overwrite=True (--overwrite) to start over",
                                     field="resume", value=str(self.dir))
            elif not overwrite:
                raise InputError(f"{self.dir} holds a checkpoint of an interrupted run; pass resume=True "
                                 "(--resume) to continue it or overwrite=True (--overwrite) to start over",
                                 field="resume", value=str(self.dir))
        if self.state is None and self.dir.exists() and not self.temporary and self.rank == 0:
            shutil.rmtree(self.dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.resumed = self.state is not None
        self.lmp = None

    # ------------------------------------------------------------------ LAMMPS
    def start(self, script, variables, data_path=None):
        """Create LAMMPS with ``variables`` and include the stage ``script`` (from the restart if resuming)."""
        v = {"inputs": inputs_dir(), **variables}
        if self.state is not None:
            v["restart"] = self.dir / self.state["restart"]
            v["from_restart"] = 1
        else:
            v["data"] = data_path
        self.lmp = Lammps(self.log, v, append=self.resumed)
        self.lmp.include(inputs_dir() / script)
        self.rank = self.lmp.rank
        return self.lmp

    def restart_var(self):
        return self.dir / self.state["restart"] if self.state is not None else "none"

    def checkpoint_due(self) -> bool:
        return time.perf_counter() - self.last_ckpt >= self.checkpoint_seconds

    def checkpoint(self, **state):
        """Write a restart file (alternating two names, so a kill mid-write leaves the other) and the state."""
        k = 0 if (self.state or {}).get("restart") == "restart.1" else 1
        name = f"restart.{k}"
        self.lmp.command(f"write_restart {self.dir / name}")
        new = {"stage": self.stage, "params": self.params, "restart": name, "step": self.lmp.step, **state}
        if self.rank == 0:
            atomic_write_text(self.dir / STATE, json.dumps(new, indent=1, default=_plain), overwrite=True)
        self.state = new
        self.last_ckpt = time.perf_counter()

    def bar(self, total, initial, desc):
        from tqdm.auto import tqdm

        return tqdm(total=int(total), initial=int(initial), desc=desc, unit="step", unit_scale=True,
                    disable=not self.progress or self.rank != 0, mininterval=1.0, dynamic_ncols=True)

    def close(self, success):
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None
        if success and self.rank == 0:
            shutil.rmtree(self.dir, ignore_errors=True)

    @property
    def seconds(self):
        return time.perf_counter() - self.t0


def _check_out(out, overwrite, what="out"):
    if out is not None and Path(out).exists() and not overwrite:
        raise InputError(f"{out} exists; pass overwrite=True (--overwrite) to replace it", field=what,
                         value=str(out))


def _load(packing, max_overlap=None) -> Packing:
    """A Packing, or the one read from a path with the overlap bound ``max_overlap`` (a fraction of the smaller
    radius; default the file's own)."""
    if isinstance(packing, Packing):
        return packing
    if max_overlap is not None:
        max_overlap = _max_overlap(max_overlap)
    return read_packing(packing, max_overlap=max_overlap)


def _max_overlap(v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise InputError(f"max_overlap must be a number, got {v!r}", field="max_overlap", value=v) from None
    if not np.isfinite(f) or f <= 0:
        raise InputError(f"max_overlap must be a positive finite fraction of the smaller radius, got {v!r}",
                         field="max_overlap", value=v)
    return f


def _solid_of(pk: Packing, solid) -> Solid:
    """``solid`` if given, else the solid recorded in the packing's metadata (every field, k(T) included)."""
    if solid is not None:
        return Solid.parse(solid) if isinstance(solid, str) else solid
    s = pk.metadata.get("solid")
    if isinstance(s, dict):
        try:
            return Solid.from_dict(s)
        except InputError as exc:
            raise InputError(f"the solid recorded in the packing's metadata: {exc}", field=exc.field or "solid",
                             value=exc.value, path=pk.source) from None
    raise InputError("the packing does not record its solid; pass solid= (--solid glass|...)", field="solid",
                     path=pk.source)


def _solid_dict(s: Solid) -> dict:
    """The metadata record of a solid: :meth:`Solid.to_dict` (k(T) as data when it is a PolynomialK)."""
    return s.to_dict()


def _pos(name, v, integer=False, allow_zero=False):
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {v!r}", field=name, value=v) from None
    if not np.isfinite(f) or f < 0 or (f == 0 and not allow_zero):
        raise InputError(f"{name} must be {'non-negative' if allow_zero else 'positive'}, got {v!r}", field=name,
                         value=v)
    if integer:
        if f != int(f):
            raise InputError(f"{name} must be an integer, got {v!r}", field=name, value=v)
        return int(f)
    return f


# ---------------------------------------------------------------------------------------------------- geometry
def _lattice(diameters, container: Container, zbot, rng):
    """Loose starting positions: a jittered square lattice of spacing 1.05 d_max, filled layer by layer."""
    n = diameters.size
    dmax = float(diameters.max())
    s = 1.05 * dmax
    jit = 0.02 * dmax
    if container.is_cylinder:
        lim = container.radius - 0.5 * dmax - jit
        g = np.arange(-np.floor(lim / s), np.floor(lim / s) + 1) * s
        X, Y = np.meshgrid(g, g)
        keep = np.hypot(X, Y) <= lim
        xy = np.column_stack([X[keep], Y[keep]])
    else:
        nx, ny = int(container.lx // s), int(container.ly // s)
        gx = (np.arange(nx) + 0.5) * container.lx / nx
        gy = (np.arange(ny) + 0.5) * container.ly / ny
        X, Y = np.meshgrid(gx, gy)
        xy = np.column_stack([X.ravel(), Y.ravel()])
    if len(xy) == 0:
        raise InputError("no grain fits across the container", field="cylinder" if container.is_cylinder else "box")
    layers = int(np.ceil(n / len(xy)))
    z = zbot + 0.5 * dmax + 0.05 * dmax + s * np.arange(layers)
    pos = np.column_stack([np.tile(xy, (layers, 1)), np.repeat(z, len(xy))])[:n]
    pos[:, :2] += rng.uniform(-jit, jit, (n, 2))
    return pos


def _overlaps(pos, rad, container: Container, walls):
    """Largest grain-grain and grain-wall overlap, as a fraction of the smaller radius (periodic aware)."""
    worst = 0.0
    if container.is_cylinder:
        tree = cKDTree(pos)
        worst = max(worst, float(np.max((np.hypot(pos[:, 0], pos[:, 1]) + rad - container.radius) / rad)))
    else:
        # cKDTree wants 0 <= x < L on periodic axes and a finite period on every axis.
        p = pos.copy()
        p[:, 0] %= container.lx
        p[:, 1] %= container.ly
        p[:, 2] -= p[:, 2].min()
        p[:, 0][p[:, 0] >= container.lx] = 0.0
        p[:, 1][p[:, 1] >= container.ly] = 0.0
        tree = cKDTree(p, boxsize=[container.lx, container.ly, 10.0 * (p[:, 2].max() + 1.0)])
    pairs = tree.query_pairs(2.0 * float(rad.max()), output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        dist = np.linalg.norm(tree.data[i] - tree.data[j], axis=1) if container.is_cylinder else None
        if dist is None:
            dvec = tree.data[i] - tree.data[j]
            for a, L in ((0, container.lx), (1, container.ly)):
                dvec[:, a] -= L * np.round(dvec[:, a] / L)
            dist = np.linalg.norm(dvec, axis=1)
        worst = max(worst, float(np.max((rad[i] + rad[j] - dist) / np.minimum(rad[i], rad[j]))))
    for w in walls:
        worst = max(worst, float(np.max((rad - w.distance(pos)) / rad)))
    return max(worst, 0.0)


def _export(g, orig_ids, container: Container, shift, zbot, lid, metadata) -> Packing:
    """A Packing of the gathered grains with container, walls, and an overlap bound that admits them."""
    pos = g.positions.copy()
    rad = g.radii
    walls = [PlaneWall(2, zbot, "lo")]
    if lid is not None:
        walls.append(PlaneWall(2, lid, "hi"))
    ov = _overlaps(pos, rad, container, walls)
    # Store a bound above what LAMMPS produced (softened grains under 1 MPa overlap by several per cent).
    max_ov = float(min(0.95, max(0.1, np.ceil(ov * 125.0) / 100.0)))
    ztop = lid if lid is not None else float(np.max(pos[:, 2] + rad))
    if container.is_cylinder:
        pos[:, 0] += shift[0]
        pos[:, 1] += shift[1]
        R = container.radius
        box = Box([shift[0] - R, shift[1] - R, zbot], [shift[0] + R, shift[1] + R, ztop], (False, False, False))
        cyl = Cylinder(R, shift, 2)
    else:
        lo = np.array([shift[0], shift[1], zbot])
        box = Box(lo, [shift[0] + container.lx, shift[1] + container.ly, ztop], (True, True, False))
        cyl = None
        pos[:, 0] += shift[0]
        pos[:, 1] += shift[1]
    meta = dict(metadata)
    meta["max_overlap_measured"] = ov
    return Packing(pos, rad, box=box, ids=orig_ids, container=cyl, walls=tuple(walls), metadata=meta,
                   max_overlap=max_ov)


def _write_data(path, pos, diameters, density, container: Container, zlo, ztop, dmax, types=None):
    """The LAMMPS data file of the starting grains (ids 1..N), through netheat's own writer."""
    (xlo, ylo), (xhi, yhi) = container.lateral_box(dmax)
    box = Box([xlo, ylo, zlo], [xhi, yhi, ztop], (not container.is_cylinder,) * 2 + (False,))
    pk = Packing(pos, 0.5 * np.asarray(diameters), box=box, types=types, max_overlap=0.99)
    from ..io import write_data

    return write_data(pk, path, density=density, overwrite=True)


def _stiffness_meta(solid: Solid, model: GrainModel, dt, r_min, safety) -> dict:
    Es = reduced_modulus(model.E_sim, model.nu)
    Er = reduced_modulus(solid.E, solid.nu)
    return {"E_sim": model.E_sim, "nu_sim": model.nu, "E_real": solid.E, "nu_real": solid.nu,
            "E_star_sim": Es, "E_star_real": Er, "contact_radius_scale": contact_radius_scale(Es, Er),
            "dt": dt, "rayleigh_time": rayleigh_time(r_min, model.E_sim, model.nu, model.density),
            "dt_safety": safety, "restitution": model.restitution, "friction": model.friction,
            "wall_friction": model.wall_friction, "density": model.density, "solid": _solid_dict(solid),
            "gravity": GRAVITY}


def _ke_scale(g) -> float:
    """N m g d of the bed [J]: the energy of lifting every grain by its diameter."""
    return float(np.sum(g.masses * GRAVITY * 2.0 * g.radii))


def _settle(sess, lmp, chunk, min_step, max_step, tol, scale, desc, extra=None, state=None):
    """Run chunks until E_kin/scale < tol (and ``extra(thermo)``) after ``min_step``; checkpoint on the way.

    ``state`` is what a checkpoint stores: a dict, or a function of the last thermo output (the lid height)."""
    bar = sess.bar(max_step - lmp.step, 0, desc)
    th = lmp.thermo()
    ok = False
    try:
        while lmp.step < max_step:
            lmp.run(chunk, pre=not lmp.ran)
            th = lmp.thermo()
            bar.update(chunk)
            ratio = th["c_ket"] / scale
            bar.set_postfix_str(f"KE/(Nmgd)={ratio:.1e}", refresh=False)
            if lmp.step >= min_step and ratio < tol and (extra is None or extra(th)):
                ok = True
                break
            if sess.checkpoint_due():
                sess.checkpoint(**(state(th) if callable(state) else (state or {})))
    finally:
        bar.close()
    return ok, th


def _measured(th, g, container, zbot):
    weight = th["v_weight"]
    top = float(np.max(g.positions[:, 2] + g.radii))
    vol = float(np.sum(4.0 / 3.0 * np.pi * g.radii ** 3))
    return {"bottom_force": th.get("f_avg[1]", th.get("c_fbot")), "side_force": th.get("f_avg[2]", th.get("v_fside")),
            "weight": weight, "ke_ratio": th["c_ket"] / _ke_scale(g), "ke_rot_ratio": th["c_ker"] / _ke_scale(g),
            "bed_height": top - zbot,
            "packing_fraction_bulk": vol / (container.area * (top - zbot))}


# ---------------------------------------------------------------------------------------------------- pour
def pour(n_grains=None, diameter=None, *, cylinder=None, box=None, size_distribution=None, solid=GLASS,
         modulus=None, seed=1, out=None, overwrite=False, resume=False, restitution=0.5, friction=0.3,
         wall_friction=0.3, safety=RAYLEIGH_SAFETY, settle_tol=SETTLE_TOL, max_time=None,
         checkpoint_seconds=CHECKPOINT_SECONDS, progress=True, chunk=None) -> PackResult:
    """Pour grains under gravity into a cylinder (or a laterally periodic box) and let them settle.

    Grains start on a jittered lattice above the bottom wall and fall freely (the paper's free-falling method,
    Sec. 4.1). The run stops when the kinetic energy E_kin < ``settle_tol`` N m g d after the fall time.

    Parameters
    ----------
    n_grains : int
        Number of grains (may be omitted with ``size_distribution='file:...'``).
    diameter : float
        Grain diameter [m] (monodisperse; ignored when ``size_distribution`` is given).
    cylinder : float
        Cylinder radius [m] (the container stands along z, centred on the z axis). Or:
    box : (float, float)
        LX, LY [m] of a box periodic in x and y.
    size_distribution : str, optional
        ``uniform:LO,HI``, ``normal:MEAN,SD``, ``lognormal:MEAN,SD`` (diameters [m]) or ``file:PATH``.
    solid : Solid or str
        Grain material; its real E stays in the metadata.
    modulus : float, optional
        Simulated Young's modulus E_sim [Pa] (default the solid's E / 1000).
    seed : int
        Seeds the diameters and the lattice jitter.
    out : str or Path, optional
        Packing file to write (LAMMPS dump + JSON sidecar).
    overwrite, resume : bool
        Replace an existing output / checkpoint; continue from ``OUT.ckpt/``.
    restitution, friction, wall_friction : float
        Normal restitution coefficient and sliding friction coefficients.
    safety : float
        Time step as a fraction of the Rayleigh time of the smallest grain.
    settle_tol : float
        Kinetic-energy criterion E_kin / (N m g d).
    max_time : float, optional
        Simulated time limit [s] (default 20 fall times + 1 s); the result says ``settled=False`` if reached.
    checkpoint_seconds : float
        Wall time between restart files.
    progress : bool
        Show a tqdm bar (rank 0).

    Returns
    -------
    PackResult

    Examples
    --------
    >>> res = pour(40, 2.3e-3, cylinder=3e-3, seed=3, progress=False)
    >>> res.settled, res.packing.n_grains, res.packing.metadata["E_sim"]
    (True, 40, 63000000.0)
    """
    sd = SizeDistribution.parse(size_distribution, diameter)
    if n_grains is None:
        if sd.kind != "file":
            raise InputError("give --grains N", field="grains")
        n_grains = len(sd.values)
    n = _pos("grains", n_grains, integer=True)
    solid = Solid.parse(solid) if isinstance(solid, str) else solid
    model = GrainModel.for_solid(solid, modulus, restitution=restitution, friction=friction,
                                 wall_friction=wall_friction)
    if cylinder is not None and box is not None:
        raise InputError("give either --cylinder or --box, not both", field="container")
    if cylinder is None and box is None:
        raise InputError("give a container: --cylinder RADIUS or --box LX,LY", field="container")
    cont = Container(radius=_pos("cylinder", cylinder)) if cylinder is not None else \
        Container(lx=_pos("box", box[0]), ly=_pos("box", box[1]))
    cont.check_fits(sd.max_diameter)
    seed = _pos("seed", seed, integer=True, allow_zero=True)
    settle_tol = _pos("settle_tol", settle_tol)
    _check_out(out, overwrite)

    rng = np.random.default_rng(seed)
    diam = sd.sample(n, rng)
    dmax = float(diam.max())
    dt = safety * rayleigh_time(0.5 * float(diam.min()), model.E_sim, model.nu, model.density)
    zbot = 0.0
    pos = _lattice(diam, cont, zbot, rng)
    h0 = float(pos[:, 2].max() - zbot)
    t_fall = float(np.sqrt(2.0 * h0 / GRAVITY))
    t_min = 1.5 * t_fall + 0.05
    t_max = 20.0 * t_fall + 1.0 if max_time is None else _pos("max_time", max_time)
    chunk = int(chunk or max(100, round(0.005 / dt)))  # 5 ms of simulated time per chunk
    params = {"n_grains": n, "size_distribution": sd.describe(), "container": cont.to_dict(), "solid": solid.name,
              "E_real": solid.E, **asdict(model), "seed": seed, "dt": dt, "settle_tol": settle_tol, "chunk": chunk,
              "t_max": t_max}
    sess = _Session("pour", out, params, resume, overwrite, checkpoint_seconds, progress)
    ok = False
    try:
        data = None
        if not sess.resumed:
            data = sess.dir / "start.data"
            if sess.rank == 0:  # LAMMPS reads data files on rank 0; the other ranks wait inside LAMMPS
                _write_data(data, pos, diam, model.density, cont, zbot - 0.05 * dmax, h0 + 2.0 * dmax, dmax)
        variables = {**model.lammps_vars(), **cont.lammps_vars(), "dt": dt, "skin": 0.1 * dmax, "g": GRAVITY,
                     "zbot": zbot, "thermo_n": chunk}
        lmp = sess.start("pour.in", variables, data)
        s_first = lmp.step
        step0 = sess.state["step0"] if sess.resumed else lmp.step
        g0 = lmp.gather()
        settled, th = _settle(sess, lmp, chunk, step0 + int(t_min / dt), step0 + int(t_max / dt), settle_tol,
                              _ke_scale(g0), "pour", state={"step0": step0})
        g = lmp.gather()
        meta = {"protocol": "pour", "n_grains": n, "diameter": sd.mean_diameter, "d_max": dmax,
                "size_distribution": sd.describe(), "container": cont.to_dict(), "seed": seed,
                **_stiffness_meta(solid, model, dt, 0.5 * float(diam.min()), safety), "settle_tol": settle_tol,
                "settled": settled, "timestep": lmp.step, "sim_time": th["Time"], "lammps_version": lmp.version}
        meas = _measured(th, g, cont, zbot)
        meta["history"] = [{"stage": "pour", "steps": lmp.step - step0, **{k: meta[k] for k in
                            ("n_grains", "size_distribution", "seed", "E_sim", "dt", "settled")}}]
        pk = _export(g, np.arange(1, n + 1), cont, (0.0, 0.0), zbot, None, meta)
        path = write_packing(pk, out, overwrite=overwrite) if out is not None and sess.rank == 0 else \
            (Path(out) if out is not None else None)
        res = PackResult("pour", pk, path, (), lmp.step - step0, lmp.step, th["Time"], sess.seconds, settled,
                         sess.resumed, {**meas, "max_overlap": pk.metadata["max_overlap_measured"]},
                         lmp.step - s_first)
        ok = True
        return res
    finally:
        sess.close(ok)


# ---------------------------------------------------------------------------------------------------- shared
def _prepare(packing, solid, modulus, overrides):
    """Load a packing and the grain model its stage runs with (metadata defaults, then overrides)."""
    pk = _load(packing)
    solid = _solid_of(pk, solid)
    meta = pk.metadata
    kw = {k: overrides[k] if overrides.get(k) is not None else meta.get(k, default)
          for k, default in (("restitution", 0.5), ("friction", 0.3), ("wall_friction", 0.3))}
    E = modulus if modulus is not None else meta.get("E_sim", solid.E / DEFAULT_SOFTENING)
    model = GrainModel(E_sim=_pos("modulus", E), nu=float(meta.get("nu_sim", solid.nu)) if modulus is None
                       else solid.nu, density=float(meta.get("density", solid.density)), **kw)
    cont, shift = Container.of_packing(pk)
    zb = [w.position for w in pk.walls if w.axis == 2 and w.side == "lo"]
    zbot = float(zb[0]) if zb else float(pk.box.lo[2])
    return pk, solid, model, cont, shift, zbot


def _start_data(sess, pk, cont, shift, zbot, model, zspan):
    pos = pk.positions.copy()
    pos[:, 0] -= shift[0]
    pos[:, 1] -= shift[1]
    dmax = 2.0 * float(pk.radii.max())
    order = np.argsort(pk.ids, kind="stable")
    pos, rad, types, ids = pos[order], pk.radii[order], pk.types[order], pk.ids[order]
    top = float(np.max(pos[:, 2] + rad)) + zspan
    p = sess.dir / "start.data"
    if sess.rank == 0:  # LAMMPS reads data files on rank 0; the other ranks wait inside LAMMPS
        _write_data(p, pos, 2.0 * rad, model.density, cont, zbot - 0.05 * dmax, top, dmax, types=types)
        np.save(sess.dir / "ids.npy", ids)
    return p, ids


def _history(pk, entry):
    h = list(pk.metadata.get("history", []))
    h.append(entry)
    return h


# ---------------------------------------------------------------------------------------------------- vibrate
def vibrate(packing, *, frequency=50.0, amplitude=0.46e-3, periods=1000, snapshots=(), out=None, solid=None,
            modulus=None, overwrite=False, resume=False, restitution=None, friction=None, wall_friction=None,
            safety=RAYLEIGH_SAFETY, settle=True, settle_tol=SETTLE_TOL, checkpoint_seconds=CHECKPOINT_SECONDS,
            progress=True, max_overlap=None) -> PackResult:
    """Vibrate a packing's bottom wall sinusoidally along z, then let it settle (paper Sec. 4.1).

    The wall moves as z = zbot + A (1 - cos 2 pi f t). The time step is the largest one below ``safety`` times
    the Rayleigh time that divides the period into a whole number of steps, so periods end on exact steps;
    snapshots and checkpoints are taken at whole periods, where the wall is at rest at zbot.

    Parameters
    ----------
    packing : Packing or path
        A packing from :func:`pour` (or any packing in a z cylinder / x-y periodic box with a bottom wall).
    frequency : float
        f [Hz].
    amplitude : float
        A [m].
    periods : int
        Number of periods K.
    snapshots : sequence of int
        Periods k (1 <= k <= K) after which the instantaneous state is written to ``OUT`` with ``.pK`` before
        the suffix (``vib.dump`` -> ``vib.p0100.dump``). Snapshots are not settled; press them with
        :func:`compress`, as the paper did.
    out : path, optional
        Final (settled) packing.
    solid, modulus, restitution, friction, wall_friction :
        Default: as recorded in the packing's metadata.
    settle : bool
        Let the bed settle with the wall at rest after the last period (kinetic-energy criterion).
    max_overlap : float, optional
        Overlap bound [fraction of the smaller radius] for reading ``packing`` from a file (default the file's
        own, else netheat's default); ignored for a Packing.

    Returns
    -------
    PackResult
        ``measured['vibration_end_step']`` is the step at which the last period ended.

    Examples
    --------
    >>> bed = pour(40, 2.3e-3, cylinder=3e-3, seed=3, progress=False).packing
    >>> res = vibrate(bed, periods=2, progress=False)
    >>> res.measured["periods_done"], res.packing.metadata["protocol"]
    (2, 'vibrate')
    """
    f = _pos("frequency", frequency)
    A = _pos("amplitude", amplitude)
    K = _pos("periods", periods, integer=True)
    snaps = sorted({_pos("snapshots", k, integer=True) for k in (snapshots or ())})
    if snaps and (snaps[0] < 1 or snaps[-1] > K):
        raise InputError(f"snapshot periods must lie in 1..{K}, got {snaps}", field="snapshots", value=snaps)
    if snaps and out is None:
        raise InputError("snapshots need an output path (--out)", field="out")
    _check_out(out, overwrite)
    snap_paths = {k: _snapshot_path(out, k, K) for k in snaps}
    resuming = resume and out is not None and (Path(str(out) + ".ckpt") / STATE).exists()
    if not resuming:  # on resume, existing snapshots are this run's own
        for p in snap_paths.values():
            _check_out(p, overwrite, "snapshots")
    pk, solid, model, cont, shift, zbot = _prepare(_load(packing, max_overlap), solid, modulus, {
        "restitution": restitution, "friction": friction, "wall_friction": wall_friction})
    dmax = 2.0 * float(pk.radii.max())
    T = 1.0 / f
    dt_max = safety * rayleigh_time(float(pk.radii.min()), model.E_sim, model.nu, model.density)
    n_per = int(np.ceil(T / dt_max))
    dt = T / n_per
    params = {"source": str(pk.source), "n_grains": pk.n_grains, "frequency": f, "amplitude": A, "periods": K,
              "snapshots": snaps, **asdict(model), "dt": dt, "settle": bool(settle), "settle_tol": settle_tol}
    sess = _Session("vibrate", out, params, resume, overwrite, checkpoint_seconds, progress)
    ok = False
    try:
        if sess.resumed:
            ids = np.load(sess.dir / "ids.npy")
            data = None
        else:
            data, ids = _start_data(sess, pk, cont, shift, zbot, model, 2.0 * A + 2.0 * dmax)
        st = sess.state or {}
        done = int(st.get("periods_done", 0))
        variables = {**model.lammps_vars(), **cont.lammps_vars(), "dt": dt, "skin": 0.1 * dmax, "g": GRAVITY,
                     "zbot": zbot, "thermo_n": n_per, "freq": f, "amp": A,
                     "shake": 0 if st.get("phase") == "settle" else 1}
        lmp = sess.start("vibrate.in", variables, data)
        s_first = lmp.step
        step0 = st.get("step0", lmp.step)
        g0 = lmp.gather()
        scale = _ke_scale(g0)
        written = [snap_paths[k] for k in snaps if k <= done]
        if st.get("phase", "vibrate") == "vibrate":
            bar = sess.bar(K * n_per, done * n_per, "vibrate")
            try:
                while done < K:
                    lmp.run(n_per, pre=not lmp.ran)
                    done += 1
                    bar.update(n_per)
                    if done in snap_paths:
                        written.append(_write_snapshot(lmp, sess, ids, cont, shift, zbot, pk, solid, model, dt,
                                                       safety, f, A, done, snap_paths[done],
                                                       overwrite or sess.resumed))
                    if sess.checkpoint_due() and done < K:
                        sess.checkpoint(phase="vibrate", periods_done=done, step0=step0)
            finally:
                bar.close()
            vib_end = lmp.step
            lmp.include(inputs_dir() / "vibrate_stop.in")
        else:
            vib_end = int(st["vibration_end_step"])
        th = lmp.thermo()
        settled = False
        if settle:
            settled, th = _settle(sess, lmp, n_per, lmp.step + n_per, lmp.step + int(max(20 * T, 2.0) / dt),
                                  settle_tol, scale, "settle",
                                  state={"phase": "settle", "periods_done": K, "step0": step0,
                                         "vibration_end_step": vib_end})
        g = lmp.gather()
        meta = _stage_meta(pk, solid, model, dt, safety, lmp, th, "vibrate",
                           {"frequency": f, "amplitude": A, "periods": K, "periods_done": K, "settled": settled,
                            "vibration_end_step": vib_end, "snapshots": snaps, "settle_tol": settle_tol})
        newpk = _export(g, ids, cont, shift, zbot, None, meta)
        path = write_packing(newpk, out, overwrite=overwrite) if out is not None and sess.rank == 0 else \
            (Path(out) if out is not None else None)
        meas = {**_measured(th, g, cont, zbot), "max_overlap": newpk.metadata["max_overlap_measured"],
                "vibration_end_step": vib_end, "periods_done": K}
        res = PackResult("vibrate", newpk, path, tuple(written), lmp.step - step0, lmp.step, th["Time"],
                         sess.seconds, settled or not settle, sess.resumed, meas, lmp.step - s_first)
        ok = True
        return res
    finally:
        sess.close(ok)


def _snapshot_path(out, k, K):
    p = Path(out)
    w = max(4, len(str(K)))
    suffix = p.suffix or ".dump"
    return p.with_name(f"{p.stem if p.suffix else p.name}.p{k:0{w}d}{suffix}")


def _stage_meta(pk, solid, model, dt, safety, lmp, th, stage, extra):
    meta = dict(pk.metadata)
    meta.update(_stiffness_meta(solid, model, dt, float(pk.radii.min()), safety))
    meta.update({"protocol": stage, "timestep": lmp.step, "sim_time": th["Time"], "lammps_version": lmp.version,
                 **extra})
    meta["history"] = _history(pk, {"stage": stage, "E_sim": model.E_sim, "dt": dt, **extra})
    return meta


def _write_snapshot(lmp, sess, ids, cont, shift, zbot, pk, solid, model, dt, safety, f, A, k, path, overwrite):
    th = lmp.thermo()
    g = lmp.gather()
    meta = _stage_meta(pk, solid, model, dt, safety, lmp, th, "vibrate",
                       {"frequency": f, "amplitude": A, "periods_done": k, "settled": False, "snapshot": True})
    snap = _export(g, ids, cont, shift, zbot, None, meta)
    if sess.rank == 0:
        write_packing(snap, path, overwrite=overwrite)
    return Path(path)


# ---------------------------------------------------------------------------------------------------- compress
def compress(packing, *, pressure=1e6, out=None, solid=None, modulus=None, overwrite=False, resume=False,
             restitution=None, friction=None, wall_friction=None, safety=COMPRESS_SAFETY, force_tol=FORCE_TOL,
             settle_tol=COMPRESS_KE_TOL, lid_speed=None, max_time=2.0, checkpoint_seconds=CHECKPOINT_SECONDS,
             progress=True, similarity=True, max_overlap=None) -> PackResult:
    """Press a packing with a flat lid to a target stress, servo-controlled on the measured lid force.

    A lid starts a quarter diameter above the highest grain and moves down at ``lid_speed`` while free; fix
    controller then moves it with d z_lid/dt = v (F_lid - F_target)/F_target until the lid force averaged over
    a chunk is within ``force_tol`` of F_target = pressure x cross-section and the kinetic energy has decayed
    (paper: 1 MPa, Sec. 4.2).

    Parameters
    ----------
    packing : Packing or path
    pressure : float
        Target stress on the lid [Pa], > 0.
    out : path, optional
    force_tol : float
        Relative tolerance on the lid force.
    settle_tol : float
        E_kin / (N m g d) criterion.
    lid_speed : float, optional
        Free lid speed v [m/s] (default 0.2, times s^(1/2) under ``similarity``). On a 150-grain bed at 630 MPa, 0.2 m/s reached 1 MPa in 0.054 s of
        simulated time, 0.05 m/s in 0.28 s, with the same stress and force balance.
    max_time : float
        Simulated time limit [s].
    similarity : bool
        Scale every force with the modulus: the lid stress and gravity become s P and s g with
        s = E*_sim / E*_real. Hertz overlaps go as (F/E*)^(2/3) and Coulomb friction as a force ratio, so the
        quasi-static end state has the overlaps the real modulus would have at the real load, at the cost of
        the soft modulus. The packing then records ``E_contact`` = E_real (the modulus its overlaps belong to)
        and netheat applies no Hertz radius correction (benchmarks/stiffness.py measures the difference).
    max_overlap : float, optional
        Overlap bound [fraction of the smaller radius] for reading ``packing`` from a file (default the file's
        own, else netheat's default); ignored for a Packing.

    Returns
    -------
    PackResult
        ``measured['stress']`` is the chunk-averaged lid force over the cross-section [Pa], in real units
        (divided by s under ``similarity``).

    Examples
    --------
    >>> bed = pour(40, 2.3e-3, cylinder=3e-3, seed=3, progress=False).packing
    >>> res = compress(bed, pressure=1e5, progress=False)
    >>> abs(res.measured["stress_error"]) < 0.05, [w.side for w in res.packing.walls]
    (True, ['lo', 'hi'])
    """
    try:
        P = float(pressure)
    except (TypeError, ValueError):
        raise InputError(f"pressure must be a number, got {pressure!r}", field="pressure", value=pressure) from None
    if not np.isfinite(P) or P <= 0:
        raise InputError(f"pressure must be positive [Pa], got {pressure!r}", field="pressure", value=pressure)
    force_tol = _pos("force_tol", force_tol)
    _check_out(out, overwrite)
    pk0 = _load(packing, max_overlap)
    if modulus is None:
        modulus = _solid_of(pk0, solid).E / COMPRESS_SOFTENING
    pk, solid, model, cont, shift, zbot = _prepare(pk0, solid, modulus, {
        "restitution": restitution, "friction": friction, "wall_friction": wall_friction})
    dmax = 2.0 * float(pk.radii.max())
    dt = safety * rayleigh_time(float(pk.radii.min()), model.E_sim, model.nu, model.density)
    chunk = max(100, int(round(0.002 / dt)))  # 2 ms of simulated time per chunk
    # Force similarity: s scales the lid stress and gravity so that the overlaps match the real modulus.
    s = reduced_modulus(model.E_sim, model.nu) / reduced_modulus(solid.E, solid.nu) if similarity else 1.0
    # With forces scaled by s and masses not, times scale by s^-1/2 and speeds by s^1/2: the dynamically
    # similar lid speed. (At 0.2 m/s under s = 0.01 the servo overshot and threw the lid and the top grains up.)
    v_lid = float(lid_speed) if lid_speed is not None else LID_SPEED * np.sqrt(s)
    v_lid = _pos("lid_speed", v_lid)
    P_sim = P * s
    F = P_sim * cont.area
    params = {"source": str(pk.source), "n_grains": pk.n_grains, "pressure": P, **asdict(model), "dt": dt,
              "force_tol": force_tol, "settle_tol": settle_tol, "lid_speed": v_lid, "max_time": max_time,
              "similarity": bool(similarity)}
    sess = _Session("compress", out, params, resume, overwrite, checkpoint_seconds, progress)
    ok = False
    try:
        # The lid region's origin is the same on a fresh start and on a resume (see compress.in).
        zlid0 = float(np.max(pk.positions[:, 2] + pk.radii)) + 0.25 * dmax
        if sess.resumed:
            ids = np.load(sess.dir / "ids.npy")
            data = None
            zlid_now = float(sess.state["zlid"])
        else:
            data, ids = _start_data(sess, pk, cont, shift, zbot, model, 2.0 * dmax)
            zlid_now = zlid0
        # Under similarity gravity is s g: a grain thrown up when the (vibrated) bed's overlaps relax at the new
        # stiffness would fly ~1/s times higher (0.3 m measured at s = 0.01) and the lid would chase it. A
        # viscous drag with a relaxation time of 20 ms damps such flights; it does not move a static state.
        m_mean = model.density * 4.0 / 3.0 * np.pi * float(np.mean(pk.radii ** 3))
        drag = m_mean / 0.02 if similarity else 0.0
        variables = {**model.lammps_vars(), **cont.lammps_vars(), "dt": dt, "skin": 0.1 * dmax, "g": GRAVITY * s,
                     "zbot": zbot, "thermo_n": chunk, "pressure": P_sim, "area": cont.area, "zlid0": zlid0,
                     "zlid_now": zlid_now,
                     "v_lid": v_lid, "drag": drag}
        lmp = sess.start("compress.in", variables, data)
        s_first = lmp.step
        step0 = sess.state["step0"] if sess.resumed else lmp.step
        g0 = lmp.gather()
        scale = F * 2.0 * float(np.mean(g0.radii))
        gap = zlid_now - float(np.max(g0.positions[:, 2] + g0.radii))
        t_min = max(gap, 0.0) / v_lid + 0.05

        def on_target(th):
            return abs(th["f_avg[3]"] / F - 1.0) < force_tol

        settled, th = _settle(sess, lmp, chunk, step0 + int(t_min / dt), step0 + int(max_time / dt), settle_tol,
                              scale, "compress", extra=on_target,
                              state=lambda th: {"step0": step0, "zlid": th["v_zlid"]})
        g = lmp.gather()
        zlid = th["v_zlid"]
        stress = th["f_avg[3]"] / cont.area / s
        extra = {"pressure": P, "stress_measured": stress, "lid_force": th["f_avg[3]"] / s,
                 "lid_position": zlid, "settled": settled, "settle_tol": settle_tol,
                 "force_tol": force_tol, "lid_speed": v_lid, "similarity": bool(similarity)}
        if similarity:
            extra.update({"force_scale": s, "pressure_simulated": P_sim, "gravity_simulated": GRAVITY * s,
                          "E_contact": solid.E, "nu_contact": solid.nu, "contact_radius_scale": 1.0})
        meta = _stage_meta(pk, solid, model, dt, safety, lmp, th, "compress", extra)
        newpk = _export(g, ids, cont, shift, zbot, zlid, meta)
        path = write_packing(newpk, out, overwrite=overwrite) if out is not None and sess.rank == 0 else \
            (Path(out) if out is not None else None)
        meas = _measured(th, g, cont, zbot)
        for key in ("bottom_force", "side_force", "weight"):  # real units under force similarity
            if meas.get(key) is not None:
                meas[key] = meas[key] / s
        meas = {**meas, "max_overlap": newpk.metadata["max_overlap_measured"],
                "lid_force": th["f_avg[3]"] / s, "target_force": F / s, "stress": stress, "pressure": P,
                "stress_error": stress / P - 1.0, "lid_position": zlid}
        res = PackResult("compress", newpk, path, (), lmp.step - step0, lmp.step, th["Time"], sess.seconds,
                         settled, sess.resumed, meas, lmp.step - s_first)
        ok = True
        return res
    finally:
        sess.close(ok)
