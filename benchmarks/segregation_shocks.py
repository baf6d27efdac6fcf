"""Speed against error of the fines transport on the two-shock problem.

For each mesh (cells over H), numerical diffusion D_omega = c_D S h and time step dt = CFL h / S: wall time,
steps, L1 error against the exact two-shock solution at t = H/(2S), over/undershoot of omega outside
[0, 1], fines mass error. Writes results/segregation_shocks.{csv,json,png}.

    .venv/bin/python benchmarks/segregation_shocks.py [--quick]
"""
import argparse
import json
import tempfile
import time
from pathlib import Path

import sys

from _results import OUT, write_table

# the verification problems live with the tests (tests/verification.py); this benchmark borrows one
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from verification import ShearColumn  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="a small sweep")
    args = ap.parse_args()
    meshes = (25, 50, 100) if args.quick else (25, 50, 100, 200, 400)
    diffusions = (0.5, 1.0) if args.quick else (0.25, 0.5, 1.0, 2.0)
    cfls = (0.5, 1.0) if args.quick else (0.25, 0.5, 1.0, 2.0)
    H, S, omega0 = ShearColumn.H, ShearColumn.S, 0.3
    t_end = 0.5 * H / S
    rows = []
    for ny in meshes:
        h = H / ny
        for c_d in diffusions:
            for cfl in cfls:
                with tempfile.TemporaryDirectory() as tmp:
                    col = ShearColumn(ny, omega0, c_d * S * h, t_end, cfl * h / S, Path(tmp))
                    t0 = time.perf_counter()
                    status = col.run()
                    wall = time.perf_counter() - t0
                    over, under = col.bounds_violation()
                    summary = json.loads((Path(tmp) / "summary.json").read_text())
                row = {"cells_over_H": ny, "dofs": col.model.W.dofmap.index_map.size_global,
                       "D_factor": c_d, "D_omega": c_d * S * h, "cfl": cfl, "dt": cfl * h / S,
                       "steps": summary["steps"], "newton_per_step": summary["newton_iterations_per_step"]["mean"],
                       "wall_time": wall, "l1_error": col.two_shock_l1(), "overshoot": over,
                       "undershoot": under, "mass_error": col.fines_mass_error(), "status": status}
                rows.append(row)
                print(" ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()),
                      flush=True)
    bounded = [r for r in rows if r["overshoot"] < 1e-3 and r["undershoot"] < 1e-3]
    best = min(bounded, key=lambda r: r["l1_error"] * r["wall_time"]) if bounded else None
    write_table("segregation_shocks", rows, {"best_error_times_time": best})
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    for c_d in diffusions:
        for cfl in cfls:
            sel = [r for r in rows if r["D_factor"] == c_d and r["cfl"] == cfl]
            ax.loglog([r["wall_time"] for r in sel], [r["l1_error"] for r in sel], "o-",
                      label=f"D = {c_d:g} S h, CFL {cfl:g}")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("L1 error at t = H/(2S)")
    ax.set_title("two-shock segregation: error against cost")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "segregation_shocks.png", dpi=100)
    print("best (bounded, smallest error x time):", best)


if __name__ == "__main__":
    main()
