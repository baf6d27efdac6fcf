"""The same answer on both platforms: a short drum window and a short silo window, each on one committed
.msh mesh (results/platforms/*.msh, so that gmsh's version does not enter), run with Debian 12's dolfinx 0.5.2
here and with Debian 13's 0.9 in the trixie chroot (scripts/debian13.sh). Their fields at every output
(matched by vertex), outlet logs, step logs and balances are compared: results/platforms.{csv,json}, one row
per compared quantity with the largest relative difference max|a - b| / max|a|.

    benchmarks/platforms.py            both platforms' runs, the table and docs/platforms.md's section
    benchmarks/platforms.py --check    the same; exit 1 where a difference exceeds TOLERANCE (CI)
    benchmarks/platforms.py --solve D  this platform's runs into folder D (what the chroot is asked to do)
    benchmarks/platforms.py --doc      only docs/platforms.md's section, from results/platforms.json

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

from granflow.output.table import TIMINGS  # noqa: E402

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
            if column in TIMINGS or not isinstance(ra[0][column], float):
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


DOC = ROOT / "docs" / "platforms.md"
DOC_MARKERS = ("<!-- platforms:start (generated by `.venv/bin/python benchmarks/platforms.py`) -->",
               "<!-- platforms:end -->")
# the rows the document groups: a quantity's kind (its name's first word) and what it stands for
KINDS = {"field": "fields at every output (each field's worst time)", "steps.csv": "step log (steps.csv)",
         "outlet.csv": "outlet log (outlet.csv)", "summary": "balances, steps, Newton iterations (summary.json)",
         "vertex": "vertex coordinates", "output": "output times"}


def doc_section():
    """docs/platforms.md's table from results/platforms.json."""
    from granflow.output.generated import replace_section
    data = json.loads((OUT / "platforms.json").read_text())
    worst = {}
    for r in data["rows"]:
        kind = KINDS[r["quantity"].split(" ")[0]]
        worst.setdefault(r["run"], {})
        worst[r["run"]][kind] = max(worst[r["run"]].get(kind, 0.0), r["relative_difference"])
    runs = data["runs"]
    lines = [f"Measured by `benchmarks/platforms.py` (`results/platforms.json`), {data['platforms']['drum']['a']} "
             f"against {data['platforms']['drum']['b']}, on the committed meshes `results/platforms/drum.msh` and "
             "`silo.msh` with fixed steps of "
             f"{DT:g} s: the largest relative difference max|a − b| / max|a| of each kind of output "
             f"(tolerance {data['tolerance']:g}, which `--check` holds in CI).", "",
             "| kind | " + " | ".join(f"{n} (`cases/{runs[n]['case']}`, {len(runs[n]['set'])} overrides)"
                                    for n in runs) + " |",
             "|---|" + "---|" * len(runs)]
    for kind in KINDS.values():
        cells = [f"{worst[n][kind]:.1e}" if kind in worst[n] else "—" for n in runs]
        lines.append(f"| {kind} | " + " | ".join(cells) + " |")
    same_counts = all(r["relative_difference"] == 0 for r in data["rows"]
                      if r["quantity"] in ("summary steps", "summary newton_iterations_total"))
    lines += ["", f"The largest of all: {data['largest_relative_difference']:.1e}"
              + ("; both stacks take the same steps with the same Newton iterations." if same_counts else
                 "; the step or Newton iteration counts differ.")]
    replace_section(DOC, DOC_MARKERS, "\n".join(lines) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--solve", type=Path, help="run this platform's windows into this folder")
    parser.add_argument("--check", action="store_true", help="exit 1 where a difference exceeds the tolerance")
    parser.add_argument("--doc", action="store_true", help="only docs/platforms.md's section, from the results")
    args = parser.parse_args()
    if args.doc:
        doc_section()
        return 0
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
    doc_section()
    return 1 if args.check and not worst <= TOLERANCE else 0


if __name__ == "__main__":
    raise SystemExit(main())
