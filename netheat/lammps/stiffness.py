"""Softened stiffness: the time step it buys and the real Hertz contact radius it must give back.

A DEM time step is bounded by the Rayleigh time, which scales as E^-1/2; softening E by 1000 makes the paper's
1000-period vibration ~30x cheaper. Contact forces in a quasi-static packing are set by the loads (gravity, the
press), not by E, so the thermal model keeps the force and recovers the real contact radius from Hertz:

    a = (3 F R* / (4 E*))^(1/3)        =>   a_real = a_sim (E*_sim / E*_real)^(1/3)   at the same F.

The relations both sides use (reduced modulus, a_real / a_sim) live in :mod:`netheat.hertz`; this module adds
the DEM side: Hertz force and contact radius at a force, the Rayleigh time and the time step.

SI units throughout: Pa, m, N, s.
"""

from __future__ import annotations

import numpy as np

from .._util import positive
from ..errors import InputError

#: Fraction of the Rayleigh time used as the time step. 0.2 is inside the 0.1-0.3 range usual for Hertz DEM
#: and kept overlaps and energy well behaved in the tests here.
RAYLEIGH_SAFETY = 0.2


def hertz_contact_radius(force, R_star, E_star):
    """Hertz contact radius a = (3 F R* / (4 E*))^(1/3) [m] for a normal force F [N].

    R* = r_i r_j / (r_i + r_j) [m] (r_i for a flat wall), E* [Pa] from :func:`netheat.hertz.reduced_modulus`.

    Examples
    --------
    >>> f"{hertz_contact_radius(1.0, 0.5e-3, 32.8125e9):.4e}"
    '2.2525e-05'
    """
    F = np.asarray(force, dtype=np.float64)
    return float(np.cbrt(3.0 * F * R_star / (4.0 * E_star))) if F.ndim == 0 else np.cbrt(3.0 * F * R_star / (4.0 * E_star))


def hertz_force(overlap, R_star, E_star):
    """Hertz normal force F = (4/3) E* sqrt(R*) d^(3/2) [N] for an overlap d [m].

    Examples
    --------
    >>> round(float(hertz_force(1e-6, 0.5e-3, 32.8125e9)), 4)
    0.9783
    """
    d = np.clip(np.asarray(overlap, dtype=np.float64), 0.0, None)
    return 4.0 / 3.0 * E_star * np.sqrt(R_star) * d ** 1.5


def rayleigh_time(radius, E, nu, density) -> float:
    """Rayleigh time t_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766) [s], G = E / (2 (1 + nu)).

    The time a Rayleigh surface wave needs to cross a grain of radius r (Li et al. 2005 form); use the smallest
    radius.

    Examples
    --------
    >>> f"{rayleigh_time(1.15e-3, 63e9, 0.2, 2500.0):.4e}"
    '1.2263e-06'
    """
    r = positive("radius", radius)
    G = positive("E", E) / (2.0 * (1.0 + nu))
    return np.pi * r * np.sqrt(positive("density", density) / G) / (0.1631 * nu + 0.8766)


def time_step(radius, E, nu, density, safety=RAYLEIGH_SAFETY) -> float:
    """DEM time step [s]: ``safety`` times the Rayleigh time of the smallest grain.

    Examples
    --------
    >>> f"{time_step(1.15e-3, 63e6, 0.2, 2500.0):.3e}"
    '7.756e-06'
    """
    s = positive("safety", safety)
    if s > 1.0:
        raise InputError(f"the time-step safety factor must be at most 1 (of the Rayleigh time), got {s}",
                         field="safety", value=s)
    return s * rayleigh_time(radius, E, nu, density)
