"""The same answer on both platforms: a short drum window and a short silo window, each on one committed
.msh mesh (results/platforms/*.msh, so that gmsh's version does not enter), run with Debian 12's dolfinx 0.5.2
here and with Debian 13's 0.9 in the trixie chroot (scripts/debian13.sh). Their fields at every output
(matched by vertex), outlet logs, step logs and balances are compared: results/platforms.{csv,json}, one row
per compared quantity with the largest relative difference max|a - b| / max|a|.

    benchmarks/platforms.py            both platforms' runs and the table
    benchmarks/platforms.py --check    the same; exit 1 where a difference exceeds TOLERANCE (CI)
    benchmarks/platforms.py --solve D  this platform's runs into folder D (what the chroot is asked to do)

Fixed time steps: an adaptive step's accept-or-reject decision would turn a round-off difference into a
different step sequence, which says nothing about the platforms' agreement.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import OUT, ROOT, read_csv, write_table  # noqa: E402

TOLERANCE = 1e-6                 # relative, set by the issue before measuring
DT = 0.01
RUNS = {   # name: (case, overrides)
    "drum": ("drum.yaml", ["scene.mesh.size=0.015", "scene.mesh.surface_size=null",
                           "physics.rheology.theta_initial=1.2", "time.end_time=0.5",
                           f"time.dt_initial={DT}", f"time.dt_min={DT}", f"time.dt_max={DT}", "output.interval=0.1"]),
    "silo": ("silo_funnel.yaml", ["scene.mesh.size=0.008", "scene.mesh.outlet_size=0.003", "time.end_time=0.5",
                                  f"time.dt_initial={DT}", f"time.dt_min={DT}", f"time.dt_max={DT}",
                                  "output.interval=0.1"]),
}
MESHES = OUT / "platforms"
DEBIAN13_COPY = "/opt/granflow-debian13/granflow"     # scripts/debian13.sh's copy of the checkout


def load(name):
    from granflow.case import load_case
    case_file, sets = RUNS[name]
    return load_case(ROOT / "cases" / case_file, sets)


def committed_mesh(name, comm):
    """The run's scene on its committed .msh (made by this machine's gmsh when absent)."""
    from granflow.geometry import scene_outline
    from granflow.geometry.mesher import SceneMesh, generate_msh, load_msh
    case = load(name)
    outline = scene_outline(case)
    path = MESHES / f"{name}.msh"
    if not path.is_file():
        if comm.rank == 0:
            generate_msh(outline, case.scene.mesh, path)
        comm.Barrier()
    mesh, cell_tags, facet_tags = load_msh(path, comm)
    return case, SceneMesh(mesh, cell_tags, facet_tags, outline, path, True)


def solve(folder: Path) -> None:
    """This platform's runs, each into folder/<name>."""
    from mpi4py import MPI
    from granflow.physics.model import Model
    from granflow.simulation import Run
    from granflow import fenicsx
    from granflow.cli import quiet_compilers
    quiet_compilers()
    for name in RUNS:
        case, scene = committed_mesh(name, MPI.COMM_WORLD)
        model = Model(case, scene)
        model.initial_state()
        out = folder / name
        out.mkdir(parents=True, exist_ok=True)
        start = time.time()
        status = Run(case, out, quiet=True, model=model).execute()
        print(f"platforms.py: {name} on {fenicsx.stack()}: status {status}, {time.time() - start:.1f} s")
        if status != 0:
            raise SystemExit(f"platforms.py: the {name} run ended with status {status} ({out})")


def relative(a, b) -> float:
    """max |a - b| / max |a|; an entry missing (NaN) on both sides agrees, on one side it differs."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or np.any(np.isnan(a) != np.isnan(b)):
        return math.inf
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    scale = float(np.max(np.abs(a))) if a.size else 0.0
    diff = float(np.max(np.abs(a - b))) if a.size else 0.0
    return diff / scale if scale > 0 else diff


def by_vertex(series):
    """The vertex order that sorts the coordinates (the platforms number the vertices differently)."""
    x = np.round(series.x, 12)
    return np.lexsort((x[:, 1], x[:, 0]))


def compare(a_dir: Path, b_dir: Path, name: str):
    """Rows: (run, quantity, largest relative difference) between two platforms' runs."""
    from granflow.postprocess.fields import FieldSeries
    rows = []
    fa, fb = FieldSeries(a_dir), FieldSeries(b_dir)
    oa, ob = by_vertex(fa), by_vertex(fb)
    rows.append({"run": name, "quantity": "vertex coordinates", "relative_difference": relative(fa.x[oa], fb.x[ob])})
    rows.append({"run": name, "quantity": "output times", "relative_difference": relative(fa.times, fb.times)})
    for field in fa.names:
        worst = 0.0
        for i in range(len(fa.times)):
            va, vb = fa.at(i), fb.at(i)
            worst = max(worst, relative(va[field][oa], vb[field][ob]) if field in vb else math.inf)
        rows.append({"run": name, "quantity": f"field {field}, every output", "relative_difference": worst})
    for log in ("steps.csv", "outlet.csv"):
        if not (a_dir / log).is_file():
            continue
        ra, rb = read_csv(a_dir / log), read_csv(b_dir / log)
        for column in ra[0]:
            if column == "wall_time" or not isinstance(ra[0][column], float):
                continue
            rows.append({"run": name, "quantity": f"{log} {column}",
                         "relative_difference": relative([r[column] for r in ra], [r[column] for r in rb])
                         if len(ra) == len(rb) else math.inf})
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a_dir, b_dir))
    for key in ("steps", "newton_iterations_total", "granular_balance", "fines_balance", "granular_volume",
                "fraction_discharged"):
        if key in sa:
            values = lambda s: [v for k, v in sorted(s[key].items()) if isinstance(v, (int, float))] \
                if isinstance(s[key], dict) else [s[key]]  # noqa: E731
            rows.append({"run": name, "quantity": f"summary {key}", "relative_difference": relative(values(sa), values(sb))})
    return rows, sa["machine"]["platform"], sb["machine"]["platform"]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--solve", type=Path, help="run this platform's windows into this folder")
    parser.add_argument("--check", action="store_true", help="exit 1 where a difference exceeds the tolerance")
    args = parser.parse_args()
    if args.solve is not None:
        solve(args.solve)
        return 0
    here = MESHES / "debian12"
    solve(here)
    # the chroot's copy of this checkout (with the committed meshes) solves the same windows
    subprocess.run(["bash", str(ROOT / "scripts" / "debian13.sh"), "run",
                    ".venv/bin/python benchmarks/platforms.py --solve benchmarks/results/platforms/debian13"],
                   check=True)
    chroot = Path(os.environ.get("GRANFLOW_DEBIAN13_ROOT", "/var/cache/granflow/trixie"))
    there = chroot / DEBIAN13_COPY.lstrip("/") / "benchmarks/results/platforms/debian13"
    rows, platforms = [], {}
    for name in RUNS:
        compared, pa, pb = compare(here / name, there / name, name)
        rows += compared
        platforms[name] = {"a": pa, "b": pb}
    worst = max(r["relative_difference"] for r in rows)
    write_table("platforms", rows, extra={"tolerance": TOLERANCE, "largest_relative_difference": worst,
                                          "platforms": platforms,
                                          "runs": {n: {"case": c, "set": s} for n, (c, s) in RUNS.items()}})
    for r in rows:
        flag = "" if r["relative_difference"] <= TOLERANCE else "   <-- above the tolerance"
        print(f"{r['run']:5s} {r['quantity']:48s} {r['relative_difference']:.2e}{flag}")
    print(f"platforms.py: largest relative difference {worst:.2e} (tolerance {TOLERANCE:g}) between "
          f"{platforms['drum']['a']} and {platforms['drum']['b']}")
    return 1 if args.check and not worst <= TOLERANCE else 0


if __name__ == "__main__":
    raise SystemExit(main())
