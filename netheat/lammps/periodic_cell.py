"""A fully periodic packing pressed isotropically to a target pressure (the paper's Li4SiO4 cell, Sec. 3).

netheat places the grains without overlap in a dilute periodic cube (``gallery.random_dense``), and LAMMPS
(``lammps_inputs/compress_periodic.in``) shrinks the cell with ``fix deform`` at a strain rate set each chunk
from the measured virial pressure, until the pressure holds within ``pressure_tol`` of the target and the
kinetic energy has decayed. The modulus is softened for speed; the packing records ``E_sim``/``nu_sim`` so that
netheat's thermal side uses the real Hertz contact radius.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from .. import gallery
from ..errors import InputError
from ..hertz import contact_radius_scale, reduced_modulus
from ..io import write_data
from ..materials import Solid
from ..packing import Box, Packing
from .runner import Lammps, inputs_dir
from .stiffness import time_step


def compress_periodic(diameters, solid: Solid, pressure: float = 1e5, modulus: float | None = None,
                      phi_start: float = 0.35, seed: int = 1, friction: float = 0.3, restitution: float = 0.5,
                      pressure_tol: float = 0.02, max_strain_rate: float | None = None, max_time: float = 1.0,
                      chunk: int = 2000, workdir=None, progress: bool = False,
                      similarity: bool = False) -> tuple[Packing, dict]:
    """Make a fully periodic packing of grains with the given diameters at isotropic ``pressure`` [Pa].

    Parameters
    ----------
    diameters : (N,) array
        Grain diameters [m] (e.g. from :class:`netheat.lammps.SizeDistribution`).
    solid : Solid
        Density, Poisson's ratio and the real modulus.
    modulus : float, optional
        Simulated Young's modulus [Pa]; default solid.E / 1000.
    pressure_tol : float
        Relative tolerance on the chunk-averaged virial pressure.
    max_strain_rate : float, optional
        Largest |d ln L / dt| [1/s]; default 2 % of the mean diameter per 1000 Rayleigh-time steps.
    similarity : bool
        Press to s x pressure with s = E*_sim / E*_real, so that the Hertz overlaps are those of the real
        modulus at the real pressure (as :func:`netheat.lammps.compress`; benchmarks/stiffness.md). The packing
        then records ``E_contact`` = E_real and netheat applies no contact-radius correction. Off by default:
        at the scaled target (1e-3 of the pressure at E/1000) this servo did not settle (the pressure of a
        barely jammed cell swings by orders of magnitude per chunk); a slower controller is future work.

    Returns
    -------
    packing : Packing (all axes periodic; metadata with E_sim, nu_sim, pressure, phi, ...)
    measured : dict (pressure, phi, kinetic-energy ratio, steps, seconds)
    """
    d = np.asarray(diameters, dtype=np.float64)
    if d.ndim != 1 or d.size < 8 or np.any(~np.isfinite(d)) or np.any(d <= 0):
        raise InputError("diameters must be at least 8 positive finite values", field="diameters")
    if not pressure > 0:
        raise InputError(f"pressure must be positive, got {pressure}", field="pressure", value=pressure)
    E_sim = solid.E / 1000.0 if modulus is None else float(modulus)
    s = E_sim / solid.E if similarity else 1.0  # same nu: E*_sim / E*_real
    target = pressure * s
    r = d / 2
    dt = time_step(r.min(), E_sim, solid.nu, solid.density)
    rng = np.random.default_rng(seed)
    # Dilute start: random_dense takes radii via polydispersity only, so place by relaxation here directly.
    vol = np.sum(np.pi / 6 * d ** 3) / phi_start
    L0 = vol ** (1 / 3)
    pos = rng.random((d.size, 3)) * L0
    per = np.ones(3, bool)
    gallery._relax(pos, r, np.full(3, L0), per, 20000, float(r.mean()),
                   lambda p: gallery._confine(p, r, np.full(3, L0), per))
    start = Packing(pos, r, box=Box(np.zeros(3), np.full(3, L0), (True, True, True)))
    work = Path(tempfile.mkdtemp(prefix="netheat-periodic-") if workdir is None else workdir)
    work.mkdir(parents=True, exist_ok=True)
    data = write_data(start, work / "start.data", density=solid.density, overwrite=True)
    m_mean = solid.density * np.pi / 6 * np.mean(d ** 3)
    # Viscous drag with a relaxation time of ~200 Rayleigh-time steps: removes the cell's kinetic energy
    # (there is no gravity or wall to settle against) without resisting the slow compression.
    gamma = m_mean / (200 * dt)
    rate_max = float((0.02 * d.mean() / L0) / (1000 * dt) if max_strain_rate is None else max_strain_rate)
    var = {"data": str(data), "E": E_sim, "nu": solid.nu, "e_rest": restitution, "mu": friction, "dt": dt,
           "skin": 0.1 * d.mean(), "gamma": gamma}
    t0 = time.perf_counter()
    steps = 0
    held = 0
    P_hist = []
    with Lammps(work / "log.lammps", variables=var) as lmp:
        lmp.include(inputs_dir() / "compress_periodic.in")
        rate = -rate_max
        while steps * dt < max_time:
            lmp.command(f"fix squeeze all deform 1 x trate {rate!r} y trate {rate!r} z trate {rate!r} remap x")
            lmp.run(chunk)
            steps += chunk
            P = lmp.variable("P")
            ekin = lmp.variable("ekin")
            P_hist.append(P)
            err = (P - target) / target
            # servo: strain rate proportional to the pressure error, capped
            rate = float(np.clip(-rate_max * (-err) if P > 0 else -rate_max, -rate_max, rate_max))
            ek_ratio = ekin / (d.size * target * np.mean(d ** 3))
            if abs(err) < pressure_tol and ek_ratio < 1e-4:
                held += 1
                if held >= 3:
                    break
            else:
                held = 0
            if progress:
                print(f"step {steps}: P = {P:.4g} Pa ({err:+.2%}), E_kin ratio {ek_ratio:.2e}", flush=True)
        lmp.command("unfix squeeze")
        g = lmp.gather()
        lmp.command("variable xl equal xlo")
        lmp.command("variable xh equal xhi")
        xlo, xhi = lmp.variable("xl"), lmp.variable("xh")
    seconds = time.perf_counter() - t0
    box = Box(np.full(3, xlo), np.full(3, xhi), (True, True, True))
    phi = float(np.sum(np.pi / 6 * d ** 3) / (xhi - xlo) ** 3)
    settled = held >= 3
    scale = contact_radius_scale(reduced_modulus(E_sim, solid.nu), reduced_modulus(solid.E, solid.nu))
    meta = {"protocol": "compress_periodic", "pressure": pressure, "pressure_measured": P_hist[-1] / s,
            "similarity": bool(similarity), "force_scale": s,
            "E_sim": E_sim, "nu_sim": solid.nu, "E_real": solid.E, "nu_real": solid.nu,
            "contact_radius_scale": scale, "dt": dt, "seed": seed, "phi": phi, "settled": settled,
            "friction": friction, "restitution": restitution, "solid": solid.to_dict(), "steps": steps}
    if similarity:
        meta.update({"E_contact": solid.E, "nu_contact": solid.nu, "contact_radius_scale": 1.0})
    pk = Packing(g.positions, g.radii, box=box, ids=g.ids, metadata=meta, max_overlap=0.2)
    measured = {"pressure": P_hist[-1] / s, "pressure_error": (P_hist[-1] - target) / target, "phi": phi,
                "steps": steps, "seconds": seconds, "settled": settled, "L": xhi - xlo}
    return pk, measured
