"""The effect of the regularisations on the answer: one revolution of the coarse drum with each
regularisation varied around the baseline; the tumbler report's measures (averaged over the revolution)
and the wall time, against the baseline. Writes results/regularisation.{csv,json}.

    .venv/bin/python benchmarks/regularisation.py [--size 0.012]
"""
import argparse
import json
import math

from _results import OUT, ROOT, run_granflow, write_table


VARIANTS = {
    "baseline": [],
    "eta_max=1e4": ["physics.rheology.eta_max=1e4"],
    "eta_max=1e6": ["physics.rheology.eta_max=1e6"],
    "eta_min=0.3": ["physics.rheology.eta_min=0.3"],
    "shear_rate_floor=1e-2": ["physics.rheology.shear_rate_floor=1e-2"],
    "shear_rate_floor=1e-4": ["physics.rheology.shear_rate_floor=1e-4"],
    "air_viscosity=1e-2": ["material.air_viscosity=1e-2"],
    "interface_thickness=0.75h": None,      # filled in from the mesh size
    "quadrature_degree=6": ["solver.quadrature_degree=6"],
}
MEASURES = ("angle_deg", "active_fraction", "mean_theta", "mean_speed", "mixing_potential", "h_over_d_0.5L")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=float, default=0.012)
    ap.add_argument("--omega", type=float, default=0.3)
    args = ap.parse_args()
    end = 2 * math.pi / args.omega
    VARIANTS["interface_thickness=0.75h"] = [f"physics.interface_params.thickness={0.75 * args.size}"]
    rows = []
    for name, sets in VARIANTS.items():
        folder = OUT / "regularisation" / name.replace("=", "_")
        run_granflow(ROOT / "cases" / "drum.yaml", folder,
                     [f"scene.mesh.size={args.size}", f"time.end_time={end}", f"operation.rotation_speed={args.omega}",
                      f"output.interval={end / 20}"] + list(sets), silent=True)
        summary = json.loads((folder / "summary.json").read_text())
        row = {"variant": name, "status": summary["status"], "wall_time": summary["wall_time"],
               "steps": summary["steps"], "rejected_steps": summary["rejected_steps"],
               "newton_mean": summary["newton_iterations_per_step"]["mean"]}
        report = folder / "report.json"
        averages = json.loads(report.read_text())["averages"] if report.is_file() else {}
        for m in MEASURES:
            row[m] = averages.get(m)
        rows.append(row)
        print(row, flush=True)
    base = rows[0]
    for r in rows:
        for m in MEASURES:
            ok = r[m] is not None and base[m] not in (None, 0)
            r[f"{m}_change"] = (r[m] - base[m]) / abs(base[m]) if ok else None
    write_table("regularisation", rows)


if __name__ == "__main__":
    main()
