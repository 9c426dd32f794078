"""The two FE inputs of the 'bob-sphere' contact model (model.md section 14, (M32)-(M37)), computed by netheat.fe.

1. Vacuum: the finite-sphere constriction. The grain-grain unit of the paper (two truncated hemispheres of radius
   r in the adiabatic cylinder, contact disc of radius a, dT between the centre planes) with no gas, for
   a/r = 0.002 ... 0.5. From Q_FE: the bulk resistance of one grain beyond the Holm constriction,
   R_s = (1/G_FE - 1/(2 k_s a)) / 2, written k_s r R_s = ln(r/a)/(4 pi) + c(a/r) (M33); c is tabulated.
2. The gas path: alpha_g(lambda) of [2-13] (M22) for a contact so small that the gas carries the heat
   (beta = lambda a / r = 0.1: the solid term 0.22 beta^2 of (M18) is <= 0.8 % of H_cont), lambda = 4 ... 1e3.

Each point is meshed at three refinements (refine = 2, sqrt 2, 1) and Richardson-extrapolated (GCI uncertainty),
as validation/fe_unit_alpha.py does. Fresh check points (not used in the tables) are written beside them.
The tables are copied into netheat/conductance.py (SPHERE_C_TABLE, SPHERE_ALPHA_G_TABLE); this script prints
them in that form and checks the copy.

Run:  OMP_NUM_THREADS=1 python validation/contact_model_table.py   (writes validation/contact_model_table.json)
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from netheat import conductance as cd
from netheat.fe import ContactUnitFE, UnitMeshOptions, alpha_from_heat, richardson

HERE = Path(__file__).resolve().parent
OUT = HERE / "contact_model_table.json"
COMMAND = "OMP_NUM_THREADS=1 python validation/contact_model_table.py"
REFINES = [2.0, math.sqrt(2.0), 1.0]
K_S, R_C = 100.0, 1.0
VAC_A = [0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5]
# 0.002 and 0.005: fresh checks; there R_s is < 1 % of the unit's resistance and c is not resolved (+-0.01)
VAC_CHECK = [0.002, 0.005, 0.03, 0.15, 0.4]
# lambda > 1e3 would need a < 1e-4 r: gmsh takes minutes per mesh there; (M34) extends the last power law
GAS_LAMBDA = [4.0, 10.0, 30.0, 100.0, 300.0, 1e3]
GAS_CHECK = [20.0, 500.0]
BETA_GAS = 0.1


def extrapolated(units, lam):
    res = [u.solve(lam) for u in units]
    rich = richardson([r.Q_fe for r in res], [r.n_dofs ** -0.5 for r in res])
    return rich, res[-1]


def vacuum_point(a):
    t0 = time.perf_counter()
    rich, last = extrapolated([ContactUnitFE(a, 0.0, False, True, UnitMeshOptions(refine=r)) for r in REFINES],
                              math.inf)
    Q = rich.value
    R_s = (1.0 / Q - 1.0 / (2.0 * K_S * a * R_C)) / 2.0
    c = K_S * R_C * R_s - math.log(1.0 / a) / (4.0 * math.pi)
    dc = K_S * R_C * rich.uncertainty / Q ** 2 / 2.0
    out = dict(a_over_r=a, q_fe=Q / (K_S * R_C), q_unc=rich.uncertainty / (K_S * R_C), order=rich.order,
               g_over_holm=Q / (2.0 * K_S * a * R_C), ks_r_Rs=K_S * R_C * R_s, c=c, c_unc=dc,
               n_dofs=last.n_dofs, seconds=time.perf_counter() - t0)
    print(f"vacuum a/r={a:g}: G/Holm={out['g_over_holm']:.5f} c={c:+.5f} +- {dc:.1e} ({out['seconds']:.1f} s)",
          flush=True)
    return out


def gas_point(lam):
    t0 = time.perf_counter()
    a = BETA_GAS / lam
    rich, last = extrapolated([ContactUnitFE(a, 0.0, False, False, UnitMeshOptions(refine=r)) for r in REFINES],
                              lam)
    Q = rich.value
    al = float(alpha_from_heat(Q, last.Q_bob, K_S, R_C, 1.0, False))
    dal = al * 0.5 * (rich.uncertainty / Q) / abs(1.0 - Q / last.Q_bob)
    out = dict(lam=lam, a_over_r=a, q_fe=Q / (K_S * R_C), q_unc=rich.uncertainty / (K_S * R_C), order=rich.order,
               q_bob=last.Q_bob / (K_S * R_C), alpha_g=al, alpha_unc=dal, alpha_paper=1.312 * lam ** -0.19,
               n_dofs=last.n_dofs, seconds=time.perf_counter() - t0)
    print(f"gas lam={lam:g} a/r={a:.3g}: alpha_g={al:.4f} +- {dal:.1e} (paper {out['alpha_paper']:.4f}; "
          f"{out['seconds']:.1f} s)", flush=True)
    return out


def main():
    t0 = time.perf_counter()
    vac = [vacuum_point(a) for a in VAC_A]
    gas = [gas_point(lam) for lam in GAS_LAMBDA]
    vac_check = [vacuum_point(a) for a in VAC_CHECK]
    gas_check = [gas_point(lam) for lam in GAS_CHECK]
    c_table = tuple((v["a_over_r"], round(v["c"], 5)) for v in vac)
    a_table = tuple((g["lam"], round(g["alpha_g"], 5)) for g in gas)
    print("SPHERE_C_TABLE =", c_table)
    print("SPHERE_ALPHA_G_TABLE =", a_table)
    # fresh points against the interpolants of the package (those must be the tables above)
    for v in vac_check:
        v["c_interp"] = float(cd.sphere_bulk_constant(v["a_over_r"]))
        x = v["a_over_r"]
        q = 1.0 / (1.0 / (2.0 * x) + 2.0 * (math.log(1.0 / x) / (4.0 * math.pi) + v["c_interp"]))
        print(f"check vacuum a/r={x:g}: c_FE={v['c']:+.5f} interp={v['c_interp']:+.5f}; G error "
              f"{100 * (q / v['q_fe'] - 1):+.3f} %")
    for g in gas_check:
        g["alpha_interp"] = float(cd.sphere_gas_alpha(g["lam"]))
        print(f"check gas lam={g['lam']:g}: alpha_FE={g['alpha_g']:.4f} interp={g['alpha_interp']:.4f}")
    same = (tuple(map(tuple, cd.SPHERE_C_TABLE)) == c_table and tuple(map(tuple, cd.SPHERE_ALPHA_G_TABLE)) == a_table)
    print("package tables identical to this run:", same)
    OUT.write_text(json.dumps({"command": COMMAND, "seconds": time.perf_counter() - t0, "refines": REFINES,
                               "k_s": K_S, "r_c": R_C, "beta_gas": BETA_GAS, "vacuum": vac, "gas": gas,
                               "vacuum_check": vac_check, "gas_check": gas_check, "c_table": c_table,
                               "alpha_g_table": a_table, "package_tables_identical": same}, indent=1,
                              default=float))
    print(f"wrote {OUT.name} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
