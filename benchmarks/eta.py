"""The progress line's ETA against the truth, on three runs as a user makes them (docs/running.md):

- silo_mass: cases/silo_mass.yaml to its stop fraction;
- drum: cases/drum.yaml for 10 s;
- silo_funnel_resumed: cases/silo_funnel.yaml stopped at 20 s, then `granflow run --resume DIR --set
  time.end_time=120` on to the case's end (its 18th sample): the resumed part's ETA, from its own pace.

Every step's ETA is in steps.csv (`eta`, what the progress line shows); the truth is the wall time left to
the part's last step (`wall_time`, the same clock). For comparison the ETA of a window of the last 20 steps'
pace (granflow's before) is replayed from the same rows. For every step from 20 % of the part's stepping
on, the factor max(ETA / truth, truth / ETA) is tabulated; its worst against the issue's bound, 1.5.
Writes results/eta.csv (the factor at tenths of the stepping) and results/eta_summary.csv (a row per run).

    python benchmarks/eta.py [--only silo_mass,drum,silo_funnel_resumed] [--reuse]
"""
import argparse
import re
import subprocess
import sys

import yaml

from _results import OUT, ROOT, write_table

from granflow.output.table import read_rows

BOUND = 1.5
FROM = 0.2
WINDOW = 20
RUNS = {
    "silo_mass": [["cases/silo_mass.yaml"]],
    "drum": [["cases/drum.yaml", "--set", "time.end_time=10"]],
    "silo_funnel_resumed": [["cases/silo_funnel.yaml", "--set", "time.end_time=20"],
                            ["--resume", None, "--set", "time.end_time=120"]],
}


def factor(eta, truth):
    if eta is None or truth <= 0:
        return None
    return max(eta / truth, truth / eta) if eta > 0 else float("inf")


def window_eta(rows, k, t_end, stop):
    """The last-WINDOW-steps ETA at row k (rows: this part's steps with their fraction discharged)."""
    if k < WINDOW:
        return None
    a, b = rows[k - WINDOW], rows[k]
    if not (b["w"] > a["w"] and b["t"] > a["t"]):
        return None
    eta = (t_end - b["t"]) * (b["w"] - a["w"]) / (b["t"] - a["t"])
    if a["d"] is not None and b["d"] is not None and b["d"] > a["d"]:
        eta = min(eta, max(stop - b["d"], 0.0) * (b["w"] - a["w"]) / (b["d"] - a["d"]))
    return eta


def measure(name, parts, reuse=False):
    folder = OUT / "eta" / name
    for args in ([] if reuse and (folder / "summary.json").is_file() else parts):
        if args[0] == "--resume":
            cmd = ["run", "--resume", str(folder)] + args[2:]
        else:
            cmd = ["run", args[0], "--out", str(folder), "--overwrite"] + args[1:]
        proc = subprocess.run([sys.executable, "-m", "granflow.cli"] + cmd + ["--quiet"], cwd=ROOT,
                              capture_output=True, text=True)
        if proc.returncode != 0:
            sys.exit(f"{cmd} failed ({proc.returncode}):\n{proc.stderr}")
    case = yaml.safe_load((folder / "case.yaml").read_text())
    t_end = case["time"]["end_time"]
    summary = yaml.safe_load((folder / "summary.json").read_text())
    steps = read_rows(folder / "steps.csv")
    resumed = re.findall(r"resumed from .* step (\d+)", (folder / "run.log").read_text())
    first = int(resumed[-1]) if resumed else 0
    outlet = {round(float(r["t"]), 9): float(r["fraction_discharged"])
              for r in read_rows(folder / "outlet.csv")} if (folder / "outlet.csv").is_file() else {}
    rows = [{"w": float(r["wall_time"]), "t": float(r["t"]), "d": outlet.get(round(float(r["t"]), 9)),
             "eta": float(r["eta"]) if r.get("eta") not in (None, "") else None}
            for r in steps if int(r["step"]) > first]
    stop = summary.get("fraction_discharged", 1.0) if summary.get("stop_reason") in ("stop_fraction", "sampled") \
        else case["operation"].get("stop_fraction", 1.0)
    begin, end = rows[0]["w"], rows[-1]["w"]
    judged, table = {"mean pace (granflow)": [], "last 20 steps": []}, []
    after = {share: [] for share in (0.3, 0.4, 0.5)}        # granflow's factors from these shares on
    marks = iter([m / 10 for m in range(2, 10)])
    mark = next(marks)
    for k, r in enumerate(rows):
        share, truth = (r["w"] - begin) / (end - begin), end - r["w"]
        pair = {"mean pace (granflow)": factor(r["eta"], truth), "last 20 steps": factor(window_eta(rows, k, t_end, stop), truth)}
        if share >= FROM and truth > 0:
            for key, f in pair.items():
                if f is not None:
                    judged[key].append(f)
            for start, factors in after.items():
                if share >= start and pair["mean pace (granflow)"] is not None:
                    factors.append(pair["mean pace (granflow)"])
        if mark is not None and share >= mark:
            table.append({"run": name, "share_of_stepping": mark, "truth": truth, "eta": r["eta"],
                          "factor": pair["mean pace (granflow)"], "factor_last_20_steps": pair["last 20 steps"]})
            mark = next(marks, None)
    worst = {k: max(v) if v else None for k, v in judged.items()}
    first_eta = next((i for i, r in enumerate(rows) if r["eta"] is not None), None)
    return table, {"run": name, "steps": len(rows), "stepping_wall": end - begin, "stop_reason": summary["stop_reason"],
                   "steps_without_eta": first_eta, "steps_judged": len(judged["mean pace (granflow)"]),
                   "worst_factor_from_20pc": worst["mean pace (granflow)"],
                   "worst_factor_last_20_steps": worst["last 20 steps"],
                   **{f"worst_factor_from_{round(100 * k)}pc": max(v) if v else None for k, v in after.items()},
                   "bound": BOUND,
                   "within_bound": worst["mean pace (granflow)"] is not None and worst["mean pace (granflow)"] <= BOUND}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default=",".join(RUNS))
    ap.add_argument("--reuse", action="store_true", help="measure the run folders already there (no new runs)")
    a = ap.parse_args()
    rows, summaries = [], []
    for name in a.only.split(","):
        r, s = measure(name, RUNS[name], a.reuse)
        rows += r
        summaries.append(s)
        print(s, flush=True)
    write_table("eta", rows)
    write_table("eta_summary", summaries)


if __name__ == "__main__":
    main()
