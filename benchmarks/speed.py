"""Speed against error: each solver lever against today's defaults, same machine, same window (not a test).

For each scene (the default funnel silo over its first `--silo-window` seconds, the default drum over its
first `--drum-window`), runs the defaults and each lever, and reports wall time, steps, rejected steps,
Newton iterations per step, and the error against the defaults' own answer on the same mesh:
- silo: the outlet's fines fraction against time (NRMSE over the window, normalised by its mean) and the
  fraction discharged at the window's end;
- drum: the lab-frame speed field at the window's end (max difference over the max speed) and the
  surface angle.
`--against COMMIT` adds the lever "code of COMMIT": the same window run by the granflow of another commit
(a git worktree of it), for a change that no case option selects; the case files are this checkout's.
`--scaling` adds the cost per simulated second against the cell count (three mesh sizes; fitted power), and
the meshes of at least MPI_CELLS cells on `mpirun -n 2`; `--scaling-solver case` runs the drum's on the drum
case's own solver instead of the levers' reference.
Writes results/speed.{csv,json,png}; run folders in results/speed/.
`--full` runs whole runs instead, for the levers given (FULL_LEVERS by default): the funnel silo's
discharge to its end, each lever's 18 outlet samples against the defaults' (NRMSE of the normalised fines
fraction, the answer held to 0.5 %) and the balances; one revolution of the drum, its mid-chord h/d and
angle against the defaults' (h held to 1 d); `--scenes sdc adc ding`: the double cones' and Ding's drum's
(cases/drum_ding2001.yaml) whole 60 s, their h/d and angle over the last two revolutions against the
defaults'; `--scenes dem_silo`: the flat-bottomed DEM silo's discharge
(cases/dem_silo_flat.yaml, 12 s, against LIGGGHTS's 1611 s), its equal-mass samples against the defaults'
and the rate and corner speed of benchmarks/dem_validation.py: results/speed_full.{csv,json}.

    .venv/bin/python benchmarks/speed.py [--scenes silo drum] [--levers ...] [--against COMMIT] [--scaling] [--collect]
    .venv/bin/python benchmarks/speed.py --full [--scenes silo drum dem_silo sdc adc ding] [--levers ...] [--collect]
    .venv/bin/python benchmarks/speed.py --profile [--scenes silo drum]     # results/speed_profile.csv
    .venv/bin/python benchmarks/speed.py --readme README.md                 # the README's cost table
"""
import argparse
import functools
import json
import math
import re
from pathlib import Path

import numpy as np

from granflow.postprocess.silo import outlet_air_breakthrough, samples_nrmse, samples_of

import dem_validation
from _results import (OUT, ROOT, SILO_STOP_BEFORE, TUMBLER_SOLVER_BEFORE, TUMBLER_SOLVER_CASES, plot_series,
                      read_csv, run_granflow, write_table)

CASES = {"silo": ROOT / "cases" / "silo_funnel.yaml", "drum": ROOT / "cases" / "drum.yaml",
         "dem_silo": ROOT / "cases" / "dem_silo_flat.yaml",          # dem_silo, sdc, adc, ding: --full only
         "sdc": ROOT / "cases" / "sdc.yaml", "adc": ROOT / "cases" / "adc.yaml",
         "ding": ROOT / "cases" / "drum_ding2001.yaml"}
# Every run of a scene starts from these overrides, a lever's own after them: the drum's and the sdc's rows were
# measured on their cases' solver before it changed (Taylor-Hood, l2, an LU per iteration), which stays their
# "defaults"; the cases' solver since is the lever "equal-order flow, no line search, Newton-Krylov on the last LU".
# The silo's rows run on to the stall, as the case did before it stopped at its 18th sample (lever "stop when sampled").
SCENE_PINS = dict({scene: TUMBLER_SOLVER_BEFORE for scene in TUMBLER_SOLVER_CASES}, silo=SILO_STOP_BEFORE)
EQUAL_ORDER = ["solver.flow_element=equal_order"]
DRUM_CASE_SOLVER = EQUAL_ORDER + ["solver.petsc_options.snes_linesearch_type=basic",
                                  "solver.reuse_factorisation=true"]          # cases/drum.yaml's solver since
# the funnel silo's mesh 0.75x the default's (silo_discharge.py's finer one, FINER_SILO below)
SILO_MESH_075 = ["scene.mesh.size=0.003", "scene.mesh.outlet_size=0.001125"]
AIR_1E2 = ["material.air_viscosity=0.01"]      # 10x the silo cases' conditioning value
TRUST_REGION_DT01 = ["time.dt_max=0.1", "solver.petsc_options.snes_type=newtontr"]
# lever name -> (case overrides, environment, MPI ranks)
LEVERS = {
    "defaults": ([], {}, 1),
    "dt_max 0.1 s": (["time.dt_max=0.1"], {}, 1),
    "dt_max 0.2 s": (["time.dt_max=0.2"], {}, 1),
    "dt_max 0.01 s": (["time.dt_max=0.01"], {}, 1),                # the DEM silo's own before 3ac86a2
    "dt_max 0.02 s": (["time.dt_max=0.02"], {}, 1),
    "dt_max 0.05 s": (["time.dt_max=0.05"], {}, 1),
    "target_iterations 6": (["time.target_iterations=6"], {}, 1),
    "target_iterations 6, dt_max 0.1 s": (["time.target_iterations=6", "time.dt_max=0.1"], {}, 1),
    "stop when sampled": (["operation.stop_when_sampled=true"], {}, 1),     # the silo case's since (SILO_STOP_BEFORE)
    # Newton from the last state instead of the linear extrapolation of the last two (solver.predictor)
    "stop when sampled, no predictor": (["operation.stop_when_sampled=true", "solver.predictor=false"], {}, 1),
    "stop when sampled (the reference of the row after it)": (["operation.stop_when_sampled=true"], {}, 1),
    "quadrature degree 3": (["solver.quadrature_degree=3"], {}, 1),
    "no line search": (["solver.petsc_options.snes_linesearch_type=basic"], {}, 1),
    "MUMPS AMD ordering": (["solver.petsc_options.mat_mumps_icntl_7=0"], {}, 1),
    "OpenBLAS 2 threads": ([], {"OPENBLAS_NUM_THREADS": "2"}, 1),
    "mpirun -n 2": ([], {}, 2),
    "atol 1e-5": (["solver.atol=1e-5"], {}, 1),
    "error control 1e-2": (["time.error_tolerance=1e-2", "time.dt_max=1.0"], {}, 1),
    "error control 3e-3": (["time.error_tolerance=3e-3", "time.dt_max=1.0"], {}, 1),
    "lagged Jacobian 2": (["solver.petsc_options.snes_lag_jacobian=2"], {}, 1),
    "air relief from the new phi": (["solver.air_relief_lagged=false"], {}, 1),      # the drum only (M1a)
    "max_iterations 15": (["solver.max_iterations=15"], {}, 1),    # the most an accepted silo step took
    "bt line search": (["solver.petsc_options.snes_linesearch_type=bt"], {}, 1),
    "wall penalty on eta_g": (["solver.nitsche_viscosity=granular"], {}, 1),
    "wall penalty on the mixture's eta": (["solver.nitsche_viscosity=mixture"], {}, 1),
    "frame lab": (["operation.frame=lab"], {}, 1),                                   # the drum only
    "frame lab, dt_max 0.25 s": (["operation.frame=lab", "time.dt_max=0.25"], {}, 1),
    "Newton-Krylov on the last LU": (["solver.reuse_factorisation=true"], {}, 1),
    "dt_initial 2.5e-4 s": (["time.dt_initial=0.00025"], {}, 1),
    "Newton-Krylov on the last LU, refactored after 10 GMRES iterations":
        (["solver.reuse_factorisation=true", "solver.refactor_iterations=10"], {}, 1),
    "divergence_tolerance 1e4": (["solver.divergence_tolerance=1e4"], {}, 1),   # PETSc's, the default to 04eb5f5
    "divergence_tolerance 1e2": (["solver.divergence_tolerance=100"], {}, 1),   # the default since 04eb5f5
    # MUMPS's automatic scaling of the matrix (ICNTL(8) 77) switched off
    "MUMPS without scaling": (["solver.petsc_options.mat_mumps_icntl_8=0"], {}, 1),
    "MUMPS (the defaults) beside MUMPS without scaling": ([], {}, 1),         # its timing reference, same load
    "MUMPS BLR 1e-8": (["solver.petsc_options.mat_mumps_icntl_35=2", "solver.petsc_options.mat_mumps_cntl_7=1e-8"],
                       {}, 1),
    # the other sparse direct solvers Debian's PETSc carries, in place of MUMPS
    "UMFPACK LU": (["solver.petsc_options.pc_factor_mat_solver_type=umfpack"], {}, 1),
    "SuperLU": (["solver.petsc_options.pc_factor_mat_solver_type=superlu"], {}, 1),
    "PETSc LU, nested dissection": (["solver.petsc_options.pc_factor_mat_solver_type=petsc",
                                     "solver.petsc_options.pc_factor_mat_ordering_type=nd"], {}, 1),
    "MUMPS (the defaults) beside the other LU solvers": ([], {}, 1),     # their timing reference, same load
    # the flow's element: P1 velocity and pressure, stabilised (M1s), in place of Taylor-Hood
    "equal-order flow": (EQUAL_ORDER, {}, 1),
    "equal-order flow, pspg_scale 0.3": (EQUAL_ORDER + ["solver.pspg_scale=0.3"], {}, 1),
    "equal-order flow, dt_max 0.1 s": (EQUAL_ORDER + ["time.dt_max=0.1"], {}, 1),
    "equal-order flow, no line search": (EQUAL_ORDER + ["solver.petsc_options.snes_linesearch_type=basic"], {}, 1),
    "equal-order flow, mesh 0.75x": (EQUAL_ORDER + SILO_MESH_075, {}, 1),
    "equal-order flow, no line search, Newton-Krylov on the last LU": (DRUM_CASE_SOLVER, {}, 1),
    # the drum case's own 60 s (the speed target), its h/d at 60 s against the defaults' at one revolution
    "the drum case's 60 s": (DRUM_CASE_SOLVER + ["time.end_time=60"], {}, 1),
    "trust-region Newton": (["solver.petsc_options.snes_type=newtontr"], {}, 1),
    "equal-order flow, dt_max 0.1 s, trust-region Newton": (EQUAL_ORDER + TRUST_REGION_DT01, {}, 1),
    "equal-order flow, error control 1e-2": (EQUAL_ORDER + ["time.error_tolerance=1e-2", "time.dt_max=1.0"], {}, 1),
    # the air's viscosity raised: does the equal-order silo then pass the air's arrival at its outlet, where it
    # failed on the finer mesh?
    "air viscosity 1e-2 Pa s": (AIR_1E2, {}, 1),
    "equal-order flow, air viscosity 1e-2 Pa s": (EQUAL_ORDER + AIR_1E2, {}, 1),
    "equal-order flow, mesh 0.75x, air viscosity 1e-2 Pa s": (EQUAL_ORDER + SILO_MESH_075 + AIR_1E2, {}, 1),
    "equal-order flow, air viscosity 1e-2 Pa s, dt_max 0.1 s, trust-region Newton": (
        EQUAL_ORDER + AIR_1E2 + TRUST_REGION_DT01, {}, 1),
    "equal-order flow, mesh 0.75x, air viscosity 1e-2 Pa s, dt_max 0.1 s, trust-region Newton": (
        EQUAL_ORDER + SILO_MESH_075 + AIR_1E2 + TRUST_REGION_DT01, {}, 1),
    "equal-order flow, mesh 0.75x, pspg_scale 0.3": (EQUAL_ORDER + SILO_MESH_075 + ["solver.pspg_scale=0.3"], {}, 1),
}
FULL_LEVERS = {"silo": ["defaults", "dt_max 0.1 s", "dt_max 0.2 s", "max_iterations 15", "error control 1e-2"],
               "drum": ["defaults", "air relief from the new phi", "target_iterations 6", "error control 1e-2",
                        "frame lab", "frame lab, dt_max 0.25 s", "equal-order flow, no line search",
                        "equal-order flow, no line search, Newton-Krylov on the last LU"],
               "dem_silo": ["defaults", "dt_max 0.01 s", "dt_max 0.02 s", "dt_max 0.05 s", "error control 1e-2",
                            "error control 3e-3", "mpirun -n 2", "target_iterations 6", "Newton-Krylov on the last LU",
                            "Newton-Krylov on the last LU, refactored after 10 GMRES iterations",
                            "dt_initial 2.5e-4 s"],
               "sdc": ["defaults", "equal-order flow, no line search, Newton-Krylov on the last LU"],
               "adc": ["defaults", "equal-order flow, no line search, Newton-Krylov on the last LU"],
               "ding": ["defaults", "equal-order flow, no line search, Newton-Krylov on the last LU"]}
SCALING_SIZES = {"silo": [0.008, 0.004, 0.002, 0.001], "drum": [0.012, 0.006, 0.003, 0.0015]}
MPI_CELLS = 10000          # the scaling's meshes of at least this many cells also run on 2 ranks
CASE_SOLVER_SUFFIX = ", the drum case's solver"      # the labels of --scaling-solver case
CHECKOUTS = {}             # lever -> the checkout whose granflow runs it (--against); the others: ROOT


REUSE = False


def run_folder(scene, label):
    """The run folder of a scene's lever (scene: silo, drum, or silo_full, drum_full, dem_silo_full for the
    whole runs)."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "_", label.replace(".", "p")).strip("_")
    return OUT / "speed" / f"{scene}_{name}"


def run(scene, label, sets, env, ranks, window, collect):
    folder = run_folder(scene, label)
    if REUSE and (folder / "summary.json").is_file():
        return folder
    if not collect:
        window_set = [] if window is None else [f"time.end_time={window}"]      # None: the case's own
        base = scene.removesuffix("_full")
        run_granflow(CASES[base], folder, window_set + SCENE_PINS.get(base, []) + list(sets), silent=True, ranks=ranks,
                     env=env, root=CHECKOUTS.get(label, ROOT))
    return folder


def silo_error(folder, reference):
    a, b = read_csv(folder / "outlet.csv"), read_csv(reference / "outlet.csv")
    tb = np.array([r["t"] for r in b])
    wb = np.array([r["outlet_fines_fraction"] for r in b])
    ta = np.array([r["t"] for r in a])
    wa = np.array([r["outlet_fines_fraction"] for r in a])
    ok = np.isfinite(wb)
    pred = np.interp(tb[ok], ta[np.isfinite(wa)], wa[np.isfinite(wa)])
    return {"outlet_nrmse": float(np.sqrt(np.mean((pred - wb[ok]) ** 2)) / np.mean(wb[ok])),
            "fraction_discharged": a[-1]["fraction_discharged"],
            "fraction_discharged_change": a[-1]["fraction_discharged"] - b[-1]["fraction_discharged"]}


def drum_error(folder, reference):
    from granflow.postprocess.fields import FieldSeries

    def last(f):
        s = FieldSeries(f)
        v = s.at(len(s.times) - 1)
        return s.x, np.linalg.norm(v["u_lab"], axis=1)
    xa, sa = last(folder)
    xb, sb = last(reference)
    if xa.shape != xb.shape:                   # an MPI run writes its vertices in its own order
        order_a, order_b = np.lexsort(xa.T[::-1]), np.lexsort(xb.T[::-1])
        sa, sb = sa[order_a], sb[order_b]
    elif not np.allclose(xa, xb):
        order_a, order_b = np.lexsort(xa.T[::-1]), np.lexsort(xb.T[::-1])
        sa, sb = sa[order_a], sb[order_b]
    report = json.loads((folder / "report.json").read_text()) if (folder / "report.json").is_file() else {}
    return {"speed_field_error": float(np.max(np.abs(sa - sb)) / np.max(sb)),
            "surface_angle_deg": report.get("averages", {}).get("angle_deg", math.nan)}


def cost(scene, label, s):
    """A run's cost from its summary s."""
    return {"scene": scene, "lever": label, "status": s["status"], "cells": s["cells"], "wall_time": s["wall_time"],
            "cpu_time": s.get("cpu_time"), "steps": s["steps"], "rejected_steps": s["rejected_steps"],
            "newton_per_step": s["newton_iterations_per_step"]["mean"]}


def row(scene, label, folder, reference, window):
    s = json.loads((folder / "summary.json").read_text())
    out = dict(cost(scene, label, s), window_s=window, ranks=s["ranks"],
               wall_per_simulated_s=s["wall_time"] / max(s["time"], 1e-12))
    if s["status"] == "completed" and folder != reference:
        out.update(silo_error(folder, reference) if scene == "silo" else drum_error(folder, reference))
    return out


# the funnel silo on the mesh 0.75x the default's (Taylor-Hood, benchmarks/silo_discharge.py): the nearest to
# a converged answer the benchmarks hold, against which an element's or a step's error is set beside the mesh's
FINER_SILO = OUT / "silos" / "silo_funnel__scale-0.75__dtmax-0.05"


def samples_error(folder, reference):
    """The whole discharge: NRMSE of the normalised fines fraction of the outlet samples against the
    reference's (sample by sample), the fraction discharged and the balances."""
    def samples(f):
        return [r["normalized_fines_fraction"] for r in read_csv(f / "samples.csv")]
    a, b = samples(folder), samples(reference)
    n = min(len(a), len(b))
    s = json.loads((folder / "summary.json").read_text())
    out = {"samples": len(a), "fraction_discharged": s.get("fraction_discharged"),
           "granular_balance_error": s["granular_balance"]["relative_error"],
           "fines_balance_error": s["fines_balance"]["relative_error"]}
    if folder != reference:
        out["samples_nrmse"] = float(np.sqrt(np.mean((np.array(a[:n]) - np.array(b[:n])) ** 2)) / np.mean(b[:n]))
    if (FINER_SILO / "samples.csv").is_file():       # silo_discharge.py's run on the 1.33x finer mesh
        out["samples_nrmse_to_finer_mesh"] = samples_nrmse(samples_of(folder), samples_of(FINER_SILO))
    out.update(outlet_air_breakthrough(folder))
    return out


def revolution_error(folder, reference):
    """One revolution of the drum (or a double cone's 60 s): the mid-chord flowing depth h/d and the angle
    against the reference's (their averages over the report's window; a run averaged over another window,
    the drum's 60 s run's last two revolutions against its one, has no change against it)."""
    def report(f):
        return json.loads((f / "report.json").read_text())
    ra, rb = report(folder), report(reference)
    a, b = ra["averages"], rb["averages"]
    # the same window up to where its first output fell (a few hundredths of a second)
    wa, wb = np.array(ra["average_window"]), np.array(rb["average_window"])
    same = bool(np.all(np.abs(wa - wb) <= 0.05 * (wb[1] - wb[0])))
    return {"h_over_d_mid": a["h_over_d_0.5L"],
            "h_over_d_mid_change": a["h_over_d_0.5L"] - b["h_over_d_0.5L"] if same else None,
            "angle_deg": a["angle_deg"], "angle_change_deg": a["angle_deg"] - b["angle_deg"] if same else None}


@functools.lru_cache(maxsize=None)
def dem_silo_measures(folder):
    """What benchmarks/dem_validation.py measures of a DEM silo run, read once per run folder (the
    reference's serve every lever's comparison)."""
    return dem_validation.silo_row(folder)[0]


def dem_silo_error(folder, reference):
    """The DEM silo's discharge: the samples and balances as the funnel silo's, and what
    benchmarks/dem_validation.py measures (the rate over 20-80 % of the mass, the corners' speed at 30 %
    discharged, the samples against the DEM's) against the reference's."""
    out = samples_error(folder, reference)
    a = dem_silo_measures(folder)
    out.update(rate_g_s=a["rate_g_s"], dem_rate_g_s=a["dem_rate_g_s"], corner_speed_mm_s=a["corner_speed_mm_s"],
               dem_samples_nrmse=a.get("samples_nrmse"))
    if folder != reference:
        b = dem_silo_measures(reference)
        out.update(rate_change=a["rate_g_s"] / b["rate_g_s"] - 1,
                   corner_speed_change_mm_s=a["corner_speed_mm_s"] - b["corner_speed_mm_s"])
    return out


# the whole run of each scene: the silo's discharge to its end, one revolution of the drum (0.3 rad/s), the
# DEM silo's discharge (to its end_time, 12 s)
FULL_WINDOWS = {"silo": None, "drum": 21.0, "dem_silo": None,          # 2 pi/0.3 = 20.9 s
                "sdc": None, "adc": None, "ding": None}       # the double cones' and Ding's drum's whole 60 s
FULL_ERRORS = {"silo": samples_error, "drum": revolution_error, "dem_silo": dem_silo_error,
               "sdc": revolution_error, "adc": revolution_error, "ding": revolution_error}


def full_runs(scene, levers, collect):
    rows = []
    window = FULL_WINDOWS[scene]
    reference = run(f"{scene}_full", "defaults", [], {}, 1, window, collect)
    for label in levers:
        sets, env, ranks = LEVERS[label]
        folder = reference if label == "defaults" else run(f"{scene}_full", label, sets, env, ranks, window, collect)
        s = json.loads((folder / "summary.json").read_text())
        rows.append(dict(cost(scene, label, s), newton_total=s["newton_iterations_total"], simulated_s=s["time"],
                         **FULL_ERRORS[scene](folder, reference)))
    return rows


# the profile's groups: where a step's time goes (a piece of cProfile's function name -> group), own times
PROFILE_GROUPS = {"'solve' of 'petsc4py.PETSc.SNES'": "SNES: LU factorisation and solve, line search (PETSc's own time)",
                  "dolfinx.cpp.fem.petsc.assemble_matrix": "Jacobian assembly",
                  "dolfinx.cpp.fem.assemble_matrix": "Jacobian assembly",        # serial: into CSR arrays
                  "dolfinx.cpp.fem.assemble_vector": "residual assembly",
                  "dolfinx.cpp.fem.apply_lifting": "residual: lifting of the strong conditions",
                  "dolfinx.cpp.fem.pack_coefficients": "packing the forms' coefficients"}


def profile(scene, window, collect):
    """cProfile of one run of the scene's window: results/speed_profile.{csv,json}, the own time of the
    groups above and the rest (Python, outputs, start-up), with call counts."""
    import pstats
    folder = OUT / "speed" / f"{scene}_profile"
    stats_file = folder.parent / f"{scene}_profile.pstats"
    if not collect:
        folder.parent.mkdir(parents=True, exist_ok=True)
        run_granflow(CASES[scene], folder, [f"time.end_time={window}"] + SCENE_PINS.get(scene, []), silent=True,
                     profile=stats_file)
    st = pstats.Stats(str(stats_file)).stats          # (file, line, name) -> (cc, nc, tottime, cumtime, callers)
    total = sum(v[2] for v in st.values())
    groups = {g: [0, 0.0] for g in PROFILE_GROUPS.values()}
    for (_, _, name), (_, calls, own, _, _) in st.items():
        for piece, g in PROFILE_GROUPS.items():
            if piece in name:
                groups[g][0] += calls
                groups[g][1] += own
    s = json.loads((folder / "summary.json").read_text())
    rows = [{"scene": scene, "window_s": window, "part": g, "calls": c, "seconds": t, "share": t / total}
            for g, (c, t) in groups.items()]
    rest = total - sum(t for _, t in groups.values())
    rows.append({"scene": scene, "window_s": window, "part": "the rest: Python, outputs, diagnostics, start-up",
                 "calls": "", "seconds": rest, "share": rest / total})
    for r in rows:
        r.update(cells=s["cells"], dofs=s["dofs"], steps=s["steps"], newton_total=s["newton_iterations_total"],
                 profiled_total_s=total, load_average_start=s.get("machine", {}).get("load_average_start"))
    return rows


README_MARKERS = ("<!-- speed:start (generated by `.venv/bin/python benchmarks/speed.py --readme README.md`) -->",
                  "<!-- speed:end -->")


DEBIAN12 = "Debian 12: dolfinx 0.5.2, PETSc 3.18.5"


def platform_name(machine):
    """'Debian 13: dolfinx 0.9.0, PETSc 3.22.5' from a summary's machine (its os and stack, granflow.fenicsx.stack);
    DEBIAN12 for the versions before they were recorded."""
    stack = machine.get("platform")
    if stack is None:
        return DEBIAN12
    parts = dict(p.strip().split(" ", 1) for p in stack.split("|"))
    system = (machine.get("os") or "").replace("Debian GNU/Linux ", "Debian ").split(" (")[0]
    return f"{system}: dolfinx {parts['dolfinx']}, PETSc {parts['PETSc']}"


def readme_table(readme):
    """The README's cost table, between README_MARKERS, from the whole runs' results (speed_full: each
    scene's defaults and the drum's lab frame) and each run's summary (the machine's cores and load, where
    the version that ran it recorded them)."""
    def table(name):
        data = json.loads((OUT / f"{name}.json").read_text())
        return data["rows"] if isinstance(data, dict) else data

    def machine(folder):
        """(CPU time, machine, platform) from the run's summary; runs of versions before they were recorded
        say so. The platform: the dolfinx and PETSc of summary.json's stack; the versions before it was
        recorded ran on Debian 12's only."""
        s = json.loads((folder / "summary.json").read_text())
        m = s.get("machine")
        if m is None:
            return "—", "2 cores shared by 2–4 benchmark runs (load not recorded)", DEBIAN12
        cpu = f"{m['cpu']}, " if m.get("cpu") else ""         # the CPU model, since versions recorded it
        return f"{s['cpu_time']:.0f} s", (f"{cpu}{m['cpus']} cores, load average {m['load_average_start']:.1f} at the "
                                          f"start, {m['load_average_end']:.1f} at the end"), platform_name(m)

    shown = {("silo", "stop when sampled"): "`cases/silo_funnel.yaml`, to its 18th sample",
             ("silo", "defaults"): "the same silo run on to its stall (the case before `operation.stop_when_sampled`)",
             ("drum", "equal-order flow, no line search, Newton-Krylov on the last LU"):
                 "`cases/drum.yaml`, one revolution (21 s)",
             ("drum", "the drum case's 60 s"): "`cases/drum.yaml`, its whole 60 s",
             ("drum", "defaults"): "the same drum on Taylor-Hood, the l2 line search and an LU per Newton iteration "
                                   "(the drum case's solver before)",
             ("drum", "frame lab"): "that Taylor-Hood drum with `operation.frame: lab` (its h/d differs: "
                                    "docs/validation.md#speed)",
             ("sdc", "equal-order flow, no line search, Newton-Krylov on the last LU"): "`cases/sdc.yaml`, its whole 60 s",
             ("sdc", "defaults"): "the same double cone on Taylor-Hood, l2 and an LU per iteration (its solver before)",
             ("adc", "defaults"): "`cases/adc.yaml`, its whole 60 s",
             ("dem_silo", "defaults"): "`cases/dem_silo_flat.yaml`, the DEM silo's whole discharge (12 s; LIGGGHTS: 1611 s)",
             ("dem_silo", "defaults with the thesis closure, on a faster machine"):
                 "the same DEM silo with the thesis's closure (its default before), on a machine of the same type "
                 "that ran it twice as fast",
             ("silo", "equal-order flow"): "the funnel silo with `solver.flow_element: equal_order`",
             ("drum", "equal-order flow"): "the drum on the equal-order element with the l2 line search and an LU "
                                           "per iteration",
             ("dem_silo", "equal-order flow"): "the DEM silo with `solver.flow_element: equal_order`"}
    order = list(shown)
    runs = [(shown[(r["scene"], r["lever"])], r, run_folder(f"{r['scene']}_full", r["lever"]))
            for r in sorted((r for r in table("speed_full") if (r["scene"], r["lever"]) in shown),
                            key=lambda r: order.index((r["scene"], r["lever"])))]
    # the shipped cases' serial runs on both platforms, side by side (benchmarks/platform_speed.py)
    if (OUT / "platform_speed.json").is_file():
        runs += [(f"{r['run']}, beside the other platform's", dict(r, newton_total=r["newton_iterations"]),
                  OUT / r["folder"]) for r in table("platform_speed") if r["ranks"] == 1 and "cells)" not in r["run"]]
    lines = ["| run | cells | wall time | CPU time | steps (rejected) | Newton iterations | machine | platform |",
             "|---|---|---|---|---|---|---|---|"]
    for what, r, folder in runs:
        cpu, where, platform = machine(folder)
        lines.append(f"| {what} | {r['cells']} | {r['wall_time']:.0f} s | {cpu} | {r['steps']} ({r['rejected_steps']}) "
                     f"| {r['newton_total']} | {where} | {platform} |")
    from granflow.output.generated import replace_section
    replace_section(readme, README_MARKERS, "\n".join(lines) + "\n")


def checkout(commit):
    """A git worktree of `commit` (removed at exit) and its lever's name."""
    import atexit
    import subprocess
    import tempfile
    short = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", commit], check=True, capture_output=True,
                           text=True).stdout.strip()
    path = Path(tempfile.mkdtemp(prefix=f"granflow_{short}_")) / "checkout"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path), short], check=True,
                   capture_output=True)
    atexit.register(subprocess.run, ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(path)],
                    capture_output=True)
    return f"code of {short}", path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", nargs="+", default=["silo", "drum"])
    ap.add_argument("--levers", nargs="+", help="the levers to run (default: all; --full: FULL_LEVERS)")
    ap.add_argument("--silo-window", type=float, default=10.0)
    ap.add_argument("--drum-window", type=float, default=5.0)
    ap.add_argument("--against", help="also run each window with the granflow of this git commit")
    ap.add_argument("--scaling", action="store_true")
    ap.add_argument("--scaling-solver", choices=["reference", "case"], default="reference",
                    help="--scaling on the drum: the levers' reference solver (pinned), or the drum case's own")
    ap.add_argument("--collect", action="store_true")
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--reuse", action="store_true", help="keep the run folders that hold a finished run")
    ap.add_argument("--profile", action="store_true", help="only profile each scene's window (cProfile)")
    ap.add_argument("--readme", help="only rewrite this README's cost table from the results")
    a = ap.parse_args()
    if not a.full and {"dem_silo", "sdc", "adc", "ding"} & set(a.scenes):
        ap.error("--scenes dem_silo, sdc, adc, ding: whole runs only (--full)")
    if a.readme:
        readme_table(a.readme)
        return
    if a.profile:
        rows = []
        for scene in a.scenes:
            rows += profile(scene, a.silo_window if scene == "silo" else a.drum_window, a.collect)
        write_table("speed_profile", rows)
        return
    global REUSE
    REUSE = a.reuse
    against = []
    if a.against:
        label, CHECKOUTS[label] = checkout(a.against)
        LEVERS[label] = ([], {}, 1)
        against = [label]
    if a.full:
        rows = []
        for scene in a.scenes:
            rows += full_runs(scene, (a.levers or FULL_LEVERS[scene]) + against, a.collect)
            write_table("speed_full", rows, merge_on=lambda r: (r["scene"], r["lever"]))
        return
    rows = []
    for scene in a.scenes:
        window = a.silo_window if scene == "silo" else a.drum_window
        reference = run(scene, "defaults", [], {}, 1, window, a.collect)
        for label in (a.levers or [k for k in LEVERS if k not in against]) + against:
            sets, env, ranks = LEVERS[label]
            folder = reference if label == "defaults" else run(scene, label, sets, env, ranks, window, a.collect)
            rows.append(row(scene, label, folder, reference, window))
            write_table("speed", rows)
        if a.scaling:
            # the scene's pinned reference solver, or (--scaling-solver case, the drum) the drum case's own
            own = a.scaling_solver == "case" and scene == "drum"
            solver, suffix = (DRUM_CASE_SOLVER, CASE_SOLVER_SUFFIX) if own else ([], "")
            for h in SCALING_SIZES[scene]:
                label = f"mesh {h}{suffix}"
                folder = run(scene, label, [f"scene.mesh.size={h}"] + solver, {}, 1, window / 5, a.collect)
                serial = dict(row(scene, label, folder, folder, window / 5), mesh_size=h)
                rows.append(serial)
                if serial["cells"] >= MPI_CELLS and serial["status"] == "completed":
                    label = f"mesh {h} mpirun -n 2{suffix}"
                    par = run(scene, label, [f"scene.mesh.size={h}"] + solver, {}, 2, window / 5, a.collect)
                    prow = row(scene, label, par, par, window / 5)
                    prow.update(mpi_mesh_size=h, mpi_speed_up=serial["wall_time"] / prow["wall_time"])
                    rows.append(prow)
            group = [r for r in rows if r["scene"] == scene and "mesh_size" in r
                     and (CASE_SOLVER_SUFFIX in r["lever"]) == own]
            pts = [(r["cells"], r["wall_per_simulated_s"]) for r in group if r["status"] == "completed"]
            if len(pts) >= 2:
                n, c = np.array(pts).T
                exponent = float(np.polyfit(np.log(n), np.log(c), 1)[0])
                for r in group:
                    r["cost_exponent"] = exponent
    write_table("speed", rows)
    series = []
    for scene in a.scenes:
        pts = [r for r in rows if r["scene"] == scene and r["lever"] in LEVERS and r["status"] == "completed"]
        key = "outlet_nrmse" if scene == "silo" else "speed_field_error"
        series += [(f"{scene}: {r['lever']}", [r["wall_time"]], [max(r.get(key, 0.0), 1e-6)], "o") for r in pts]
    if series:
        plot_series("speed", series, "wall time [s]", "error against the defaults (1e-6: the defaults)")


if __name__ == "__main__":
    main()
