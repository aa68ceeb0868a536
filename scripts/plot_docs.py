#!/usr/bin/python3
"""Plots error against run time from the accuracy benches' CSVs (docs/bench_*_accuracy*.csv)
into docs/accuracy_<name>.png, one figure per bench, one line per series.
Usage: /usr/bin/python3 scripts/plot_accuracy.py [docs-dir]   (Debian's python3 with python3-matplotlib)"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# csv file -> (figure name, title, x column, x label, y column, y label, series column or None,
#              series label format, point label column or None, row filter)
PLOTS = [
    ("bench_mpm_accuracy_bar.csv", "mpm_bar", "MPM elastic: vibrating bar (Bardenhagen 2002)",
     "seconds", "run time for one period (s)", "max_vcm_error_rel", "max |v_cm - exact| / amplitude",
     "cfl", "cfl = {}", "dx", None),
    ("bench_rigid_accuracy.csv", "rigid", "Rigid integrators: joint-angle error at t = 1 s",
     "wall_s_per_sim_s", "wall time per simulated second (s)", "q_error_rad", "joint-angle error (rad)",
     ("case", "integrator"), "{} / {}", "dt_s", lambda r: r.get("stable", "1") == "1"),
    ("bench_coupling_accuracy.csv", "coupling", "Rigid <-> MPM: resting-contact force error",
     "seconds", "run time (s)", "force_error", "|F - m g| / (m g)",
     "softness_cells", "softness = {} cells", "dx_m", None),
    ("bench_mpm_accuracy_sand.csv", "mpm_sand", "MPM sand: column-collapse runout (a = 2)",
     "seconds_per_sim_s", "wall time per simulated second (s)", "change_vs_finest",
     "|runout - finest run's| / finest run's", "cfl", "cfl = {}", "cells_per_L0",
     lambda r: float(r["change_vs_finest"]) > 0),
    ("bench_mpm_accuracy_metal.csv", "mpm_metal", "MPM metal: cantilever struck past yield",
     "seconds_per_sim_s", "wall time per simulated second (s)", "change_vs_finest",
     "max over peak and set of |x - finest run's| / finest run's", "cfl", "cfl = {}", "dx",
     lambda r: float(r["change_vs_finest"]) > 0),
    ("bench_mpm_accuracy_snow.csv", "mpm_snow", "MPM snow: snowball thrown at a wall",
     "seconds_per_sim_s", "wall time per simulated second (s)", "change_vs_finest",
     "max over KE left and COM velocity of |x - finest| / finest", "cfl", "cfl = {}", "dx",
     lambda r: float(r["change_vs_finest"]) > 0),
    ("bench_mpm_accuracy_dambreak.csv", "mpm_dambreak", "MPM fluid: dam-break front (Martin & Moyce 1952)",
     "seconds_per_simulated_second", "wall time per simulated second (s)", "max_front_error_rel",
     "max |x_front - experiment| / experiment", "cfl", "cfl = {}", "cells_per_a", None),
    ("bench_xpbd_accuracy.csv", "xpbd", "XPBD at equal cost: substeps x iterations fixed per case",
     "substeps", "substeps (the rest of the fixed budget as iterations)", "error",
     "relative error (see docs/accuracy.md)", "case", "{}", None, None),
]


LABELS = {"dx": "Δx", "dx_m": "Δx", "dt_s": "Δt", "cells_per_a": "a/Δx", "cells_per_L0": "L0/Δx"}


def key(row, col):
    return tuple(row[c] for c in col) if isinstance(col, tuple) else (row[col],)


def main():
    docs = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "docs")
    for fname, name, title, xc, xl, yc, yl, sc, sfmt, lc, keep in PLOTS:
        path = os.path.join(docs, fname)
        if not os.path.exists(path):
            print(f"skip {fname}: not there")
            continue
        with open(path, newline="") as f:
            rows = [r for r in csv.DictReader(f) if keep is None or keep(r)]
        missing = [c for c in ([xc, yc] + list(sc if isinstance(sc, tuple) else (sc,))) if rows and c not in rows[0]]
        if missing:
            sys.exit(f"{fname}: no column(s) {missing}; columns are {list(rows[0])}")
        fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
        series = {}
        for r in rows:
            series.setdefault(key(r, sc), []).append(r)
        for s, rs in series.items():
            rs.sort(key=lambda r: float(r[xc]))
            xs = [float(r[xc]) for r in rs]
            ys = [max(float(r[yc]), 1e-300) for r in rs]
            ax.plot(xs, ys, marker="o", label=sfmt.format(*s))
            if lc:
                for x, y, r in zip(xs, ys, rs):
                    ax.annotate(f"{LABELS.get(lc, lc)}={float(r[lc]):g}", (x, y), textcoords="offset points", xytext=(4, 4),
                                fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        out = os.path.join(docs, f"accuracy_{name}.png")
        fig.savefig(out)
        plt.close(fig)
        print(f"wrote {out} ({len(rows)} points)")


if __name__ == "__main__":
    main()
