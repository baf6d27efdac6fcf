"""Speed against error of the coupled solver on the drum.

One revolution (t = 2 pi / omega) of cases/drum.yaml at each rotation speed on each mesh: wall time,
cells, dofs, steps, rejected steps, Newton iterations per step (mean, max), status, and the mid-chord
active depth at the end against the finest mesh. Writes results/drum_revolution.{csv,json,png}.

    .venv/bin/python benchmarks/drum_revolution.py [--speeds 0.3 1.2] [--sizes 0.01 0.0075 0.005]
        [--solver case|taylor_hood|equal_order]

--solver: case (the default) runs cases/drum.yaml as it stands (the equal-order element, the full Newton step,
Newton-Krylov on the step's LU): run folders drum_w*_h*, results/drum_revolution.{csv,json,png}. taylor_hood
pins the drum case's solver before 4781092 (_results.TUMBLER_SOLVER_BEFORE: Taylor-Hood, the l2 line search, an
LU every Newton iteration; folders *_th, results/drum_revolution_taylor_hood.*); equal_order that solver with
the equal-order element only (folders *_eo, results/drum_revolution_equal_order.*). Each table's depth
difference is to its own finest mesh.
"""
import argparse
import json
import math

from _results import OUT, ROOT, TUMBLER_SOLVER_BEFORE, plot_series, run_granflow, write_table

# --solver: the run folders' suffix and the settings pinned
SOLVERS = {"case": ("", []),
           "taylor_hood": ("_th", TUMBLER_SOLVER_BEFORE),
           "equal_order": ("_eo", TUMBLER_SOLVER_BEFORE + ["solver.flow_element=equal_order"])}


def folder_solver(name):
    """The --solver a run folder drum_w<omega>_h<size>[suffix] was made with."""
    return next((k for k, (suffix, _) in SOLVERS.items() if suffix and name.endswith(suffix)), "case")


def run(speed, size, folder, extra):
    end = 2 * math.pi / speed
    run_granflow(ROOT / "cases" / "drum.yaml", folder,
                 [f"operation.rotation_speed={speed}", f"scene.mesh.size={size}", "scene.mesh.surface_size=null",
                  f"time.end_time={end}", f"output.interval={end / 20}"] + list(extra))
    return json.loads((folder / "summary.json").read_text())


def mid_chord_depth(folder, speed):
    from granflow.postprocess.fields import FieldSeries
    from granflow.postprocess.tumbler import surface_measures
    series = FieldSeries(folder)
    values = series.at(len(series.times) - 1)
    m = surface_measures(series.x, series.cells, values, series.times[-1], speed, fractions=(0.5,))
    return m["profiles"][0]["active_depth"], m["angle_deg"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.3, 1.2])
    ap.add_argument("--sizes", type=float, nargs="+", default=[0.01, 0.0075, 0.005])
    ap.add_argument("--set", dest="extra", action="append", default=[])
    ap.add_argument("--table-only", action="store_true", help="only rebuild the table from existing runs")
    ap.add_argument("--solver", choices=list(SOLVERS), default="case",
                    help="the case's own solver, or the one before 4781092 on either element")
    args = ap.parse_args()
    suffix, pins = SOLVERS[args.solver]
    extra = pins + args.extra
    if not args.table_only:
        for speed in args.speeds:
            for size in args.sizes:
                run(speed, size, OUT / f"drum_w{speed:g}_h{size:g}{suffix}", extra)
    # the table covers every run folder present, so runs from separate invocations combine
    rows = []
    for folder in sorted(OUT.glob("drum_w*_h*")):
        if not (folder / "summary.json").is_file() or folder_solver(folder.name) != args.solver:
            continue
        s = json.loads((folder / "summary.json").read_text())
        speed = float(folder.name.split("_")[1][1:])
        size = float(folder.name.split("_")[2][1:])
        depth, angle = (None, None)
        if s["status"] == "completed":
            try:
                depth, angle = mid_chord_depth(folder, speed)
            except ValueError:
                pass
        row = {"omega": speed, "mesh_size": size, "cells": s["cells"], "dofs": s["dofs"],
               "status": s["status"], "simulated_time": s["time"], "wall_time": s["wall_time"],
               "steps": s["steps"], "rejected_steps": s["rejected_steps"],
               "newton_mean": s["newton_iterations_per_step"]["mean"],
               "newton_max": s["newton_iterations_per_step"]["max"],
               "mid_chord_active_depth": depth, "surface_angle_deg": angle}
        rows.append(row)
        print(row, flush=True)
    speeds = sorted({r["omega"] for r in rows})
    for speed in speeds:
        sel = [r for r in rows if r["omega"] == speed]
        finest = min(sel, key=lambda r: r["mesh_size"])
        for r in sel:
            ok = r["mid_chord_active_depth"] is not None and finest["mid_chord_active_depth"] is not None
            r["depth_difference_to_finest"] = (abs(r["mid_chord_active_depth"] - finest["mid_chord_active_depth"])
                                               if ok else None)
    name = "drum_revolution" + (f"_{args.solver}" if args.solver != "case" else "")
    write_table(name, rows)
    series = []
    for speed in speeds:
        sel = sorted([r for r in rows if r["omega"] == speed], key=lambda r: r["cells"])
        series.append((f"omega = {speed:g} rad/s", [r["cells"] for r in sel], [r["wall_time"] / 60 for r in sel], "o-"))
    plot_series(name, series, "cells", "wall time per revolution [min]")


if __name__ == "__main__":
    main()
