"""`granflow fit`: calibrate one case constant against a measured silo outlet curve.

Each trial is a run of the case with the constant set (the mesh comes from the mesh cache after the
first), scored by the NRMSE of its samples against the data where they overlap (postprocess/silo.py);
scipy's bounded scalar search (Brent's method on an interval) picks the next value. Writes, in the fit
folder, one run folder per trial, fit.json (value, NRMSE, every trial, total cost) and plots/fit.png (data,
best curve, trial curves). A trial that fails or does not overlap the data scores FAILED_SCORE, so the
search moves away from it; it is reported as failed.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from .case import CaseError, load_case
from .output import json_text

FAILED_SCORE = 10.0          # NRMSE given to a failed or non-overlapping trial (a real curve scores < 1)


def parse_bounds(text: Optional[str], case, key: str) -> Tuple[float, float]:
    """LO,HI from --bounds; without it, half and twice the case's value."""
    if text is None:
        value = value_at(case, key)
        if value <= 0:
            raise CaseError(case.source, key, f"value {value:g}: give --bounds LO,HI (the default bounds are "
                                              "half and twice a positive value)")
        return 0.5 * value, 2.0 * value
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise CaseError("--bounds", "", f"{text!r}: expected two numbers LO,HI") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise CaseError("--bounds", "", f"{text!r}: expected finite LO < HI")
    return lo, hi


def value_at(case, key: str) -> float:
    node = case
    for part in key.split("."):
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise CaseError(case.source, key, f"is {node!r}: fit calibrates a number")
    return float(node)


class Fit:
    def __init__(self, case_file: str, data: Path, key: str, bounds: Optional[str], overrides: Sequence[str],
                 out: Path, max_trials: int, xtol: float):
        from .postprocess.silo import read_measured

        self.case_file, self.key, self.overrides = case_file, key, list(overrides)
        case = load_case(case_file, self.overrides)
        if not case.is_silo or not case.physics.segregation:
            raise CaseError(case.source, "scene.family", "fit calibrates against a silo outlet curve: needs a silo "
                                                         "case with physics.segregation: true")
        value_at(case, key)                                   # the key exists and is a number
        from .geometry import check_mesh_size
        check_mesh_size(case)
        self.lo, self.hi = parse_bounds(bounds, case, key)
        for v in (self.lo, self.hi):                          # both ends are valid values of the key
            load_case(case_file, self.overrides + [f"{key}={float(v)!r}"])
        try:
            self.dx, self.dy, self.source = read_measured(data)
        except (OSError, KeyError, ValueError) as exc:
            raise CaseError(str(data), "", str(exc)) from None
        self.data, self.out = data, out or Path("runs") / f"{case.name}_fit"
        if max_trials < 1:
            raise CaseError("--max-trials", "", f"{max_trials}: at least 1")
        if not 0 < xtol < 0.5:
            raise CaseError("--xtol", "", f"{xtol:g}: a fraction of the interval, in (0, 0.5)")
        self.max_trials, self.xtol = max_trials, xtol
        self.trials: List[Dict[str, object]] = []

    def trial(self, value: float) -> float:
        from mpi4py import MPI

        from .postprocess.silo import samples_of, score
        from .simulation import Run

        comm = MPI.COMM_WORLD
        folder = self.out / f"trial_{len(self.trials) + 1:02d}"
        case = load_case(self.case_file, self.overrides + [f"{self.key}={float(value)!r}"])
        start = time.time()
        Run(case, folder, quiet=True).execute()
        # rank 0 reads what the run wrote; every rank scores the same numbers, so the search agrees
        samples, summary = comm.bcast((samples_of(folder), json.loads((folder / "summary.json").read_text()))
                                      if comm.rank == 0 else None, root=0)
        status = summary["status"]
        mx, my, used, value_nrmse = score(samples, self.dx, self.dy)
        ok = status == "completed" and math.isfinite(value_nrmse)
        self.trials.append({"trial": len(self.trials) + 1, "value": value, "nrmse": value_nrmse if ok else None,
                            "status": status if used else f"{status}, no overlap with the data",
                            "points_used": used, "wall_time": time.time() - start, "folder": folder.name,
                            "curve": [mx, my]})
        if comm.rank == 0:
            print(f"granflow fit: trial {len(self.trials)}: {self.key} = {value:.6g}: "
                  + (f"NRMSE {value_nrmse:.4f} ({used} points)" if ok else f"failed ({self.trials[-1]['status']})"),
                  flush=True)
            self.write(complete=False)       # a long fit stopped early keeps every trial it made
        return value_nrmse if ok else FAILED_SCORE

    def result(self, complete: bool) -> Dict[str, object]:
        good = [t for t in self.trials if t["nrmse"] is not None]
        best = min(good, key=lambda t: t["nrmse"]) if good else None
        return {"case": str(self.case_file), "data": str(self.data), "source": self.source, "param": self.key,
                "bounds": [self.lo, self.hi], "xtol": self.xtol, "overrides": self.overrides, "complete": complete,
                "value": best["value"] if best else None, "nrmse": best["nrmse"] if best else None,
                "best_trial": best["trial"] if best else None, "trials": self.trials,
                "cost": {"wall_time": time.time() - self.start, "runs": len(self.trials)}}

    def write(self, complete: bool) -> Dict[str, object]:
        """fit.json (rank 0): the search so far, or, complete, its end."""
        result = self.result(complete)
        (self.out / "fit.json").write_text(json_text.dumps(result))
        return result

    def run(self) -> int:
        from mpi4py import MPI
        from scipy.optimize import minimize_scalar

        self.start = time.time()
        self.out.mkdir(parents=True, exist_ok=True)
        minimize_scalar(self.trial, bounds=(self.lo, self.hi), method="bounded",
                        options={"xatol": self.xtol * (self.hi - self.lo), "maxiter": self.max_trials})
        result = self.result(complete=True)
        best = next((t for t in self.trials if t["trial"] == result["best_trial"]), None)
        if MPI.COMM_WORLD.rank == 0:
            self.write(complete=True)
            self.plot(best)
            if best:
                print(f"granflow fit: best {self.key} = {best['value']:.6g} (NRMSE {best['nrmse']:.4f}, "
                      f"{len(self.trials)} runs, {result['cost']['wall_time']:.0f} s); put in the case: "
                      f"{self.key}: {best['value']:.4g}")
            else:
                print(f"granflow fit: every trial failed; see {self.out}", flush=True)
        return 0 if best else 3

    def plot(self, best) -> None:
        from .postprocess.plots import pyplot, save

        fig, ax = pyplot().subplots(figsize=(6, 4))
        for t in self.trials:
            if t["nrmse"] is not None and t is not best:
                ax.plot(*t["curve"], "-", color="0.7", lw=0.8)
        if best:
            ax.plot(*best["curve"], "o-", label=f"best: {self.key.split('.')[-1]} = {best['value']:.4g} "
                                                f"(NRMSE {best['nrmse']:.3f})")
        ax.plot(self.dx, self.dy, "ks", label=f"data ({self.source[:40]})")
        ax.plot([], [], "-", color="0.7", label="trials")
        ax.set_xlabel("fraction discharged")
        ax.set_ylabel("normalized fines fraction")
        ax.legend(fontsize=8)
        save(fig, self.out, "fit.png")
