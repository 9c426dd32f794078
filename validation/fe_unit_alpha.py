"""The paper's FE calibration of alpha (Sec. 2.4, Fig. 3/4; model.md (M22)) redone with netheat.fe.

For every geometry (r_cont/r_c = 0.002 ... 0.0477 contacting, h/r_c = 2e-6 ... 0.2 separated; grain-grain and
grain-wall units) the unit is meshed at three refinements (refine = 2, sqrt 2, 1), the heat Q_FE for dT = 1 K is
computed for every lambda on each mesh and extrapolated (Richardson, observed order, GCI uncertainty), and alpha is
recomputed by [2-13] with Q_BOB = H_cont of netheat.conductance, exactly as the paper did (k_s = 100 W/mK,
r_c = 1 m). Then:

- alpha_FE against the fit 1.312 lambda^-0.19, per geometry and as the paper's per-lambda mean;
- the unit error of the paper's model, G_model / G_FE - 1 with 1/G_model = 1/H_cont + 2 R_cyl(alpha_fit)
  (one R_cyl for a wall unit), which is what the network inherits.

Run:  OMP_NUM_THREADS=1 python validation/fe_unit_alpha.py   (writes validation/fe_unit_alpha.{csv,json,md,png})
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from netheat.conductance import alpha as alpha_fit_clamped
from netheat.fe import ContactUnitFE, UnitMeshOptions, alpha_from_heat, richardson
from netheat.fe import unit as fe_unit
from netheat.fe._backend import Assembled

HERE = Path(__file__).resolve().parent
OUT = HERE / "fe_unit_alpha"
LAMBDAS = [4.0, 10.0, 30.0, 100.0, 300.0, 1e3, 1e4, 1e5, 1e6]
R_CONT = [0.002, 0.005, 0.01, 0.02, 0.0477]
GAPS = [2e-6, 2e-5, 2e-4, 2e-3, 2e-2, 0.2]
REFINES = [2.0, math.sqrt(2.0), 1.0]
K_S, R_C = 100.0, 1.0
COMMAND = "OMP_NUM_THREADS=1 python validation/fe_unit_alpha.py"


def fit(lam):
    """The paper's fit (M21) [2-14], unclamped (NaN in vacuum)."""
    return 1.312 * lam ** -0.19 if np.all(np.isfinite(lam)) else float("nan")


def unit_rows(wall: bool):
    rows = []
    geoms = [("contact", a, 0.0) for a in R_CONT] + [("gap", 0.0, h) for h in GAPS]
    for kind, a, h in geoms:
        t0 = time.perf_counter()
        units = [ContactUnitFE(a, h, wall, False, UnitMeshOptions(refine=r)) for r in REFINES]
        vac = [ContactUnitFE(a, h, wall, True, UnitMeshOptions(refine=r)) for r in REFINES] if a > 0 else []
        for lam in LAMBDAS + ([math.inf] if a > 0 else []):
            res = [u.solve(lam) for u in (vac if math.isinf(lam) else units)]
            q = [r.Q_fe for r in res]
            rich = richardson(q, [r.n_dofs ** -0.5 for r in res])
            Q, dQ = rich.value, rich.uncertainty
            Qb = res[-1].Q_bob
            al = float(alpha_from_heat(Q, Qb, K_S, R_C, 1.0, wall))
            ratio = Q / Qb
            # d alpha / alpha = 0.5 (dQ / Q) / (1 - Q / Q_BOB)
            dal = al * 0.5 * (dQ / Q) / abs(1.0 - ratio) if np.isfinite(al) else float("nan")
            af = float(alpha_fit_clamped(lam))  # what netheat uses (lambda clamped to [4, 1e6], capped at 1)
            n_cyl = 1.0 if wall else 2.0
            R_cyl = R_C / (K_S * math.pi * (af * R_C) ** 2)
            G_model = 1.0 / (1.0 / Qb + n_cyl * R_cyl)
            rows.append(dict(unit="wall" if wall else "grain", kind=kind, r_cont=a, gap=h, lam=lam,
                             q_fe_coarse=q[0] / (K_S * R_C), q_fe_mid=q[1] / (K_S * R_C),
                             q_fe_fine=q[2] / (K_S * R_C), q_fe=Q / (K_S * R_C), q_fe_unc=dQ / (K_S * R_C),
                             order=rich.order, monotone=rich.monotone, n_dofs_fine=res[-1].n_dofs,
                             q_bob=Qb / (K_S * R_C), alpha_fe=al, alpha_unc=dal, alpha_fit=fit(lam),
                             alpha_netheat=af, alpha_dev=al / fit(lam) - 1.0 if np.isfinite(al * fit(lam)) else float("nan"),
                             unit_error=G_model / Q - 1.0))
        print(f"{'wall' if wall else 'grain'} {kind} r_cont={a:g} h={h:g}: {time.perf_counter() - t0:.1f} s",
              flush=True)
    return rows


def cusp_check():
    """Q with the default cusp chord and with half its angle (lambda = 4 and 1e3, r_cont = 0.01)."""
    out = {}
    for lam in (4.0, 1e3):
        q = []
        for ang in (fe_unit.CUSP_ANGLE, fe_unit.CUSP_ANGLE / 2):
            m = fe_unit.unit_mesh(0.01, 0.0, False, UnitMeshOptions(refine=1.0), cusp_angle=ang)
            q.append(Assembled(m, 2).solve(K_S, K_S / lam, dT=0.5).Q)
        out[f"lam={lam:g}"] = {"Q_default": q[0], "Q_half_angle": q[1], "rel_change": q[1] / q[0] - 1.0}
    return out


def per_lambda(rows, unit):
    """The paper's procedure: mean alpha over the contacting and over the separated geometries (NaN left out),
    then the average of the two."""
    out = []
    for lam in LAMBDAS:
        c = [r["alpha_fe"] for r in rows if r["unit"] == unit and r["lam"] == lam and r["kind"] == "contact"]
        s = [r["alpha_fe"] for r in rows if r["unit"] == unit and r["lam"] == lam and r["kind"] == "gap"]
        c = [x for x in c if np.isfinite(x)]
        s = [x for x in s if np.isfinite(x)]
        mc = float(np.mean(c)) if c else float("nan")
        ms = float(np.mean(s)) if s else float("nan")
        both = float(np.nanmean([mc, ms])) if (c or s) else float("nan")
        out.append(dict(lam=lam, alpha_contact=mc, n_contact=len(c), alpha_gap=ms, n_gap=len(s), alpha_mean=both,
                        alpha_fit=fit(lam), dev=both / fit(lam) - 1.0))
    return out


def power_fit(tab, lo, hi):
    sel = [t for t in tab if lo <= t["lam"] <= hi and np.isfinite(t["alpha_mean"])]
    x = np.log([t["lam"] for t in sel])
    y = np.log([t["alpha_mean"] for t in sel])
    B, lnA = np.polyfit(x, y, 1)
    return {"A": float(math.exp(lnA)), "B": float(B), "lam_range": [lo, hi]}


def fmt(x, p=4):
    return "nan" if not np.isfinite(x) else f"{x:.{p}g}"


def write_md(rows, tabs, fits, cusp, seconds):
    L = [f"# Contact-unit FE against the alpha fit 1.312 lambda^-0.19", "",
         f"Command: `{COMMAND}` ({seconds / 60:.1f} min on one thread). Data: `fe_unit_alpha.csv` (one row per unit,",
         "geometry and lambda: Q_FE on three meshes, extrapolated, its uncertainty and observed order, Q_BOB, alpha by",
         "[2-13]), `fe_unit_alpha.json` (per-lambda means, power fits, checks), `fe_unit_alpha.png`.", "",
         "Set-up as the paper: r_c = 1 m, k_s = 100 W/mK, k_g = k_s / lambda, dT = 1 K between the sphere-centre planes,",
         "adiabatic cylinder side, continuum gas. Q in units of k_s r_c dT. alpha_fe is from the extrapolated Q_FE;",
         "alpha_dev = alpha_fe / (1.312 lambda^-0.19) - 1; unit_error = G_model / G_FE - 1 with netheat's alpha",
         "(lambda clamped to [4, 1e6]); vacuum rows (lambda = inf) use the clamped alpha(1e6).", ""]
    for unit in ("grain", "wall"):
        L += [f"## grain-{'grain' if unit == 'grain' else 'wall'} unit: alpha_fe (alpha_dev in %)", ""]
        geoms = sorted({(r["kind"], r["r_cont"], r["gap"]) for r in rows if r["unit"] == unit},
                       key=lambda g: (g[0] != "contact", g[1] if g[0] == "contact" else g[2]))
        L.append("| geometry | " + " | ".join(f"lam={lam:g}" for lam in LAMBDAS) + " |")
        L.append("|---" * (len(LAMBDAS) + 1) + "|")
        for kind, a, h in geoms:
            cells = []
            for lam in LAMBDAS:
                r = next(r for r in rows if r["unit"] == unit and r["kind"] == kind and r["r_cont"] == a
                         and r["gap"] == h and r["lam"] == lam)
                cells.append("NaN" if not np.isfinite(r["alpha_fe"]) else
                             f"{r['alpha_fe']:.3f} ({100 * r['alpha_dev']:+.0f})")
            L.append(f"| {'r_cont' if kind == 'contact' else 'h'}/r_c={a if kind == 'contact' else h:g} | "
                     + " | ".join(cells) + " |")
        L += ["", f"Per-lambda mean (the paper's procedure) for the {unit} unit:", "",
              "| lambda | mean alpha contact | mean alpha gap | average | fit | dev % |", "|---|---|---|---|---|---|"]
        for t in tabs[unit]:
            L.append(f"| {t['lam']:g} | {fmt(t['alpha_contact'])} ({t['n_contact']}) | {fmt(t['alpha_gap'])} "
                     f"({t['n_gap']}) | {fmt(t['alpha_mean'])} | {t['alpha_fit']:.4f} | {100 * t['dev']:+.1f} |")
        L += ["", f"Power fits of the per-lambda mean: " + "; ".join(
            f"lambda {f['lam_range'][0]:g}-{f['lam_range'][1]:g}: alpha = {f['A']:.3f} lambda^{f['B']:.3f}"
            for f in fits[unit]), ""]
        L += [f"## {unit} unit: G_model / G_FE - 1 in % (paper's model with netheat's alpha)", "",
              "| geometry | " + " | ".join(f"lam={lam:g}" for lam in LAMBDAS + [math.inf]) + " |",
              "|---" * (len(LAMBDAS) + 2) + "|"]
        for kind, a, h in geoms:
            cells = []
            for lam in LAMBDAS + [math.inf]:
                r = [r for r in rows if r["unit"] == unit and r["kind"] == kind and r["r_cont"] == a
                     and r["gap"] == h and r["lam"] == lam]
                cells.append(f"{100 * r[0]['unit_error']:+.1f}" if r else "-")
            L.append(f"| {'r_cont' if kind == 'contact' else 'h'}/r_c={a if kind == 'contact' else h:g} | "
                     + " | ".join(cells) + " |")
        L.append("")
    worst = max(r["q_fe_unc"] / r["q_fe"] for r in rows)
    L += ["## Convergence", "",
          f"Largest relative GCI uncertainty of an extrapolated Q_FE: {worst:.2e}. Observed orders (in n_dofs^-1/2):"
          f" median {np.nanmedian([r['order'] for r in rows]):.2f}, "
          f"{sum(1 for r in rows if not r['monotone'])} of {len(rows)} sequences not monotone (their uncertainty is "
          "1.25 x the last change).", "",
          "Cusp chord at the cylinder wall (module docstring of netheat/fe/unit.py), halving its angle: " +
          "; ".join(f"{k}: {v['rel_change']:+.1e}" for k, v in cusp.items()), ""]
    (OUT.with_suffix(".md")).write_text("\n".join(L))


def plot(rows, tabs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    lam = np.logspace(np.log10(4), 6, 100)
    for ax, unit in zip(axes[:2], ("grain", "wall")):
        ax.plot(lam, fit(lam), "k-", lw=2, label=r"fit $1.312\,\lambda^{-0.19}$")
        ax.fill_between(lam, 0.95 * fit(lam), 1.05 * fit(lam), color="0.85", label="fit $\\pm$5 %")
        cm_c, cm_g = plt.get_cmap("Reds"), plt.get_cmap("Blues")
        for i, a in enumerate(R_CONT):
            s = [r for r in rows if r["unit"] == unit and r["kind"] == "contact" and r["r_cont"] == a
                 and np.isfinite(r["lam"])]
            ax.plot([r["lam"] for r in s], [r["alpha_fe"] for r in s], "o-", ms=4,
                    color=cm_c(0.35 + 0.65 * i / len(R_CONT)), label=f"contact r/r_c={a:g}")
        for i, h in enumerate(GAPS):
            s = [r for r in rows if r["unit"] == unit and r["kind"] == "gap" and r["gap"] == h]
            ax.plot([r["lam"] for r in s], [r["alpha_fe"] for r in s], "s--", ms=4,
                    color=cm_g(0.35 + 0.65 * i / len(GAPS)), label=f"gap h/r_c={h:g}")
        t = tabs[unit]
        ax.plot([x["lam"] for x in t], [x["alpha_mean"] for x in t], "k*", ms=12, label="per-lambda mean")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\lambda = k_s/k_g$")
        ax.set_ylabel(r"$\alpha$ by [2-13]")
        ax.set_title(f"{unit} unit (FE, extrapolated)")
        ax.legend(fontsize=6, ncol=2)
    ax = axes[2]
    for unit, mk in (("grain", "o"), ("wall", "^")):
        for kind, col in (("contact", "C3"), ("gap", "C0")):
            s = [r for r in rows if r["unit"] == unit and r["kind"] == kind and np.isfinite(r["lam"])]
            ax.plot([r["lam"] for r in s], [100 * r["unit_error"] for r in s], mk, color=col, ms=4, alpha=0.7,
                    label=f"{unit}, {kind}")
    ax.axhspan(-5, 5, color="0.85")
    ax.set_xscale("log")
    ax.set_xlabel(r"$\lambda$")
    ax.set_ylabel(r"$G_{model}/G_{FE} - 1$ [%]")
    ax.set_title("unit conductance error of the paper's model")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT.with_suffix(".png"), dpi=120)


def main():
    t0 = time.perf_counter()
    rows = unit_rows(False) + unit_rows(True)
    cusp = cusp_check()
    tabs = {u: per_lambda(rows, u) for u in ("grain", "wall")}
    fits = {u: [power_fit(tabs[u], 4, 1e3), power_fit(tabs[u], 4, 1e6)] for u in ("grain", "wall")}
    seconds = time.perf_counter() - t0
    keys = list(rows[0])
    with open(OUT.with_suffix(".csv"), "w", newline="") as fh:
        fh.write(f"# {COMMAND}\n")
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items()})
    OUT.with_suffix(".json").write_text(json.dumps(
        {"command": COMMAND, "seconds": seconds, "per_lambda": tabs, "power_fits": fits, "cusp_check": cusp,
         "refines": REFINES, "k_s": K_S, "r_c": R_C}, indent=1, default=float))
    write_md(rows, tabs, fits, cusp, seconds)
    plot(rows, tabs)
    print(f"done in {seconds:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
