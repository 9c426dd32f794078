"""``effective_conductivity``: from a packing, a solid and a gas to keff in one call (dispatch only).

It builds the :class:`~netheat.ContactModel` (with the real Hertz contact radius of a softened packing), then
hands the scene to the walled solve, the periodic cell (``walls='none'``) or ``model='auto'``
(:func:`netheat.audit.auto_model`). Every branch returns a :class:`netheat.result.Result`.
"""

from __future__ import annotations

from .audit import auto_model
from .conductance import CONTACT_MODELS, ContactModel
from .errors import InputError
from .hertz import hertz_radius_scale
from .keff import solve_scene
from .materials import Gas, Solid
from .packing import Packing

def model_choices() -> tuple:
    """The ``model`` names :func:`effective_conductivity` takes: the registered contact models, and 'auto'.

    Examples
    --------
    >>> model_choices()
    ('bob', 'contact-radius', 'auto')
    """
    return tuple(CONTACT_MODELS) + ("auto",)


def effective_conductivity(packing: Packing, solid: Solid | None = None, gas: Gas | None = None, axis="z",
                           walls: str = "box", model="bob", delta_T: float | None = None, solver: str = "auto",
                           tol: float = 1e-10, balance_tol: float | None = None, bin_width: float | None = None,
                           real_contact_radius: bool = True, auto_tolerance: float = 0.01, **model_options):
    """Effective conductivity of a packing between isothermal hot (upper) and cold walls: one SPD solve.

    Parameters
    ----------
    packing : Packing
    solid : Solid
        Grain material (k evaluated at the gas temperature if it depends on T). Required unless ``model`` is
        a :class:`~netheat.ContactModel`, which carries its own solid and gas.
    gas : Gas, optional
        Interstitial gas; default helium at 1 atm, 293.15 K. ``Gas.helium(0.0)`` is vacuum.
    axis : {'x', 'y', 'z'}
        Heat axis.
    walls : {'box', 'tangent', 'none'}
        Wall placement (see :func:`netheat.contact_units.thermal_walls`). 'none' (fully periodic packings
        only) returns a :class:`netheat.periodic.PeriodicResult` with the 3x3 keff tensor.
    model : str or ContactModel
        A key of :data:`netheat.conductance.CONTACT_MODELS` ('bob', 'contact-radius'), 'auto', or a
        ContactModel (then ``solid``, ``gas``, ``real_contact_radius`` and ``**model_options`` must not be
        given). ``**model_options`` (smoluchowski, cylinders, gas_terms, ...) go to ContactModel. 'auto'
        solves the full BOB model and the reduced ones of :data:`netheat.audit.REDUCED_MODELS` and returns
        the simplest whose keff lies within ``auto_tolerance`` of the full one, with ``result.auto`` holding
        the choice and its measured error.
    delta_T : float, optional
        Wall temperature difference [K] (default 1); the walls sit at T_gas -+ delta_T/2. Not for periodic
        cells, which impose a unit gradient.
    solver : str
        A key of :data:`netheat.solvers.SOLVERS`: 'rs', 'sa', 'jacobi-cg', 'direct', 'auto'.
    tol : float
        Relative residual target.
    balance_tol : float, optional
        Largest accepted energy imbalance; default max(1e-6, 1e4 tol).
    bin_width : float, optional
        Temperature bin width for [2-17] (default: the mean grain diameter). Not for periodic cells.
    real_contact_radius : bool
        If the packing records a softened simulation modulus (metadata ``E_sim``), scale contact radii to the
        real modulus at the same force, a_real = a_sim (E*_sim / E*_real)^(1/3).

    Returns
    -------
    KeffResult or PeriodicResult
        Both follow :class:`netheat.result.Result`: ``keff``, ``to_dict()``, ``summary()``.

    Raises
    ------
    InputError
        Bad geometry or options, a ContactModel together with solid/gas or model options, options that do not
        apply to a periodic cell.
    SolverError
        The solve did not converge or its energy balance failed, or no heat path joins the walls.

    Examples
    --------
    >>> import netheat as nh
    >>> pk = nh.gallery.simple_cubic((3, 3, 5), radius=1.15e-3, gap=1e-6)
    >>> res = effective_conductivity(pk, nh.materials.GLASS, nh.Gas.helium(1e5, 300.0))
    >>> round(res.keff_inflow, 4)
    0.4212
    """
    if isinstance(model, ContactModel):
        given = [n for n, v in (("solid", solid), ("gas", gas)) if v is not None] + sorted(model_options)
        if not real_contact_radius:
            given.append("real_contact_radius")
        if given:
            raise InputError(f"a ContactModel carries its own solid, gas and options; do not also pass "
                             f"{', '.join(given)} (use model.replace(...))", field="model", value=given)
        cm = model
    else:
        if model not in model_choices():
            raise InputError(f"model must be one of {', '.join(model_choices())} or a ContactModel, got {model!r}",
                             field="model", value=str(model))
        if not isinstance(solid, Solid):
            raise InputError(f"solid must be a netheat.Solid (e.g. nh.materials.GLASS), got {solid!r}",
                             field="solid", value=repr(solid))
        gas = Gas.helium() if gas is None else gas
        scale = hertz_radius_scale(packing, solid) if real_contact_radius else 1.0
        cm = ContactModel(solid, gas, model="bob" if model == "auto" else model, contact_radius_scale=scale,
                          **model_options)
    scene = dict(axis=axis, walls=walls, solver=solver, tol=tol, balance_tol=balance_tol, bin_width=bin_width,
                 delta_T=1.0 if delta_T is None else delta_T)
    if walls == "none" and delta_T is not None:
        raise InputError("a periodic cell (walls='none') imposes a unit gradient: delta_T does not apply",
                         field="delta_T", value=delta_T)
    if model == "auto":
        return auto_model(packing, cm, auto_tolerance, **scene)
    return solve_scene(packing, cm, **scene)


__all__ = ["effective_conductivity", "model_choices"]
