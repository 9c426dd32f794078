"""The 'bob-sphere' contact model (model.md section 14, (M32)-(M37)) against the continuum, beside the paper's 'bob'.

1. The contact unit: every row of validation/fe_unit_alpha.csv (grain-grain and grain-wall units, lambda 4 ... 1e6
   and vacuum, r_cont/r_c 0.002 ... 0.0477, h/r_c 2e-6 ... 0.2; the FE there is not re-solved). Of these only
   the beta = 0.1 gas points and the vacuum contacts of validation/contact_model_table.py enter the model's
   tables, and none of those is a row here, so every row is a check.
2. Fresh FE points not used in the tables (validation/contact_model_table.json, 'vacuum_check', 'gas_check').
3. The SC lattice of validation/fe_lattice_network.csv (FE k_eff, kappa 10 ... 1e4 and vacuum, a/R 0.02 ... 0.2):
   netheat's periodic network with each model (Smoluchowski off, Hertz overlap so that r_cont = a).
4. Vacuum: Holm (2 k_s a per contact), Chan & Tien's lattice factors k = c k_s a / R (docs/validation-data.md
   section 7: c = 0.9416 SC, 1.6309 BCC, 2.6633 FCC), the lattice FE (SC; BCC/FCC with --bcc-fcc) and the
   RN_model stored run (analytic random-bed estimate phi Z G / (2 pi R)).

Run:  OMP_NUM_THREADS=1 python validation/contact_model_fe.py [--bcc-fcc]
      (writes validation/contact_model_fe.{csv,json,md,png})
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import netheat as nh
from netheat.conductance import ContactModel, cylinder_resistance, alpha as alpha_paper, sphere_unit
from netheat.periodic import periodic_conductivity

HERE = Path(__file__).resolve().parent
OUT = HERE / "contact_model_fe"
COMMAND = "OMP_NUM_THREADS=1 python validation/contact_model_fe.py"
K_S, R_C = 100.0, 1.0
R = 1e-3
GAS = nh.Gas.helium(1e5, 300.0)
CHAN_TIEN = {"sc": 0.9416, "bcc": 1.6309, "fcc": 2.6633}
HOLM_NET = {"sc": 1.0, "bcc": math.sqrt(3.0), "fcc": 2.0 * math.sqrt(2.0)}   # network of Holm contacts
RN_RUN = dict(phi=0.61399, Z=5.3375, a=14.19e-6, k_s=2.553, R=0.5e-3, keff_network=0.076275, keff_analytic=0.075594)


def read_csv(path):
    return list(csv.DictReader(line for line in open(path) if not line.startswith("#")))


def sphere_unit_q(lam, a, h, wall):
    """bob-sphere G of the FE unit (k_s = 100, r_c = 1, continuum gas) / (k_s r_c)."""
    k_g = 0.0 if math.isinf(lam) else K_S / lam
    G = sphere_unit(K_S, k_g, lam, R_C, math.inf if wall else R_C, a, h)[0]
    return float(G) / (K_S * R_C)


def bob_unit_q(lam, a, wall):
    """the paper's vacuum G (for rows where fe_unit_alpha.csv has none): 2 k_s a in series with the cylinders."""
    Hs = 2.0 * K_S * a
    R_c = float(cylinder_resistance(R_C, K_S, float(alpha_paper(lam)), R_C))
    return 1.0 / (1.0 / Hs + (1.0 if wall else 2.0) * R_c) / (K_S * R_C)


def unit_part():
    rows = []
    for r in read_csv(HERE / "fe_unit_alpha.csv"):
        lam, a, h, wall = float(r["lam"]), float(r["r_cont"]), float(r["gap"]), r["unit"] == "wall"
        q_fe = float(r["q_fe"])
        q_new = sphere_unit_q(lam, a, h, wall)
        rows.append(dict(unit=r["unit"], kind=r["kind"], r_cont=a, gap=h, lam=lam, q_fe=q_fe,
                         q_fe_unc=float(r["q_fe_unc"]), err_bob=float(r["unit_error"]), q_sphere=q_new,
                         err_sphere=q_new / q_fe - 1.0))
    return rows


def fresh_part():
    tab = json.loads((HERE / "contact_model_table.json").read_text())
    out = []
    for v in tab["vacuum_check"]:
        a = v["a_over_r"]
        q = sphere_unit_q(math.inf, a, 0.0, False)
        out.append(dict(kind="vacuum", x=a, fe=v["q_fe"], sphere=q, err_sphere=q / v["q_fe"] - 1.0,
                        err_bob=bob_unit_q(math.inf, a, False) / v["q_fe"] - 1.0))
    for g in tab["gas_check"]:
        q = sphere_unit_q(g["lam"], g["a_over_r"], 0.0, False)
        qb = 1.0 / (1.0 / g["q_bob"] + 2.0 * float(cylinder_resistance(R_C, K_S, float(alpha_paper(g["lam"])), R_C))
                    * K_S * R_C)
        out.append(dict(kind="gas beta=0.1", x=g["lam"], fe=g["q_fe"], sphere=q, err_sphere=q / g["q_fe"] - 1.0,
                        err_bob=qb / g["q_fe"] - 1.0))
    return out


def network(kappa, a, model, lattice="sc"):
    d = 2 * (a * R) ** 2 / R   # Hertz overlap: r_cont = sqrt(r_ij d / 2) = a
    vac = math.isinf(kappa)
    gas = nh.Gas.helium(0.0, 300.0) if vac else GAS
    k_s = 1.0 if vac else kappa * GAS.k
    solid = nh.Solid(k=k_s, E=1e9, nu=0.3, molar_mass=0.06, name=f"k_s={k_s:g}")
    cm = ContactModel(solid, gas, model=model, smoluchowski=False)
    if lattice == "sc":
        pk = nh.gallery.simple_cubic((4, 4, 4), radius=R, gap=-d, periodic=(True, True, True))
    else:
        pk = nh.gallery.fcc((2, 2, 2), radius=R, gap=-d, periodic=(True, True, True))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = periodic_conductivity(pk, cm, "z", solver="direct")
    return float(res.keff_tensor[2, 2]) / (k_s if vac else GAS.k)


def lattice_part():
    out = []
    for r in read_csv(HERE / "fe_lattice_network.csv"):
        kappa, a = float(r["kappa"]), float(r["a_over_R"])
        k_new = network(kappa, a, "bob-sphere")
        out.append(dict(kappa=kappa, a_over_R=a, fe=float(r["fe"]), fe_unc=float(r["fe_unc"]),
                        net_bob=float(r["net_hertz"]), err_bob=float(r["err_hertz"]), net_sphere=k_new,
                        err_sphere=k_new / float(r["fe"]) - 1.0))
    return out


def vacuum_part(bcc_fcc: bool):
    """k_eff / (k_s a / R) of each lattice in vacuum: Chan & Tien c, Holm network, the two models, FE."""
    fe_sc = {float(r["a_over_R"]): float(r["fe"]) for r in read_csv(HERE / "fe_lattice_network.csv")
             if math.isinf(float(r["kappa"]))}
    out = []
    for lat in ("sc", "bcc", "fcc"):
        for a in (0.02, 0.05, 0.1, 0.2):
            G_sphere = sphere_unit(1.0, 0.0, math.inf, 1.0, 1.0, a, 0.0)[0] / (2.0 * a)   # / Holm
            G_bob = bob_unit_q(math.inf, a, False) * K_S / (2.0 * K_S * a)
            row = dict(lattice=lat, a_over_R=a, chan_tien=CHAN_TIEN[lat], holm=HOLM_NET[lat],
                       bob=HOLM_NET[lat] * G_bob, sphere=HOLM_NET[lat] * float(G_sphere), fe=float("nan"))
            if lat == "sc":
                row["fe"] = fe_sc[a] / a   # k_eff / k_s / (a / R), R = 1 in the FE cell
                # spacing: the FE cell has centre distance 2 sqrt(R^2 - a^2), the Holm/C&T/network 2R
                row["net_sphere_periodic"] = network(math.inf, a, "bob-sphere") / a
            elif bcc_fcc and a == 0.1:
                # two meshes only (refine 2, sqrt 2): the finest value, its change from the coarser as the error
                from netheat.fe import lattice_keff
                t0 = time.perf_counter()
                vals = [lattice_keff(lat, math.inf, a, refine=r) / a for r in (2.0, math.sqrt(2.0))]
                row["fe"], row["fe_change"] = vals[-1], vals[-1] - vals[0]
                print(f"FE {lat} vacuum a/R={a}: {vals} ({time.perf_counter() - t0:.0f} s)", flush=True)
            out.append(row)
    rn = dict(RN_RUN)
    a_r = rn["a"] / rn["R"]
    g_sph = float(sphere_unit(rn["k_s"], 0.0, math.inf, rn["R"], rn["R"], rn["a"], 0.0)[0])
    g_bob = bob_unit_q(math.inf, a_r, False) * K_S * R_C / (K_S * R_C) * rn["k_s"] * rn["R"]
    est = lambda G: rn["phi"] * rn["Z"] * G / (2.0 * math.pi * rn["R"])  # noqa: E731
    rn.update(G_holm=2 * rn["k_s"] * rn["a"], G_sphere=g_sph, G_bob=g_bob, keff_holm=est(2 * rn["k_s"] * rn["a"]),
              keff_sphere=est(g_sph), keff_bob=est(g_bob))
    return out, rn


def fmt(x, p=1):
    return "-" if x is None or not np.isfinite(x) else f"{100 * x:+.{p}f}"


def write_md(unit, fresh, lat, vac, rn, seconds, bcc_fcc):
    L = []
    L.append("# The 'bob-sphere' contact model against the continuum (unit FE, lattice FE, vacuum references)\n")
    L.append(f"Command: `{COMMAND}{' --bcc-fcc' if bcc_fcc else ''}` ({seconds / 60:.1f} min on one thread). Data: "
             "`contact_model_fe.csv` (unit rows), `contact_model_fe.json` (everything), figure "
             "`contact_model_fe.png`. Model: model.md section 14, (M32)-(M37); its FE inputs from "
             "`validation/contact_model_table.py` (`contact_model_table.json`). The paper's 'bob' numbers are "
             "those committed in `fe_unit_alpha.csv` / `fe_lattice_network.csv`. Errors are model / FE - 1 in %.\n")
    lams = sorted({r["lam"] for r in unit})
    for u in ("grain", "wall"):
        L.append(f"\n## {u} unit: G_model / G_FE - 1, % — bob-sphere (bob)\n")
        L.append("| geometry | " + " | ".join("vac" if math.isinf(x) else f"lam={x:g}" for x in lams) + " |")
        L.append("|---|" + "---|" * len(lams))
        geoms = []
        for r in unit:
            g = (r["kind"], r["r_cont"], r["gap"])
            if r["unit"] == u and g not in geoms:
                geoms.append(g)
        for g in geoms:
            cells = []
            for lam in lams:
                m = [r for r in unit
                     if r["unit"] == u and (r["kind"], r["r_cont"], r["gap"]) == g and r["lam"] == lam]
                cells.append(f"{fmt(m[0]['err_sphere'])} ({fmt(m[0]['err_bob'])})" if m else "-")
            name = f"r_cont/r_c={g[1]:g}" if g[0] == "contact" else f"h/r_c={g[2]:g}"
            L.append(f"| {name} | " + " | ".join(cells) + " |")
    L.append("\n### Summary over the unit rows\n")
    L.append("| rows | n | bob max abs | bob rows > 10 % | bob-sphere max abs | bob-sphere rows > 10 % |")
    L.append("|---|---|---|---|---|---|")
    groups = [("all", lambda r: True), ("lam <= 30", lambda r: r["lam"] <= 30),
              ("100 <= lam <= 1e4", lambda r: 100 <= r["lam"] <= 1e4),
              ("lam >= 1e5 and vacuum", lambda r: r["lam"] >= 1e5),
              ("contacts", lambda r: r["kind"] == "contact"), ("gaps", lambda r: r["kind"] == "gap")]
    for name, f in groups:
        sel = [r for r in unit if f(r)]
        eb = np.array([r["err_bob"] for r in sel])
        es = np.array([r["err_sphere"] for r in sel])
        L.append(f"| {name} | {len(sel)} | {100 * np.abs(eb).max():.1f} | {int((np.abs(eb) > 0.1).sum())} | "
                 f"{100 * np.abs(es).max():.1f} | {int((np.abs(es) > 0.1).sum())} |")
    L.append("\n## Fresh FE points (not in the model's tables), grain-grain unit\n")
    L.append("| point | FE q | bob-sphere q | bob-sphere % | bob % |")
    L.append("|---|---|---|---|---|")
    for f in fresh:
        lab = f"vacuum a/r={f['x']:g}" if f["kind"] == "vacuum" else f"gas beta=0.1, lam={f['x']:g}"
        L.append(f"| {lab} | {f['fe']:.6g} | {f['sphere']:.6g} | {fmt(f['err_sphere'], 2)} | {fmt(f['err_bob'], 1)} |")
    L.append("\n## SC lattice: k_net / k_FE - 1, % — bob-sphere (bob)\n")
    kap = sorted({r["kappa"] for r in lat})
    L.append("| a/R | " + " | ".join("vacuum" if math.isinf(k) else f"kappa={k:g}" for k in kap) + " |")
    L.append("|---|" + "---|" * len(kap))
    for a in sorted({r["a_over_R"] for r in lat}):
        cells = []
        for k in kap:
            m = [r for r in lat if r["a_over_R"] == a and r["kappa"] == k][0]
            cells.append(f"{fmt(m['err_sphere'])} ({fmt(m['err_bob'])})")
        L.append(f"| {a:g} | " + " | ".join(cells) + " |")
    L.append("\n| a/R | kappa | FE | +- | net bob | net bob-sphere |")
    L.append("|---|---|---|---|---|---|")
    for r in lat:
        kap_s = "vacuum" if math.isinf(r["kappa"]) else f"{r['kappa']:g}"
        L.append(f"| {r['a_over_R']:g} | {kap_s} | {r['fe']:.6g} | {r['fe_unc']:.2g} | {r['net_bob']:.5g} | "
                 f"{r['net_sphere']:.5g} |")
    L.append("\n## Vacuum: k_eff / (k_s a / R) of regular lattices\n")
    L.append("Chan & Tien's c (docs/validation-data.md section 7); 'Holm network' = contacts of 2 k_s a only; the "
             "models' values are the Holm network times G_unit / (2 k_s a) (a perfect lattice's network is "
             "uniform); SC also from netheat's periodic network. FE: the lattice cell (centre distance "
             "2 sqrt(R^2 - a^2) instead of 2R: below 1 % at a/R <= 0.1, 2 % at 0.2).\n")
    L.append("| lattice | a/R | Chan & Tien | Holm network | bob | bob-sphere | bob-sphere periodic network | FE |")
    L.append("|---|---|---|---|---|---|---|---|")
    for v in vac:
        fe = f"{v['fe']:.4f}" if np.isfinite(v["fe"]) else "-"
        if "fe_change" in v:
            fe += f" (coarser mesh {v['fe'] - v['fe_change']:.4f}; SC: Richardson value)"
        L.append(f"| {v['lattice'].upper()} | {v['a_over_R']:g} | {v['chan_tien']:.4f} | {v['holm']:.4f} | "
                 f"{v['bob']:.4f} | {v['sphere']:.4f} | {v.get('net_sphere_periodic', float('nan')):.4f} | "
                 f"{fe} |")
    L.append("\nRN_model stored run (SIM, docs/validation-data.md section 7.1; phi = 0.61399, Z = 5.3375, "
             "a = 14.19 um, R = 0.5 mm, k_s = 2.553 W/m/K): the analytic estimate phi Z G / (2 pi R) with each "
             "model's G (the packing itself is not stored, so no network run).\n")
    L.append("| | G per contact [W/K] | keff estimate [W/m/K] |")
    L.append("|---|---|---|")
    L.append(f"| RN_model network (their run) | - | {rn['keff_network']:.6f} |")
    L.append(f"| RN_model analytic (their run, 2 k_s a) | {rn['G_holm']:.4e} | {rn['keff_analytic']:.6f} |")
    L.append(f"| Holm 2 k_s a (recomputed) | {rn['G_holm']:.4e} | {rn['keff_holm']:.6f} |")
    L.append(f"| netheat bob (alpha at clamped lambda = 1e6) | {rn['G_bob']:.4e} | {rn['keff_bob']:.6f} |")
    L.append(f"| netheat bob-sphere | {rn['G_sphere']:.4e} | {rn['keff_sphere']:.6f} |")
    (OUT.with_suffix(".md")).write_text("\n".join(L) + "\n")


def plot(unit, lat):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for model, mk in (("bob", "o"), ("sphere", "s")):
        for kind, col in (("contact", "C0"), ("gap", "C1")):
            sel = [r for r in unit if r["kind"] == kind]
            lam = np.array([1e7 if math.isinf(r["lam"]) else r["lam"] for r in sel])
            ax[0].scatter(lam, [100 * r[f"err_{model}"] for r in sel], marker=mk, s=14, c=col,
                          alpha=0.4 if model == "bob" else 0.9,
                          label=f"{'bob' if model == 'bob' else 'bob-sphere'} {kind}s")
    ax[0].set_xscale("log"); ax[0].axhspan(-10, 10, color="0.9", zorder=0); ax[0].set_xlabel("lambda (1e7: vacuum)")
    ax[0].set_ylabel("G_model / G_FE - 1 [%]"); ax[0].set_title("contact units (grain and wall)")
    ax[0].legend(fontsize=7)
    for model, ls in (("bob", "--"), ("sphere", "-")):
        for i, a in enumerate(sorted({r["a_over_R"] for r in lat})):
            sel = sorted([r for r in lat if r["a_over_R"] == a], key=lambda r: r["kappa"])
            k = [1e6 if math.isinf(r["kappa"]) else r["kappa"] for r in sel]
            ax[1].plot(k, [100 * r[f"err_{model}"] for r in sel], ls, marker="o", c=f"C{i}",
                       label=f"a/R={a:g} {'bob' if model == 'bob' else 'bob-sphere'}")
    ax[1].set_xscale("log"); ax[1].axhspan(-10, 10, color="0.9", zorder=0); ax[1].set_xlabel("kappa (1e6: vacuum)")
    ax[1].set_title("SC lattice, network vs FE"); ax[1].legend(fontsize=6, ncol=2)
    fig.tight_layout(); fig.savefig(OUT.with_suffix(".png"), dpi=120)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bcc-fcc", action="store_true",
                   help="also solve the BCC/FCC vacuum lattice FE (a/R = 0.1, two meshes)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    unit = unit_part()
    fresh = fresh_part()
    lat = lattice_part()
    vac, rn = vacuum_part(args.bcc_fcc)
    seconds = time.perf_counter() - t0
    with open(OUT.with_suffix(".csv"), "w", newline="") as f:
        f.write(f"# {COMMAND}\n")
        w = csv.DictWriter(f, fieldnames=list(unit[0]))
        w.writeheader(); w.writerows(unit)
    OUT.with_suffix(".json").write_text(json.dumps({"command": COMMAND, "seconds": seconds, "unit": unit,
                                                    "fresh": fresh, "lattice": lat, "vacuum": vac, "rn_model": rn},
                                                   indent=1, default=float))
    write_md(unit, fresh, lat, vac, rn, seconds, args.bcc_fcc)
    plot(unit, lat)
    print(OUT.with_suffix(".md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
