"""Speed of ``nh.structure`` (netheat.microstructure: q6, S6, Voronoi phi_V, surface grains), 1e4 to 1e6 grains.

Scenes: a jittered FCC lattice (gap 0.05 r, jitter 0.015 r: every grain has its own neighbour distances and a
mix of gaps), periodic in x and y, between stored flat walls on z; and one cylinder case at 1e5 (the same
lattice cut by a z cylinder of radius 20 d, plates on z). Goal: 1e6 grains within 60 s on a 2-core machine.

Usage::

    python benchmarks/structure_speed.py [--sizes 1e4 1e5 1e6] [--cylinder 1e5] [--out benchmarks/structure_speed]

writes ``OUT.md`` (a table with the command and the machine) and ``OUT.csv``, and refuses to overwrite them
unless ``--overwrite``.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sys
import time

import freud  # noqa: F401  imported here so that its import time (~0.4 s) is not charged to the first case
import numpy as np

import netheat as nh
from netheat.io import atomic_write_text
from netheat.microstructure import structure

RADIUS = 1e-3
GAP = 0.05 * RADIUS
JITTER = 0.015


def _cells_for(n: int) -> tuple:
    c = (n / 4.0) ** (1.0 / 3.0)
    cx = int(round(c))
    cz = max(1, int(round(n / (4.0 * cx * cx))))
    return cx, cx, cz


def fcc_between_walls(n: int) -> nh.Packing:
    """Jittered FCC of about n grains, periodic in x, y, with stored walls at the z box faces."""
    pk = nh.gallery.fcc(_cells_for(n), RADIUS, gap=GAP, periodic=(True, True, False), jitter=JITTER, seed=1)
    walls = (nh.PlaneWall(2, pk.box.lo[2], "lo"), nh.PlaneWall(2, pk.box.hi[2], "hi"))
    return pk.replace(walls=walls)


def fcc_in_cylinder(n: int, radius_in_d: float = 20.0) -> nh.Packing:
    """The same lattice cut by a z cylinder of radius ``radius_in_d`` diameters, about n grains."""
    R = radius_in_d * 2 * RADIUS
    a = (2 * RADIUS + GAP) * np.sqrt(2.0)
    side = int(np.ceil(2 * R / a)) + 1
    cz = max(1, int(round(n / (4 * np.pi * (R - RADIUS) ** 2 / a ** 2))))
    pk = nh.gallery.fcc((side, side, cz), RADIUS, gap=GAP, periodic=(False, False, False), jitter=JITTER, seed=2)
    c = 0.5 * (pk.box.lo + pk.box.hi)
    rho = np.hypot(pk.positions[:, 0] - c[0], pk.positions[:, 1] - c[1])
    keep = rho <= R - RADIUS * (1 + 3 * JITTER)
    box = nh.Box([c[0] - R, c[1] - R, pk.box.lo[2]], [c[0] + R, c[1] + R, pk.box.hi[2]])
    return nh.Packing(pk.positions[keep], pk.radii[keep], box=box, container=nh.Cylinder(R, (c[0], c[1]), 2))


def run_case(name: str, make, n: int, harmonics: str = "freud") -> dict:
    t0 = time.perf_counter()
    pk = make(n)
    t_make = time.perf_counter() - t0
    load = os.getloadavg()[0]
    c0 = os.times()
    st = structure(pk, on_volume_mismatch="raise", harmonics=harmonics)
    c1 = os.times()
    t = st.timings
    row = {"case": name, "harmonics": harmonics, "n_grains": pk.n_grains, "n_images": st.n_mirror_images,
           "neighbors_s": t["neighbors"], "q6_s": t["q6"], "S6_s": t["S6"], "voronoi_s": t["voronoi"],
           "other_s": t["total"] - t["neighbors"] - t["q6"] - t["S6"] - t["voronoi"],
           "total_s": t["total"], "cpu_s": (c1.user + c1.system) - (c0.user + c0.system), "load_1min": load,
           "build_packing_s": t_make, "S6_mean": st.S6_mean, "phi_V_mean": st.phi_V_mean,
           "n_surface": st.n_surface, "volume_error": st.volume_error,
           "peak_rss_GB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6}
    print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", nargs="*", type=float, default=[1e4, 1e5, 1e6])
    p.add_argument("--cylinder", nargs="*", type=float, default=[1e5])
    p.add_argument("--numpy-sizes", nargs="*", type=float, default=[1e6],
                   help="also time these fcc sizes with harmonics='numpy'")
    p.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "structure_speed"))
    p.add_argument("--overwrite", action="store_true")
    args = p.parse_args(argv)
    rows = [run_case("fcc, walls on z", fcc_between_walls, int(n)) for n in args.sizes]
    rows += [run_case("fcc in cylinder R = 20 d", fcc_in_cylinder, int(n)) for n in args.cylinder]
    rows += [run_case("fcc, walls on z", fcc_between_walls, int(n), "numpy") for n in args.numpy_sizes]

    keys = list(rows[0])
    csv = ",".join(keys) + "\n" + "".join(",".join(f"{r[k]:.6g}" if isinstance(r[k], float) else str(r[k])
                                                   for k in keys) + "\n" for r in rows)
    cmd = "python benchmarks/structure_speed.py " + " ".join(argv if argv is not None else sys.argv[1:])
    head = (f"# netheat.structure speed\n\nCommand: `{cmd.strip()}`  \n"
            f"Machine: {platform.node()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"freud {freud.__version__}, numpy {np.__version__}. Wall-clock seconds of one call of "
            "`structure(packing)`; `build_packing_s` (lattice + Packing validation) is not part of it.\n\n"
            "| case | q6 by | grains | mirror images | 12-NN (cKDTree) | q6 | S6 (numpy) | "
            "Voronoi (freud, with images) | other | total | CPU s | load | S6_mean | phi_V_mean | surface | "
            "volume error | peak RSS |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {r['case']} | {r['harmonics']} | {r['n_grains']} | {r['n_images']} | {r['neighbors_s']:.2f} | "
        f"{r['q6_s']:.2f} | {r['S6_s']:.2f} | {r['voronoi_s']:.2f} | {r['other_s']:.2f} | **{r['total_s']:.1f}** | "
        f"{r['cpu_s']:.1f} | {r['load_1min']:.1f} | {r['S6_mean']:.3f} | "
        f"{r['phi_V_mean']:.4f} | {r['n_surface']} | {r['volume_error']:.1e} | {r['peak_rss_GB']:.1f} GB |\n"
        for r in rows)
    notes = ("\nStages: *12-NN* = scipy cKDTree k-nearest query in float64 (2 workers) and the bond vectors; "
             "*q6* = freud `Steinhardt(l=6)` on that neighbour list (float32, scaled coordinates) and the "
             "reordering to m = -6..6, or with `harmonics='numpy'` the float64 polynomial Y_6m of "
             "`netheat.microstructure.q6_numpy`; *S6* = float64 normalised dot products over the 12 bonds; "
             "*Voronoi* = the "
             "mirror images at the walls (cylinder: 5 tangent planes per wall grain) and freud `Voronoi` (voro++) "
             "over grains + images in the padded periodic box; *other* = bounds, surface rule and volume check. "
             "The script imports freud before the first case (~0.4 s, once per process). *CPU s* = user + system "
             "CPU time of the call (all threads); *load* = the 1-minute load average when the case started: the "
             "machine is shared, and a load above 2 means other jobs took CPU from this one, so wall time "
             "exceeds CPU time.\n")
    atomic_write_text(args.out + ".csv", csv, overwrite=args.overwrite)
    atomic_write_text(args.out + ".md", head + body + notes, overwrite=args.overwrite)
    print(head + body + notes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
