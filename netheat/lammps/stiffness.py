"""Softened stiffness: the time step it buys and the real Hertz contact radius it must give back.

A DEM time step is bounded by the Rayleigh time, which scales as E^-1/2; softening E by 1000 makes the paper's
1000-period vibration ~30x cheaper. Contact forces in a quasi-static packing are set by the loads (gravity, the
press), not by E, so the thermal model keeps the force and recovers the real contact radius from Hertz:

    a = (3 F R* / (4 E*))^(1/3)        =>   a_real = a_sim (E*_sim / E*_real)^(1/3)   at the same F.

SI units throughout: Pa, m, N, s.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

#: Fraction of the Rayleigh time used as the time step. 0.2 is inside the 0.1-0.3 range usual for Hertz DEM
#: and kept overlaps and energy well behaved in the tests here.
RAYLEIGH_SAFETY = 0.2


def _pos(name, v):
    v = float(v)
    if not np.isfinite(v) or v <= 0:
        raise InputError(f"{name} must be positive and finite, got {v!r}", field=name, value=v)
    return v


def reduced_modulus(E, nu, E2=None, nu2=None) -> float:
    """Hertz reduced modulus E* [Pa]: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (like grains by default).

    This is the E_eff that LAMMPS ``hertz/material`` uses for a pair and, with the same E and nu, for a wall.

    Examples
    --------
    >>> f"{reduced_modulus(63e9, 0.2):.6g}"
    '3.28125e+10'
    """
    E2 = E if E2 is None else E2
    nu2 = nu if nu2 is None else nu2
    return 1.0 / ((1.0 - nu ** 2) / _pos("E", E) + (1.0 - nu2 ** 2) / _pos("E2", E2))


def contact_radius_scale(E_sim_star, E_real_star) -> float:
    """Factor a_real / a_sim = (E*_sim / E*_real)^(1/3) at the same contact force (Hertz).

    Multiply a contact radius measured in a softened packing (a_sim = sqrt(R* d_sim), (M4)) by this factor.

    Examples
    --------
    >>> round(contact_radius_scale(63e6, 63e9), 6)
    0.1
    """
    return (_pos("E_sim_star", E_sim_star) / _pos("E_real_star", E_real_star)) ** (1.0 / 3.0)


def real_contact_radius(a_sim, E_sim_star, E_real_star):
    """Real Hertz contact radius [m] from one measured at the simulated modulus, at the same force.

    a_real = a_sim (E*_sim / E*_real)^(1/3).

    Examples
    --------
    >>> f"{float(real_contact_radius(1e-4, 63e6, 63e9)):.6g}"
    '1e-05'
    """
    return np.asarray(a_sim, dtype=np.float64) * contact_radius_scale(E_sim_star, E_real_star)


def hertz_contact_radius(force, R_star, E_star):
    """Hertz contact radius a = (3 F R* / (4 E*))^(1/3) [m] for a normal force F [N].

    R* = r_i r_j / (r_i + r_j) [m] (r_i for a flat wall), E* [Pa] from :func:`reduced_modulus`.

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
    r = _pos("radius", radius)
    G = _pos("E", E) / (2.0 * (1.0 + nu))
    return np.pi * r * np.sqrt(_pos("density", density) / G) / (0.1631 * nu + 0.8766)


def time_step(radius, E, nu, density, safety=RAYLEIGH_SAFETY) -> float:
    """DEM time step [s]: ``safety`` times the Rayleigh time of the smallest grain.

    Examples
    --------
    >>> f"{time_step(1.15e-3, 63e6, 0.2, 2500.0):.3e}"
    '7.756e-06'
    """
    s = _pos("safety", safety)
    if s > 1.0:
        raise InputError(f"the time-step safety factor must be at most 1 (of the Rayleigh time), got {s}",
                         field="safety", value=s)
    return s * rayleigh_time(radius, E, nu, density)
