"""LAMMPS's own transient conduction on a frozen packing: the independent reference for netheat's network.

``lammps_inputs/heat.in`` runs ``pair_style granular ... heat radius k_s`` (Q = 2 k_s a dT) between grains and
with two isothermal ``fix wall/gran`` planes, and ``fix heat/flow`` integrates the grain temperatures. The heat
through each wall comes from the walls' ``contacts`` arrays (``compute pair/local p13`` is wrong in this LAMMPS
build and is not used). netheat's ``model='contact-radius'`` builds the same network, so the two must agree to
solver precision.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ..contact_units import thermal_walls
from ..errors import InputError
from ..io import write_data
from ..materials import Gas
from ..packing import axis_index
from ..pipeline import effective_conductivity
from ..transient import explicit_step_limit, heat_capacity
from .runner import Lammps, LammpsError, inputs_dir


def _wall_heat(lmp, fix_id) -> float:
    """Heat flowing from a wall into the grains [W]: column 9 of the wall's ``contacts`` array."""
    import lammps
    arr = lmp._lmp.numpy.extract_fix(fix_id, lammps.LMP_STYLE_ATOM, lammps.LMP_TYPE_ARRAY)
    if arr is None or arr.ndim != 2 or arr.shape[1] < 9:
        raise LammpsError(f"fix {fix_id} gave no heat column in its contacts array", command=f"extract_fix {fix_id}")
    return float(np.sum(arr[:, 8]))


def lammps_transient(packing, solid, axis="z", walls: str = "box", delta_T: float = 1.0, T_mean: float = 293.15,
                     balance_tol: float = 1e-6, dt: float | None = None, check_every: int = 50,
                     max_steps: int = 50_000_000, workdir=None, record=()) -> dict:
    """Run LAMMPS's transient conduction until |Q_in - Q_out| / Q_in < ``balance_tol``.

    Parameters
    ----------
    packing : Packing
        Written to a LAMMPS data file at %.17g (ids renumbered 1..N; results come back in packing order).
    solid : Solid
        k_s for ``heat radius``, E and nu for the Hertz contact radius, density and c_p for m c_p.
    dt : float, optional
        Time step [s]; default 0.9 x the explicit stability limit 2/lambda_max(C^-1 A) of the same
        network (computed by netheat), the largest step LAMMPS's explicit integration can take.
    check_every : int
        Steps between energy-balance checks.
    record : iterable of float
        Balance tolerances at which to keep a snapshot (temperatures, seconds, steps).

    Returns
    -------
    dict with ``temperature`` (N,) [K] in packing order, ``heat_inflow``, ``heat_outflow`` [W],
    ``energy_imbalance``, ``steps``, ``dt``, ``seconds`` (LAMMPS run time, set-up excluded),
    ``setup_seconds``, ``seconds_per_step``, ``snapshots`` {tol: (T, seconds, steps)}.
    """
    a = axis_index(axis)
    tw = thermal_walls(packing, a, walls)
    # A cylinder container is adiabatic in both codes: LAMMPS gets no wall for it, only the two thermal planes.
    if not 0 < balance_tol < 1:
        raise InputError(f"balance_tol must lie in (0, 1), got {balance_tol}", field="balance_tol", value=balance_tol)
    T_cold, T_hot = T_mean - delta_T / 2, T_mean + delta_T / 2
    ref = effective_conductivity(packing, solid, Gas.helium(0.0, T_mean), axis=a, walls=walls, model="contact-radius",
                                 delta_T=delta_T, solver="direct", real_contact_radius=False)
    if dt is None:
        net = ref.network
        dt = 0.9 * explicit_step_limit(net.A, heat_capacity(packing, solid, net.active))
    work = Path(tempfile.mkdtemp(prefix="netheat-lmp-heat-") if workdir is None else workdir)
    work.mkdir(parents=True, exist_ok=True)
    order = np.argsort(packing.ids, kind="stable")
    renum = packing.replace(ids=np.arange(1, packing.n_grains + 1)[np.argsort(order)], walls=(), container=None,
                            metadata={})
    data = write_data(renum, work / "heat.data", density=solid.density, overwrite=True)
    flags = ["p" if p else "f" for p in packing.box.periodic]
    var = {"data": str(data), "E": solid.E, "nu": solid.nu, "ks": solid.at(T_mean).k, "cp": solid.heat_capacity,
           "dt": float(dt), "wall": "xyz"[a] + "plane", "lo": tw.cold, "hi": tw.hot, "Tcold": T_cold, "Thot": T_hot,
           "T0": T_cold, "bx": flags[0], "by": flags[1], "bz": flags[2]}
    t0 = time.perf_counter()
    snaps = {}
    pending = sorted((float(r) for r in record), reverse=True)
    with Lammps(work / "log.lammps", variables=var) as lmp:
        lmp.include(inputs_dir() / "heat.in")
        lmp.run(0)
        setup = time.perf_counter() - t0
        t1 = time.perf_counter()
        steps, imb = 0, float("inf")
        q_in = q_out = 0.0
        history = []

        def temps():
            n = lmp.natoms
            T_by_id = np.ctypeslib.as_array(lmp._lmp.gather_atoms("temperature", 1, 1), shape=(n,)).astype(np.float64)
            return T_by_id[renum.ids - 1]

        while steps < max_steps:
            lmp.run(check_every, pre=False)
            steps += check_every
            q_in = _wall_heat(lmp, "hot")
            q_out = -_wall_heat(lmp, "cold")
            imb = abs(q_in - q_out) / abs(q_in) if q_in else float("inf")
            history.append((steps, imb))
            while pending and imb < pending[0]:
                snaps[pending.pop(0)] = (temps(), time.perf_counter() - t1, steps)
            if imb < balance_tol:
                break
        seconds = time.perf_counter() - t1
        T = temps()
    return {"temperature": T, "heat_inflow": q_in, "heat_outflow": q_out, "energy_imbalance": imb, "steps": steps,
            "dt": float(dt), "seconds": seconds, "setup_seconds": setup, "seconds_per_step": seconds / max(steps, 1),
            "snapshots": snaps, "history": history, "netheat": ref, "workdir": str(work)}
