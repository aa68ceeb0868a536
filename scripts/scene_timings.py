#!/usr/bin/python3
"""Where a run's wall time goes, from the summary.json of `splatsim run`: one CSV row for the wall
time and one for each solver's and coupler's fenced `seconds`, for docs/bench_scenes.csv (plotted by
scripts/plot_docs.py as one stacked bar per scene).
Usage: scripts/scene_timings.py RUN_DIR [RUN_DIR ...] >> docs/bench_scenes.csv   (--header first)"""
import json
import os
import sys

HEADER = "scene,part,seconds,particles,substeps,backend,threads"


def main():
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    if args[0] == "--header":
        print(HEADER)
        args = args[1:]
    for run in args:
        with open(os.path.join(run, "summary.json")) as f:
            s = json.load(f)
        if s.get("status") != "ok":
            sys.exit(f"{run}: status {s.get('status')!r}, not a finished run")
        scene = os.path.basename(s["scene"])
        threads = os.environ.get("OMP_NUM_THREADS", "")
        rows = [("wall", s["wall_seconds"])]
        rows += [(x["name"], x["seconds"]) for x in s.get("solvers", []) if "seconds" in x]
        rows += [(f"{c['mechanism']}", c["seconds"]) for c in s.get("couplers", []) if "seconds" in c]
        for part, sec in rows:
            print(f"{scene},{part},{sec:.6g},{s['particles']},{s['substeps']},{s['backend']},{threads}")


if __name__ == "__main__":
    main()
