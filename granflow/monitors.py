"""What a run does after each accepted step, one job per monitor: the step statistics of the summary,
the step log, the field output, the periodic checkpoint, the interrupt signals. A silo's discharge
(discharge.py) is one more. Each has `after_step(result, ...)`; those that can end the run set `stop`
to (status, stop_reason, message); those whose progress a checkpoint must keep have `state()`.
"""
from __future__ import annotations

import math
import signal
import time as wallclock
from typing import Callable, Dict, Optional, Tuple

import numpy as np
from mpi4py import MPI

from .stepper import StepResult

Stop = Tuple[str, str, str]          # (status, stop_reason, message)


class StepStatistics:
    """The run's step statistics for summary.json: dt and Newton iterations of every accepted step (a
    resumed run takes its earlier steps from the step log, as kept on resuming) and the extremes of omega
    and c seen."""

    def __init__(self, run, state, steplog):
        self.run = run
        self.dts, self.iterations = [], []
        self.omega_seen, self.c_seen = [math.inf, -math.inf], [math.inf, -math.inf]
        self.stage_steps: Dict[str, int] = {}            # accepted steps per stage (stages.py)
        if state is not None:
            rows = run.comm.bcast(steplog.kept if run.comm.rank == 0 else None, root=0)
            self.dts = [float(r["dt"]) for r in rows]
            self.iterations = [int(r["newton_iterations"]) for r in rows]
            for r in rows:
                if r.get("stage"):
                    self.stage_steps[r["stage"]] = self.stage_steps.get(r["stage"], 0) + 1
            self.omega_seen = state.get("omega_seen", self.omega_seen)
            self.c_seen = state.get("c_seen", self.c_seen)

    def after_step(self, result: StepResult) -> None:
        self.dts.append(result.dt)
        self.iterations.append(result.iterations)
        stage = self.run.model.schedule.stage_at(result.t)
        self.stage_steps[stage] = self.stage_steps.get(stage, 0) + 1
        if "fines" in self.run.model.index:
            lo, hi = self.run.omega_range()
            self.omega_seen = [min(self.omega_seen[0], lo), max(self.omega_seen[1], hi)]
            c_lo, c_hi = self.run.field_range("fines")
            self.c_seen = [min(self.c_seen[0], c_lo), max(self.c_seen[1], c_hi)]

    def state(self):
        return {"omega_seen": self.omega_seen, "c_seen": self.c_seen}

    def summary(self):
        its, dts = self.iterations, self.dts
        return {"newton_iterations_per_step": {"mean": float(np.mean(its)) if its else 0.0,
                                               "max": int(max(its)) if its else 0},
                "dt": {"min": min(dts) if dts else None, "mean": float(np.mean(dts)) if dts else None,
                       "max": max(dts) if dts else None}}

    def fines_summary(self):
        return {"omega_granular": {"min": self.omega_seen[0], "max": self.omega_seen[1]},
                "fines_volume_fraction": {"min": self.c_seen[0], "max": self.c_seen[1]}}


class StepRow:
    """steps.csv: one row per accepted step."""

    def __init__(self, run, steplog):
        self.run, self.steplog = run, steplog

    def after_step(self, result: StepResult, volume: float) -> None:
        run = self.run
        th = run.field_range("theta")
        self.steplog.add({"step": result.step, "t": result.t, "dt": result.dt,
                          "newton_iterations": result.iterations, "rejected_before": result.rejected,
                          "stage": run.model.schedule.stage_at(result.t),
                          "max_speed": run.max_speed(), "theta_min": th[0], "theta_max": th[1],
                          "granular_volume": volume, "local_error": result.error, "error_field": result.error_field,
                          "wall_time": wallclock.time() - run.wall0, "eta": "" if run.eta is None else run.eta})


class FieldOutput:
    """fields.xdmf every output.interval of simulated time, and at the run's last step."""

    def __init__(self, writer, interval: float, state: Optional[Dict[str, object]]):
        self.writer, self.interval = writer, interval
        self.next_output = state["next_output"] if state is not None else 0.0

    def write_initial(self) -> None:
        self.writer.write(0.0)
        self.next_output = self.interval

    def after_step(self, result: StepResult, last: bool) -> None:
        t = result.t
        if t >= self.next_output * (1 - 1e-9) or last:
            self.writer.write(t)
            while self.next_output <= t * (1 + 1e-9):
                self.next_output += self.interval

    def state(self):
        return {"next_output": self.next_output}


class Checkpoints:
    """A checkpoint every output.checkpoint_steps accepted steps and at least every checkpoint_minutes."""

    def __init__(self, save: Callable[[], None], every_steps: int, every_minutes: float):
        self.save, self.every_steps, self.every_seconds = save, every_steps, 60 * every_minutes
        self.last = wallclock.time()

    def after_step(self, result: StepResult) -> None:
        if result.step % self.every_steps == 0 or wallclock.time() - self.last > self.every_seconds:
            self.save()
            self.last = wallclock.time()


class UnreadOptions:
    """After the first step (every PETSc object has read its options by then): warn of each of the case's
    solver.petsc_options that PETSc did not read."""

    def __init__(self, run):
        self.run, self.done = run, False

    def after_step(self, result: StepResult) -> None:
        if self.done:
            return
        self.done = True
        for key in self.run.solver.unused_user_options():
            self.run.log(f"granflow: warning: PETSc did not read solver.petsc_options.{key}: a misspelled or "
                         "inapplicable option has no effect", error=True)


class StopSignal:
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

    def after_step(self, result: StepResult, volume: float) -> None:
        if self.any_received():
            self.stop = ("interrupted", "interrupted", f"interrupted by {signal.Signals(self.shared).name} after "
                                                       f"the step to t = {result.t:.6g} s")

    def restore(self) -> None:
        for s, handler in self.previous.items():
            signal.signal(s, handler)
        self.previous = {}
