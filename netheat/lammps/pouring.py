"""Stage 1, pour: grains fall under gravity into a cylinder or a laterally periodic box (paper Sec. 4.1)."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from .._util import positive
from ..errors import InputError
from ..materials import GLASS, Solid
from .geometry import Container, Frame, _lattice
from .model import GRAVITY, GrainModel, _stiffness_meta
from .session import CHECKPOINT_SECONDS, SETTLE_TOL, PackResult, Session, _check_out, _ke_scale
from .sizes import SizeDistribution
from .stiffness import RAYLEIGH_SAFETY, rayleigh_time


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
    n = positive("grains", n_grains, integer=True)
    solid = Solid.parse(solid) if isinstance(solid, str) else solid
    model = GrainModel.for_solid(solid, modulus, restitution=restitution, friction=friction,
                                 wall_friction=wall_friction)
    if cylinder is not None and box is not None:
        raise InputError("give either --cylinder or --box, not both", field="container")
    if cylinder is None and box is None:
        raise InputError("give a container: --cylinder RADIUS or --box LX,LY", field="container")
    cont = Container(radius=positive("cylinder", cylinder)) if cylinder is not None else \
        Container(lx=positive("box", box[0]), ly=positive("box", box[1]))
    cont.check_fits(sd.max_diameter)
    seed = positive("seed", seed, integer=True, allow_zero=True)
    settle_tol = positive("settle_tol", settle_tol)
    _check_out(out, overwrite)

    rng = np.random.default_rng(seed)
    diam = sd.sample(n, rng)
    dmax = float(diam.max())
    dt = safety * rayleigh_time(0.5 * float(diam.min()), model.E_sim, model.nu, model.density)
    frame = Frame(cont)  # LAMMPS's coordinates are the packing's: the bottom wall at z = 0
    pos = _lattice(diam, cont, frame.zbot, rng)
    h0 = float(pos[:, 2].max() - frame.zbot)
    t_fall = float(np.sqrt(2.0 * h0 / GRAVITY))
    t_min = 1.5 * t_fall + 0.05
    t_max = 20.0 * t_fall + 1.0 if max_time is None else positive("max_time", max_time)
    chunk = int(chunk or max(100, round(0.005 / dt)))  # 5 ms of simulated time per chunk
    params = {"n_grains": n, "size_distribution": sd.describe(), "container": cont.to_dict(), "solid": solid.name,
              "E_real": solid.E, **asdict(model), "seed": seed, "dt": dt, "settle_tol": settle_tol, "chunk": chunk,
              "t_max": t_max}
    sess = Session("pour", out, params, resume=resume, overwrite=overwrite, checkpoint_seconds=checkpoint_seconds,
                   progress=progress)
    ok = False
    try:
        data = None if sess.resumed else sess.write_start(pos, diam, model.density, frame, h0 + 2.0 * dmax, dmax)
        variables = {**model.lammps_vars(), **cont.lammps_vars(), "dt": dt, "skin": 0.1 * dmax, "g": GRAVITY,
                     "zbot": frame.zbot, "thermo_n": chunk}
        lmp = sess.start("pour.in", variables, data)
        settled, th = sess.settle(chunk, sess.step0 + int(t_min / dt), sess.step0 + int(t_max / dt), settle_tol,
                                  _ke_scale(lmp.gather()), "pour")
        meta = {"protocol": "pour", "n_grains": n, "diameter": sd.mean_diameter, "d_max": dmax,
                "size_distribution": sd.describe(), "container": cont.to_dict(), "seed": seed,
                **_stiffness_meta(solid, model, dt, 0.5 * float(diam.min()), safety), "settle_tol": settle_tol,
                "settled": settled, **sess.record(th)}
        meta["history"] = [{"stage": "pour", "steps": lmp.step - sess.step0, **{k: meta[k] for k in
                            ("n_grains", "size_distribution", "seed", "E_sim", "dt", "settled")}}]
        res = sess.finish(th, frame, np.arange(1, n + 1), meta, settled)
        ok = True
        return res
    finally:
        sess.close(ok)
