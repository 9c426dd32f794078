"""A fully periodic packing pressed isotropically to a target stress (the paper's Li4SiO4 cell, Sec. 3).

netheat places the grains without overlap in a dilute periodic cube (``gallery._relax``), and LAMMPS
(``lammps_inputs/compress_periodic.in``) strains the box axis by axis with ``fix deform``, chunk by chunk, from
the measured virial stress tensor (a Hertz-step servo with adaptive gains, :func:`compress_periodic`), until each
diagonal stress holds within ``pressure_tol`` of the target, each shear stress within ``pressure_tol`` of zero
(the cell is triclinic and its tilt factors follow the shear stresses), and the kinetic energy has decayed. The
modulus is softened for speed and, by default, the stress is scaled with it (force similarity), so that the
overlaps are those of the real modulus at the real stress; the packing records ``E_contact`` so that netheat's
thermal side takes its contact radii as they are.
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


#: Gain of the Hertz-step servo: the fraction of the estimated overlap error corrected per chunk.
SERVO_GAIN = 0.6
#: delta / d = (C_HERTZ sigma / E*)^(2/3): the mean Hertz overlap of a random dense packing under stress sigma,
#: from Love-Weber sigma = z phi f / (pi d^2) with f = (2/3) E* d^(1/2) delta^(3/2) (equal spheres, R* = d/4),
#: z = 6 and phi = 0.63, C = 3 pi / (2 z phi). Only ratios of it enter the servo, so z and phi set its gain.
C_HERTZ = 3.0 * np.pi / (2.0 * 6.0 * 0.63)


def hertz_overlap(stress, E_star, d_mean):
    """Mean Hertz overlap [m] of a dense random packing of diameter d_mean under an isotropic ``stress`` [Pa]
    (see :data:`C_HERTZ`); 0 for stress <= 0.

    Examples
    --------
    >>> round(float(hertz_overlap(1e5, 4.5e10, 4.4e-4) / 4.4e-4), 7)  # ~2e-4 d at 0.1 MPa, E* = 45 GPa
    0.0001973
    """
    return d_mean * (C_HERTZ * np.maximum(np.asarray(stress, dtype=np.float64), 0.0) / E_star) ** (2.0 / 3.0)


def compress_periodic(diameters, solid: Solid, pressure: float = 1e5, modulus: float | None = None,
                      phi_start: float = 0.35, seed: int = 1, friction: float = 0.3, restitution: float = 0.5,
                      pressure_tol: float = 0.01, max_strain_rate: float | None = None, max_time: float = 2.0,
                      chunk: int = 1000, workdir=None, progress: bool = False,
                      similarity: bool = True, ke_tol: float = 1e-4, gain: float = SERVO_GAIN,
                      friction_compress: float | None = None, shear: bool = True) -> tuple[Packing, dict]:
    """Make a fully periodic packing of grains with the given diameters at an isotropic stress ``pressure`` [Pa].

    The cell starts dilute and is pressed by LAMMPS (``lammps_inputs/compress_periodic.in``; ``fix deform`` on
    each axis, viscous drag, no gravity). Each chunk of ``chunk`` steps strains the box for half the chunk and
    lets it relax for the other half, then reads the virial stress tensor averaged over the last quarter.
    Until the grains carry load the box shrinks at the largest strain rate; after that a Hertz-step servo sets
    each axis' strain from the stress error: delta(sigma) = d (C sigma / E*)^(2/3) (:func:`hertz_overlap`) is the
    mean overlap under stress sigma, and the axis is strained by ``gain`` x (delta(sigma_aa) - delta(target)) / d.
    The step is thus the size of the overlaps themselves, which is what a barely jammed cell needs (its stress
    changes by orders of magnitude over strains of 1e-4). The shear stresses drive the tilt factors the same
    way: an engineering shear strain of ``gain`` x (2/3) (delta(target) / d) x sigma_ab / target, the Hertz
    step's linearisation (the cell is triclinic from the start; without it a finite cell keeps shear stresses
    of 0.1-4 % of the pressure at 2000 grains). Done when every diagonal stress is within ``pressure_tol`` of
    the target, every shear stress within ``pressure_tol`` x target of zero, and E_kin / (N target d^3) <
    ``ke_tol``, for three chunks in a row.

    Parameters
    ----------
    diameters : (N,) array
        Grain diameters [m] (e.g. from :class:`netheat.lammps.SizeDistribution`).
    solid : Solid
        Density, Poisson's ratio and the real modulus.
    modulus : float, optional
        Simulated Young's modulus [Pa]; default solid.E / 1000.
    pressure_tol : float
        Relative tolerance on each chunk-averaged diagonal stress.
    max_strain_rate : float, optional
        Largest |d ln L / dt| [1/s]; default 2 % of the mean diameter per 1000 Rayleigh-time steps.
    similarity : bool
        Force similarity (default): press to s x pressure with s = E*_sim / E*_real, so that the Hertz overlaps
        are those of the real modulus at the real stress (as :func:`netheat.lammps.compress`;
        benchmarks/stiffness.md). The packing then records ``E_contact`` = E_real and netheat applies no
        contact-radius correction. ``False`` presses the soft grains to the real stress (overlaps
        (E*_real/E*_sim)^(2/3) times too deep, corrected on the thermal side by the Hertz radius scale).
    ke_tol : float
        Kinetic-energy criterion E_kin / (N sigma_target d^3).
    gain : float
        Servo gain (fraction of the overlap error corrected per chunk).
    friction_compress : float, optional
        Sliding friction during the compression; the cell is settled at the target with it, then ``friction``
        is restored and the servo settles it again (a protocol for denser cells: frictionless compression gives
        random close packing, phi ~ 0.64, as vibration-filled beds reach). Default: ``friction`` throughout.
    shear : bool
        Hold the shear stresses at zero with a tiltable (triclinic) cell (default). ``False``: an orthogonal
        cell whose shear stresses are measured, not controlled.

    Returns
    -------
    packing : Packing (all axes periodic; metadata with E_sim, nu_sim, pressure, phi, the stress tensor ...)
    measured : dict (pressure, stress tensor xx yy zz xy xz yz [real Pa], phi, kinetic-energy ratio, steps,
        seconds, settled, tilt)
    """
    d = np.asarray(diameters, dtype=np.float64)
    if d.ndim != 1 or d.size < 8 or np.any(~np.isfinite(d)) or np.any(d <= 0):
        raise InputError("diameters must be at least 8 positive finite values", field="diameters")
    if not pressure > 0:
        raise InputError(f"pressure must be positive, got {pressure}", field="pressure", value=pressure)
    E_sim = solid.E / 1000.0 if modulus is None else float(modulus)
    s = E_sim / solid.E if similarity else 1.0  # same nu: E*_sim / E*_real
    target = pressure * s
    E_star = reduced_modulus(E_sim, solid.nu)
    d_mean = float(d.mean())
    delta_target = float(hertz_overlap(target, E_star, d_mean))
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
    rate_max = float((0.02 * d_mean / L0) / (1000 * dt) if max_strain_rate is None else max_strain_rate)
    mu_c = friction if friction_compress is None else float(friction_compress)
    var = {"data": str(data), "E": E_sim, "nu": solid.nu, "e_rest": restitution, "mu": mu_c, "dt": dt,
           "skin": 0.1 * d_mean, "gamma": gamma, "triclinic": int(bool(shear))}
    half = max(2, int(chunk) // 2)
    quarter = max(1, half // 2)
    samples = 5
    t0 = time.perf_counter()
    state = {"steps": 0, "loaded": False, "held": 0}
    history = []

    def settle(lmp):
        """Servo chunks until the cell holds the target (or the time runs out); True if it settled."""
        n_ctl = 6 if shear else 3
        gains = np.full(n_ctl, float(gain))
        err_prev = None
        state["held"] = 0
        rates = np.zeros(n_ctl)
        if not state["loaded"]:
            rates[:3] = -rate_max
        while state["steps"] * dt < max_time:
            # trate: d ln L / dt per axis; erate: d(tilt) / dt over the perpendicular length (engineering shear
            # strain rate); flip no: a tilt beyond half the box is an error, not a remapped cell.
            lmp.command("fix squeeze all deform 1 " + " ".join(f"{a} trate {float(q)!r}" for a, q in zip("xyz", rates))
                        + "".join(f" {a} erate {float(q)!r}" for a, q in zip(("xy", "xz", "yz"), rates[3:]))
                        + " remap x" + (" flip no" if shear else ""))
            lmp.run(half)
            lmp.command("unfix squeeze")
            lmp.run(half - quarter)
            sig = np.zeros(6)
            ekin = 0.0
            for _ in range(samples):  # stress averaged over the last quarter of the chunk
                lmp.run(max(1, quarter // samples), pre=False)
                sig += [lmp.variable(v) for v in ("pxx", "pyy", "pzz", "pxy", "pxz", "pyz")]
                ekin = lmp.variable("ekin")
            sig /= samples
            state["steps"] += 2 * half
            diag = sig[:3]
            err = (diag - target) / target
            if shear:
                err = np.concatenate([err, sig[3:] / target])
            ek_ratio = ekin / (d.size * target * d_mean ** 3)
            history.append((state["steps"], *sig.tolist(), ek_ratio))
            if not state["loaded"] and np.all(diag > 1e-3 * target):
                state["loaded"] = True
            if state["loaded"]:
                # Adaptive gain per axis: up by 1.5 while an error keeps its sign and shrinks by less than half
                # (a frictional cell creeps, and its response to strain near jamming is far below the affine
                # Hertz estimate), down by 2 when it changes sign (overshoot).
                if err_prev is not None:
                    same = np.sign(err) == np.sign(err_prev)
                    slow = same & (np.abs(err) > 0.5 * np.abs(err_prev))
                    gains = np.where(slow, gains * 1.5, np.where(same, gains, gains * 0.5))
                    gains = np.clip(gains, 0.02 * gain, 100.0 * gain)
                err_prev = err
                # Hertz step: strain each axis by its gain times its overlap error (expansion if over target).
                # (clipped to +-50 % before the log: a grown gain times a deep target overlap, as in a soft cell
                # pressed without similarity, could ask for more than the whole length; the rate cap binds anyway)
                strain = np.clip(gains[:3] * (hertz_overlap(diag, E_star, d_mean) - delta_target) / d_mean, -0.5, 0.5)
                rates = np.clip(np.log1p(strain) / (half * dt), -rate_max, rate_max)
                if shear:
                    # Virial P_ab = -sigma_ab: a positive P_xy asks for a larger tilt xy, as a positive P_xx - target
                    # asks for a longer x (tests/test_lammps_similarity.py checks that the shear settles).
                    gamma_s = np.clip(gains[3:] * (2.0 / 3.0) * (delta_target / d_mean) * err[3:], -0.05, 0.05)
                    rates = np.concatenate([rates, np.clip(gamma_s / (half * dt), -rate_max, rate_max)])
            else:
                rates = np.zeros(n_ctl)
                rates[:3] = -rate_max
            if np.all(np.abs(err) < pressure_tol) and ek_ratio < ke_tol:
                state["held"] += 1
                if state["held"] >= 3:
                    return True
            else:
                state["held"] = 0
            if progress:
                print(f"step {state['steps']}: sigma_aa/target - 1 = {err[0]:+.2%} {err[1]:+.2%} {err[2]:+.2%}, "
                      + (f"sigma_ab/target = {err[3]:+.2%} {err[4]:+.2%} {err[5]:+.2%}, " if shear else "")
                      + f"E_kin ratio {ek_ratio:.2e}", flush=True)
        return False

    with Lammps(work / "log.lammps", variables=var) as lmp:
        lmp.include(inputs_dir() / "compress_periodic.in")
        settled_compress = settle(lmp)
        steps_compress = state["steps"]
        phi_compress = float(np.sum(np.pi / 6 * d ** 3) / lmp.variable("V"))
        if mu_c != friction:
            lmp.command(f"pair_coeff * * hertz/material {E_sim!r} {restitution!r} {solid.nu!r} tangential mindlin NULL "
                        f"1.0 {float(friction)!r} damping coeff_restitution twisting marshall")
            settled = settle(lmp) and settled_compress
        else:
            settled = settled_compress
        g = lmp.gather()
        lmp.command("variable xl equal xlo")
        lmp.command("variable xh equal xhi")
        lmp.command("variable yl equal ylo")
        lmp.command("variable yh equal yhi")
        lmp.command("variable zl equal zlo")
        lmp.command("variable zh equal zhi")
        lo = np.array([lmp.variable(v) for v in ("xl", "yl", "zl")])
        hi = np.array([lmp.variable(v) for v in ("xh", "yh", "zh")])
        tilt = (0.0, 0.0, 0.0)
        if shear:
            for v in ("xy", "xz", "yz"):
                lmp.command(f"variable t{v} equal {v}")
            tilt = tuple(float(lmp.variable("t" + v)) for v in ("xy", "xz", "yz"))
    seconds = time.perf_counter() - t0
    box = Box(lo, hi, (True, True, True), tilt)
    phi = float(np.sum(np.pi / 6 * d ** 3) / np.prod(hi - lo))
    steps = state["steps"]
    last = np.array(history[-1][1:7]) / s  # real-stress tensor xx yy zz xy xz yz [Pa]
    scale = contact_radius_scale(reduced_modulus(E_sim, solid.nu), reduced_modulus(solid.E, solid.nu))
    meta = {"protocol": "compress_periodic", "pressure": pressure, "pressure_measured": float(last[:3].mean()),
            "stress_tensor": last.tolist(), "similarity": bool(similarity), "force_scale": s,
            "E_sim": E_sim, "nu_sim": solid.nu, "E_real": solid.E, "nu_real": solid.nu,
            "contact_radius_scale": scale, "dt": dt, "seed": seed, "phi": phi, "settled": settled,
            "friction": friction, "friction_compress": mu_c, "phi_compress": phi_compress,
            "restitution": restitution, "solid": solid.to_dict(), "steps": steps, "shear_control": bool(shear)}
    if similarity:
        meta.update({"E_contact": solid.E, "nu_contact": solid.nu, "contact_radius_scale": 1.0})
    pk = Packing(g.positions, g.radii, box=box, ids=g.ids, metadata=meta, max_overlap=0.2)
    measured = {"pressure": float(last[:3].mean()), "stress": last.tolist(),
                "pressure_error": float((last[:3].mean() - pressure) / pressure),
                "stress_errors": ((last[:3] - pressure) / pressure).tolist(), "phi": phi, "steps": steps,
                "seconds": seconds, "settled": settled, "L": (hi - lo).tolist(), "kinetic_ratio": history[-1][7],
                "similarity": bool(similarity), "force_scale": s, "chunks": len(history),
                "friction_compress": mu_c, "phi_compress": phi_compress, "steps_compress": steps_compress,
                "shear_errors": (last[3:] / pressure).tolist(), "tilt": list(tilt),
                "tilt_strain": [tilt[0] / (hi - lo)[1], tilt[1] / (hi - lo)[2], tilt[2] / (hi - lo)[2]]}
    return pk, measured
