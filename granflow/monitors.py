"""What a run does after each accepted step: one monitor, one job, in a list the run walks in order.

Every monitor has the interface of `Monitor`: `begin()` before the first step, `after_step(record)` with
the step's `StepRecord`; what a
checkpoint must keep of its progress in `state()`; its part of summary.json in `summary()`. A monitor is
given what it needs when it is made (the state's measures, a log, a writer), never the run. The record
carries the step (the stepper's result, the granular volume, the stage, the wall time) and what earlier
monitors found that later ones read: the fraction discharged (the discharge, discharge.py), the ETA
(Eta), and `stop` once a monitor ends the run (the discharge's criteria, a signal). A new monitor is one
class here (or in its own module) and one line in the run's list (simulation.Run._monitors).
"""
from __future__ import annotations

import math
import signal
import sys
import time as wallclock
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np
from mpi4py import MPI

from .stepper import StepResult

Stop = Tuple[str, str, str]          # (status, stop_reason, message)
PROGRESS_SECONDS = 10.0              # between progress lines when the output is not a terminal
ETA_STEPS = 20                       # the ETA's pace is this part's since its ETA_STEPS-th step (remaining_time)


@dataclass
class StepRecord:
    """One accepted step as the monitors see it, filled in as they run (see the module's text)."""
    result: StepResult
    volume: float                      # the granular volume inside (per depth: the 2D integral)
    stage: str                         # the stage the step belongs to (stages.py)
    wall_time: float                   # wall seconds since the run (this part of it) started
    stage_ended: bool = False          # the step ended on its stage's end or on the end time
    discharged: Optional[float] = None     # the fraction discharged (a silo once its outlet is open)
    eta: Optional[float] = None        # wall seconds to the end (Eta), once it can be estimated
    stop: Optional[Stop] = None        # set by the first monitor that ends the run

    def end(self, stop: Stop) -> None:
        if self.stop is None:
            self.stop = stop


class Monitor:
    """One job after every accepted step (see the module's text)."""

    def begin(self) -> None:
        """Before the first step of this part of the run (a new run's or a resumed one's)."""

    def after_step(self, record: StepRecord) -> None:
        raise NotImplementedError

    def state(self) -> Dict[str, object]:
        return {}

    def summary(self) -> Dict[str, object]:
        return {}


class StepStatistics(Monitor):
    """The run's step statistics for summary.json: dt and Newton iterations of every accepted step (a
    resumed run takes its earlier steps from the step log's kept rows) and the extremes of omega and c
    seen."""

    def __init__(self, measures, state, kept_rows):
        self.measures = measures
        self.fines = "fines" in measures.model.index
        self.dts, self.iterations = [], []
        self.omega_seen, self.c_seen = [math.inf, -math.inf], [math.inf, -math.inf]
        self.stage_steps: Dict[str, int] = {}            # accepted steps per stage (stages.py)
        if state is not None:
            self.dts = [float(r["dt"]) for r in kept_rows]
            self.iterations = [int(r["newton_iterations"]) for r in kept_rows]
            for r in kept_rows:
                if r.get("stage"):
                    self.stage_steps[r["stage"]] = self.stage_steps.get(r["stage"], 0) + 1
            self.omega_seen = state.get("omega_seen", self.omega_seen)
            self.c_seen = state.get("c_seen", self.c_seen)

    def after_step(self, record: StepRecord) -> None:
        self.dts.append(record.result.dt)
        self.iterations.append(record.result.iterations)
        self.stage_steps[record.stage] = self.stage_steps.get(record.stage, 0) + 1
        if self.fines:
            lo, hi = self.measures.omega_range()
            self.omega_seen = [min(self.omega_seen[0], lo), max(self.omega_seen[1], hi)]
            c_lo, c_hi = self.measures.field_range("fines")
            self.c_seen = [min(self.c_seen[0], c_lo), max(self.c_seen[1], c_hi)]

    def state(self):
        return {"omega_seen": self.omega_seen, "c_seen": self.c_seen}

    def summary(self):
        its, dts = self.iterations, self.dts
        out = {"newton_iterations_per_step": {"mean": float(np.mean(its)) if its else 0.0,
                                              "max": int(max(its)) if its else 0},
               "dt": {"min": min(dts) if dts else None, "mean": float(np.mean(dts)) if dts else None,
                      "max": max(dts) if dts else None}}
        if self.fines:
            out.update({"omega_granular": {"min": self.omega_seen[0], "max": self.omega_seen[1]},
                        "fines_volume_fraction": {"min": self.c_seen[0], "max": self.c_seen[1]}})
        return out


class Conservation(Monitor):
    """The conserved volumes (per depth: the 2D integrals): the granular and the fines volume at the start
    and at the end, with their relative drift; once a silo's outlet has opened, the granular volume's
    balance counts what left and is the discharge's (discharge.py), so only the two volumes are given."""

    def __init__(self, measures, state, discharge=None):
        self.measures, self.discharge = measures, discharge
        self.fines = "fines" in measures.model.index
        if state is not None:
            self.volume0, self.fines0 = state["volume0"], state.get("fines0")
        else:
            self.volume0 = measures.granular_volume()
            self.fines0 = measures.fines_volume() if self.fines else None

    def after_step(self, record: StepRecord) -> None:
        pass

    def state(self):
        return {"volume0": self.volume0, "fines0": self.fines0}

    def summary(self):
        volume = self.measures.granular_volume()
        out = {"granular_volume": {"initial": self.volume0, "final": volume}}
        if self.discharge is None or not self.discharge.started:
            out["granular_volume"]["relative_error"] = (volume - self.volume0) / self.volume0
        if self.fines and self.fines0:
            fines = self.measures.fines_volume()
            out["fines_volume"] = {"initial": self.fines0, "final": fines,
                                   "relative_error": (fines - self.fines0) / self.fines0}
        return out


class StepRow(Monitor):
    """steps.csv: one row per accepted step."""

    def __init__(self, steplog, measures):
        self.steplog, self.measures = steplog, measures

    def after_step(self, record: StepRecord) -> None:
        result, th = record.result, self.measures.field_range("theta")
        self.steplog.add({"step": result.step, "t": result.t, "dt": result.dt,
                          "newton_iterations": result.iterations, "rejected_before": result.rejected,
                          "stage": record.stage, "max_speed": self.measures.max_speed(), "theta_min": th[0],
                          "theta_max": th[1], "granular_volume": record.volume, "local_error": result.error,
                          "error_field": result.error_field, "wall_time": record.wall_time,
                          "eta": "" if record.eta is None else record.eta})


class FieldOutput(Monitor):
    """fields.xdmf every output.interval of simulated time, and at the run's last step (the end time, a
    stage's end, or a monitor's stop before it in the list)."""

    def __init__(self, writer, interval: float, state: Optional[Dict[str, object]]):
        self.writer, self.interval, self.fresh = writer, interval, state is None
        self.next_output = state["next_output"] if state is not None else 0.0

    def begin(self) -> None:
        if self.fresh:          # a new run's fields start with the initial state; a resumed one's with its steps
            self.write_initial()

    def write_initial(self) -> None:
        self.writer.write(0.0)
        self.next_output = self.interval

    def after_step(self, record: StepRecord) -> None:
        t = record.result.t
        if t >= self.next_output * (1 - 1e-9) or record.stop is not None or record.stage_ended:
            self.writer.write(t)
            while self.next_output <= t * (1 + 1e-9):
                self.next_output += self.interval

    def state(self):
        return {"next_output": self.next_output}


class Checkpoints(Monitor):
    """A checkpoint every output.checkpoint_steps accepted steps and at least every checkpoint_minutes."""

    def __init__(self, save: Callable[[], None], every_steps: int, every_minutes: float):
        self.save, self.every_steps, self.every_seconds = save, every_steps, 60 * every_minutes
        self.last = wallclock.time()

    def after_step(self, record: StepRecord) -> None:
        if record.result.step % self.every_steps == 0 or wallclock.time() - self.last > self.every_seconds:
            self.save()
            self.last = wallclock.time()


class UnreadOptions(Monitor):
    """After the first step (every PETSc object has read its options by then): warn of each of the case's
    solver.petsc_options that PETSc did not read."""

    def __init__(self, unused: Callable[[], List[str]], warn: Callable[[str], None]):
        self.unused, self.warn, self.done = unused, warn, False

    def after_step(self, record: StepRecord) -> None:
        if self.done:
            return
        self.done = True
        for key in self.unused():
            self.warn(f"granflow: warning: PETSc did not read solver.petsc_options.{key}: a misspelled or "
                      "inapplicable option has no effect")


def remaining_time(anchor, latest, t_end: float, stop_fraction: float) -> Optional[float]:
    """The ETA: wall seconds to the end at the mean pace of this part of the run (not its setup, nor a part
    before a resume) since its ETA_STEPS-th step, `anchor`, to the last, `latest`, each (wall time, t,
    fraction discharged or None): the simulated time left at that pace; for a silo the sooner of that and
    the stop fraction at the mean discharge rate. The mean over the part, not the last steps': a drum's pace
    varies several fold within a run (benchmarks/eta.py compares the two; docs/running.md). None without an
    anchor."""
    if anchor is None:
        return None
    (w0, t0, d0), (w1, t1, d1) = anchor, latest
    if not (w1 > w0 and t1 > t0):
        return None
    eta = (t_end - t1) * (w1 - w0) / (t1 - t0)
    if d1 is not None and d0 is not None and d1 > d0:
        eta = min(eta, max(stop_fraction - d1, 0.0) * (w1 - w0) / (d1 - d0))
    return eta


class Eta(Monitor):
    """The record's ETA: None ("—") for the part's first 2 ETA_STEPS steps (the first ETA_STEPS set the
    anchor, past the start's small steps), then remaining_time's; a silo's goal is its discharge's stop_at."""

    def __init__(self, t_end: float, discharge=None):
        self.t_end, self.discharge = t_end, discharge
        self.steps, self.anchor = 0, None

    def after_step(self, record: StepRecord) -> None:
        entry = (record.wall_time, record.result.t, record.discharged)
        self.steps += 1
        if self.steps == ETA_STEPS:
            self.anchor = entry
        goal = self.discharge.stop_at if self.discharge is not None and self.discharge.started else 1.0
        record.eta = remaining_time(self.anchor, entry, self.t_end, goal) if self.steps >= 2 * ETA_STEPS else None


class Progress(Monitor):
    """The progress line: rewritten in place on a terminal, a full line every PROGRESS_SECONDS when the
    output is a file, a pipe, or under mpirun (Open MPI hands its ranks a pty even when mpirun's own output
    is redirected to a log). A silo's line shows the fraction discharged, a staged run its stage."""

    def __init__(self, t_end: float, show_stage: bool, terminal: bool):
        self.t_end, self.show_stage, self.terminal = t_end, show_stage, terminal
        self.last = -math.inf

    def after_step(self, record: StepRecord) -> None:
        now = wallclock.time()
        if not self.terminal and now - self.last < PROGRESS_SECONDS:
            return
        self.last = now
        r = record.result
        text = f"t = {r.t:9.4f} / {self.t_end:g} s  dt = {r.dt:8.2e} s  Newton {r.iterations:2d}  step {r.step:6d}"
        if self.show_stage:
            text += f"  {record.stage:9s}"
        if record.discharged is not None:
            text += f"  discharged {100 * record.discharged:5.1f} %"
        eta = record.eta
        text += f"  wall {record.wall_time:7.1f} s  ETA " + ("      —" if eta is None else f"{eta:7.0f} s")
        sys.stdout.write(("\r" + text + " ") if self.terminal else (text + "\n"))
        sys.stdout.flush()


class StopSignal(Monitor):
    """SIGINT and SIGTERM during a run: the first asks the loop to end after the current step (checkpoint,
    summary, exit 128 + signal); a second one interrupts at once (Python's default for SIGINT). Every rank
    stops together: the signal one rank received is shared after each step."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, comm, on_signal: Optional[Callable[[int], None]] = None):
        """on_signal(signum): also called on the first signal (a sweep passes it on to its members)."""
        self.comm, self.on_signal = comm, on_signal
        self.received = 0                  # the signal a rank caught (this rank's handler)
        self.shared = 0                    # the signal any rank caught, after the last step
        self.stop: Optional[Stop] = None
        self.previous = {}
        try:
            for s in self.SIGNALS:
                self.previous[s] = signal.signal(s, self._handle)
        except ValueError:          # not the main thread (a run inside a thread): no handlers
            self.previous = {}

    def _handle(self, signum, frame):
        if self.received:
            self.restore()
            raise KeyboardInterrupt
        self.received = signum
        if self.on_signal is not None:
            self.on_signal(signum)

    def any_received(self) -> int:
        """The signal any rank caught so far (0: none), shared: every rank must call it (comm None: this
        process alone)."""
        self.shared = self.received if self.comm is None else self.comm.allreduce(self.received, op=MPI.MAX)
        return self.shared

    def after_step(self, record: StepRecord) -> None:
        if self.any_received():
            self.stop = ("interrupted", "interrupted", f"interrupted by {signal.Signals(self.shared).name} after "
                                                       f"the step to t = {record.result.t:.6g} s")
            record.end(self.stop)

    def restore(self) -> None:
        for s, handler in self.previous.items():
            signal.signal(s, handler)
        self.previous = {}
