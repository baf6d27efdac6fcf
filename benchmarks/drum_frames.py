"""The drum in its own frame against the lab frame (operation.frame), on two meshes (not a test).

One revolution (21 s at 0.3 rad/s) of cases/drum.yaml in each frame on each mesh size (6 and 4.2 mm; at 3 mm the
first avalanche took steps of 3e-4 s in the lab frame and the runs were stopped for time): cost (wall time,
cells, steps, rejected steps, Newton iterations) and the rolling bed's measures averaged over its last
quarter revolution (t >= 15.75 s, after the first avalanche): surface angle, mid-chord active depth h/d,
flowing-layer depth and surface speed on the line through the axis, passive departure. Which frame's answer
moves less with the mesh says which discretisation error is the larger. Writes
results/drum_frames.{csv,json,png}; run folders in results/drum_frames/.

    .venv/bin/python benchmarks/drum_frames.py [--sizes 0.006 0.0042] [--frames tumbler lab]
        [--jobs 2] [--collect]
"""
import argparse
import json
import math
from concurrent.futures import ThreadPoolExecutor

from _results import OUT, ROOT, plot_series, read_csv, run_granflow, write_table

from granflow.case import load_case

CASE = ROOT / "cases" / "drum.yaml"
REVOLUTION = 2 * math.pi / abs(load_case(CASE).operation.rotation_speed)      # s
STEADY_FROM = 0.75 * REVOLUTION                # the last quarter revolution
MEASURES = ("angle_deg", "h_over_d_0.5L", "flowing_layer_depth", "surface_speed", "passive_departure")


def folder_for(frame, size):
    return OUT / "drum_frames" / f"{frame}_h{size:g}"


def run(frame, size):
    folder = folder_for(frame, size)
    sets = [f"operation.frame={frame}", f"scene.mesh.size={size}", f"time.end_time={REVOLUTION:.4f}"]
    run_granflow(CASE, folder, sets, silent=True)


def row(frame, size):
    folder = folder_for(frame, size)
    s = json.loads((folder / "summary.json").read_text())
    out = {"frame": frame, "mesh_size": size, "cells": s["cells"], "status": s["status"], "wall_time": s["wall_time"],
           "steps": s["steps"], "rejected_steps": s["rejected_steps"], "newton_total": s["newton_iterations_total"],
           "newton_per_step": s["newton_iterations_per_step"]["mean"]}
    rows = [r for r in read_csv(folder / "tumbler.csv") if r["t"] >= STEADY_FROM - 1e-9]
    for key in MEASURES:
        values = [r[key] for r in rows if isinstance(r[key], float) and math.isfinite(r[key])]
        out[key] = sum(values) / len(values) if values else math.nan
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=float, nargs="+", default=[0.006, 0.0042])
    ap.add_argument("--frames", nargs="+", default=["tumbler", "lab"])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--collect", action="store_true", help="read the run folders, run nothing")
    a = ap.parse_args()
    pairs = [(f, h) for h in a.sizes for f in a.frames]
    if not a.collect:
        with ThreadPoolExecutor(a.jobs) as pool:
            list(pool.map(lambda p: run(*p), pairs))
    rows = [row(f, h) for f, h in pairs if (folder_for(f, h) / "summary.json").is_file()]
    write_table("drum_frames", rows)
    series = []
    for f, style in zip(a.frames, ("o-", "s--")):
        mine = sorted((r for r in rows if r["frame"] == f), key=lambda r: r["mesh_size"])
        series.append((f"{f} frame", [r["mesh_size"] * 1e3 for r in mine], [r["h_over_d_0.5L"] for r in mine], style))
    plot_series("drum_frames", series, "mesh size [mm]", "mid-chord h/d, last quarter revolution")

if __name__ == "__main__":
    main()
