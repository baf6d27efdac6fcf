"""A thesis short silo filled before its discharge, beside the well-mixed start (not a test: each run takes
many minutes). cases/silo_funnel.yaml (axisymmetric funnel silo, 1 L, the thesis's imposed 2.2e-5 m^3/s
outlet and K(omega) percolation) run twice with the same rheology: from the homogeneous bed, and with
operation.stages [fill, rest, discharge] fed on the axis (operation.fill_rate, fill_width). Reports the
heap (angle against the law's repose angle, the fines under the feed and at the foot), the fill's balances,
both outlet curves (equal-mass samples) and how far the filled one moves from the homogeneous one (NRMSE
of the one against the other), wall times. Writes results/filled_silo.{csv,json,png}; run folders in
results/filled_silo/ (git-ignored but for their summaries).

    .venv/bin/python benchmarks/filled_silo.py [--case cases/silo_funnel.yaml] [--name filled_silo]
        [--law nonlocal_fluidity] [--fill-rate 1e-4] [--fill-width 0.02] [--rest 1.0] [--set KEY=VALUE ...]
        [--collect]
    .venv/bin/python benchmarks/filled_silo.py --case cases/silo_filled.yaml --name filled_small_silo \
        --fill-rate 5e-5 --fill-width 0.012 --rest 0.5
"""
import argparse
import json
from pathlib import Path

from _results import OUT, ROOT, WALL_PENALTY_ON_MIXTURE, plot_series, run_granflow, write_table

from granflow.postprocess.silo import samples_nrmse, samples_of

CASE = ROOT / "cases" / "silo_funnel.yaml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default=str(CASE), help="a silo case (its own stages are replaced)")
    ap.add_argument("--name", default="filled_silo", help="results/<name>.{csv,json,png} and run folders")
    ap.add_argument("--law", default="nonlocal_fluidity")
    ap.add_argument("--fill-rate", type=float, default=1e-4)
    ap.add_argument("--fill-width", type=float, default=0.02)
    ap.add_argument("--rest", type=float, default=1.0)
    ap.add_argument("--set", action="append", default=[], dest="extra")
    ap.add_argument("--collect", action="store_true")
    a = ap.parse_args()
    common = [f"physics.rheology.law={a.law}", "output.samples_mode=equal_mass", "output.samples=18",
              "output.interval=1.0"] + a.extra
    case = Path(a.case).resolve()
    runs = {"homogeneous": common + ["operation.stages=[discharge]", "operation.fill_rate=null",
                                     "operation.fill_width=null"],
            "filled": common + ["operation.stages=[fill, rest, discharge]", f"operation.fill_rate={a.fill_rate}",
                                f"operation.fill_width={a.fill_width}", f"operation.rest_time={a.rest}"]}
    base = OUT / a.name
    procs = {}
    if not a.collect:
        for name, sets in runs.items():          # both at once: one core each
            procs[name] = run_granflow(case, base / name, sets + [WALL_PENALTY_ON_MIXTURE], wait=False)
        for p in procs.values():
            p.wait()
    rows, curves = [], []
    samples = {name: samples_of(base / name) for name in runs}
    for name in runs:
        folder = base / name
        s = json.loads((folder / "summary.json").read_text())
        row = {"run": name, "law": a.law, "status": s["status"], "time": s["time"], "steps": s["steps"],
               "rejected_steps": s["rejected_steps"], "wall_time": s["wall_time"],
               "fraction_discharged": s.get("fraction_discharged"), "sample_variance": s.get("sample_variance"),
               "mixing_index": s.get("mixing_index"),
               "granular_balance_error": s.get("granular_balance", {}).get("relative_error"),
               "fines_balance_error": s.get("fines_balance", {}).get("relative_error")}
        if "fill" in s:
            f = s["fill"]
            row.update({"fill_duration": f["duration"], "fill_steps": s["stages"][0]["steps"],
                        "fill_granular_balance_error": f.get("granular_balance", {}).get("relative_error"),
                        "fill_fines_balance_error": f.get("fines_balance", {}).get("relative_error")})
            heap = folder / "heap.json"
            if heap.is_file():
                h = json.loads(heap.read_text())
                row.update({k: h.get(k) for k in ("angle_mean_deg", "repose_angle_deg", "omega_under_feed",
                                                  "omega_at_foot")})
        x = [r["fraction_discharged"] for r in samples[name]]
        y = [r["normalized_fines_fraction"] for r in samples[name]]
        if x:
            curves.append((f"{name} ({s['status']})", x, y, "o-"))
        rows.append(row)
    hom, fil = samples["homogeneous"], samples["filled"]
    if hom and fil:
        rows[1]["nrmse_against_homogeneous"] = samples_nrmse(hom, fil)
    write_table(a.name, rows, extra={"case": str(case.relative_to(ROOT)), "fill_rate": a.fill_rate,
                                            "fill_width": a.fill_width, "rest_time": a.rest, "sets": a.extra})
    if curves:
        plot_series(a.name, curves, "fraction of the total discharged", "normalised fines fraction")


if __name__ == "__main__":
    main()
