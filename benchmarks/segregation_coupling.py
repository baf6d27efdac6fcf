"""Monolithic against split coupling of the segregation block: speed and error.

Both scenes run with solver.coupling = monolithic and = split:
  - the drum with segregation (d_c/d_f = 2, omega0 = 0.2, one revolution at 0.3 rad/s, 10 mm mesh): wall
    time, steps, Newton iterations, fines conservation, the radial core (core and surface omega) and the
    largest difference of the final omega field from the monolithic run;
  - the default funnel silo: wall time, steps, balances and the NRMSE of the samples' normalized fines
    fraction against the monolithic run.
Writes results/segregation_coupling.{csv,json}.

    .venv/bin/python benchmarks/segregation_coupling.py [--jobs 2] [--collect] [--scenes drum silo_funnel]

--collect tabulates the run folders already in results/coupling instead of running them; --scenes runs only
those scenes and keeps the table's rows of the others. The drum runs its case's own solver (the equal-order
element, the full Newton step, Newton-Krylov on the step's LU).
"""
import argparse
import json
import math

import numpy as np
from _results import OUT, ROOT, SILO_STOP_BEFORE, write_table

from granflow.postprocess.fields import FieldSeries
from granflow.postprocess.segregation import radial_core
from granflow.postprocess.silo import nrmse, samples_of
from granflow.sweep import plan, run_members

DRUM = [f"time.end_time={2 * math.pi / 0.3}", "scene.mesh.size=0.01", "physics.segregation=true",
        "material.fine_diameter=0.45e-3", "material.coarse_diameter=0.9e-3",
        "physics.segregation_params.omega0=0.2", "output.interval=1.0"]
SCENES = ("drum", "silo_funnel")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--collect", action="store_true", help="tabulate the run folders already there")
    ap.add_argument("--scenes", nargs="+", choices=SCENES, default=list(SCENES))
    args = ap.parse_args()
    out = OUT / "coupling"
    vary = ["solver.coupling=monolithic,split"]
    drum = plan([str(ROOT / "cases" / "drum.yaml")], vary, DRUM, out) if "drum" in args.scenes else []
    silo = plan([str(ROOT / "cases" / "silo_funnel.yaml")], vary, SILO_STOP_BEFORE, out) \
        if "silo_funnel" in args.scenes else []
    if not args.collect:
        run_members(drum + silo, args.jobs)
    rows = []
    ref_omega = None
    for m in drum:
        s = json.loads((m.folder / "summary.json").read_text())
        series = FieldSeries(m.folder)
        values = series.at(len(series.times) - 1)
        core = radial_core(series.x, series.cells, values, series.times[-1], 0.3)
        if ref_omega is None:
            ref_omega = values["omega"]
        rows.append({"scene": "drum", "coupling": m.values["solver.coupling"], "status": s["status"],
                     "wall_time": s["wall_time"], "steps": s["steps"], "rejected_steps": s["rejected_steps"],
                     "newton_mean": s["newton_iterations_per_step"]["mean"],
                     "fines_balance_error": s["fines_volume"]["relative_error"],
                     "core_omega": core["core_omega"], "surface_omega": core["surface_omega"],
                     "max_omega_difference": float(np.max(np.abs(values["omega"] - ref_omega))),
                     "nrmse_to_monolithic": None})
    ref = None
    for m in silo:
        s = json.loads((m.folder / "summary.json").read_text())
        samples = samples_of(m.folder)
        xy = ([r["fraction_discharged"] for r in samples], [r["normalized_fines_fraction"] for r in samples])
        ref = xy if ref is None else ref
        rows.append({"scene": "silo_funnel", "coupling": m.values["solver.coupling"], "status": s["status"],
                     "wall_time": s["wall_time"], "steps": s["steps"], "rejected_steps": s["rejected_steps"],
                     "newton_mean": s["newton_iterations_per_step"]["mean"],
                     "fines_balance_error": s["fines_balance"]["relative_error"], "core_omega": None,
                     "surface_omega": None, "max_omega_difference": None,
                     "nrmse_to_monolithic": nrmse(*xy, *ref)})
    for r in rows:
        print(r)
    table = OUT / "segregation_coupling.json"
    before = json.loads(table.read_text()) if table.is_file() else []
    write_table("segregation_coupling", [r for scene in SCENES
                                         for r in (rows if scene in args.scenes else before) if r["scene"] == scene])


if __name__ == "__main__":
    main()
