"""The paper's network model against the continuum on simple-cubic lattices with flat contacts (issue 14, parts 2-4).

FE (netheat.fe, symmetry cell [0, c]^3, three refinements, Richardson-extrapolated with the GCI uncertainty) and
netheat's network (periodic 4x4x4 SC cell, ``periodic_conductivity``, model 'bob' with continuum gas: Smoluchowski
off, k_g' = k_g) of the same lattice: spheres of radius R with flat contacts of radius a, kappa = k_s / k_g = 10,
100, 1000, 1e4 and vacuum, a / R = 0.02, 0.05, 0.1, 0.2.

The network needs an overlap d: netheat's contact radius is the Hertz one, (M4) r_cont = sqrt(r_ij d / 2) with
r_ij = R for equal grains, not the geometric sqrt(R d - d^2 / 4) of truncated spheres. Two ways to give the network
the FE's contact:

- 'hertz' (the main column): d = 2 a^2 / R, so the network's r_cont is a; its centre distance 2R - 2a^2/R is
  then a^2/R shorter than the FE lattice's 2 sqrt(R^2 - a^2) (0.1 % at a = 0.02 R, 1 % at 0.2 R);
- 'same-lattice': d = 2R - 2 sqrt(R^2 - a^2) (the FE's spacing) and contact_radius_scale = a / sqrt(R d / 2), so
  both spacing and contact radius equal the FE's.

The model error is k_net / k_FE - 1. Nothing in the model is tuned.

Run:  OMP_NUM_THREADS=1 python validation/fe_lattice_network.py   (writes validation/fe_lattice_network.*)
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import netheat as nh
from netheat.conductance import ContactModel
from netheat.fe import lattice as fl
from netheat.fe._backend import Assembled
from netheat.periodic import periodic_conductivity

HERE = Path(__file__).resolve().parent
OUT = HERE / "fe_lattice_network"
KAPPAS = [10.0, 100.0, 1e3, 1e4]
RATIOS = [0.02, 0.05, 0.1, 0.2]
REFINES = {0.02: [2 * math.sqrt(2.0), 2.0, math.sqrt(2.0)]}
DEFAULT_REFINES = [2.0, math.sqrt(2.0), 1.0]
COMMAND = "OMP_NUM_THREADS=1 python validation/fe_lattice_network.py"
R = 1e-3  # network grain radius [m] (k_eff / k_g does not depend on it)
GAS = nh.Gas.helium(1e5, 300.0)


def fe_cases(a):
    """FE k_eff / k_g for every kappa and k_eff / k_s in vacuum, on three meshes, with Richardson."""
    geom = fl.LATTICES["sc"](a)
    refines = REFINES.get(a, DEFAULT_REFINES)
    out = {k: [] for k in KAPPAS + [math.inf]}
    for ref in refines:
        opts = fl.CellMeshOptions(refine=ref)
        t0 = time.perf_counter()
        mesh = fl.cell_mesh(geom, False, opts)
        asm = Assembled(mesh, 2)
        for k in KAPPAS:
            out[k].append(fl._solve_cell(mesh, geom, k, 2, "auto", 1e-10, asm, "sc", a))
        vmesh = fl.cell_mesh(geom, True, opts)
        out[math.inf].append(fl._solve_cell(vmesh, geom, math.inf, 2, "auto", 1e-10, None, "sc", a))
        print(f"a={a} refine={ref:.3f}: {mesh.n_cells} + {vmesh.n_cells} cells, {time.perf_counter() - t0:.0f} s",
              flush=True)
    res = {}
    for k, cells in out.items():
        vals = [c.keff_solid if math.isinf(k) else c.keff_gas for c in cells]
        rich = fl.richardson(vals, [c.size for c in cells])
        res[k] = dict(values=vals, n_dofs=[c.n_dofs for c in cells], refines=refines, rich=rich)
    return res


def network(kappa, a, variant):
    """netheat's periodic SC network: k_eff / k_g (k_eff / k_s in vacuum)."""
    if variant == "hertz":
        d = 2 * (a * R) ** 2 / R
        scale = 1.0
    else:
        d = 2 * R - 2 * math.sqrt(R ** 2 - (a * R) ** 2)
        scale = a * R / math.sqrt(R * d / 2)
    vac = math.isinf(kappa)
    gas = nh.Gas.helium(0.0, 300.0) if vac else GAS
    k_s = 1.0 if vac else kappa * GAS.k
    solid = nh.Solid(k=k_s, E=1e9, nu=0.3, molar_mass=0.06, name=f"k_s={k_s:g}")
    cm = ContactModel(solid, gas, smoluchowski=False, contact_radius_scale=scale)
    pk = nh.gallery.simple_cubic((4, 4, 4), radius=R, gap=-d, periodic=(True, True, True))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the alpha clamp warning in vacuum and above lambda = 1e6
        res = periodic_conductivity(pk, cm, "z", solver="direct")
    k = float(res.keff_tensor[2, 2])
    u = res.conductance
    return dict(keff=k / (k_s if vac else GAS.k), r_cont=float(u.r_cont.max()) / R, alpha=float(u.alpha.max()),
                spacing=(2 * R - d) / R, G=float(u.G.max()), H=float(u.H_cont.max()))


def main():
    t0 = time.perf_counter()
    rows = []
    for a in RATIOS:
        fe = fe_cases(a)
        c = math.sqrt(1 - a * a)
        for k in KAPPAS + [math.inf]:
            f = fe[k]
            ri = f["rich"]
            nh_h = network(k, a, "hertz")
            nh_g = network(k, a, "same-lattice")
            holm = 2 * a / (2 * c) * (1.0 if math.isinf(k) else k)  # 2 k_s a / s in units of k_g (k_s in vacuum)
            rows.append(dict(kappa=k, a_over_R=a, fe_coarse=f["values"][0], fe_mid=f["values"][1],
                             fe_fine=f["values"][2], fe=ri.value, fe_unc=ri.uncertainty, order=ri.order,
                             monotone=ri.monotone, n_dofs_fine=f["n_dofs"][2], refines=f["refines"],
                             net_hertz=nh_h["keff"], err_hertz=nh_h["keff"] / ri.value - 1,
                             net_same=nh_g["keff"], err_same=nh_g["keff"] / ri.value - 1,
                             alpha_net=nh_h["alpha"], net_r_cont=nh_h["r_cont"], holm_only=holm,
                             fe_over_holm=ri.value / holm))
            print(rows[-1], flush=True)
    seconds = time.perf_counter() - t0
    keys = [k for k in rows[0] if k != "refines"]
    with open(OUT.with_suffix(".csv"), "w", newline="") as fh:
        fh.write(f"# {COMMAND}\n# k values: k_eff / k_g (kappa = inf: vacuum, k_eff / k_s)\n")
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items() if k in keys})
    OUT.with_suffix(".json").write_text(json.dumps({"command": COMMAND, "seconds": seconds, "rows": rows},
                                                   indent=1, default=float))
    write_md(rows, seconds)
    plot(rows)
    print(f"done in {seconds:.0f} s", file=sys.stderr)


def write_md(rows, seconds):
    def get(k, a):
        return next(r for r in rows if r["kappa"] == k and r["a_over_R"] == a)
    ks = KAPPAS + [math.inf]
    kname = lambda k: "vacuum" if math.isinf(k) else f"{k:g}"  # noqa: E731
    L = ["# SC lattice with flat contacts: netheat's network against the continuum (FE)", "",
         f"Command: `{COMMAND}` ({seconds / 60:.1f} min on one thread). Data: `fe_lattice_network.csv` / `.json`,",
         "figure `fe_lattice_network.png`. k in units of k_g (vacuum: k_s). FE: symmetry cell [0, c]^3, quadratic",
         "curved tetrahedra, three refinements, Richardson value +- GCI. Network: netheat 'bob', Smoluchowski off",
         "(continuum gas), periodic 4x4x4 cell; 'hertz' overlap d = 2a^2/R (network r_cont = a by (M4)), 'same lattice'",
         "overlap = the FE's spacing with r_cont scaled to a.", "",
         "## Model error k_net / k_FE - 1 (hertz overlap; same-lattice in brackets), %", "",
         "| a/R | " + " | ".join(f"kappa={kname(k)}" for k in ks) + " |", "|---" * (len(ks) + 1) + "|"]
    for a in RATIOS:
        L.append(f"| {a:g} | " + " | ".join(
            f"{100 * get(k, a)['err_hertz']:+.1f} ({100 * get(k, a)['err_same']:+.1f})" for k in ks) + " |")
    L += ["", "## FE k_eff (extrapolated +- uncertainty; observed order) and network k_eff", "",
          "| a/R | kappa | FE fine | FE extrapolated | +- | order | net (hertz) | net (same) | Holm only 2k_s a/s | "
          "FE / Holm |", "|---|---|---|---|---|---|---|---|---|---|"]
    for a in RATIOS:
        for k in ks:
            r = get(k, a)
            L.append(f"| {a:g} | {kname(k)} | {r['fe_fine']:.6g} | {r['fe']:.6g} | {r['fe_unc']:.2g} | "
                     f"{r['order']:.2f} | {r['net_hertz']:.5g} | {r['net_same']:.5g} | {r['holm_only']:.5g} | "
                     f"{r['fe_over_holm']:.4f} |")
    L.append("")
    OUT.with_suffix(".md").write_text("\n".join(L))


def plot(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for i, a in enumerate(RATIOS):
        s = [r for r in rows if r["a_over_R"] == a and np.isfinite(r["kappa"])]
        kk = [r["kappa"] for r in s]
        axes[0].errorbar(kk, [r["fe"] for r in s], yerr=[r["fe_unc"] for r in s], fmt="o-", color=f"C{i}",
                         label=f"FE a/R={a:g}")
        axes[0].plot(kk, [r["net_hertz"] for r in s], "s--", color=f"C{i}", mfc="none", label=f"network a/R={a:g}")
        axes[1].plot(kk + [3e4], [100 * r["err_hertz"] for r in s] +
                     [100 * next(r for r in rows if r["a_over_R"] == a and math.isinf(r["kappa"]))["err_hertz"]],
                     "o-", color=f"C{i}", label=f"a/R={a:g}")
    axes[0].set_xscale("log")
    axes[0].set_yscale("log")
    axes[0].set_xlabel(r"$\kappa = k_s/k_g$")
    axes[0].set_ylabel(r"$k_{eff}/k_g$")
    axes[0].legend(fontsize=7)
    axes[0].set_title("SC lattice, flat contacts of radius a")
    axes[1].set_xscale("log")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_xticks(KAPPAS + [3e4])
    axes[1].set_xticklabels([f"{k:g}" for k in KAPPAS] + ["vacuum"])
    axes[1].set_xlabel(r"$\kappa$")
    axes[1].set_ylabel(r"$k_{net}/k_{FE} - 1$ [%]")
    axes[1].set_title("model error of the paper's network (hertz overlap)")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT.with_suffix(".png"), dpi=120)


if __name__ == "__main__":
    main()
