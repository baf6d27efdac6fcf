"""The Krylov path (`solver.linear_solver: fieldsplit`) against the direct one (not a test).

The drum case's first 0.2 s from rest (Taylor-Hood, the l2 line search, a new Jacobian every Newton
iteration; 18 steps at the case's time step) on meshes from 348 cells up, each with:
- direct: one MUMPS LU of the whole system per Newton iteration (the default);
- fieldsplit: FGMRES with block_preconditioner.py's preconditioner, the velocity block by ILU (its default);
- fieldsplit, amg: the same with one BoomerAMG V-cycle on the velocity block;
on the first mesh, the fieldsplit path with its velocity block, then its flow block, solved exactly (what
each part of the preconditioner costs in iterations); and, on one mesh, the fieldsplit path against the
viscosity contrast (physics.rheology.eta_max).
Reports cells, dofs, steps, Newton iterations, FGMRES iterations per Newton iteration, wall and CPU time,
and the last output's fields against the direct run's (max |a - b| / max |a| over u, p, theta, phi).
Writes results/krylov.{csv,json,png}; run folders in results/krylov/.

    .venv/bin/python benchmarks/krylov.py [--sizes 0.015 0.0075 0.005] [--collect]
"""
import argparse
import json

import h5py
import numpy as np

from _results import OUT, ROOT, plot_series, run_granflow, write_table

CASE = ROOT / "cases" / "drum.yaml"
BASE = ["time.end_time=0.2", "scene.mesh.surface_size=null", "solver.flow_element=taylor_hood",
        "solver.reuse_factorisation=false", "solver.petsc_options.snes_linesearch_type=l2", "output.interval=0.1"]
PATHS = {"direct": [], "fieldsplit": ["solver.linear_solver=fieldsplit"],
         "fieldsplit, amg": ["solver.linear_solver=fieldsplit",
                             "solver.petsc_options.fieldsplit_flow_fieldsplit_u_pc_type=hypre"]}
# what the preconditioner's parts are worth, on the first mesh: each part exact in turn
PARTS = {"fieldsplit, velocity block exact": ["solver.linear_solver=fieldsplit",
                                              "solver.petsc_options.fieldsplit_flow_fieldsplit_u_pc_type=lu"],
         "fieldsplit, flow block exact": ["solver.linear_solver=fieldsplit",
                                          "solver.petsc_options.fieldsplit_flow_pc_type=lu"]}
CONTRAST = [1e3, 1e4, 1e5, 1e6]        # eta_max / Pa s, eta_min the law's 1 Pa s: the contrast eta_max/eta_min


def last_fields(folder):
    with h5py.File(folder / "fields.h5", "r") as h5:
        out = {}
        for name in ("u", "p", "theta", "phi"):
            keys = sorted(h5[f"Function/{name}"].keys(), key=lambda k: float(k.replace("_", ".")))
            out[name] = h5[f"Function/{name}/{keys[-1]}"][:]
    return out


def difference(a, b):
    return max(float(np.max(np.abs(a[f] - b[f])) / max(np.max(np.abs(a[f])), 1e-300)) for f in a)


def run(name, sets, collect):
    folder = OUT / "krylov" / name
    if not collect:
        run_granflow(CASE, folder, BASE + sets, silent=True)
    return folder


def row(label, size, folder, reference):
    s = json.loads((folder / "summary.json").read_text())
    newton = s["newton_iterations_total"]
    r = {"path": label, "mesh_size": size, "cells": s["cells"], "dofs": s["dofs"], "status": s["status"],
         "steps": s["steps"], "rejected_steps": s["rejected_steps"], "newton_iterations": newton,
         "lu_factorisations": s["lu_factorisations"], "krylov_iterations": s["krylov_iterations"],
         "krylov_per_newton": s["krylov_iterations"] / max(newton, 1), "wall_time": s["wall_time"],
         "cpu_time": s["cpu_time"], "load_average_start": s["machine"]["load_average_start"]}
    if reference is not None and s["status"] == "completed":
        r["field_difference_to_direct"] = difference(last_fields(reference), last_fields(folder))
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", nargs="+", type=float, default=[0.015, 0.0075, 0.005])
    ap.add_argument("--contrast-size", type=float, default=0.0075)
    ap.add_argument("--collect", action="store_true")
    a = ap.parse_args()
    rows = []
    for size in a.sizes:
        reference = None
        for label, sets in PATHS.items():
            folder = run(f"{label.replace(', ', '_')}_{size:g}", [f"scene.mesh.size={size}"] + sets, a.collect)
            rows.append(row(label, size, folder, reference))
            reference = reference or folder
    size = a.sizes[0]
    reference = OUT / "krylov" / f"direct_{size:g}"
    for label, sets in PARTS.items():
        folder = run(f"{label.replace(', ', '_').replace(' ', '_')}_{size:g}", [f"scene.mesh.size={size}"] + sets,
                     a.collect)
        rows.append(row(label, size, folder, reference))
    for eta_max in CONTRAST:
        sets = [f"scene.mesh.size={a.contrast_size}", f"physics.rheology.eta_max={eta_max:g}"]
        reference = run(f"direct_eta_max_{eta_max:g}", sets, a.collect)
        folder = run(f"fieldsplit_eta_max_{eta_max:g}", sets + PATHS["fieldsplit"], a.collect)
        rows.append(dict(row("direct", a.contrast_size, reference, None), eta_max=eta_max))
        rows.append(dict(row("fieldsplit", a.contrast_size, folder, reference), eta_max=eta_max))
    write_table("krylov", rows)
    mesh_rows = [r for r in rows if "eta_max" not in r and r["path"] in PATHS]
    plot_series("krylov", [(label, [r["cells"] for r in mesh_rows if r["path"] == label],
                            [r["krylov_per_newton"] for r in mesh_rows if r["path"] == label], "o-")
                           for label in PATHS if label != "direct"],
                "cells", "FGMRES iterations per Newton iteration")
    for r in rows:
        print(json.dumps(r))


if __name__ == "__main__":
    main()
