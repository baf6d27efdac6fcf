"""`granflow fit`: calibrate one case constant against a measured silo outlet curve.

Each trial is a run of the case with the constant set (the mesh comes from the mesh cache after the
first), scored by the NRMSE of its samples against the data where they overlap (postprocess/silo.py);
scipy's bounded scalar search (Brent's method on an interval) picks the next value. Writes, in the fit
folder, one run folder per trial, fit.json (value, NRMSE, every trial, whether the search converged, total
cost) and plots/fit.png (data, best curve, trial curves). A trial that fails or does not overlap the data
scores FAILED_SCORE, so the search moves away from it; it is reported as failed.

Before any run: a constant of a law the case does not use (K under thesis_K_of_omega) is refused, naming
the laws that read it (the model is built through a case.ReadRecord), and so are bounds the search cannot
resolve. SIGINT or SIGTERM stops the fit (the running trial ends at its step with a checkpoint); the same
command again continues it: the search is deterministic, so it replays the trials fit.json holds, resumes
the interrupted one from its checkpoint and goes on (a larger --max-trials extends a search that stopped
at the limit). Exit status: 0 converged, 1 stopped at --max-trials, 2 bad input, 3 every trial failed,
128 + the signal when interrupted.
"""
from __future__ import annotations

import hashlib
import json
import math
import signal
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from .case import CaseError, ReadRecord, check_mesh_size, load_case
from .geometry import build_mesh
from .output import json_text
from .disk import replace_text, writing
from .schema import param_at

FAILED_SCORE = 10.0          # NRMSE given to a failed or non-overlapping trial (a real curve scores < 1)
# what makes a fit the same fit (a rerun into its folder continues it; other inputs are refused)
INPUTS = ("case", "case_sha1", "data", "param", "bounds", "xtol", "overrides")


class FitStopped(Exception):
    """The search ends before converging: `code` the exit status, `reason` its one line."""

    def __init__(self, code: int, reason: str):
        super().__init__(reason)
        self.code, self.reason = code, reason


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


def check_resolution(lo: float, hi: float, xtol: float) -> None:
    """The search places values to xtol (HI - LO): an interval on one side of zero whose end nearest zero is
    below that resolution (1e-300,1e300) cannot be searched near that end; refused."""
    near = lo if lo > 0 else -hi if hi < 0 else None
    resolution = xtol * (hi - lo)
    if near is not None and resolution >= near:
        raise CaseError("--bounds", "", f"{lo:g},{hi:g}: the search resolves the interval to xtol (HI - LO) = "
                                        f"{resolution:.3g}, not finer than its end nearest zero ({near:.3g}): "
                                        f"narrow it (HI - LO below that end / xtol = {near / xtol:.3g})")


def law_selector(key: str):
    """(the dotted key of the law choice whose section holds `key`, its choices), or None for a key outside
    every law's section (schema: a section with a `law` key; the innermost one)."""
    parts, found = key.split("."), None
    for i in range(1, len(parts)):
        if parts[-1] == "law":
            break
        law_key = ".".join(parts[:i] + ["law"])
        law = param_at(law_key)
        if law is not None and law.choices:
            found = (law_key, law.choices)
    return found


def keys_read(case, scene) -> set:
    """The case keys the model of `case` reads when it is built and set to its initial state."""
    from .physics.model import Model

    record = ReadRecord(case)
    Model(record.view, scene).initial_state()
    return record.keys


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
        check_mesh_size(case)
        if max_trials < 1:
            raise CaseError("--max-trials", "", f"{max_trials}: at least 1")
        if not 0 < xtol < 0.5:
            raise CaseError("--xtol", "", f"{xtol:g}: a fraction of the interval, in (0, 0.5)")
        self.lo, self.hi = parse_bounds(bounds, case, key)
        check_resolution(self.lo, self.hi, xtol)
        for v in (self.lo, self.hi):                          # both ends are valid values of the key
            load_case(case_file, self.overrides + [f"{key}={float(v)!r}"])
        try:
            self.dx, self.dy, self.source = read_measured(data)
        except (OSError, KeyError, ValueError) as exc:
            raise CaseError(str(data), "", str(exc)) from None
        self.data, self.out = data, out or Path("runs") / f"{case.name}_fit"
        self.max_trials, self.xtol = max_trials, xtol
        self.case_sha1 = hashlib.sha1(case.to_yaml().encode()).hexdigest()
        self.trials: List[Dict[str, object]] = []
        self.recorded = self._recorded()                      # before any meshing: a foreign fit is refused
        self._check_read(case, key)

    def inputs(self) -> Dict[str, object]:
        return {"case": str(self.case_file), "case_sha1": self.case_sha1, "data": str(self.data), "param": self.key,
                "bounds": [self.lo, self.hi], "xtol": self.xtol, "overrides": self.overrides}

    def _recorded(self) -> List[Dict[str, object]]:
        """The trials of the fit its folder holds (to replay), after checking it is this fit."""
        path = self.out / "fit.json"
        if not path.is_file():
            return []
        try:
            before = json.loads(path.read_text())
            trials = list(before["trials"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise CaseError(str(path), "", f"unreadable ({type(exc).__name__}: {exc}); remove it or choose "
                                           "another --out") from None
        mine = self.inputs()
        differ = [f"{k} ({before.get(k)!r} there, {mine[k]!r} now)" for k in INPUTS if before.get(k) != mine[k]]
        if differ:
            raise CaseError(str(path), "", "holds a fit of other inputs: " + "; ".join(differ) + ". Continue it "
                            "with its own inputs, or choose another --out")
        return trials

    def _check_read(self, case, key: str) -> None:
        """A constant of a law the case does not use would run the same trial every time: refused, naming the
        laws that read it."""
        selector = law_selector(key)
        if selector is None:
            return
        from mpi4py import MPI      # MPI: loaded by a fit that builds a model

        scene = build_mesh(case, MPI.COMM_WORLD)
        if key in keys_read(case, scene):
            return
        law_key, choices = selector
        active = case
        for part in law_key.split("."):
            active = active[part]
        readers = []
        for choice in choices:
            if choice == active:
                continue
            try:
                other = load_case(self.case_file, self.overrides + [f"{law_key}={choice}"])
            except CaseError:
                continue
            if key in keys_read(other, scene):
                readers.append(choice)
        raise CaseError(case.source, key, f"is not read by the case's {law_key} {active!r} (every trial would run "
                        "the same case)" + (f"; read by {', '.join(readers)}: set {law_key} to calibrate it"
                                            if readers else "; no choice of that law reads it in this case"))

    def trial(self, value: float) -> float:
        from mpi4py import MPI

        from .postprocess.silo import samples_of, score
        from .simulation import Run

        comm = MPI.COMM_WORLD
        number = len(self.trials) + 1
        signum = self.signals.any_received()
        if signum:
            raise FitStopped(128 + signum, f"interrupted by {signal.Signals(signum).name} before trial {number}")
        if number > self.max_trials:
            raise FitStopped(1, f"not converged: the search reached --max-trials {self.max_trials}")
        old = self.recorded[number - 1] if number <= len(self.recorded) else None
        same = old is not None and repr(float(old["value"])) == repr(float(value))
        if same and old["status"] != "interrupted":
            self.trials.append(old)               # the same search, replayed: this trial was made
            if comm.rank == 0:
                print(f"granflow fit: trial {number}: {self.key} = {value:.6g}: from {self.out / 'fit.json'}",
                      flush=True)
            return old["nrmse"] if old["nrmse"] is not None else FAILED_SCORE
        folder = self.out / f"trial_{number:02d}"
        case = load_case(self.case_file, self.overrides + [f"{self.key}={float(value)!r}"])
        start = time.time()
        resume = same and (folder / "checkpoint" / "state.json").is_file()
        code = Run(case, folder, quiet=True, resume_hint=False).execute(resume=resume)
        # rank 0 reads what the run wrote; every rank scores the same numbers, so the search agrees
        samples, summary = comm.bcast((samples_of(folder), json.loads((folder / "summary.json").read_text()))
                                      if comm.rank == 0 else None, root=0)
        status = summary["status"]
        mx, my, used, value_nrmse = score(samples, self.dx, self.dy)
        ok = status == "completed" and math.isfinite(value_nrmse)
        self.trials.append({"trial": number, "value": value, "nrmse": value_nrmse if ok else None,
                            "status": status if used or status == "interrupted" else f"{status}, no overlap with "
                                                                                     "the data",
                            "points_used": used, "wall_time": time.time() - start + (old["wall_time"] if resume else 0),
                            "folder": folder.name, "curve": [mx, my]})
        if code >= 128:                           # the run stopped at a signal: so does the fit
            raise FitStopped(code, f"interrupted by {signal.Signals(code - 128).name} during trial {number} "
                                   f"(its checkpoint is in {folder})")
        if comm.rank == 0:
            print(f"granflow fit: trial {number}: {self.key} = {value:.6g}: "
                  + (f"NRMSE {value_nrmse:.4f} ({used} points)" if ok else f"failed ({self.trials[-1]['status']})"),
                  flush=True)
            self.write(complete=False)       # a long fit stopped early keeps every trial it made
        return value_nrmse if ok else FAILED_SCORE

    def result(self, complete: bool, converged: bool = False, stopped: Optional[str] = None) -> Dict[str, object]:
        good = [t for t in self.trials if t["nrmse"] is not None]
        best = min(good, key=lambda t: t["nrmse"]) if good else None
        return {**self.inputs(), "source": self.source, "complete": complete, "converged": converged,
                "stopped": stopped, "max_trials": self.max_trials,
                "value": best["value"] if best else None, "nrmse": best["nrmse"] if best else None,
                "best_trial": best["trial"] if best else None, "trials": self.trials,
                "cost": {"wall_time": sum(t["wall_time"] for t in self.trials), "runs": len(self.trials)}}

    def write(self, complete: bool, converged: bool = False, stopped: Optional[str] = None) -> Dict[str, object]:
        """fit.json (rank 0): the search so far, or, complete, its end (converged, or why it stopped)."""
        result = self.result(complete, converged, stopped)
        replace_text(self.out / "fit.json", json_text.dumps(result))
        return result

    def run(self) -> int:
        from mpi4py import MPI
        from scipy.optimize import minimize_scalar

        from .monitors import StopSignal

        comm = MPI.COMM_WORLD
        if comm.rank == 0:
            with writing(self.out):
                self.out.mkdir(parents=True, exist_ok=True)
        self.signals = StopSignal(comm)
        stop = None
        try:
            found = minimize_scalar(self.trial, bounds=(self.lo, self.hi), method="bounded",
                                    options={"xatol": self.xtol * (self.hi - self.lo), "maxiter": self.max_trials})
            if not found.success:
                stop = FitStopped(1, f"not converged: {found.message}")
        except FitStopped as exc:
            stop = exc
        finally:
            self.signals.restore()
        interrupted = stop is not None and stop.code >= 128
        stopped = stop.reason if stop is not None else None
        result = self.result(complete=not interrupted, converged=stop is None, stopped=stopped)
        best = next((t for t in self.trials if t["trial"] == result["best_trial"]), None)
        if comm.rank == 0:
            self.write(complete=not interrupted, converged=stop is None, stopped=stopped)
            self.plot(best)
            cost = f"{len(self.trials)} runs, {result['cost']['wall_time']:.0f} s"
            found_text = f"{self.key} = {best['value']:.6g} (NRMSE {best['nrmse']:.4f}, {cost})" if best else "none"
            if interrupted:
                print(f"granflow fit: {stopped}; fit.json keeps every trial made; the same command continues "
                      "the fit", flush=True)
            elif stop is not None:
                print(f"granflow fit: {stopped} ({cost}): best so far {found_text}; the same command with a larger "
                      "--max-trials continues the search", flush=True)
            elif best:
                print(f"granflow fit: converged: best {found_text}; put in the case: {self.key}: {best['value']:.4g}")
            else:
                print(f"granflow fit: every trial failed; see {self.out}", flush=True)
        if stop is not None:
            return stop.code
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
