"""Li4SiO4 pebble bed in helium against gas pressure, in a fully periodic cell (paper Sec. 3, Fig. 5 right).

Packing: polydisperse Li4SiO4 pebbles, diameters uniform in 0.25-0.63 mm (the size range of the EU reference
material; the paper's distribution is not given), made by LAMMPS (netheat.lammps.compress_periodic): a dilute
periodic cube pressed isotropically to 0.1 MPa at a softened modulus E/1000, with the real-modulus Hertz
contact radius on the thermal side. keff is the mean of the diagonal of the 3x3 tensor of the periodic cell
(``walls='none'``); the tensor's anisotropy is reported too.

Temperatures 20 C and 500 C (k_s(T) of Li4SiO4, k_g(T) and the mean free path of helium at that T); helium
pressures 10 Pa to 0.4 MPa. Accommodation from the paper's Goodman form (M9): a_T = 0.0750 for Li4SiO4/He.

Compared with (validation-data.md): the Dalle Donne/Reimann correlation B4 at 0.1 MPa (EU-ref Li4SiO4,
0.25-0.63 mm; label S), the Pupeschi fits B1-B3 at 0.12-0.4 MPa (pebbles with 20-30 mol% Li2TiO3; label S,
+-10 %), and ZBS with the Smoluchowski term, gamma = 0.075 (label M), over the whole range.
A size check repeats the 0.1 MPa, 20 C case with half and double the grains (and another seed).

Usage::

    python validation/li4sio4_helium.py [--grains 2000] [--overwrite] [--model bob-sphere]

Writes validation/li4sio4_helium.csv and .png; with ``--model NAME`` other than 'bob' it writes
li4sio4_helium_NAME.{csv,json,png} instead, with the 'bob' keff on the same cell beside it.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import netheat as nh  # noqa: E402
from netheat.io import atomic_write_text  # noqa: E402
from netheat.lammps.periodic_cell import compress_periodic  # noqa: E402

PRESSURES = [10.0, 100.0, 1e3, 1e4, 3e4, 1e5, 1.2e5, 2e5, 4e5]
TEMPS_C = [20.0, 500.0]
STRESS = 1e5  # isotropic mechanical pressure of the cell [Pa]

# validation-data.md section 2.2/2.3 (label S: fits, quoted as printed there)
def dalle_donne(T_C):
    return 0.768 + 4.96e-4 * T_C


PUPESCHI = {0.12e6: (0.879, 3.01e-4), 0.2e6: (0.912, 3.37e-4), 0.4e6: (0.927, 4.17e-4)}
# validation-data.md section 2.4 (label M): ZBS + Smoluchowski, gamma = 0.075, phi 0.64, d = 0.4 mm
ZBS = {20.0: {100: 0.003, 1000: 0.027, 10000: 0.193, 30000: 0.368, 100000: 0.568, 200000: 0.652, 400000: 0.706},
       500.0: {100: 0.002, 1000: 0.017, 10000: 0.146, 30000: 0.330, 100000: 0.604, 200000: 0.742, 400000: 0.841}}


def diameters(n, seed):
    return np.random.default_rng(seed).uniform(0.25e-3, 0.63e-3, n)


def make_cell(n, seed, cache: Path):
    path = cache / f"li4sio4_periodic_{n}_s{seed}.dump"
    if path.exists():
        return nh.read_packing(path), json.loads((cache / (path.name + ".measured.json")).read_text())
    pk, meas = compress_periodic(diameters(n, seed), nh.materials.LI4SIO4, pressure=STRESS, seed=seed)
    nh.write_packing(pk, path)
    (cache / (path.name + ".measured.json")).write_text(json.dumps(meas))
    return pk, meas


def keff_cell(pk, p, T_C, model="bob"):
    res = nh.effective_conductivity(pk, nh.materials.LI4SIO4, nh.Gas.helium(p, T_C + 273.15), walls="none",
                                    model=model)
    K = res.keff_tensor
    return float(np.trace(K) / 3), K, res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grains", type=int, default=2000)
    ap.add_argument("--overwrite", action="store_true")
    ap.add_argument("--model", default="bob", choices=list(nh.conductance.CONTACT_MODELS),
                    help="contact model (model.md); not 'bob': outputs named li4sio4_helium_<model>.*")
    a = ap.parse_args(argv)
    stem = "li4sio4_helium" if a.model == "bob" else f"li4sio4_helium_{a.model}"
    warnings.simplefilter("ignore")
    cache = HERE / ".cache"
    cache.mkdir(exist_ok=True)
    t0 = time.perf_counter()
    pk, meas = make_cell(a.grains, 1, cache)
    print(f"cell: {pk!r}, phi = {meas['phi']:.4f}, pressure {meas['pressure']:.4g} Pa, made in {meas['seconds']:.0f} s")
    rows = []
    for T_C in TEMPS_C:
        for p in PRESSURES:
            k, K, res = keff_cell(pk, p, T_C, a.model)
            aniso = float((np.max(np.diag(K)) - np.min(np.diag(K))) / k)
            ref, label, src = None, "", ""
            if p == 1e5:
                ref, label, src = dalle_donne(T_C), "S", "Dalle Donne/Reimann B4 (EU-ref Li4SiO4)"
            elif p in PUPESCHI:
                c0, c1 = PUPESCHI[p]
                ref, label, src = c0 + c1 * T_C, "S", f"Pupeschi 2017 fit at {p / 1e6:g} MPa (Li4SiO4+Li2TiO3)"
            zbs = ZBS[T_C].get(int(p))
            lam = res.conductance.lam[np.isfinite(res.conductance.lam)]
            rows.append({"T_C": T_C, "p_He_Pa": p, "keff": k, "keff_xx": K[0, 0], "keff_yy": K[1, 1], "keff_zz": K[2, 2],
                         "anisotropy": aniso, "lambda_median": float(np.median(lam)), "reference": ref,
                         "reference_source": src, "label": label,
                         "deviation": None if ref is None else (k - ref) / ref, "ZBS_gamma0.075": zbs,
                         "deviation_ZBS": None if zbs is None else (k - zbs) / zbs})
            if a.model != "bob":
                kb = keff_cell(pk, p, T_C)[0]
                rows[-1].update(model=a.model, keff_bob=kb,
                                deviation_bob=None if ref is None else (kb - ref) / ref)
            print(f"T {T_C:5.0f} C  p {p:8.3g} Pa  keff {k:.4f}  (aniso {aniso:.1%})"
                  + (f"  ref {ref:.3f} ({(k - ref) / ref:+.1%})" if ref else "")
                  + (f"  ZBS {zbs:.3f}" if zbs else ""), flush=True)
    # size and seed check at 0.1 MPa, 20 C
    size_rows = []
    for n, seed in ((a.grains // 2, 1), (a.grains, 2), (2 * a.grains, 1)):
        pk2, m2 = make_cell(n, seed, cache)
        k2, _, _ = keff_cell(pk2, 1e5, 20.0, a.model)
        size_rows.append({"grains": n, "seed": seed, "cell_mm": float(pk2.box.lengths[0] * 1e3), "phi": m2["phi"],
                          "keff": k2})
        print(f"size check: N {n} seed {seed}: L = {pk2.box.lengths[0] * 1e3:.2f} mm, phi {m2['phi']:.4f}, "
              f"keff {k2:.4f}", flush=True)
    base = next(r["keff"] for r in rows if r["T_C"] == 20.0 and r["p_He_Pa"] == 1e5)
    for r in size_rows:
        r["relative_to_base"] = (r["keff"] - base) / base
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    buf.write("\n")
    w2 = csv.DictWriter(buf, fieldnames=list(size_rows[0]))
    w2.writeheader()
    w2.writerows(size_rows)
    atomic_write_text(HERE / f"{stem}.csv", buf.getvalue(), overwrite=a.overwrite)
    plot(rows, HERE / f"{stem}.png", a.overwrite)
    summary = {"grains": pk.n_grains, "phi": meas["phi"], "cell_mm": float(pk.box.lengths[0] * 1e3),
               "seconds": time.perf_counter() - t0, "size_check": size_rows,
               "command": f"python validation/li4sio4_helium.py --grains {a.grains}"
                          + ("" if a.model == "bob" else f" --model {a.model}")}
    atomic_write_text(HERE / f"{stem}.json", json.dumps(summary, indent=1) + "\n", overwrite=a.overwrite)
    print(json.dumps(summary, indent=1))


def plot(rows, path, overwrite):
    from matplotlib.figure import Figure
    if path.exists() and not overwrite:
        raise SystemExit(f"{path} exists; pass --overwrite")
    fig = Figure(figsize=(6.4, 4.4), constrained_layout=True)
    ax = fig.subplots()
    for T_C, c in zip(TEMPS_C, ("tab:blue", "tab:red")):
        sel = [r for r in rows if r["T_C"] == T_C]
        ax.semilogx([r["p_He_Pa"] for r in sel], [r["keff"] for r in sel], "o-", color=c,
                    label=f"netheat, {T_C:.0f} C")
        z = sorted(ZBS[T_C].items())
        ax.semilogx([p for p, _ in z], [v for _, v in z], ":", color=c, label=f"ZBS gamma=0.075, {T_C:.0f} C (M)")
        ax.errorbar([1e5], [dalle_donne(T_C)], yerr=[0.1 * dalle_donne(T_C)], fmt="s", color=c, mfc="none",
                    label=f"Dalle Donne/Reimann, {T_C:.0f} C (S)")
        pp = sorted(PUPESCHI)
        ax.errorbar(pp, [PUPESCHI[p][0] + PUPESCHI[p][1] * T_C for p in pp],
                    yerr=[0.1 * (PUPESCHI[p][0] + PUPESCHI[p][1] * T_C) for p in pp], fmt="^", color=c, mfc="none",
                    label=f"Pupeschi fits, {T_C:.0f} C (S, +-10 %)")
    ax.set_xlabel("helium pressure [Pa]")
    ax.set_ylabel("k_eff [W/m/K]")
    ax.set_title("Li4SiO4 pebbles 0.25-0.63 mm, periodic cell at 0.1 MPa")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
