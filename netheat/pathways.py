"""The least model a scene needs: pathway shares, the measured effect of each term, and ``model='auto'``.

Heat shares come from one solution: the heat through each unit, split for contacting units into the
solid-contact term A_c and the gas terms of (M18)-(M19) by their share of H_cont (both are in series with the
same cylinders, so the split holds for the heat too). The effect of a term on keff is measured, never estimated:
the scene is solved again with the term switched off.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .conductance import AlphaRangeWarning, ContactModel
from .errors import InputError

#: Reduced models tried by ``model='auto'``, simplest first: (name, ContactModel options).
REDUCED_MODELS = (
    ("contact-only", {"gas_terms": False}),
    ("no-smoluchowski", {"smoluchowski": False}),
    ("no-cylinders", {"cylinders": False}),
)


def pathway_shares(result) -> dict:
    """Shares of the heat crossing all units (grain-grain and grain-wall) by pathway.

    Returns ``solid_contact``, ``gas_contacting`` (gas around contact discs), ``gas_separated`` (gas across
    gaps); they add up to 1. Also ``wall_units``, the share of that heat that crosses grain-wall units.

    Examples
    --------
    >>> import netheat as nh
    >>> res = nh.effective_conductivity(nh.gallery.chain(3, 1e-3, gap=-1e-7), nh.materials.STEEL304, nh.Gas.air())
    >>> s = pathway_shares(res)
    >>> round(s["solid_contact"] + s["gas_contacting"] + s["gas_separated"], 12)
    1.0
    """
    u, c = result.units, result.conductance
    q = np.abs(result.unit_heat)
    total = float(q.sum())
    if total == 0:
        return {"solid_contact": 0.0, "gas_contacting": 0.0, "gas_separated": 0.0, "wall_units": 0.0}
    con = u.contacting
    with np.errstate(invalid="ignore", divide="ignore"):
        f_solid = np.where(con & (c.H_cont > 0), c.H_solid / np.where(c.H_cont > 0, c.H_cont, 1.0), 0.0)
    solid = float(np.sum(q * f_solid))
    gas_con = float(np.sum(q[con])) - solid
    gas_sep = float(np.sum(q[~con]))
    return {"solid_contact": solid / total, "gas_contacting": gas_con / total, "gas_separated": gas_sep / total,
            "wall_units": float(np.sum(q[u.wall >= 0])) / total}


@dataclass
class Audit:
    """keff of the full model and of each reduced one, with the measured relative change."""

    full: float
    reduced: dict
    shares: dict
    seconds: float
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"keff_full": self.full, "shares": self.shares,
                "reduced": {k: {"keff": v, "relative_change": (v - self.full) / self.full if self.full else None}
                            for k, v in self.reduced.items()},
                "audit_seconds": self.seconds}

    def summary(self) -> str:
        lines = [f"effect of each term on keff (re-solved without it, {self.seconds:.2f} s):"]
        for k, v in self.reduced.items():
            rel = f"{(v - self.full) / self.full:+.2%}" if self.full else "n/a"
            lines.append(f"  {k:16s} keff {v:.6g} W/m/K ({rel} against the full model)")
        return "\n".join(lines)


def _solve_reduced(packing, model: ContactModel, opts: dict, kw: dict):
    """The scene solved with ``model.replace(**opts)``; None where that model leaves no conducting path
    (keff = 0, e.g. point contacts with the gas switched off)."""
    from .analysis import effective_conductivity
    from .errors import SolverError
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AlphaRangeWarning)
        try:
            return effective_conductivity(packing, model.solid, model.gas, model=model.replace(**opts), **kw)
        except SolverError as exc:
            if "no conducting path" in str(exc):
                return None
            raise


def _keff(result):
    return result.keff_inflow if hasattr(result, "heat_inflow") and not hasattr(result, "keff_tensor") \
        else result.keff


def audit(packing, model: ContactModel, full=None, **kw) -> Audit:
    """Solve the scene with each term switched off (REDUCED_MODELS) and report each keff.

    ``full`` is the full-model result if already computed; ``**kw`` go to effective_conductivity (axis,
    walls, solver, tol).
    """
    from .analysis import effective_conductivity
    t0 = time.perf_counter()
    if full is None:
        full = effective_conductivity(packing, model.solid, model.gas, model=model, **kw)
    reduced = {}
    for name, opts in REDUCED_MODELS:
        r = _solve_reduced(packing, model, opts, kw)
        reduced[name] = 0.0 if r is None else _keff(r)
    shares = pathway_shares(full) if hasattr(full, "unit_heat") else {}
    return Audit(_keff(full), reduced, shares, time.perf_counter() - t0)


def auto_model(packing, model: ContactModel, tolerance: float = 0.01, **kw):
    """``model='auto'``: the simplest model whose keff lies within ``tolerance`` (relative) of the full model.

    The full model is always solved too, so the chosen model's error is measured, not estimated.

    Returns
    -------
    result : the chosen model's result, with ``result.auto`` = {'chosen', 'error', 'tolerance', 'candidates'}

    Examples
    --------
    >>> import netheat as nh
    >>> cm = nh.ContactModel(nh.materials.GLASS, nh.Gas.helium(1e9, 300.0))  # continuum: Kn ~ 0
    >>> res = auto_model(nh.gallery.simple_cubic((3, 3, 4), 1e-3, gap=1e-6), cm)
    >>> res.auto["chosen"], res.auto["error"] < 0.01
    ('no-smoluchowski', True)
    """
    from .analysis import effective_conductivity
    if not 0 < tolerance < 1:
        raise InputError(f"tolerance must lie in (0, 1), got {tolerance}", field="tolerance", value=tolerance)
    full = effective_conductivity(packing, model.solid, model.gas, model=model, **kw)
    k_full = _keff(full)
    candidates = {}
    chosen, chosen_res = "full", full
    for name, opts in REDUCED_MODELS:
        r = _solve_reduced(packing, model, opts, kw)
        if r is None:
            candidates[name] = {"keff": 0.0, "error": 1.0}
            continue
        err = abs(_keff(r) - k_full) / k_full if k_full else 0.0
        candidates[name] = {"keff": _keff(r), "error": err}
        if err <= tolerance:
            chosen, chosen_res = name, r
            break
    chosen_res.auto = {"chosen": chosen, "error": candidates.get(chosen, {"error": 0.0})["error"],
                       "tolerance": tolerance, "keff_full": k_full, "candidates": candidates}
    return chosen_res
