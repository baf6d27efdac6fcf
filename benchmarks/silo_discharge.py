"""Speed against error of a full short-silo discharge.

cases/silo_funnel.yaml and silo_mass.yaml at mesh-scale:dt_max variants (bulk and outlet sizes scaled
together; time.dt_max the largest step): wall time, cells, steps, Newton iterations, discharged fraction,
balances, regime metrics, and the NRMSE of the samples' normalized fines fraction against the finest run
(smallest scale, then smallest dt_max) and against the same mesh's smallest dt_max (the time-step error).
Writes results/silo_discharge.{csv,json,png}.

    .venv/bin/python benchmarks/silo_discharge.py [--jobs 2] [--variants 1.5:0.05 1:0.05 0.75:0.05 1:0.025]
        [--collect]

--collect tabulates the run folders already in results/silos instead of running them.
"""
import argparse
import json

from _results import OUT, ROOT, SILO_STOP_BEFORE, plot_series, write_table

from granflow.postprocess.silo import outlet_air_breakthrough, samples_nrmse, samples_of
from granflow.sweep import plan, run_members

CASES = ("silo_funnel", "silo_mass")


def members(variants):
    out = OUT / "silos"
    result = []
    for name in CASES:
        case_file = str(ROOT / "cases" / f"{name}.yaml")
        base = plan([case_file], [], [], out)[0].case.scene.mesh
        for s, dt in variants:
            sets = [f"scene.mesh.size={base.size * s:.6g}", f"scene.mesh.outlet_size={base.outlet_size * s:.6g}",
                    f"time.dt_max={dt}"] + SILO_STOP_BEFORE
            m = plan([case_file], [], sets, out)[0]
            m.folder = out / f"{name}__scale-{s:g}__dtmax-{dt:g}"
            m.values = {"mesh_scale": s, "dt_max": dt}
            result.append((name, s, dt, m))
    return result


def curve_error(member, reference):
    """NRMSE of a member's samples' curve against the reference run's (None for the reference itself)."""
    a, b = samples_of(member.folder), samples_of(reference.folder)
    if member is reference or not a or not b:
        return None
    return samples_nrmse(a, b)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--variants", nargs="+", default=["1.5:0.05", "1:0.05", "0.75:0.05", "1:0.025"],
                    help="mesh scale:dt_max pairs")
    ap.add_argument("--collect", action="store_true", help="tabulate the run folders already there")
    args = ap.parse_args()
    plan_ = members([tuple(float(a) for a in v.split(":")) for v in args.variants])
    if not args.collect:
        run_members([m for *_, m in plan_], args.jobs)
    rows = []
    for name in CASES:
        sel = [(s, dt, m) for n, s, dt, m in plan_ if n == name]
        ref = min(sel, key=lambda r: (r[0], r[1]))[2]
        for s, dt, m in sel:
            summ = json.loads((m.folder / "summary.json").read_text()) if (m.folder / "summary.json").is_file() else {}
            same_mesh = min([r for r in sel if r[0] == s], key=lambda r: r[1])[2]
            err, err_dt = curve_error(m, ref), curve_error(m, same_mesh)
            stagnant = summ.get("stagnant_fraction", {})
            row = {"case": name, "mesh_scale": s, "dt_max": dt, "status": summ.get("status"),
                   "stop_reason": summ.get("stop_reason"), "end_time": summ.get("time"),
                   "cells": summ.get("cells"), "wall_time": summ.get("wall_time"), "cpu_time": summ.get("cpu_time"),
                   "steps": summ.get("steps"),
                   "rejected_steps": summ.get("rejected_steps"),
                   "newton_mean": summ.get("newton_iterations_per_step", {}).get("mean"),
                   "fraction_discharged": summ.get("fraction_discharged"), "flow_regime": summ.get("flow_regime"),
                   **{f"stagnant_at_{f}": stagnant.get(f) for f in ("0.1", "0.3", "0.6")},
                   "granular_balance_error": summ.get("granular_balance", {}).get("relative_error"),
                   "fines_balance_error": summ.get("fines_balance", {}).get("relative_error"),
                   "mixing_index": summ.get("mixing_index"), "nrmse_to_finest": err,
                   "nrmse_to_smallest_dt": err_dt,
                   **(outlet_air_breakthrough(m.folder) if summ else {})}
            rows.append(row)
            print(row, flush=True)
    write_table("silo_discharge", rows, {"reference": "finest mesh, smallest dt_max of each case"})
    series = []
    for name in CASES:
        sel = [r for r in rows if r["case"] == name and r["nrmse_to_finest"] is not None and r["wall_time"]]
        series.append((name, [r["wall_time"] / 60 for r in sel], [r["nrmse_to_finest"] for r in sel], "o"))
    plot_series("silo_discharge", series, "wall time [min]", "NRMSE to the finest run")


if __name__ == "__main__":
    main()
