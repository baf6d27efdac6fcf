"""The free orifice (operation.outlet_mode: free) against Beverloo's scaling: the flat-bottomed DEM silo
(cases/dem_silo_flat.yaml, no fines) discharged through three slot widths D; the rate W that emerges,
fitted over a window after the start-up, against W = C rho_b sqrt(g) L (D - k d)^(3/2) (fit C, k, and the
free exponent n of W ~ (D - k d)^n with the DEM's k = 1.5). Not a test: each run takes minutes.
Writes results/free_orifice_<law>.{csv,json}.

    .venv/bin/python benchmarks/free_orifice.py [--law mu_I] [--widths 0.008 0.012 0.016] [--window 0.4 0.8]
        [--set KEY=VALUE ...] [--collect]
"""
import argparse
import json
import math
from pathlib import Path

import numpy as np

from _results import DEM_SILO_STEPS_BEFORE, OUT, ROOT, WALL_PENALTY_ON_MIXTURE, run_granflow, write_table

from granflow.output.table import read_rows

CASE = ROOT / "cases" / "dem_silo_flat.yaml"
# time.dt_max 0.01 s (the case's before 3ac86a2): the rate is fitted over a 0.4 s window of the outlet log's rows,
# one a step, at least 6 of them
BASE = ["physics.segregation=false", "material.mixture_diameter=false", "scene.mesh.size=0.006",
        "scene.mesh.outlet_size=0.0015", "time.dt_max=0.01", WALL_PENALTY_ON_MIXTURE] + DEM_SILO_STEPS_BEFORE


def rate(folder: Path, window):
    rows = read_rows(folder / "outlet.csv")
    t = np.array([float(r["t"]) for r in rows])
    m = np.array([float(r["cumulative_mass"]) for r in rows])
    sel = (t >= window[0]) & (t <= window[1])
    if t[-1] < window[1] or sel.sum() < 6:
        return math.nan, [math.nan, math.nan]       # the run did not cover the window (a failed run)
    slope = np.polyfit(t[sel], m[sel], 1)[0]
    # constancy over the window: the rates of its two halves
    mid = 0.5 * (window[0] + window[1])
    halves = [np.polyfit(t[s], m[s], 1)[0] for s in (sel & (t <= mid), sel & (t >= mid))]
    return float(slope), [float(h) for h in halves]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--widths", nargs="+", type=float, default=[0.008, 0.012, 0.016])
    ap.add_argument("--window", nargs=2, type=float, default=[0.4, 0.8])
    ap.add_argument("--law", default="mu_I")
    ap.add_argument("--set", action="append", default=[], dest="extra")
    ap.add_argument("--collect", action="store_true")
    a = ap.parse_args()
    rows = []
    for D in a.widths:
        folder = OUT / f"free_orifice_{a.law}" / f"D{1e3 * D:g}mm"
        if not a.collect:
            sets = BASE + [f"scene.geometry.outlet_width={D}", f"time.end_time={a.window[1]}",
                           f"physics.rheology.law={a.law}"] + a.extra
            run_granflow(CASE, folder, sets, quiet=False)
        summary = json.loads((folder / "summary.json").read_text())
        W, halves = rate(folder, a.window)
        rows.append({"outlet_width": D, "rate_kg_s": W, "rate_first_half": halves[0], "rate_second_half": halves[1],
                     "status": summary["status"], "steps": summary["steps"],
                     "rejected_steps": summary["rejected_steps"], "wall_time": summary["wall_time"],
                     "cells": summary["cells"]})
    import yaml
    case = yaml.safe_load((OUT / f"free_orifice_{a.law}" / f"D{1e3 * a.widths[0]:g}mm" / "case.yaml").read_text())
    rho, L, d = case["material"]["density"], case["operation"]["planar_depth"], 2e-3
    ok = [r for r in rows if math.isfinite(r["rate_kg_s"])]      # the fit uses the runs that covered the window
    D = np.array([r["outlet_width"] for r in ok])
    W = np.array([r["rate_kg_s"] for r in ok])
    # W^(2/3) is linear in D for Beverloo's 3/2 power: its intercept gives k d, its slope C
    slope, intercept = np.polyfit(D, W ** (2 / 3), 1)
    k = -intercept / slope / d
    C = slope ** 1.5 / (rho * math.sqrt(9.81) * L)
    n = float(np.polyfit(np.log(D - 1.5 * d), np.log(W), 1)[0])
    for r in rows:
        r["beverloo_C_k1.5"] = r["rate_kg_s"] / (rho * math.sqrt(9.81) * L * (r["outlet_width"] - 1.5 * d) ** 1.5)
    extra = {"fitted_widths": len(ok), "fit_exponent_k1.5": n, "fit_C": float(C), "fit_k": float(k), "window_s": a.window,
             "dem_C_k1.5": 0.72, "dem_rate_D12mm_kg_s": 0.01359}
    write_table(f"free_orifice_{a.law}", rows, extra)
    print(json.dumps(dict(extra, rows=rows), indent=1))


if __name__ == "__main__":
    main()
