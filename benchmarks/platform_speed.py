"""What Debian 13's stack costs against Debian 12's, and what its PETSc opens (not a test).

Each run is made on Debian 12 (dolfinx 0.5.2, PETSc 3.18, MUMPS 5.5, here) and then on Debian 13 (dolfinx 0.9,
PETSc 3.22, MUMPS 5.7, in the trixie chroot of scripts/debian13.sh), one run at a time on the same machine:
- the shipped cases, serial, as they stand: the drum's first revolution, the double cone's 60 s and the DEM
  silo's discharge (the funnel silo's ~500 s and the ADC's ~900 s a platform on this machine are left out);
- the 25-32k-cell meshes of benchmarks/speed.py --scaling (the funnel silo on a 1 mm mesh for its first
  0.5 s, the drum case's solver on a 1.5 mm mesh for 1 s) under `mpirun -n 2`, and on Debian 13 also with
  MUMPS's parallel analysis and ordering (ICNTL(28) = 2, ICNTL(29) = 1: PT-SCOTCH); the drum's window serial
  too, for the speed-up. The drum's rows also on PyPI's dolfinx 0.11 wheel (PETSc 3.25, whose MUMPS has
  PT-SCOTCH; scripts/debian13.sh pypi-run), where Debian's MUMPS (5.5 and 5.7, built with PORD alone) stops
  with INFOG(1) = -38.
results/platform_speed.{csv,json}: wall and CPU time, cells, steps, rejected steps, Newton iterations, LU
factorisations, Krylov iterations, and the answer's difference from Debian 12's same run (the last output's
fields, max |a - b| / max |a| over the fields, matched by vertex; the gmsh versions differ, so the meshes do
too except where a case names the same cell count).

    .venv/bin/python benchmarks/platform_speed.py [--only LABEL ...] [--platforms debian12 debian13 pypi] [--collect]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import OUT, ROOT, run_granflow, write_table  # noqa: E402

# scripts/debian13.sh's copies of the checkout: its command, the copy's folder, the MPI launcher there
CHROOT_PLATFORMS = {"debian13": ("run", "/opt/granflow-debian13/granflow", "mpirun --allow-run-as-root -n"),
                    "pypi": ("pypi-run", "/opt/granflow-pypi/granflow", ".venv/bin/mpirun -n")}
PTSCOTCH = ["solver.petsc_options.mat_mumps_icntl_28=2", "solver.petsc_options.mat_mumps_icntl_29=1"]
DRUM_32K = ["scene.mesh.size=0.0015", "time.end_time=1.0"]
SILO_25K = ["scene.mesh.size=0.001", "time.end_time=0.5"]
# label: (case, overrides, ranks, platforms)
RUNS = {
    "drum.yaml, one revolution (20.9 s)": ("drum.yaml", ["time.end_time=20.94"], 1, ("debian12", "debian13")),
    "sdc.yaml, its 60 s": ("sdc.yaml", [], 1, ("debian12", "debian13")),
    "dem_silo_flat.yaml with the thesis's closure (its default then), its discharge (12 s)":
        ("dem_silo_flat.yaml", ["physics.segregation_params.percolation.law=thesis_K_of_omega"], 1,
         ("debian12", "debian13")),
    "drum 1.5 mm (32k cells), 1 s, serial": ("drum.yaml", DRUM_32K, 1, ("debian12", "debian13", "pypi")),
    "drum 1.5 mm (32k cells), 1 s, mpirun -n 2": ("drum.yaml", DRUM_32K, 2, ("debian12", "debian13", "pypi")),
    "drum 1.5 mm (32k cells), 1 s, mpirun -n 2, PT-SCOTCH ordering": ("drum.yaml", DRUM_32K + PTSCOTCH, 2,
                                                                     ("debian13", "pypi")),
    "funnel silo 1 mm (25k cells), 0.5 s, mpirun -n 2": ("silo_funnel.yaml", SILO_25K, 2, ("debian12", "debian13")),
    "funnel silo 1 mm (25k cells), 0.5 s, mpirun -n 2, PT-SCOTCH ordering": ("silo_funnel.yaml", SILO_25K + PTSCOTCH, 2,
                                                                           ("debian13",)),
}
FOLDERS = OUT / "platform_speed"


def folder_name(label):
    return "".join(c if c.isalnum() else "_" for c in label).strip("_")


def run_debian12(case, sets, ranks, out):
    run_granflow(ROOT / "cases" / case, out, sets, silent=True, ranks=ranks, env={"OPENBLAS_NUM_THREADS": "1"})


def run_chroot(platform, case, sets, ranks, out):
    """The same command in the chroot's copy of this checkout (Debian's stack or PyPI's); its run folder is
    copied to `out`."""
    verb, copy, launcher = CHROOT_PLATFORMS[platform]
    inside = "benchmarks/results/platform_speed/chroot_run"
    mpirun = f"{launcher} {ranks} " if ranks > 1 else ""
    command = (f"rm -rf {inside} && {mpirun}.venv/bin/python -m granflow.cli run cases/{case} --out {inside} "
               f"--overwrite --quiet " + " ".join(f"--set {s}" for s in sets) + " > /dev/null")
    subprocess.run(["bash", str(ROOT / "scripts" / "debian13.sh"), verb, command], check=False)
    chroot = Path(os.environ.get("GRANFLOW_DEBIAN13_ROOT", "/var/cache/granflow/trixie"))
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(chroot / copy.lstrip("/") / inside, out)


def last_fields_difference(a_dir, b_dir):
    """max over the fields of max|a - b| / max|a| at the last common output, matched by vertex; None where the
    meshes differ."""
    import numpy as np
    from granflow.postprocess.fields import FieldSeries
    from platforms import by_vertex, relative
    if not ((a_dir / "fields.h5").is_file() and (b_dir / "fields.h5").is_file()):
        return None
    fa, fb = FieldSeries(a_dir), FieldSeries(b_dir)
    if fa.x.shape != fb.x.shape:
        return None
    oa, ob = by_vertex(fa), by_vertex(fb)
    if not np.allclose(fa.x[oa], fb.x[ob], rtol=0, atol=1e-12):
        return None
    common = sorted(set(np.round(fa.times, 9)) & set(np.round(fb.times, 9)))
    if not common:
        return None
    ia = list(np.round(fa.times, 9)).index(common[-1])
    ib = list(np.round(fb.times, 9)).index(common[-1])
    va, vb = fa.at(ia), fb.at(ib)
    return max(relative(va[name][oa], vb[name][ob]) for name in va)


def row(label, platform, out, reference):
    s = json.loads((out / "summary.json").read_text())
    return {"run": label, "platform_key": platform, "platform": s["machine"]["platform"], "status": s["status"],
            "ranks": s["ranks"],
            "cells": s["cells"], "dofs": s["dofs"], "simulated_s": s["time"], "wall_time": s["wall_time"],
            "cpu_time": s["cpu_time"], "message": s["message"], "steps": s["steps"], "rejected_steps": s["rejected_steps"],
            "newton_iterations": s["newton_iterations_total"], "lu_factorisations": s.get("lu_factorisations"),
            "krylov_iterations": s.get("krylov_iterations"), "cpu": s["machine"]["cpu"],
            "load_average_start": s["machine"]["load_average_start"],
            "fields_vs_debian12": last_fields_difference(reference, out) if reference is not None else None,
            "folder": str(out.relative_to(OUT))}


DOC = ROOT / "docs" / "platforms.md"
DOC_MARKERS = ("<!-- platform-speed:start (generated by `.venv/bin/python benchmarks/platform_speed.py --collect`) -->",
               "<!-- platform-speed:end -->")


PLATFORM_NAMES = {"debian12": "Debian 12", "debian13": "Debian 13", "pypi": "Debian 13, PyPI's wheel"}


def doc_section(rows):
    """docs/platforms.md's cost table: a row per run and platform, beside Debian 12's same run (or, for a
    lever only Debian 13 has, beside Debian 13's run without it)."""
    from granflow.output.generated import replace_section
    by = {(r["run"], r["platform_key"]): r for r in rows}
    lines = ["Measured by `benchmarks/platform_speed.py` (`results/platform_speed.json`), one run at a time on "
             f"one machine ({rows[0]['cpu']}, 2 cores). The stacks: "
             + "; ".join(f"{PLATFORM_NAMES[k]}: {next(r['platform'] for r in rows if r['platform_key'] == k)}"
                         for k in PLATFORM_NAMES if any(r["platform_key"] == k for r in rows))
             + ". gmsh 4.8 and 4.13 mesh the shipped cases differently, so Debian 13's cells, steps and "
             "iterations differ from Debian 12's except where a case's mesh comes out the same; the fields' "
             "difference (max |a − b| / max |a| at the last output) is given where the meshes are the same.", "",
             "| run | platform | status | wall time | CPU time | cells | steps (rejected) | Newton iterations | "
             "LU factorisations | wall time against | fields' difference |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for label in RUNS:
        for key in PLATFORM_NAMES:
            r = by.get((label, key))
            if r is None:
                continue
            base_label = label.replace(", PT-SCOTCH ordering", "")
            base = by.get((label, "debian12")) if key != "debian12" else None
            if base is None and base_label != label:
                base = by.get((base_label, key))
            against = "—" if base is None or base is r else \
                f"{r['wall_time'] / base['wall_time']:.2f}× {PLATFORM_NAMES[base['platform_key']]}'s" + \
                (" without PT-SCOTCH" if base["run"] != label else "")
            if r["status"] != "completed":
                against = "— (" + r["message"].split(" (MUMPS ")[-1].split(":")[0].replace("INFOG", "MUMPS INFOG") + ")" \
                    if "INFOG" in r["message"] else "—"
            diff = r["fields_vs_debian12"]
            lines.append(f"| {label} | {PLATFORM_NAMES[key]} | {r['status']} | {r['wall_time']:.0f} s | "
                         f"{r['cpu_time']:.0f} s | {r['cells']} | {r['steps']} ({r['rejected_steps']}) | "
                         f"{r['newton_iterations']} | {r['lu_factorisations']} | {against} | "
                         f"{'—' if diff is None else f'{diff:.1e}'} |")
    replace_section(DOC, DOC_MARKERS, "\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="+", help="the labels to run (default: all)")
    ap.add_argument("--platforms", nargs="+", choices=list(PLATFORM_NAMES), help="run on these only")
    ap.add_argument("--collect", action="store_true", help="only tabulate the run folders there are")
    a = ap.parse_args()
    for label, (case, sets, ranks, platforms) in RUNS.items():
        if a.collect or (a.only and label not in a.only):
            continue
        for platform in platforms:
            if a.platforms and platform not in a.platforms:
                continue
            out = FOLDERS / platform / folder_name(label)
            if platform == "debian12":
                run_debian12(case, sets, ranks, out)
            else:
                run_chroot(platform, case, sets, ranks, out)
            s = json.loads((out / "summary.json").read_text())
            print(f"{label:70s} {platform}: {s['wall_time']:.1f} s, {s['steps']} steps, "
                  f"{s['newton_iterations_total']} Newton, {s.get('lu_factorisations')} LU", flush=True)
    # the table: every run folder there is (those of earlier invocations too)
    rows = []
    for label, (case, sets, ranks, platforms) in RUNS.items():
        reference = FOLDERS / "debian12" / folder_name(label.replace(", PT-SCOTCH ordering", ""))
        for platform in platforms:
            out = FOLDERS / platform / folder_name(label)
            if (out / "summary.json").is_file():
                rows.append(row(label, platform, out, reference if reference.is_dir() and reference != out else None))
    write_table("platform_speed", rows)
    doc_section(rows)

if __name__ == "__main__":
    main()
