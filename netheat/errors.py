"""netheat's own exception types.

Every error names the culprit (file, field, grain ids, value) and, where it can, the fix.
"""

from __future__ import annotations


class NetheatError(Exception):
    """Base class of every error netheat raises on purpose."""


class InputError(NetheatError, ValueError):
    """Bad input: a packing, a file, a material or an option that netheat cannot use.

    Attributes
    ----------
    field : str or None
        The field (column, argument, property) at fault.
    ids : tuple of int
        Grain ids at fault (at most a few are listed in the message).
    value : object
        The offending value, if one value is at fault.
    path : str or None
        The file at fault, if any.
    """

    def __init__(self, message, *, field=None, ids=(), value=None, path=None):
        parts = []
        if path is not None:
            parts.append(f"{path}: ")
        parts.append(message)
        super().__init__("".join(parts))
        self.field = field
        self.ids = tuple(int(i) for i in ids)
        self.value = value
        self.path = None if path is None else str(path)


class SolverError(NetheatError, RuntimeError):
    """A linear solve that did not converge or failed its own checks.

    Attributes
    ----------
    residual : float
        Final relative residual ||b - A x|| / ||b||.
    energy_imbalance : float
        |Q_in - Q_out| / Q_in of the returned field.
    iterations : int
        Iterations taken.
    solver : str
        Solver name.
    """

    def __init__(self, message, *, residual=float("nan"), energy_imbalance=float("nan"),
                 iterations=-1, solver=""):
        super().__init__(
            f"{message} (solver={solver}, iterations={iterations}, "
            f"relative residual={residual:.3e}, energy imbalance={energy_imbalance:.3e})")
        self.residual = residual
        self.energy_imbalance = energy_imbalance
        self.iterations = iterations
        self.solver = solver


def format_ids(ids, limit=8):
    """Return a short text listing of grain ids, e.g. ``'3, 17, 42 (and 5 more)'``."""
    ids = [int(i) for i in ids]
    head = ", ".join(str(i) for i in ids[:limit])
    if len(ids) > limit:
        head += f" (and {len(ids) - limit} more)"
    return head
