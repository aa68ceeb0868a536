#!/usr/bin/python3
"""Every figure of docs/ from the CSVs the benches write (docs/bench_*.csv):
  - accuracy against run time (docs/accuracy_<name>.png): one line per series, log-log;
  - throughput and stage times (docs/perf_<name>.png): bars, one bar per case.
Usage: /usr/bin/python3 scripts/plot_docs.py [--docs DIR] [--out DIR] [--check]
  (Debian's python3 with python3-matplotlib). --out: write the PNGs there instead of DIR.
  --check: draw every figure into a temporary folder and fail (exit 1) when a committed PNG is not
  what its CSV draws now, when a CSV has no figure, or when a figure is not shown in docs/*.md or
  README.md. CI runs it (tests/CMakeLists.txt: docs_plots), so a plot can never drift from its CSV.
The PNGs carry no date or version text, so the same CSV draws the same bytes with one matplotlib."""
import argparse
import csv
import filecmp
import glob
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "splatsim"
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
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


def read(docs, fname, keep=None):
    with open(os.path.join(docs, fname), newline="") as f:
        return [r for r in csv.DictReader(f) if keep is None or keep(r)]


def save(fig, out_dir, png):
    fig.tight_layout()
    path = os.path.join(out_dir, png)
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return path


def accuracy_figure(docs, out_dir, spec):
    fname, name, title, xc, xl, yc, yl, sc, sfmt, lc, keep = spec
    rows = read(docs, fname, keep)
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
    return save(fig, out_dir, f"accuracy_{name}.png"), len(rows)


# Throughput figures: (csv file, figure name, title, value column, value label, bar label (a
# function of the row), row filter or None, log scale?, target column or None). One horizontal bar
# per row, in the CSV's order, the value printed at the bar's end; several rows with the same
# label (repeated runs) are drawn as one bar at their median with the range as an error bar.
def num(r, c):
    v = r.get(c, "")
    return float(v) if v not in ("", None) else float("nan")


PERF = [
    ("bench_mpm_throughput.csv", "mpm_throughput", "MPM substep throughput (bench_mpm_throughput)",
     "median_particle_steps_per_s", "particle-steps per second (median of the runs)",
     lambda r: f"{r['material']}, {int(float(r['particles'])):,} particles, {r['threads']} thr"
               + ("" if r["start_order"] == "cell" and r["sort_every"] == "-1"
                  else f", {r['start_order']} start, sort every {r['sort_every']}"),
     None, False, None),
    ("bench_cell_list_sort.csv", "cell_list_sort", "Cell-list sort (bench_cell_list_sort)",
     "mparticles_per_s", "million particles sorted per second (median)",
     lambda r: f"{r['input']}, {int(float(r['particles'])):,}, {r['threads']} thr", None, False, None),
    ("bench_splat_fill.csv", "splat_fill", "Splats to particles, stage by stage (bench_splat_fill)",
     "seconds", "seconds", lambda r: r["stage"], lambda r: float(r["seconds"]) > 1e-4, False, "target_s"),
    ("bench_sdf_bake.csv", "sdf_bake", "Collision-mesh SDF bake (bench_sdf_bake)", None, "seconds",
     None, None, False, None),  # stages are columns: drawn by sdf_bake_figure
    ("bench_sdf_sampling.csv", "sdf_sampling", "SDF queries (bench_sdf_sampling)", "median_msamples_per_s",
     "million queries per second (median)", lambda r: f"{r['sampler']}, {r['query']}, {r['order']}, {r['threads']} thr",
     None, False, None),
    ("bench_rigid_humanoid.csv", "rigid_humanoid", "One MuJoCo humanoid with contacts (bench_rigid_humanoid)",
     "steps_per_s", "steps per second (all humanoids together)",
     lambda r: f"{r['run']}, {r['humanoids']} humanoid(s) on {r['threads']} thr", None, False, None),
    ("bench_rigid_batch.csv", "rigid_batch", "Articulations stepped together (bench_rigid_batch)",
     "artsteps_per_s", "articulation-steps per second (median run)",
     lambda r: f"{r['instances']} x {r['model']}, {r['threads']} thr", None, True, None),
    ("bench_xpbd_cloth.csv", "xpbd_cloth", "XPBD cloth 200 x 200, 5 substeps (bench_xpbd_cloth)",
     "median_ms_per_step", "ms per step (median step of a run)",
     lambda r: f"{r['parallel']}, {r['threads']} thr", None, False, "target_ms"),
    ("bench_xpbd_vs_pbd.csv", "xpbd_vs_pbd", "Cloth against PositionBasedDynamics", "ms_per_step", "ms per step",
     lambda r: f"{r['engine']}, {r['parallel']}, {r['threads']} thr", None, False, None),
    ("bench_xpbd_bodies.csv", "xpbd_bodies", "PBF and tet soft body (bench_xpbd_bodies)", "ms_per_step", "ms per step",
     lambda r: f"{r['case']}: {int(float(r['elements'])):,} {r['element_kind']}, {r['substeps']} x {r['iterations']}, {r['threads']} thr",
     None, False, None),
    ("bench_sph_dambreak.csv", "sph_dambreak", "SPH dam break (bench_sph_dambreak)", "ms_per_substep",
     "ms per substep", lambda r: f"{r['method']}, {int(float(r['particles'])):,} particles, {r['threads']} thr",
     None, False, None),
    ("bench_render_splat.csv", "render_splat", "Preview rasterizer (bench_render_splat)", "frame_median_s",
     "seconds per frame (median)", lambda r: f"{r['case']}, {r['width']} x {r['height']}, {r['threads']} thr",
     None, False, "target_s"),
    ("bench_scenes.csv", "scenes", "Shipped scenes: wall time and where it goes (scripts/scene_timings.py)", None,
     "seconds", None, None, False, None),  # drawn by scenes_figure
]


def si(v):
    """3 significant digits with an SI prefix: 9.44 M, 23.3, 0.181."""
    for scale, prefix in ((1e9, " G"), (1e6, " M"), (1e3, " k")):
        if abs(v) >= scale:
            return f"{v / scale:.3g}{prefix}"
    return f"{v:.3g}"


def bars(ax, labels, values, lo=None, hi=None, log=False, targets=None):
    ys = list(range(len(labels)))[::-1]
    ax.barh(ys, values, color="#4c72b0",
            xerr=None if lo is None else [[v - a for v, a in zip(values, lo)], [b - v for v, b in zip(values, hi)]],
            capsize=2)
    ax.set_yticks(ys)
    ax.set_yticklabels(labels, fontsize=7)
    if log:
        ax.set_xscale("log")
    for y, v, end in zip(ys, values, hi if hi is not None else values):
        ax.annotate(si(v), (max(v, end), y), textcoords="offset points", xytext=(4, -3), fontsize=7)
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: si(v) if v else "0"))
    if targets:
        for y, t in zip(ys, targets):
            if t == t and t > 0:
                ax.plot([t, t], [y - 0.4, y + 0.4], color="#c44e52", lw=2)
        ax.plot([], [], color="#c44e52", lw=2, label="target")
        ax.legend(fontsize=7, loc="lower right")
    ax.grid(True, axis="x", which="both", alpha=0.3)
    ax.set_xlim(right=ax.get_xlim()[1] * (3 if log else 1.15))


def perf_figure(docs, out_dir, spec):
    fname, name, title, vc, vl, label, keep, log, tc = spec
    if name == "sdf_bake":
        return sdf_bake_figure(docs, out_dir, spec)
    if name == "scenes":
        return scenes_figure(docs, out_dir, spec)
    rows = read(docs, fname, keep)
    groups = {}
    for r in rows:
        groups.setdefault(label(r), []).append(r)
    labels = list(groups)
    med, lo, hi, targets = [], [], [], []
    for k in labels:
        vs = sorted(num(r, vc) for r in groups[k])
        med.append(vs[len(vs) // 2] if len(vs) % 2 else 0.5 * (vs[len(vs) // 2 - 1] + vs[len(vs) // 2]))
        lo.append(vs[0])
        hi.append(vs[-1])
        targets.append(num(groups[k][0], tc) if tc else float("nan"))
    fig, ax = plt.subplots(figsize=(7.2, 0.8 + 0.32 * len(labels)), dpi=120)
    bars(ax, labels, med, lo, hi, log, targets if tc else None)
    ax.set_xlabel(vl)
    ax.set_title(title, fontsize=10)
    return save(fig, out_dir, f"perf_{name}.png"), len(rows)


def sdf_bake_figure(docs, out_dir, spec):
    fname, name, title = spec[:3]
    rows = read(docs, fname)
    stages = [("load_s", "load (assimp)"), ("bvh_s", "BVH + winding tree"), ("distance_s", "distances"),
              ("sign_s", "signs"), ("copy_s", "copy to device"), ("total_s", "total")]
    fig, ax = plt.subplots(figsize=(7.2, 0.8 + 0.32 * len(stages) * len(rows)), dpi=120)
    labels, values = [], []
    for r in rows:
        for c, l in stages:
            labels.append(f"{r['mesh']} {r['resolution']}^3, {r['threads']} thr: {l}")
            values.append(num(r, c))
    bars(ax, labels, values, targets=[5.0 if l.endswith("total") else float("nan") for l in labels])
    ax.set_xlabel("seconds")
    ax.set_title(title, fontsize=10)
    return save(fig, out_dir, f"perf_{name}.png"), len(rows)


def scenes_figure(docs, out_dir, spec):
    """One stacked bar per scene: wall seconds split into each solver's and coupler's fenced time
    (summary.json's seconds) and the rest (set-up, output, the World loop)."""
    fname, name, title = spec[:3]
    rows = read(docs, fname)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    parts = list(dict.fromkeys(r["part"] for r in rows if r["part"] != "wall"))
    fig, ax = plt.subplots(figsize=(7.2, 1.2 + 0.45 * len(scenes)), dpi=120)
    ys = list(range(len(scenes)))[::-1]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    left = [0.0] * len(scenes)
    for k, part in enumerate(parts + ["other"]):
        widths = []
        for i, sc in enumerate(scenes):
            mine = {r["part"]: float(r["seconds"]) for r in rows if r["scene"] == sc}
            w = mine.get(part, 0.0) if part != "other" else max(0.0, mine["wall"] - sum(
                v for p, v in mine.items() if p != "wall"))
            widths.append(w)
        ax.barh(ys, widths, left=left, color=colours[k % len(colours)] if part != "other" else "#bbbbbb", label=part)
        left = [a + b for a, b in zip(left, widths)]
    for y, sc, total in zip(ys, scenes, left):
        ax.annotate(f"{total:.3g} s", (total, y), textcoords="offset points", xytext=(3, -3), fontsize=7)
    ax.set_yticks(ys)
    ax.set_yticklabels(scenes, fontsize=7)
    ax.set_xlabel("wall seconds (other: set-up, writing frames, the World loop)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, ncol=3, loc="lower right")
    ax.set_xlim(right=max(left) * 1.15)
    return save(fig, out_dir, f"perf_{name}.png"), len(rows)


def draw_all(docs, out_dir):
    made = {}
    for spec in PLOTS:
        if os.path.exists(os.path.join(docs, spec[0])):
            made[spec[0]] = accuracy_figure(docs, out_dir, spec)
    for spec in PERF:
        if os.path.exists(os.path.join(docs, spec[0])):
            made[spec[0]] = perf_figure(docs, out_dir, spec)
    return made


def check(docs):
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        made = draw_all(docs, tmp)
        for fname in sorted(os.path.basename(p) for p in glob.glob(os.path.join(docs, "bench_*.csv"))):
            if fname not in made:
                problems.append(f"{fname}: no figure is drawn from it (add it to PLOTS or PERF)")
        texts = ""
        for md in glob.glob(os.path.join(docs, "*.md")) + [os.path.join(docs, "..", "README.md")]:
            if os.path.exists(md):
                texts += open(md, encoding="utf-8").read()
        for fname, (path, n) in sorted(made.items()):
            png = os.path.basename(path)
            committed = os.path.join(docs, png)
            if not os.path.exists(committed):
                problems.append(f"{png}: drawn from {fname} but not in {docs} (run scripts/plot_docs.py)")
            elif not filecmp.cmp(path, committed, shallow=False):
                problems.append(f"{png}: not what {fname} draws now (run scripts/plot_docs.py and commit the PNG)")
            if f"]({png})" not in texts and f"](docs/{png})" not in texts:
                problems.append(f"{png}: not shown in docs/*.md or README.md (![...]({png}))")
        print(f"checked {len(made)} figures")
    for p in problems:
        print("FAIL " + p)
    return 1 if problems else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--docs", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--markdown", action="store_true", help="print each bar figure's numbers as a markdown table")
    a = ap.parse_args()
    if a.out:
        os.makedirs(a.out, exist_ok=True)
    if a.check:
        sys.exit(check(a.docs))
    if a.markdown:
        for spec in PERF:
            fname, name, title, vc, vl, label, keep, log, tc = spec
            if vc is None or not os.path.exists(os.path.join(a.docs, fname)):
                continue
            groups = {}
            for r in read(a.docs, fname, keep):
                groups.setdefault(label(r), []).append(num(r, vc))
            print(f"\n{title}\n\n| case | {vl} | runs |\n|---|---:|---|")
            for k, vs in groups.items():
                vs = sorted(vs)
                print(f"| {k} | {vs[len(vs) // 2]:.4g} | {', '.join(f'{v:.4g}' for v in vs)} |")
        return
    for fname, (path, n) in draw_all(a.docs, a.out or a.docs).items():
        print(f"wrote {path} ({n} rows of {fname})")


if __name__ == "__main__":
    main()
