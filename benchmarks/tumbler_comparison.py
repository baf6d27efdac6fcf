"""The thesis's tumbler comparison: drum, SDC and ADC at 0.3 rad/s, and the drum's mid-chord
active depth against the rotation speed.

1. `granflow sweep` of cases/drum.yaml, sdc.yaml, adc.yaml as they stand (60 s, the thesis's): h/d at
   0.2L/0.5L/0.8L, M_p and A_a/A_0 averaged over the run's last two revolutions (report.json), beside the
   thesis's table 3.3, M_p = 16, 19, 24 and the drum's "about one third" (data/thesis_tumblers.csv).
2. `granflow sweep` of the drum over omega = 0.3, 0.6, 0.9, 1.2 rad/s (two revolutions each): the fitted
   exponent of h ~ omega^n and h/d against Q' (eq. 3.6) beside MiDi (n = 0.5) and Felix (n = 0.25).
Writes results/tumbler_comparison.{csv,json} and results/drum_speed_sweep.{csv,json,png}.

    .venv/bin/python benchmarks/tumbler_comparison.py [--jobs 2] [--set scene.mesh.size=0.009] [--part 1|2]
        [--collect]   (part 1 from the member folders already run, e.g. after re-running one tumbler)
"""
import argparse
import csv
import json
import math
import shutil

from _results import OUT, ROOT, write_table

from granflow.sweep import plan, run_members, write_results

SPEEDS = (0.3, 0.6, 0.9, 1.2)


def thesis_values():
    with open(ROOT / "data" / "thesis_tumblers.csv") as f:
        return {r["tumbler"]: r for r in csv.DictReader(line for line in f if not line.startswith("#"))}


def tumblers(jobs, extra, collect=False):
    out = OUT / "tumblers"
    common = list(extra)
    cases = [str(ROOT / "cases" / f"{n}.yaml") for n in ("drum", "sdc", "adc")]
    members = plan(cases, [], common, out)
    if not collect:
        run_members(members, jobs)
    write_results(members, out)
    thesis = thesis_values()
    rows = []
    for m in members:
        s = json.loads((m.folder / "summary.json").read_text())
        report = m.folder / "report.json"
        a = json.loads(report.read_text())["averages"] if report.is_file() else {}
        t = thesis[m.case.scene.family]
        row = {"tumbler": m.case.scene.family, "status": s["status"], "time": s["time"],
               "wall_time": s["wall_time"], "cells": s["cells"], "steps": s["steps"],
               "rejected_steps": s["rejected_steps"], "newton_mean": s["newton_iterations_per_step"]["mean"]}
        row["theta_inertia"] = m.case.physics.rheology.theta_inertia
        row["slip_ratio"] = m.case.material.slip_ratio
        row["passive_departure"] = a.get("passive_departure")
        row["angle_deg"] = a.get("angle_deg")
        row["interface_spread"] = a.get("interface_spread")
        for key in ("h_over_d_0.2L", "h_over_d_0.5L", "h_over_d_0.8L", "mixing_potential", "active_fraction"):
            row[key] = a.get(key)
            row[f"thesis_{key}"] = float(t[key]) if t[key] else None
        rows.append(row)
        print(row, flush=True)
    write_table("tumbler_comparison", rows, {"source": "data/thesis_tumblers.csv (thesis table 3.3, 3.3.5, 3.3.6)"})


def speeds(jobs, extra):
    out = OUT / "drum_speeds"
    # two revolutions at every speed: the end time follows omega, so each speed is planned on its own
    members = [m for w in SPEEDS for m in plan([str(ROOT / "cases" / "drum.yaml")], [f"operation.rotation_speed={w}"],
                                              [f"time.end_time={4 * math.pi / w}",
                                               f"output.interval={2 * math.pi / w / 20}"] + extra, out)]
    run_members(members, jobs)
    result = write_results(members, out)
    rows = [{k: r.get(k) for k in ("operation.rotation_speed", "status", "time", "wall_time", "cells", "steps",
                                   "rejected_steps", "newton_mean", "h_0.5L", "h_over_d_0.5L", "angle_deg",
                                   "active_fraction", "mixing_potential")} for r in result["runs"]]
    write_table("drum_speed_sweep", rows, {"scaling": result.get("active_depth_scaling")})
    if (out / "plots" / "active_depth.png").is_file():
        shutil.copy(out / "plots" / "active_depth.png", OUT / "drum_speed_sweep.png")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", dest="extra", action="append", default=[])
    ap.add_argument("--part", type=int, choices=(1, 2), default=None)
    ap.add_argument("--collect", action="store_true", help="part 1: tabulate the member folders already run")
    args = ap.parse_args()
    if args.part in (None, 1):
        tumblers(args.jobs, args.extra, args.collect)
    if args.part in (None, 2):
        speeds(args.jobs, args.extra)


if __name__ == "__main__":
    main()
