"""The least model a scene needs: the measured effect of each term on keff, and ``model='auto'``.

The effect of a term is measured, never estimated: the scene is solved again with the term switched off
(:data:`REDUCED_MODELS`), with the same solve as the full model (:func:`netheat.keff.solve_scene`).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

from ._util import fraction
from .conductance import AlphaRangeWarning, ContactModel
from .errors import SolverError
from .keff import solve_scene
from .pathways import pathway_shares

#: Reduced models tried by ``model='auto'``, simplest first: (name, ContactModel options).
REDUCED_MODELS = (
    ("contact-only", {"gas_terms": False}),
    ("no-smoluchowski", {"smoluchowski": False}),
    ("no-cylinders", {"cylinders": False}),
)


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
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AlphaRangeWarning)
        try:
            return solve_scene(packing, model.replace(**opts), **kw)
        except SolverError as exc:
            if "no conducting path" in str(exc):
                return None
            raise


def audit(packing, model: ContactModel, full=None, **kw) -> Audit:
    """Solve the scene with each term switched off (REDUCED_MODELS) and report each keff.

    ``full`` is the full-model result if already computed; ``**kw`` go to :func:`netheat.keff.solve_scene`
    (axis, walls, solver, tol).
    """
    t0 = time.perf_counter()
    if full is None:
        full = solve_scene(packing, model, **kw)
    reduced = {}
    for name, opts in REDUCED_MODELS:
        r = _solve_reduced(packing, model, opts, kw)
        reduced[name] = 0.0 if r is None else r.keff
    shares = pathway_shares(full) if hasattr(full, "unit_heat") else {}
    return Audit(full.keff, reduced, shares, time.perf_counter() - t0)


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
    fraction("tolerance", tolerance)
    full = solve_scene(packing, model, **kw)
    k_full = full.keff
    candidates = {}
    chosen, chosen_res = "full", full
    for name, opts in REDUCED_MODELS:
        r = _solve_reduced(packing, model, opts, kw)
        if r is None:
            candidates[name] = {"keff": 0.0, "error": 1.0}
            continue
        err = abs(r.keff - k_full) / k_full if k_full else 0.0
        candidates[name] = {"keff": r.keff, "error": err}
        if err <= tolerance:
            chosen, chosen_res = name, r
            break
    chosen_res.auto = {"chosen": chosen, "error": candidates.get(chosen, {"error": 0.0})["error"],
                       "tolerance": tolerance, "keff_full": k_full, "candidates": candidates}
    return chosen_res


__all__ = ["REDUCED_MODELS", "Audit", "audit", "auto_model"]
