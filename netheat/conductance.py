"""The modified Batchelor-O'Brien unit conductance, (M1)-(M23) of model.md, vectorised over units.

Per unit: geometry -> L_f (M11-M14) -> Kn, k_g', lambda (M8-M10) -> H_cont (M15-M19) -> alpha(lambda),
R_cyl (M20-M21) -> G = 1 / R_total (M23). All lengths in m, conductivities in W/m/K, conductances in W/K.
The 'bob-sphere' model (model.md section 14, (M32)-(M37)) keeps H_cont and replaces the cylinders by a grain bulk
resistance that tends to the finite-sphere constriction in vacuum; its two small tables come from the unit FE
(validation/contact_model_table.py) and are stored here, so no FE package is needed at run time.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ._util import choice
from .errors import InputError
from .hertz import reduced_modulus
from .materials import Gas, Mixture, Solid

#: Range of lambda over which the alpha fit (M21) was calibrated by FE (paper Sec. 2.4).
ALPHA_LAMBDA_RANGE = (4.0, 1e6)
#: Regime thresholds of (M16) (xi) and (M19) (beta).
XI_LOW, XI_HIGH = 0.01, 100.0
BETA_LOW, BETA_HIGH = 1.0, 100.0



class AlphaRangeWarning(UserWarning):
    """lambda lies outside the calibrated range of the alpha fit (M21); the documented clamp was applied."""


# ---------------------------------------------------------------------------------------------- gas
def accommodation(m_s: float, m_g: float):
    """(M9) [2-4] Goodman accommodation a_T = 2.4 m_r/(1 + m_r)^2 and beta_T = (2 - a_T)/a_T, m_r = m_s/m_g.

    Molar masses in any one unit (only the ratio enters).

    Examples
    --------
    >>> a, b = accommodation(60.08, 4.0)
    >>> round(a, 6), round(b, 4)
    (0.140461, 13.2388)
    """
    m_r = m_s / m_g
    a_T = 2.4 * m_r / (1.0 + m_r) ** 2
    return a_T, (2.0 - a_T) / a_T


def _mean_gap_term(r_k, r_eff, r_cont):
    """Per-grain L_f term r_k[(t_e - t_c) - (sin t_e - sin t_c)]/(t_e - t_c), t_e = asin(r_eff/r_k),
    t_c = asin(r_cont/r_k) (model.md section 4) [m]. r_k = inf (a wall) contributes 0.

    Computed on whole arrays, without masks (a wall gives 0/0, replaced by 0): the masked copies cost ~5x the time
    of the arithmetic on a first call, most of it faulting in fresh memory (benchmarks/petsc_scaling.md).
    """
    r_k = np.asarray(r_k, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        se = np.minimum(r_eff / r_k, 1.0)
        sc = np.minimum(r_cont / r_k, se)
        span = np.arcsin(se) - np.arcsin(sc)
        val = r_k * (span - (se - sc)) / span
    # A contact disc as wide as the outer radius leaves no gas region: L_f -> 0.
    return np.where((span > 0) & np.isfinite(r_k), val, 0.0)


def feature_length(r_i, r_j, r_eff, r_cont, gap, wall_includes_h: bool = True):
    """(M11)-(M14) [2-6]-[2-9] feature length L_f of the interstitial gas [m].

    Separated units (r_cont = 0): L_f = h + sum_k term_k; contacting: sum_k term_k with t_c > 0. A wall
    (r_j = inf) contributes nothing, so grain-wall units reduce to (M13)/(M14): L_f = h + r_i(1 - 2/pi), etc.
    ``wall_includes_h=False`` drops the h of (M13) (model.md U4).

    Examples
    --------
    >>> float(feature_length(1.15e-3, 1.15e-3, 1.15e-3, 0.0, 1e-6))  # model.md section 11, case A
    0.000836774...
    """
    h = np.maximum(np.asarray(gap, dtype=np.float64), 0.0)
    L = _mean_gap_term(r_i, r_eff, r_cont) + _mean_gap_term(r_j, r_eff, r_cont)
    if not wall_includes_h:
        h = np.where(np.isfinite(np.asarray(r_j)), h, 0.0)
    return L + h


def knudsen(mean_free_path: float, L_f):
    """(M10) [2-5] Kn = MFP / L_f; infinite in vacuum or for L_f = 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.asarray(L_f) > 0, mean_free_path / np.asarray(L_f, dtype=np.float64), np.inf)


def smoluchowski_conductivity(k_g: float, beta_T: float, Kn):
    """(M8) [2-3] k_g' = k_g / (1 + 2 beta_T Kn) [W/m/K]; 0 for Kn = inf (vacuum).

    Examples
    --------
    >>> round(float(smoluchowski_conductivity(0.151996, 13.2388, 2.4102e-4)), 6)
    0.151032
    """
    Kn = np.asarray(Kn, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(Kn), k_g / (1.0 + 2.0 * beta_T * Kn), 0.0)


# ---------------------------------------------------------------------------------------------- BOB
def bob_separated(k_g, lam, r_ij, h):
    """(M15)-(M16) [2-1] H_cont of a separated unit [W/K].

    xi = lambda^2 h / r_ij; H = pi k_g r_ij ln(lambda^2) for xi < 0.01, pi k_g r_ij ln(1 + r_ij/h) for xi > 100,
    the smaller of the two otherwise (r := r_ij, U10). h = 0 gives ln(lambda^2). k_g = 0 (vacuum) gives 0.

    Examples
    --------
    >>> float(bob_separated(0.151032, 7.94535, 1.15e-3, 1e-6))  # model.md section 11, case A
    0.0022618...
    """
    k_g, lam, r_ij, h = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (k_g, lam, r_ij, h)))
    gas = k_g > 0
    every = bool(gas.all())
    kg, lm, r, hh = (k_g, lam, r_ij, h) if every else (k_g[gas], lam[gas], r_ij[gas], h[gas])
    ln_l2 = 2.0 * np.log(lm)
    with np.errstate(divide="ignore"):
        ln_gap = np.where(hh > 0, np.log1p(r / np.where(hh > 0, hh, 1.0)), np.inf)
    xi = lm ** 2 * hh / r
    val = np.where(xi < XI_LOW, ln_l2, np.where(xi > XI_HIGH, ln_gap, np.minimum(ln_l2, ln_gap)))
    if every:
        return np.pi * kg * r * val
    out = np.zeros(k_g.shape)
    out[gas] = np.pi * kg * r * val
    return out


def _h_small(k_g, lam, r_ij, beta):
    """(M18) pi k_g r_ij [ln lambda^2 + 0.22 beta^2 - 0.05 beta^2]."""
    return np.pi * k_g * r_ij * (2.0 * np.log(lam) + 0.17 * beta ** 2)


def _hs_small(k_g, r_ij, beta):
    """(M18) the solid-contact term pi k_g r_ij 0.22 beta^2 of H_small [W/K]."""
    return np.pi * k_g * r_ij * 0.22 * beta ** 2


def _h_large(k_s, k_g, r_ij, r_cont):
    """(M18) pi k_g r_ij [ln lambda^2 + 2 beta/pi - 2 ln beta] = 2 k_s r_cont + 2 pi k_g r_ij ln(r_ij/r_cont).

    The second form is the same algebra and stays finite in vacuum (k_g = 0, lambda = inf)."""
    return 2.0 * k_s * r_cont + 2.0 * np.pi * k_g * r_ij * np.log(r_ij / r_cont)


def bob_contact(k_s, k_g, lam, r_ij, r_cont):
    """(M17)-(M19) [2-2] H_cont of a contacting unit [W/K].

    beta = lambda r_cont / r_ij; H_small below beta = 1, H_large above beta = 100, and between them the
    straight line in beta from H_small(1) to H_large(100) (not a blend of both formulas at the current beta).

    Examples
    --------
    >>> round(float(bob_contact(1.2, 0.151057, 7.94401, 1.15e-3, 50e-6)), 7)  # model.md section 11, case B
    0.0022731
    """
    k_s, k_g, lam, r_ij, r_cont = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (k_s, k_g, lam, r_ij, r_cont)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        beta = np.where(k_g > 0, lam * r_cont / r_ij, np.inf)
    out = np.empty(k_s.shape)
    lo = beta < BETA_LOW
    hi = beta > BETA_HIGH
    mid = ~(lo | hi)
    out[lo] = _h_small(k_g[lo], lam[lo], r_ij[lo], beta[lo])
    out[hi] = _h_large(k_s[hi], k_g[hi], r_ij[hi], r_cont[hi])
    if np.any(mid):
        kg, lm, r, ks = k_g[mid], lam[mid], r_ij[mid], k_s[mid]
        h1 = _h_small(kg, lm, r, 1.0)
        # H_large(beta = 100) at this unit's lambda: r_cont = 100 r_ij / lambda.
        h100 = _h_large(ks, kg, r, BETA_HIGH * r / lm)
        out[mid] = h1 + (beta[mid] - BETA_LOW) * (h100 - h1) / (BETA_HIGH - BETA_LOW)
    return out


def bob_contact_parts(k_s, k_g, lam, r_ij, r_cont):
    """(M17)-(M19) H_cont of contacting units and its solid-contact term together [W/K]: what
    :func:`bob_contact` and :func:`bob_contact_solid_part` give, with beta and its ranges worked out once.

    Examples
    --------
    >>> H, Hs = bob_contact_parts(1.2, 0.151057, 7.94401, 1.15e-3, 50e-6)  # model.md section 11, case B
    >>> round(float(H), 7), bool(0 < Hs < H)
    (0.0022731, True)
    """
    k_s, k_g, lam, r_ij, r_cont = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (k_s, k_g, lam, r_ij, r_cont)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        beta = np.where(k_g > 0, lam * r_cont / r_ij, np.inf)
    lo = beta < BETA_LOW
    if lo.all():  # the common case in a gas: no gathers
        return _h_small(k_g, lam, r_ij, beta), _hs_small(k_g, r_ij, beta)
    H = np.empty(k_s.shape)
    Hs = np.empty(k_s.shape)
    hi = beta > BETA_HIGH
    mid = ~(lo | hi)
    kg, r = k_g[lo], r_ij[lo]
    H[lo] = _h_small(kg, lam[lo], r, beta[lo])
    Hs[lo] = _hs_small(kg, r, beta[lo])
    H[hi] = _h_large(k_s[hi], k_g[hi], r_ij[hi], r_cont[hi])
    Hs[hi] = 2.0 * k_s[hi] * r_cont[hi]
    if np.any(mid):
        kg, lm, r, ks, bm = k_g[mid], lam[mid], r_ij[mid], k_s[mid], beta[mid]
        h1 = _h_small(kg, lm, r, 1.0)
        h100 = _h_large(ks, kg, r, BETA_HIGH * r / lm)  # H_large(beta = 100): r_cont = 100 r_ij / lambda
        H[mid] = h1 + (bm - BETA_LOW) * (h100 - h1) / (BETA_HIGH - BETA_LOW)
        a1 = _hs_small(kg, r, 1.0)
        a100 = 2.0 * ks * BETA_HIGH * r / lm
        Hs[mid] = a1 + (bm - BETA_LOW) * (a100 - a1) / (BETA_HIGH - BETA_LOW)
    return H, Hs


def bob_contact_solid_part(k_s, k_g, lam, r_ij, r_cont):
    """The solid-contact term of (M18)-(M19): pi k_g r_ij A_c with A_c = 0.22 beta^2 (beta < 1), 2 beta / pi
    (beta > 100, i.e. 2 k_s r_cont) and the same straight line in beta in between [W/K].

    In the Cheng-Yu-Zulli form H = pi k_g r_ij (A_g + A_c + dA_g) of (M18), A_c is the contact term; the rest,
    A_g + dA_g, is gas conduction through the gap around the contact disc. In vacuum it is all of H.

    Examples
    --------
    >>> round(float(bob_contact_solid_part(1.2, 1.2e-4, 1e4, 1e-3, 5e-5)), 9)  # beta = 500: 2 k_s r_cont
    0.00012
    """
    k_s, k_g, lam, r_ij, r_cont = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (k_s, k_g, lam, r_ij, r_cont)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        beta = np.where(k_g > 0, lam * r_cont / r_ij, np.inf)
    out = 2.0 * k_s * r_cont  # beta > 100 and vacuum
    lo = beta < BETA_LOW
    out = np.where(lo, np.pi * k_g * r_ij * 0.22 * np.where(lo, beta, 0.0) ** 2, out)
    mid = (beta >= BETA_LOW) & (beta <= BETA_HIGH)
    a1 = np.pi * k_g * r_ij * 0.22
    a100 = 2.0 * k_s * BETA_HIGH * r_ij / np.where(mid, lam, 1.0)
    return np.where(mid, a1 + (beta - BETA_LOW) * (a100 - a1) / (BETA_HIGH - BETA_LOW), out)


# ---------------------------------------------------------------------------------------------- cylinders
def alpha(lam, clamp: bool = True):
    """(M21) [2-14] cylinder-radius ratio alpha = 1.312 lambda^-0.19.

    The fit was calibrated for 4 <= lambda <= 1e6. With ``clamp=True`` (default) the lambda used here is clipped
    to that range and alpha is capped at 1 (a cylinder no wider than the grain): below lambda = 4 the fit would
    exceed 1, and as lambda -> inf (vacuum) it would go to 0 and cut every contact.

    Examples
    --------
    >>> round(float(alpha(120.0)), 4), round(float(alpha(10.0)), 4)
    (0.5283, 0.8471)
    """
    lam = np.asarray(lam, dtype=np.float64)
    if clamp:
        lam = np.clip(lam, *ALPHA_LAMBDA_RANGE)
        return np.minimum(1.312 * lam ** -0.19, 1.0)
    with np.errstate(divide="ignore"):
        return 1.312 * lam ** -0.19


def cylinder_resistance(r_k, k_s, alpha_, r_eff):
    """(M20) [2-10] R_cyl,k = r_k / (k_s pi (alpha r_eff)^2) [K/W]; 0 for a wall (r_k = inf, isothermal).

    Examples
    --------
    >>> round(float(cylinder_resistance(1.15e-3, 1.2, 0.88494, 1.15e-3)), 2)  # model.md section 11, case A
    294.54
    """
    r_k = np.asarray(r_k, dtype=np.float64)
    fin = np.isfinite(r_k)
    with np.errstate(invalid="ignore", divide="ignore"):
        den = (k_s * np.pi) * (alpha_ * r_eff) ** 2
        if fin.all():
            return r_k / den
        return np.where(fin, np.where(fin, r_k, 0.0) / den, 0.0)


# ---------------------------------------------------------------------------------------------- model
@dataclass(frozen=True)
class ContactModel:
    """What conducts in a unit, and how.

    Parameters
    ----------
    solid : Solid
    gas : Gas
    model : {'bob', 'contact-radius', 'bob-sphere'}
        'bob': the paper's modified BOB unit (M1-M23). 'contact-radius': LAMMPS's ``heat radius`` model,
        G = 2 k_s r_cont for contacting units and nothing else (no gas, no cylinders), for cross-checks.
        'bob-sphere': the paper's H_cont with the grain bulk resistance of model.md section 14 (M32)-(M37),
        which tends to the finite-sphere constriction in vacuum.
    smoluchowski : bool
        Use k_g' (M8); False sets k_g' = k_g (the paper's Fig. 12 "Smoluchowski off").
    cylinders : bool
        Include the cylindrical resistors R_cyl (M20).
    gas_terms : bool
        Include gas conduction in H_cont; False keeps only the solid contact 2 k_s r_cont.
    alpha_clamp : bool
        Clamp lambda in alpha to the calibrated range (see :func:`alpha`).
    wall_includes_h : bool
        Keep h in the grain-wall L_f (M13) (model.md U4).
    contact_radius_scale : float
        Factor on every r_cont, e.g. (E*_sim/E*_real)^(1/3) for a packing made at a softened modulus.
    accommodation : float, optional
        Thermal accommodation coefficient a_T of the gas on the solid, 0 < a_T <= 1; default None: the paper's
        Goodman form (M9) from the molar masses. For a measured value (e.g. a sensitivity study).
    radiation : bool
        Add thermal radiation between grains (and between grains and the thermal walls) as network links in
        parallel with the units (model.md section 15, (M38)-(M41)); needs the solid's emissivity. Off by
        default: the paper's model neglects radiation.
    wall_emissivity : float, optional
        Emissivity of the hot and cold walls for the radiation term (default: 1, black walls).
    sim_modulus : (E, nu), optional
        The modulus the packing's overlaps belong to (a softened LAMMPS packing's E_sim, nu_sim). With a
        :class:`~netheat.materials.Mixture` each pair's contact radius is scaled by (E*_sim / E*_pair)^(1/3)
        (Hertz at the same force, (M42)); for one solid the pipeline folds that factor into
        ``contact_radius_scale`` instead.

    Examples
    --------
    >>> import netheat as nh
    >>> ContactModel(nh.materials.GLASS, nh.Gas.helium(1e5, 300.0)).describe()
    'bob (Smoluchowski on, cylinders on, gas on) glass in helium at 1e+05 Pa, 300 K'
    """

    solid: Solid
    gas: Gas
    model: str = "bob"
    smoluchowski: bool = True
    cylinders: bool = True
    gas_terms: bool = True
    alpha_clamp: bool = True
    wall_includes_h: bool = True
    contact_radius_scale: float = 1.0
    accommodation: float | None = None
    radiation: bool = False
    wall_emissivity: float | None = None
    sim_modulus: tuple | None = None

    def __post_init__(self):
        choice("model", self.model, tuple(CONTACT_MODELS))
        if not isinstance(self.solid, (Solid, Mixture)):
            raise InputError(f"solid must be a netheat.Solid or a netheat.materials.Mixture, got {self.solid!r}",
                             field="solid", value=repr(self.solid))
        if self.radiation:
            solids = self.solid.solids if isinstance(self.solid, Mixture) else (self.solid,)
            none = [s.name for s in solids if s.emissivity is None]
            if none:
                raise InputError(f"radiation needs the emissivity of every solid; {', '.join(none)} has none (give "
                                 "it, e.g. --solid li4sio4,eps=0.8 or Solid(..., emissivity=0.8))", field="emissivity",
                                 value=None)
        if self.wall_emissivity is not None:
            e = self.wall_emissivity
            if isinstance(e, bool) or not isinstance(e, (int, float, np.floating)) or not 0.0 <= float(e) <= 1.0:
                raise InputError(f"wall_emissivity must be a number in [0, 1], got {e!r}", field="wall_emissivity",
                                 value=e)
        if self.sim_modulus is not None:
            try:
                E, nu = (float(v) for v in self.sim_modulus)
            except (TypeError, ValueError):
                raise InputError(f"sim_modulus must be (E [Pa], nu), got {self.sim_modulus!r}", field="sim_modulus",
                                 value=repr(self.sim_modulus)) from None
            if not (np.isfinite(E) and E > 0 and -1.0 < nu < 0.5):
                raise InputError(f"sim_modulus must be (E > 0 [Pa], -1 < nu < 0.5), got {self.sim_modulus!r}",
                                 field="sim_modulus", value=repr(self.sim_modulus))
            object.__setattr__(self, "sim_modulus", (E, nu))
        s = float(self.contact_radius_scale)
        if not (np.isfinite(s) and s > 0):
            raise InputError(f"contact_radius_scale must be positive, got {s}", field="contact_radius_scale",
                             value=s)
        if self.accommodation is not None:
            a = self.accommodation
            if isinstance(a, bool) or not isinstance(a, (int, float, np.floating)) or not 0.0 < float(a) <= 1.0:
                raise InputError(f"accommodation must be a number in (0, 1], got {a!r}", field="accommodation",
                                 value=a)

    def beta_T(self, solid: Solid | None = None) -> float:
        """(M9) beta_T = (2 - a_T) / a_T of this model: from ``accommodation`` if set, else Goodman's form for
        ``solid`` (default: the model's one solid)."""
        if self.accommodation is not None:
            a = float(self.accommodation)
            return (2.0 - a) / a
        solid = self.solid if solid is None else solid
        if isinstance(solid, Mixture):
            raise InputError("beta_T of a mixture differs by solid: pass solid=mixture[type]", field="solid",
                             value=solid.name)
        return accommodation(solid.molar_mass, self.gas.molar_mass)[1]

    @property
    def is_mixture(self) -> bool:
        return isinstance(self.solid, Mixture)

    def describe(self) -> str:
        return CONTACT_MODELS[self.model].describe(self)

    def replace(self, **kw) -> "ContactModel":
        return replace(self, **kw)


@dataclass(frozen=True, eq=False)
class Conductances:
    """Per-unit conductance G [W/K] and its parts (arrays over units)."""

    G: np.ndarray
    H_cont: np.ndarray
    R_cyl_i: np.ndarray
    R_cyl_j: np.ndarray
    H_solid: np.ndarray  # the solid-contact term pi k_g r_ij A_c of H_cont (bob_contact_solid_part); 0 for gaps
    L_f: np.ndarray
    Kn: np.ndarray
    k_gas: np.ndarray
    lam: np.ndarray
    alpha: np.ndarray
    r_cont: np.ndarray
    model: ContactModel = field(repr=False)
    n_alpha_clamped: int = 0
    G_radiation: np.ndarray | None = None  # the radiation part of G per unit (M41); None without radiation
    radiation: object = field(default=None, repr=False)  # the RadiationLinks it came from


def conductances(units, model: ContactModel) -> Conductances:
    """G of every unit from the model's entry in :data:`CONTACT_MODELS` ((M23) for 'bob').

    Examples
    --------
    >>> import netheat as nh
    >>> from netheat.contact_units import find_units
    >>> u = find_units(nh.gallery.chain(2, 1.15e-3, gap=1e-6, wall_gap=1e-6))
    >>> c = conductances(u, ContactModel(nh.materials.GLASS, nh.Gas.helium(1e5, 300.0)))
    >>> [f"{g:.4e}" for g in c.G]   # model.md section 11: cases A (grain-grain) and C (grain-wall)
    ['9.6974e-04', '1.9341e-03', '1.9341e-03']
    """
    return CONTACT_MODELS[model.model].conductances(units, model)


def contact_radius_conductances(units, model: ContactModel) -> Conductances:
    """LAMMPS's ``heat radius`` model: G = 2 k_s r_cont for contacting units [W/K], nothing else (no gas, no
    cylinders); for cross-checks against LAMMPS's own transient conduction.

    Examples
    --------
    >>> import netheat as nh
    >>> from netheat.contact_units import find_units
    >>> u = find_units(nh.gallery.chain(2, 1e-3, gap=-1e-7))
    >>> cm = ContactModel(nh.materials.GLASS, nh.Gas.helium(), model="contact-radius")
    >>> bool(np.allclose(contact_radius_conductances(u, cm).G, 2 * 1.2 * u.r_cont))
    True
    """
    k_s = unit_solid_k(units, model)[2]
    r_cont = units.r_cont * unit_radius_scale(units, model)[1]
    contact = units.overlap > 0
    M = units.n_units
    G = np.where(contact, 2.0 * k_s * r_cont, 0.0)
    z = np.zeros(M)
    return Conductances(G, G.copy(), z, z.copy(), G.copy(), z.copy(), np.full(M, np.inf), z.copy(),
                        np.full(M, np.inf), np.ones(M), r_cont, model)


# ---------------------------------------------------------------------------------------------- solids per unit
def _unit_types(units, mix: Mixture):
    """Index into ``mix.solids`` of the two sides of every unit (a wall unit: the grain's own solid twice)."""
    if units.grain_types is None:
        raise InputError("these units carry no grain types; a Mixture needs find_units of a Packing",
                         field="solid", value=mix.name)
    t = np.asarray(units.grain_types, dtype=np.int64)
    table = mix.type_table(int(t.max()) if t.size else 0)
    g = table[t]
    if np.any(g < 0):
        mix.check_types(t)
    gi = g[units.i]
    gj = np.where(units.j >= 0, g[np.maximum(units.j, 0)], gi)
    return gi, gj


def unit_solid_k(units, model: ContactModel):
    """(M43) k_s of the two sides of every unit and of its contact at the scene temperature [W/K/m]:
    (k_i, k_j, k_pair), k_pair = 2 k_i k_j / (k_i + k_j) (the two solids in series in the contact constriction,
    each a half-space: 1/(4 k_i a) + 1/(4 k_j a) = 1/(2 k_pair a)). Scalars for one solid.

    Examples
    --------
    >>> import netheat as nh
    >>> from netheat.contact_units import find_units
    >>> pk = nh.gallery.chain(2, 1e-3, gap=-1e-7, types=[1, 2])
    >>> cm = ContactModel(nh.materials.Mixture({1: nh.materials.GLASS, 2: nh.materials.STEEL304}), nh.Gas.helium())
    >>> k_i, k_j, k_pair = unit_solid_k(find_units(pk), cm)
    >>> round(float(k_pair[0]), 4)   # 2 * 1.2 * 16.2 / 17.4
    2.2345
    """
    T = model.gas.temperature
    if not isinstance(model.solid, Mixture):
        k = model.solid.at(T).k
        return k, k, k
    ks = np.array([s.at(T).k for s in model.solid.solids])
    gi, gj = _unit_types(units, model.solid)
    k_i, k_j = ks[gi], ks[gj]
    return k_i, k_j, 2.0 * k_i * k_j / (k_i + k_j)


def grain_solid_k(model: ContactModel, types):
    """k_s of every grain at the scene temperature [W/m/K]: a scalar for one solid, per grain for a Mixture."""
    T = model.gas.temperature
    if not isinstance(model.solid, Mixture):
        return model.solid.at(T).k
    t = np.asarray(types, dtype=np.int64)
    model.solid.check_types(t)
    ks = np.array([s.at(T).k for s in model.solid.solids])
    return ks[model.solid.type_table(int(t.max()))[t]]


def unit_beta_T(units, model: ContactModel):
    """(M44) the Smoluchowski jump coefficient of a unit's gap: the mean (beta_T,i + beta_T,j) / 2 of its two
    surfaces, so that k_g' = k_g / (1 + (beta_T,i + beta_T,j) Kn) (M8); a scalar for one solid."""
    if not isinstance(model.solid, Mixture):
        return model.beta_T()
    b = np.array([model.beta_T(s) for s in model.solid.solids])
    gi, gj = _unit_types(units, model.solid)
    return 0.5 * (b[gi] + b[gj])


def unit_radius_scale(units, model: ContactModel):
    """(M42) the factor on every unit's contact radius and a key for caches: ``contact_radius_scale`` times,
    with ``sim_modulus`` set, the Hertz factor (E*_sim / E*_pair)^(1/3) of each pair's real reduced modulus."""
    extra = float(model.contact_radius_scale)
    if model.sim_modulus is None:
        return extra, extra
    E_s, nu_s = model.sim_modulus
    star_sim = reduced_modulus(E_s, nu_s)
    solids = model.solid.solids if isinstance(model.solid, Mixture) else (model.solid,)
    table = np.array([[(star_sim / reduced_modulus(a.E, a.nu, b.E, b.nu)) ** (1.0 / 3.0) for b in solids]
                      for a in solids]) * extra
    key = (extra, model.sim_modulus, model.solid)
    if isinstance(model.solid, Mixture):
        gi, gj = _unit_types(units, model.solid)
        return key, table[gi, gj]
    return key, float(table[0, 0])


def _feature_length_of(units, model: ContactModel, r_cont, contact, gap):
    """L_f of every unit (M11)-(M14): geometry only, so it is kept on the units for the next condition of a
    sweep (same contact-radius scale and wall rule)."""
    cache = units.__dict__.setdefault("_feature_length", {})
    key = (unit_radius_scale(units, model)[0], bool(model.wall_includes_h))
    if key not in cache:
        L_f = feature_length(units.r_i, units.r_j, units.r_eff, np.where(contact, r_cont, 0.0), gap,
                             model.wall_includes_h)
        L_f.setflags(write=False)
        cache[key] = L_f
    return cache[key]


def _bob_geometry(units, scale, key=None) -> dict:
    """The geometry-only inputs of the BOB unit for a contact-radius scale: r_cont, the contact mask, h >= 0, the
    indices of contacting and separated units and their r_ij, h and r_cont. Kept on the units (like L_f), so
    each condition of a sweep only recomputes what the gas and temperature change."""
    cache = units.__dict__.setdefault("_bob_geometry", {})
    key = float(scale) if key is None else key
    if key not in cache:
        r_cont = units.r_cont * scale
        contact = units.overlap > 0
        gap = np.maximum(units.gap, 0.0)
        con, sep = np.flatnonzero(contact), np.flatnonzero(~contact)
        geo = dict(r_cont=r_cont, contact=contact, gap=gap, con=con, sep=sep, r_ij_con=units.r_ij[con],
                   r_cont_con=r_cont[con], r_ij_sep=units.r_ij[sep], gap_sep=gap[sep])
        for v in geo.values():
            v.setflags(write=False)
        cache[key] = geo
    return cache[key]


def bob_conductances(units, model: ContactModel) -> Conductances:
    """The paper's modified BOB unit (M1)-(M23): 1/G = 1/H_cont + R_cyl,i + R_cyl,j [W/K].

    Examples
    --------
    >>> import netheat as nh
    >>> from netheat.contact_units import find_units
    >>> u = find_units(nh.gallery.chain(2, 1.15e-3, gap=1e-6, wall_gap=1e-6))
    >>> c = bob_conductances(u, ContactModel(nh.materials.GLASS, nh.Gas.helium(1e5, 300.0)))
    >>> f"{c.G[0]:.4e}"
    '9.6974e-04'
    """
    k_i, k_j, k_s = unit_solid_k(units, model)  # scalars for one solid; per unit for a Mixture (M43)
    key, scale = unit_radius_scale(units, model)
    geo = _bob_geometry(units, scale, key)
    r_cont, contact, gap, con, sep = geo["r_cont"], geo["contact"], geo["gap"], geo["con"], geo["sep"]
    M = units.n_units
    mixed = np.ndim(k_s) > 0

    L_f, Kn, k_g, lam = _gas_state(units, model, k_s, r_cont, contact, gap)

    # The separated and the contacting units are gathered by index (cached with the geometry for a sweep).
    H = np.empty(M)
    H[sep] = bob_separated(k_g[sep], lam[sep], geo["r_ij_sep"], geo["gap_sep"])
    H_solid = np.zeros(M)
    H[con], H_solid[con] = bob_contact_parts(k_s[con] if mixed else k_s, k_g[con], lam[con], geo["r_ij_con"],
                                             geo["r_cont_con"])

    outside = (lam < ALPHA_LAMBDA_RANGE[0]) | (lam > ALPHA_LAMBDA_RANGE[1])
    n_out = int(np.count_nonzero(outside & (H > 0))) if outside.any() else 0
    if model.cylinders:
        a = alpha(lam, clamp=model.alpha_clamp)
        if n_out and model.alpha_clamp:
            warnings.warn(f"{n_out} of {M} units have lambda outside the alpha fit's calibrated range "
                          f"[{ALPHA_LAMBDA_RANGE[0]:g}, {ALPHA_LAMBDA_RANGE[1]:g}] (lambda from {lam.min():.3g} to "
                          f"{lam.max():.3g}); alpha uses lambda clipped to that range, capped at 1",
                          AlphaRangeWarning, stacklevel=2)
        if mixed:  # each cylinder in its own solid, alpha of its own lambda_k = k_k / k_g' (M45)
            with np.errstate(divide="ignore"):
                a_i = alpha(np.where(k_g > 0, k_i / np.where(k_g > 0, k_g, 1.0), np.inf), clamp=model.alpha_clamp)
                a_j = alpha(np.where(k_g > 0, k_j / np.where(k_g > 0, k_g, 1.0), np.inf), clamp=model.alpha_clamp)
            R_i = cylinder_resistance(units.r_i, k_i, a_i, units.r_eff)
            R_j = cylinder_resistance(units.r_j, k_j, a_j, units.r_eff)
        else:
            R_i = cylinder_resistance(units.r_i, k_s, a, units.r_eff)
            R_j = cylinder_resistance(units.r_j, k_s, a, units.r_eff)
    else:
        a = np.full(M, np.nan)
        R_i = np.zeros(M)
        R_j = np.zeros(M)
    # (M23) G = 1 / (1/H + R_i + R_j); H = 0 (a vacuum gap) gives 1/inf = 0 exactly.
    with np.errstate(divide="ignore"):
        G = 1.0 / H
        G += R_i
        G += R_j
        np.divide(1.0, G, out=G)
    return Conductances(G, H, R_i, R_j, H_solid, L_f, Kn, k_g, lam, a, r_cont, model, n_out)


# ---------------------------------------------------------------------------------------------- bob-sphere
#: (M33) c(a/r) of the finite-sphere constriction k_s r R_s = ln(r/a)/(4 pi) + c, from the vacuum unit FE:
#: (a/r, c) pairs made by ``OMP_NUM_THREADS=1 python validation/contact_model_table.py`` (its JSON holds the
#: FE values with their uncertainties and fresh check points; that script checks this copy).
SPHERE_C_TABLE = ((0.01, -0.00209), (0.02, -0.00266), (0.05, -0.00381), (0.1, -0.00723), (0.2, -0.01505),
                  (0.3, -0.02389), (0.5, -0.04585))
#: (M34) alpha_g(lambda) of the gas path: [2-13] for a unit whose heat the gas carries (beta = 0.1), from the
#: unit FE; (lambda, alpha_g) pairs made by the same command.
SPHERE_ALPHA_G_TABLE = ((4.0, 1.04031), (10.0, 0.85648), (30.0, 0.68336), (100.0, 0.51496), (300.0, 0.38171),
                        (1000.0, 0.26319))


def sphere_bulk_constant(a_over_r):
    """(M33) the constant c(a/r) of the finite-sphere constriction, linear in ln(a/r) between the points of
    :data:`SPHERE_C_TABLE` and held at its end values outside them (dimensionless).

    Examples
    --------
    >>> c = float(sphere_bulk_constant(0.1))
    >>> -0.05 < c < 0.05
    True
    """
    x = np.log(np.asarray(a_over_r, dtype=np.float64))
    t = np.asarray(SPHERE_C_TABLE, dtype=np.float64)
    return np.interp(x, np.log(t[:, 0]), t[:, 1])


def sphere_bulk_resistance(r_k, k_s, r_cont):
    """(M33) finite-sphere constriction: the resistance of grain k between its contact disc of radius r_cont and
    its centre plane, beyond the half-space (Holm) part 1/(4 k_s r_cont) [K/W]:
    R_s,k = [ln(r_k / r_cont) / (4 pi) + c(r_cont / r_k)] / (k_s r_k); 0 for a wall (r_k = inf) and for
    r_cont = 0.

    Examples
    --------
    >>> R = float(sphere_bulk_resistance(1.0, 100.0, 0.01))   # ln(100)/(4 pi) = 0.366, over k_s r = 100
    >>> 0.0030 < R < 0.0040
    True
    """
    r_k, r_cont = np.broadcast_arrays(np.asarray(r_k, dtype=np.float64), np.asarray(r_cont, dtype=np.float64))
    ok = np.isfinite(r_k) & (r_cont > 0)
    rk = np.where(ok, r_k, 1.0)
    a = np.where(ok, np.minimum(r_cont, rk), 1.0)
    val = (np.log(rk / a) / (4.0 * np.pi) + sphere_bulk_constant(a / rk)) / (k_s * rk)
    return np.where(ok, np.maximum(val, 0.0), 0.0)


def sphere_gas_alpha(lam):
    """(M34) alpha_g(lambda) of the gas path's cylinder: ln alpha_g linear in ln lambda between the points of
    :data:`SPHERE_ALPHA_G_TABLE` (unit FE), the power law of the last interval beyond it and the first value below
    it (not capped at 1: the FE gives 1.04 at lambda = 4); for lambda = inf (vacuum: no gas path, the value does
    not enter G) the last table value (dimensionless).

    Examples
    --------
    >>> a = sphere_gas_alpha([10.0, 1e3])
    >>> bool(a[0] > a[1] > 0)
    True
    """
    lam = np.asarray(lam, dtype=np.float64)
    t = np.asarray(SPHERE_ALPHA_G_TABLE, dtype=np.float64)
    xl, yl = np.log(t[:, 0]), np.log(t[:, 1])
    slope = (yl[-1] - yl[-2]) / (xl[-1] - xl[-2])
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.log(np.where(np.isfinite(lam), np.maximum(lam, 1.0), t[-1, 0]))
    y = np.where(x > xl[-1], yl[-1] + slope * (x - xl[-1]), np.interp(x, xl, yl))
    return np.exp(y)


def _gas_state(units, model: ContactModel, k_s, r_cont, contact, gap):
    """L_f, Kn, k_g' and lambda of every unit, (M8)-(M14): the gas state both BOB models share."""
    gas = model.gas
    M = units.n_units
    L_f = _feature_length_of(units, model, r_cont, contact, gap)
    if not model.gas_terms or gas.is_vacuum:
        k_g = np.zeros(M)
        Kn = np.full(M, np.inf)
    elif model.smoluchowski:
        beta_T = unit_beta_T(units, model)
        Kn = knudsen(gas.mean_free_path, L_f)
        k_g = smoluchowski_conductivity(gas.k, beta_T, Kn)
    else:
        Kn = knudsen(gas.mean_free_path, L_f)
        k_g = np.full(M, gas.k)
    with np.errstate(divide="ignore"):
        lam = np.where(k_g > 0, k_s / np.where(k_g > 0, k_g, 1.0), np.inf)
    if M and float(lam.min()) < 1.0:
        ks = float(np.min(k_s))
        raise InputError(f"lambda = k_s / k_g' = {float(lam.min()):.4g} < 1 (k_s = {ks:g} W/m/K, k_g = {gas.k:g} "
                         "W/m/K): the BOB contact unit (M15)-(M19) assumes a solid that conducts better than the "
                         "gas (H ~ ln lambda^2 turns negative below 1)", field="solid.k", value=ks)
    return L_f, Kn, k_g, lam


def sphere_unit(k_s, k_g, lam, r_i, r_j, r_cont, gap, cylinders: bool = True, k_i=None, k_j=None):
    """(M32)-(M37) unit conductance G of the 'bob-sphere' model [W/K], with its H_cont, H_solid and the two grain
    bulk resistances R_b,i, R_b,j [K/W] and the alpha_g used (arrays over units; r_j = inf is an isothermal
    wall).

    A wall unit is half of the unit of the grain and its mirror image (M32): r_ij -> r_i, h -> 2 h, G doubled.
    H = H_g + H_s from (M15)-(M19) on that pair (M35); R_b,k = (H_g R_cyl,k + H_s R_s,k) / H (M36) with R_cyl,k
    of (M20) at alpha_g (M34) and R_s,k of (M33); 1/G = 1/H_cont + R_b,i + R_b,j (M37). ``k_s`` is the contact's
    conductivity; ``k_i``, ``k_j`` (default ``k_s``) are each grain's own, for its bulk resistance and its
    alpha_g(k_k / k_g') (a pair of two solids, (M43)-(M45)).

    Examples
    --------
    >>> G, H, Hs, Ri, Rj, a_g = sphere_unit(100.0, 0.0, np.inf, 1.0, 1.0, 0.01, 0.0)   # vacuum, a = 0.01 r
    >>> round(float(G / (2 * 100.0 * 0.01)), 3)   # the unit FE: 0.9856 of Holm's 2 k_s a
    0.986
    """
    mixed = k_i is not None or k_j is not None
    k_i = k_s if k_i is None else k_i
    k_j = k_s if k_j is None else k_j
    k_s, k_g, lam, r_i, r_j, r_cont, gap, k_i, k_j = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (k_s, k_g, lam, r_i, r_j, r_cont, gap, k_i, k_j)))
    wall = ~np.isfinite(r_j)
    r_m = np.where(wall, r_i, r_j)                      # the mirror grain of a wall unit (M32)
    r_pair = 2.0 * r_i * r_m / (r_i + r_m)
    h_pair = np.where(wall, 2.0, 1.0) * np.maximum(gap, 0.0)
    contact = r_cont > 0
    H = np.zeros(k_s.shape)
    Hs = np.zeros(k_s.shape)
    sep = ~contact
    H[sep] = bob_separated(k_g[sep], lam[sep], r_pair[sep], h_pair[sep])
    if np.any(contact):
        H[contact], Hs[contact] = bob_contact_parts(k_s[contact], k_g[contact], lam[contact], r_pair[contact],
                                                    r_cont[contact])
    Hg = H - Hs
    if cylinders:
        a_g = sphere_gas_alpha(lam)
        r_eff = np.minimum(r_i, r_m)
        if mixed:
            with np.errstate(divide="ignore"):
                a_i = sphere_gas_alpha(np.where(k_g > 0, k_i / np.where(k_g > 0, k_g, 1.0), np.inf))
                a_m = sphere_gas_alpha(np.where(k_g > 0, k_j / np.where(k_g > 0, k_g, 1.0), np.inf))
        else:
            a_i = a_m = a_g
        Rc_i = cylinder_resistance(r_i, k_i, a_i, r_eff)
        Rc_m = cylinder_resistance(r_m, k_j, a_m, r_eff)
        Rs_i = sphere_bulk_resistance(r_i, k_i, r_cont)
        Rs_m = sphere_bulk_resistance(r_m, k_j, r_cont)
        with np.errstate(invalid="ignore", divide="ignore"):
            w = np.where(H > 0, Hs / np.where(H > 0, H, 1.0), 0.0)
        R_i = (1.0 - w) * Rc_i + w * Rs_i
        R_m = (1.0 - w) * Rc_m + w * Rs_m
    else:
        a_g = np.full(k_s.shape, np.nan)
        R_i = np.zeros(k_s.shape)
        R_m = np.zeros(k_s.shape)
    with np.errstate(divide="ignore"):
        R_pair = np.where(H > 0, 1.0 / np.where(H > 0, H, 1.0) + R_i + R_m, np.inf)
        G = np.where(np.isfinite(R_pair), np.where(wall, 2.0, 1.0) / R_pair, 0.0)
    f = np.where(wall, 2.0, 1.0)
    # as one unit: 1/G = 1/H_cont + R_b,i + R_b,j, with H_cont = f H_pair and (wall) R_b,j = 0
    return G, f * H, f * Hs, R_i, np.where(wall, 0.0, R_m), a_g


def sphere_conductances(units, model: ContactModel) -> Conductances:
    """The 'bob-sphere' unit (model.md section 14, (M32)-(M37)): the paper's H_cont (M15)-(M19) split into its gas
    and solid-contact parts, in series with a grain bulk resistance that is the heat-weighted mean of the gas
    path's cylinder (alpha_g from the unit FE, (M34)) and the finite-sphere constriction of the contact (M33);
    grain-wall units as half of the grain and its mirror image [W/K].

    Examples
    --------
    >>> import netheat as nh
    >>> from netheat.contact_units import find_units
    >>> u = find_units(nh.gallery.chain(2, 1.15e-3, gap=1e-6, wall_gap=1e-6))
    >>> cm = ContactModel(nh.materials.GLASS, nh.Gas.helium(1e5, 300.0), model="bob-sphere")
    >>> c = sphere_conductances(u, cm)
    >>> bool(np.allclose(1 / c.G, 1 / c.H_cont + c.R_cyl_i + c.R_cyl_j))
    True
    """
    k_i, k_j, k_s = unit_solid_k(units, model)
    r_cont = units.r_cont * unit_radius_scale(units, model)[1]
    contact = units.overlap > 0
    gap = np.maximum(units.gap, 0.0)
    L_f, Kn, k_g, lam = _gas_state(units, model, k_s, r_cont, contact, gap)
    G, H, Hs, R_i, R_j, a_g = sphere_unit(k_s, k_g, lam, units.r_i, units.r_j, np.where(contact, r_cont, 0.0), gap,
                                          cylinders=model.cylinders, k_i=k_i, k_j=k_j)
    # n_alpha_clamped = 0: nothing is clamped; alpha_g is extended beyond its table (M34), where its cylinder
    # vanishes against 1/H_cont, and held below lambda = 4
    return Conductances(G, H, R_i, R_j, Hs, L_f, Kn, k_g, lam, a_g, np.where(contact, r_cont, 0.0), model, 0)


def _describe_sphere(m: ContactModel) -> str:
    on = lambda b: "on" if b else "off"  # noqa: E731
    return (f"bob-sphere (Smoluchowski {on(m.smoluchowski)}, grain bulk {on(m.cylinders)}, gas "
            f"{on(m.gas_terms and not m.gas.is_vacuum)}{', radiation on' if m.radiation else ''}) {m.solid.name} in "
            f"{m.gas.name} at "
            f"{m.gas.pressure:.3g} Pa, {m.gas.temperature:.4g} K")


def _describe_bob(m: ContactModel) -> str:
    on = lambda b: "on" if b else "off"  # noqa: E731
    acc = "" if m.accommodation is None else f", a_T {float(m.accommodation):g}"
    acc += ", radiation on" if m.radiation else ""
    return (f"bob (Smoluchowski {on(m.smoluchowski)}, cylinders {on(m.cylinders)}, gas "
            f"{on(m.gas_terms and not m.gas.is_vacuum)}{acc}) {m.solid.name} in {m.gas.name} at "
            f"{m.gas.pressure:.3g} Pa, {m.gas.temperature:.4g} K")


def _describe_contact_radius(m: ContactModel) -> str:
    return f"contact-radius (Q = 2 k_s a dT, no gas{', radiation on' if m.radiation else ''}) {m.solid.name}"


@dataclass(frozen=True)
class ContactModelEntry:
    """A registry entry: conductances(units, model) -> Conductances, describe(model) -> str, and a help line."""

    conductances: Callable
    describe: Callable
    help: str


#: name -> ContactModelEntry; ``ContactModel(model=name)``, the CLI's ``--model`` choices (with 'auto') and
#: :meth:`ContactModel.describe` read it. Adding a model: one function and one entry (docs/extending.md).
CONTACT_MODELS = {
    "bob": ContactModelEntry(bob_conductances, _describe_bob,
                             "the paper's modified Batchelor-O'Brien unit with Smoluchowski gas and cylinders"),
    "contact-radius": ContactModelEntry(contact_radius_conductances, _describe_contact_radius,
                                        "LAMMPS 'heat radius': G = 2 k_s a of contacting units only"),
    "bob-sphere": ContactModelEntry(sphere_conductances, _describe_sphere,
                                    "the paper's H_cont with a grain bulk resistance that tends to the finite-sphere "
                                    "constriction in vacuum (model.md section 14; not the default)"),
}
