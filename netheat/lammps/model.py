"""The grain model of a LAMMPS run and its record: simulated modulus, contact law, the solid behind it.

The solid keeps its real E; only LAMMPS sees ``E_sim``. :func:`_stiffness_meta` is what every protocol writes
into a packing's metadata about the two moduli, and :func:`_solid_of` reads the solid back from it, so that
``vibrate`` and ``compress`` continue with the material ``pour`` started with (k(T) included).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._util import positive
from ..errors import InputError
from ..hertz import contact_radius_scale, reduced_modulus
from ..materials import Solid
from ..packing import Packing
from .stiffness import rayleigh_time

#: Default softening: E_sim = E_real / 1000 (63 MPa for glass), the stiffness that made the paper's
#: 1000-period protocol take 30-45 min for 5000 grains here.
DEFAULT_SOFTENING = 1000.0
GRAVITY = 9.81


@dataclass(frozen=True)
class GrainModel:
    """Contact law of a LAMMPS run: simulated modulus E_sim [Pa], Poisson's ratio, restitution, friction.

    The solid keeps its real E; only LAMMPS sees ``E_sim``.

    Examples
    --------
    >>> from netheat.materials import GLASS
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

    @classmethod
    def of_packing(cls, pk: Packing, solid: Solid, modulus=None, overrides=None) -> "GrainModel":
        """The model a later stage runs ``pk`` with: its metadata's contact law, then ``overrides``.

        ``modulus`` (E_sim) replaces the recorded one, and then Poisson's ratio is the solid's."""
        overrides = overrides or {}
        meta = pk.metadata
        kw = {k: overrides[k] if overrides.get(k) is not None else meta.get(k, default)
              for k, default in (("restitution", 0.5), ("friction", 0.3), ("wall_friction", 0.3))}
        E = modulus if modulus is not None else meta.get("E_sim", solid.E / DEFAULT_SOFTENING)
        return cls(E_sim=positive("modulus", E), nu=float(meta.get("nu_sim", solid.nu)) if modulus is None
                   else solid.nu, density=float(meta.get("density", solid.density)), **kw)

    def lammps_vars(self) -> dict:
        return {"E": self.E_sim, "nu": self.nu, "e_rest": self.restitution, "mu": self.friction,
                "mu_wall": self.wall_friction}


# ---------------------------------------------------------------------------------------------------- record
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


def _stiffness_meta(solid: Solid, model: GrainModel, dt, r_min, safety) -> dict:
    """The two moduli, the Hertz radius factor, the time step and the contact law, for a packing's metadata."""
    Es = reduced_modulus(model.E_sim, model.nu)
    Er = reduced_modulus(solid.E, solid.nu)
    return {"E_sim": model.E_sim, "nu_sim": model.nu, "E_real": solid.E, "nu_real": solid.nu,
            "E_star_sim": Es, "E_star_real": Er, "contact_radius_scale": contact_radius_scale(Es, Er),
            "dt": dt, "rayleigh_time": rayleigh_time(r_min, model.E_sim, model.nu, model.density),
            "dt_safety": safety, "restitution": model.restitution, "friction": model.friction,
            "wall_friction": model.wall_friction, "density": model.density, "solid": _solid_dict(solid),
            "gravity": GRAVITY}
