"""`granflow sweep`: one or more cases over the Cartesian product of `--vary KEY=V1,V2,...` values.

Every combination is validated before anything runs (a bad value stops the sweep naming the file and
the key). Each run gets its own folder under the sweep folder; a folder whose summary says completed for
the same resolved case is kept, and one interrupted or killed with a checkpoint of that case is resumed,
so an interrupted sweep continues where it stopped (SIGINT or SIGTERM stops the sweep and its running
members at their steps, exit 128 + the signal, sweep.json marked incomplete). The sweep writes
sweep.csv / sweep.json (one row per run: the varied values, status, cost and the scene's measures) and
plots: silos the normalized fines fraction of every run against the fraction discharged, tumblers,
when the rotation speed is varied, the mid-chord active depth against it with a fitted power law.
"""
from __future__ import annotations

import concurrent.futures
import itertools
import json
import math
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .case import CaseError, check_mesh_size, load_case
from .output import json_text
from .disk import replace_text, writing
from .output.table import write_rows


@dataclass
class Member:
    case_file: Path
    overrides: List[str]          # the varied values (KEY=VALUE), then the common --set values
    values: Dict[str, str]        # varied key -> value text
    folder: Path
    resolved: str                 # the resolved case YAML
    case: object                  # the validated Case


def parse_vary(items: Sequence[str]) -> List[Tuple[str, List[str]]]:
    """['a.b=1,2', ...] -> [('a.b', ['1', '2']), ...]."""
    out = []
    for item in items:
        key, sep, values = item.partition("=")
        if not sep or not key or not values:
            raise CaseError("--vary", item, "expected KEY.PATH=V1,V2,...")
        out.append((key.strip(), [v.strip() for v in values.split(",") if v.strip()]))
    return out


def _label(key: str, value: str) -> str:
    return f"{key.split('.')[-1]}-{value}".replace("/", "_")


def plan(case_files: Sequence[str], vary: Sequence[str], common: Sequence[str], out: Path) -> List[Member]:
    """All members of the sweep, each validated (CaseError names the file and key of a bad one)."""
    axes = parse_vary(vary)
    members = []
    for case_file in case_files:
        for combo in itertools.product(*[[(k, v) for v in vs] for k, vs in axes]):
            overrides = [f"{k}={v}" for k, v in combo] + list(common)
            case = load_case(case_file, overrides)
            check_mesh_size(case)
            name = "__".join([case.name] + [_label(k, v) for k, v in combo])
            members.append(Member(Path(case_file), overrides, dict(combo), out / name, case.to_yaml(), case))
    names = [m.folder.name for m in members]
    if len(set(names)) != len(names):
        raise CaseError("sweep", "", "two members would share a run folder (the same case file twice?)")
    return members


def _state(member: Member) -> str:
    """What the member's folder holds: 'done' (completed, this case), 'resumable' (this case, stopped with
    a checkpoint: interrupted or killed), or 'new' (nothing, another case, or a failed run: run again)."""
    summary, case = member.folder / "summary.json", member.folder / "case.yaml"
    if not case.is_file() or case.read_text() != member.resolved:
        return "new"
    try:
        status = json.loads(summary.read_text()).get("status") if summary.is_file() else None
    except (OSError, ValueError):
        status = None
    if status == "completed":
        return "done"
    if status in (None, "interrupted") and (member.folder / "checkpoint" / "state.json").is_file():
        return "resumable"
    return "new"


class Members:
    """The member runs of a sweep, each a `granflow run` process in its own session (a Ctrl-C at the
    terminal reaches the sweep alone, which passes it on once). After a signal no member starts, and the
    running ones are sent it: each ends its step with a checkpoint, which the next sweep resumes from."""

    def __init__(self):
        self.lock = threading.Lock()
        self.running: Dict[str, subprocess.Popen] = {}
        self.stopped = 0                  # the signal that stopped the sweep, 0 while running

    def stop(self, signum: int) -> None:
        with self.lock:
            self.stopped = self.stopped or signum
            for proc in self.running.values():
                proc.send_signal(signum)

    def run(self, member: Member) -> Optional[int]:
        """The member's exit status (0 for one already done), None if the sweep stopped before it started."""
        state = _state(member)
        if state == "done":
            return 0
        cmd = [sys.executable, "-m", "granflow.cli", "run", "--quiet"]
        if state == "resumable":                # its case.yaml is this member's case
            cmd += ["--resume", str(member.folder)]
        else:
            cmd += [str(member.case_file), "--out", str(member.folder), "--overwrite"]
            for o in member.overrides:
                cmd += ["--set", o]
        with writing(member.folder):
            member.folder.mkdir(parents=True, exist_ok=True)
        with writing(member.folder / "sweep-run.out"), open(member.folder / "sweep-run.out", "a") as log:
            with self.lock:
                if self.stopped:
                    return None
                proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
                self.running[member.folder.name] = proc
            code = proc.wait()
            with self.lock:
                del self.running[member.folder.name]
        return code


def row_of(member: Member) -> Dict[str, object]:
    """The member's measures from its summary.json (and report.json for tumblers)."""
    row: Dict[str, object] = {"run": member.folder.name, "case": str(member.case_file)}
    row.update(member.values)
    path = member.folder / "summary.json"
    if not path.is_file():
        row["status"] = "not run"
        return row
    s = json.loads(path.read_text())
    row.update({"status": s["status"], "time": s["time"], "wall_time": s["wall_time"], "cells": s["cells"],
                "steps": s["steps"], "rejected_steps": s["rejected_steps"],
                "newton_mean": s["newton_iterations_per_step"]["mean"]})
    for key in ("fraction_discharged", "flow_regime", "sample_variance", "mixing_index"):
        if key in s:
            row[key] = s[key]
    for key in ("granular_balance", "fines_balance"):
        if key in s:
            row[f"{key}_error"] = s[key]["relative_error"]
    if "stagnant_fraction" in s:
        for mark, value in s["stagnant_fraction"].items():
            row[f"stagnant_at_{mark}"] = value
    report = member.folder / "report.json"
    if report.is_file():
        averages = json.loads(report.read_text())["averages"]
        for key in ("angle_deg", "active_fraction", "mixing_potential", "mean_inertial_number", "passive_departure",
                    "h_over_d_0.2L", "h_over_d_0.5L", "h_over_d_0.8L", "h_0.5L"):
            row[key] = averages.get(key)
    return row


def power_law(x: Sequence[float], y: Sequence[float]) -> Optional[Dict[str, float]]:
    """Least-squares fit y = a x^b in log-log (needs two or more positive points)."""
    pts = [(a, b) for a, b in zip(x, y) if a is not None and b is not None and a > 0 and b > 0]
    if len(pts) < 2:
        return None
    lx, ly = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    b, log_a = np.polyfit(lx, ly, 1)
    return {"exponent": float(b), "prefactor": float(math.exp(log_a)), "points": len(pts)}


def write_results(members: List[Member], out: Path, stopped: int = 0) -> Dict[str, object]:
    """sweep.csv, sweep.json (complete: false, and what stopped it, after a signal) and the plots."""
    rows = [row_of(m) for m in members]
    write_rows(out / "sweep.csv", rows)
    result: Dict[str, object] = {"complete": not stopped,
                                 "stopped": f"interrupted by {signal.Signals(stopped).name}" if stopped else None,
                                 "runs": rows}
    speed_key = "operation.rotation_speed"
    depth = [(m, r) for m, r in zip(members, rows)
             if speed_key in m.values and r.get("status") == "completed"
             and isinstance(r.get("h_0.5L"), float) and math.isfinite(r["h_0.5L"]) and r["h_0.5L"] > 0]
    if depth:
        result["active_depth_scaling"] = active_depth_scaling(depth, speed_key, out)
    if any((m.folder / "samples.csv").is_file() for m in members):
        _plot_outlet(members, out)
    replace_text(out / "sweep.json", json_text.dumps(result))
    return result


def _plot_outlet(members: List[Member], out: Path) -> None:
    from .postprocess.plots import pyplot, save
    from .postprocess.silo import samples_of

    fig, ax = pyplot().subplots(figsize=(7, 4.5))
    for m in members:
        samples = samples_of(m.folder)
        if samples:
            ax.plot([s["fraction_discharged"] for s in samples], [s["normalized_fines_fraction"] for s in samples],
                    "o-", ms=3, label=m.folder.name)
    ax.axhline(1.0, color="k", lw=0.5)
    ax.set_xlabel("fraction discharged")
    ax.set_ylabel("normalized fines fraction")
    ax.legend(fontsize=6)
    save(fig, out, "sweep_outlet.png")


def active_depth_scaling(depth, speed_key: str, out: Path) -> Dict[str, object]:
    """Mid-chord active depth against rotation speed: the fitted power law h ~ omega^n, and h/d against
    the filled drum's flow-rate number Q' (eq. 3.2, 3.6) beside the MiDi h/d ~ Q'^(1/2) (eq. 3.1) and
    the Felix et al. h ~ omega^0.25 the thesis uses for this drum, each with its prefactor fitted."""
    from .postprocess.tumbler import flow_rate_number, segmental_angle

    omegas = [abs(float(r[speed_key])) for _, r in depth]
    h = [r["h_0.5L"] for _, r in depth]
    fit = power_law(omegas, h)
    case = depth[0][0].case
    g = case.scene.geometry
    result: Dict[str, object] = {"omega": omegas, "h_mid_chord": h, "power_law_omega": fit}
    if case.scene.family == "drum":
        alpha = segmental_angle(g.fill_fraction)
        d = case.material.diameter
        q = [flow_rate_number(w, g.diameter, d, alpha, case.physics.gravity) for w in omegas]
        hd = np.array(h) / d
        result.update({"segmental_angle": alpha, "Q_prime": q, "h_over_d": hd.tolist()})
        for name, n in (("midi_k", 0.5), ("felix_k", 0.25)):
            result[name] = float(np.exp(np.mean(np.log(hd) - n * np.log(q))))     # h/d = k Q'^n, log LSQ
        _plot_depth(q, hd, fit, result, out)
    return result


def _plot_depth(q, hd, fit, result, out: Path) -> None:
    from .postprocess.plots import pyplot, save

    q = np.asarray(q)
    fig, ax = pyplot().subplots(figsize=(5.5, 4))
    label = "granflow, mid-chord" + (f" (h ~ omega^{fit['exponent']:.2f})" if fit else "")
    ax.loglog(q, hd, "o", label=label)
    qs = np.geomspace(q.min() / 1.5, q.max() * 1.5, 50)
    ax.loglog(qs, result["midi_k"] * qs ** 0.5, "--", label="MiDi h/d = k Q'^0.5 (eq. 3.1, 3.6)")
    ax.loglog(qs, result["felix_k"] * qs ** 0.25, ":", label="Felix et al. n = 0.25")
    ax.set_xlabel(f"Q' (filling correction, alpha = {result['segmental_angle']:.2f} rad)")
    ax.set_ylabel("mid-chord active depth h/d")
    ax.legend(fontsize=7)
    save(fig, out, "active_depth.png")


def run_members(members: List[Member], jobs: int = 1) -> int:
    """Runs the members (jobs at a time), a line per member as it ends: how many are done, its status and
    wall time, and an estimate of the time left from the mean wall time so far. SIGINT or SIGTERM stops
    them (Members); returns that signal, 0 if none came."""
    from .monitors import StopSignal

    runs = Members()
    signals = StopSignal(None, on_signal=runs.stop)
    start, done = time.time(), 0
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(runs.run, m): m for m in members}
            for fut in concurrent.futures.as_completed(futures):
                m, code = futures[fut], fut.result()
                if code is None:
                    continue
                done += 1
                summary = m.folder / "summary.json"
                try:
                    status = json.loads(summary.read_text()).get("status", "?") if summary.is_file() else "no summary"
                except (OSError, ValueError):
                    status = "unreadable summary"
                elapsed = time.time() - start
                left = elapsed / done * (len(members) - done)
                print(f"  [{done}/{len(members)}] {m.folder.name}: {status} (exit {code}); {elapsed:.0f} s so far, "
                      + ("stopping" if runs.stopped else f"about {left:.0f} s left"), flush=True)
    finally:
        signals.restore()
    return runs.stopped


def sweep(case_files: Sequence[str], vary: Sequence[str], common: Sequence[str], out: Path, jobs: int = 1) -> int:
    """Exit status: 0 every member completed, 1 some did not, 2 bad input, 128 + the signal that stopped it."""
    if jobs < 1:
        raise CaseError("--jobs", "", f"{jobs}: the number of runs at a time, at least 1")
    members = plan(case_files, vary, common, out)      # validates everything first
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    print(f"granflow sweep: {len(members)} runs in {out}", flush=True)
    stopped = run_members(members, jobs)
    result = write_results(members, out, stopped)
    if stopped:
        print(f"granflow sweep: interrupted by {signal.Signals(stopped).name}: the running members stopped with "
              f"their checkpoints; the same command resumes them; table so far {out / 'sweep.csv'}", flush=True)
        return 128 + stopped
    failed = [r["run"] for r in result["runs"] if r.get("status") != "completed"]
    print(f"granflow sweep: {len(members) - len(failed)} of {len(members)} completed; table {out / 'sweep.csv'}")
    return 0 if not failed else 1
