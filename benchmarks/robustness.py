"""Robustness of the rheology laws on every shipped case (not a test: each run takes minutes).

Runs each case of cases/ with each law asked for, over the first `--window` seconds of simulated time
(the start from rest, the hardest part of every run: a bed that starts to flow, a silo outlet that opens)
on the case's own mesh, and tabulates how the solver fared: status, steps, rejected steps, Newton
iterations per step, wall time. Writes results/robustness.{csv,json}; run folders in results/robustness/.

    .venv/bin/python benchmarks/robustness.py [--laws mu_I nonlocal_fluidity] [--cases drum silo_mass]
        [--window 1.0 | --full] [--element equal_order] [--drum-solver case] [--speed 4] [--newton newtontr]
        [--set KEY=VALUE --label NAME] [--collect]

--speed X runs the tumblers at X times their case's rotation speed; --newton TYPE with that SNES type
(results/robustness_speed<X>_<type>.{csv,json}).

--element equal_order runs the windows with solver.flow_element: equal_order instead (results/
robustness_equal_order.{csv,json}, run folders results/robustness/<case>_<law>_equal_order).

--drum-solver case runs the drum on cases/drum.yaml's own solver (the equal-order element, the full Newton
step, Newton-Krylov on the step's LU) instead of the one before it, which the other tables were made with
(results/robustness_drum_case_solver.{csv,json}, run folders <case>_<law>_drum_case_solver).

--full runs each case to its own end (time.end_time, or until its discharge ends) instead of a window:
results/robustness_full.{csv,json}, run folders results/robustness/<case>_<law>_full.

A rerun keeps the runs already made for the same window (and runs that failed before reaching it).
"""
import argparse
import json
from pathlib import Path
from typing import Optional

from _results import (DEM_SILO_CASE, DEM_SILO_STEPS_BEFORE, OUT, RELIEF_FROM_NEW_PHI, ROOT, TUMBLER_SOLVER_BEFORE,
                      TUMBLER_SOLVER_CASES, WALL_PENALTY_ON_MIXTURE, run_granflow, write_table)
from granflow.case import load_case

CASES = sorted(p.stem for p in (ROOT / "cases").glob("*.yaml"))


def covered(folder: Path, window: Optional[float]) -> bool:
    """A run of this window (None: to the case's end) is there already (or one that failed before reaching
    it): not run again."""
    summary = folder / "summary.json"
    if not summary.is_file():
        return False
    s = json.loads(summary.read_text())
    if s["status"] not in ("completed", "failed"):       # interrupted: not a result
        return False
    return window is None or s["end_time"] == window or (s["status"] == "failed" and s["time"] < window)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--laws", nargs="+", default=["mu_I", "nonlocal_fluidity"])
    ap.add_argument("--cases", nargs="+", default=CASES)
    ap.add_argument("--window", type=float, default=1.0, help="simulated seconds per run")
    ap.add_argument("--full", action="store_true", help="each case to its own end, not a window")
    ap.add_argument("--collect", action="store_true", help="read the run folders, run nothing")
    ap.add_argument("--element", choices=["equal_order"], help="the flow's element, windows only (default: the case's)")
    ap.add_argument("--drum-solver", choices=["before", "case"], default="before",
                    help="the drum's and sdc's solver: the one before their cases' (default: the tables were made "
                         "with it, _results.TUMBLER_SOLVER_BEFORE) or the cases' own "
                         "(results/robustness_drum_case_solver)")
    ap.add_argument("--speed", type=float, default=1.0,
                    help="tumblers: this multiple of the case's operation.rotation_speed (table robustness_speed<X>)")
    ap.add_argument("--newton", help="the SNES type instead of newtonls, e.g. newtontr (table suffix _<type>)")
    ap.add_argument("--set", action="append", default=[], dest="extra", help="KEY=VALUE for every run")
    ap.add_argument("--label", help="a table suffix naming what --set changes")
    a = ap.parse_args()
    if a.element and a.full:
        ap.error("--element: windows only")
    window = None if a.full else a.window
    suffix = "_full" if a.full else (f"_{a.element}" if a.element else "")
    if a.drum_solver == "case":
        suffix += "_drum_case_solver"
    suffix += (f"_speed{a.speed:g}" if a.speed != 1.0 else "") + (f"_{a.newton}" if a.newton else "") \
        + (f"_{a.label}" if a.label else "")
    pin = TUMBLER_SOLVER_BEFORE if a.drum_solver == "before" else []
    rows = []
    for name in a.cases:
        for law in a.laws:
            folder = OUT / "robustness" / f"{name}_{law}{suffix}"
            if not a.collect and not covered(folder, window):
                # the whole runs (60 s tumblers) were made before the relief was lagged and before the walls'
                # penalty on eta_g: pinned
                end = [RELIEF_FROM_NEW_PHI, WALL_PENALTY_ON_MIXTURE] if a.full else [f"time.end_time={window}"]
                sets = [f"physics.rheology.law={law}"] + end + (pin if name in TUMBLER_SOLVER_CASES else []) \
                    + (DEM_SILO_STEPS_BEFORE if name == DEM_SILO_CASE else [])
                if a.element:
                    sets.append(f"solver.flow_element={a.element}")
                if a.speed != 1.0:
                    omega = load_case(ROOT / "cases" / f"{name}.yaml").operation.rotation_speed
                    sets.append(f"operation.rotation_speed={a.speed * omega:g}")
                if a.newton:
                    sets.append(f"solver.petsc_options.snes_type={a.newton}")
                sets += a.extra
                run_granflow(ROOT / "cases" / f"{name}.yaml", folder, sets, quiet=False, silent=True)
            summary_file = folder / "summary.json"
            if not summary_file.exists():
                rows.append({"case": name, "law": law, "status": "no summary"})
                continue
            s = json.loads(summary_file.read_text())
            rows.append({"case": name, "law": law, "speed_factor": a.speed, "newton": a.newton or "newtonls",
                         "status": s["status"], "window_s": s["end_time"],
                         "t_reached": s["time"],
                         "cells": s["cells"], "steps": s["steps"], "rejected_steps": s["rejected_steps"],
                         "newton_per_step": s["newton_iterations_per_step"]["mean"],
                         "newton_max": s["newton_iterations_per_step"]["max"], "wall_time": s["wall_time"],
                         "cpu_time": s.get("cpu_time"),
                         "message": s.get("message", "")})
            write_table("robustness" + suffix, rows, {"window_s": window})


if __name__ == "__main__":
    main()
