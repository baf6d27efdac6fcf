"""Shared by the benchmarks: where results go, how a table is written (CSV + JSON) and read."""
import csv
import json
import math
import os
import subprocess
import sys

from granflow.output import json_text
from granflow.output.table import write_rows
from pathlib import Path

OUT = Path(__file__).resolve().parent / "results"
ROOT = OUT.parents[1]


# The tumbler figures made before the air relief (M1a) was lagged (solver.air_relief_lagged, default true since
# the relief change): robustness.py --full, not re-run since, pins the old setting so that it regenerates its
# table (every other benchmark was re-run as shipped in 2454c20). On the drum's revolution the lag moved h/d
# by +0.12 d and the angle by -0.03 deg (results/speed_full.csv).
RELIEF_FROM_NEW_PHI = "solver.air_relief_lagged=false"
# The walls' Nitsche penalty on the mixture's viscosity, the default before aca27a8 (the granular one since,
# but for mu_I; docs/calibration.md#solver-nitsche-viscosity): the benchmarks not re-run since pin it so that
# they regenerate their tables (re-run with it: speed, dem_validation, silo_discharge, segregation_coupling,
# drum_revolution, regularisation, tumbler_comparison, drum_frames, robustness's windows).
WALL_PENALTY_ON_MIXTURE = "solver.nitsche_viscosity=mixture"
# cases/drum.yaml's and sdc.yaml's solver before they took the equal-order flow element, no line search and
# Newton-Krylov on the step's LU (docs/calibration.md#the-drum-cases-solver): Taylor-Hood, the l2 line
# search, an LU every Newton iteration (adc.yaml's still). Pinned by speed.py's drum and sdc rows (the levers'
# reference), robustness.py --drum-solver before and drum_revolution.py --solver taylor_hood / equal_order, so
# that they regenerate their tables; tumbler_comparison.py, drum_frames.py, regularisation.py,
# segregation_coupling.py's drum and drum_revolution.py run the cases as they stand.
TUMBLER_SOLVER_BEFORE = ["solver.flow_element=taylor_hood", "solver.petsc_options.snes_linesearch_type=l2",
                      "solver.reuse_factorisation=false"]
TUMBLER_SOLVER_CASES = ("drum", "sdc")        # the cases whose own solver changed (the pin matters for them)
# cases/silo_funnel.yaml before it stopped at its 18th sample (operation.stop_when_sampled): it ran
# on to the stall. The benchmarks not re-run since pin it (speed.py's silo rows, silo_discharge.py,
# segregation_coupling.py), so that they regenerate their tables; speed.py's lever "stop when sampled" is the case.
SILO_STOP_BEFORE = ["operation.stop_when_sampled=false"]
# cases/dem_silo_flat.yaml's steps before it took time.target_iterations 6 and time.dt_initial 2.5e-4 s:
# the step grows after 3 Newton iterations too, and starts where its first step passes; results/speed_full.csv's
# rows "target_iterations 6", "dt_initial 2.5e-4 s" and "defaults of a82d522"). The benchmarks not re-run since
# pin them (robustness.py's dem_silo_flat rows, dem_silo_segregation.py, free_orifice.py, dem_side_walls.py's
# silo), so that they regenerate their tables; speed.py --full --scenes dem_silo and dem_validation.py's silo
# run the case as it stands.
DEM_SILO_STEPS_BEFORE = ["time.target_iterations=4", "time.dt_initial=0.001"]
DEM_SILO_CASE = "dem_silo_flat"


def run_granflow(case, folder, sets=(), *, quiet=True, silent=False, ranks=1, env=None, wait=True, profile=None,
                 root=ROOT):
    """`granflow run case --out folder --overwrite --set s ...` from the repository's root (or another
    checkout's, `root`, whose granflow package then runs), with this interpreter: --quiet unless quiet is
    false, its standard output dropped when silent, on `ranks` MPI ranks, `env` added to the environment,
    under cProfile writing `profile` when given. Returns the finished process, or the running one when wait
    is false."""
    cmd = [sys.executable] + (["-m", "cProfile", "-o", str(profile)] if profile else [])
    cmd += ["-m", "granflow.cli", "run", str(case), "--out", str(folder), "--overwrite"]
    cmd += (["--quiet"] if quiet else []) + [a for s in sets for a in ("--set", s)]
    if ranks > 1:
        from granflow.fenicsx import mpirun
        cmd = mpirun(ranks) + cmd
    options = dict(cwd=root, env={**os.environ, **(env or {})}, stdout=subprocess.DEVNULL if silent else None)
    return subprocess.run(cmd, check=False, **options) if wait else subprocess.Popen(cmd, **options)


def _number(v):
    try:
        return float(v) if v not in ("", None) else math.nan
    except ValueError:
        return v               # a text column (samples.csv's mode)


def read_csv(path):
    """A CSV table (a run's log, the DEM's files: '#' lines are comments) as rows of numbers, a text column's
    entries left as text."""
    from granflow.output.table import bare
    with open(path) as f:
        return [{bare(k): _number(v) for k, v in r.items()}
                for r in csv.DictReader(l for l in f if not l.startswith("#"))]


def write_table(name: str, rows, extra=None, merge_on=None) -> None:
    """results/<name>.csv with the rows, results/<name>.json with the rows (and `extra` entries). merge_on:
    a function of a row giving its key; the table's rows with the key of a new row are replaced by it, the
    others kept (a call that re-runs some rows of a table)."""
    if merge_on is not None and (OUT / f"{name}.json").is_file():
        old = json.loads((OUT / f"{name}.json").read_text())
        old = old["rows"] if isinstance(old, dict) else old
        new = {merge_on(r) for r in rows}
        rows = [r for r in old if merge_on(r) not in new] + list(rows)
        keys = list(dict.fromkeys(k for r in rows for k in r))
        rows = [{k: r.get(k) for k in keys} for r in rows]
    OUT.mkdir(exist_ok=True)
    write_rows(OUT / f"{name}.csv", rows)
    payload = rows if extra is None else dict(extra, rows=rows)
    (OUT / f"{name}.json").write_text(json_text.dumps(payload))


def plot_series(name: str, series, xlabel: str, ylabel: str) -> None:
    """results/<name>.png: one line per (label, x, y, style) in series."""
    from granflow.postprocess.plots import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, x, y, style in series:
        ax.plot(x, y, style, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / f"{name}.png", dpi=100)
    plt.close(fig)
