"""A run: case -> mesh -> model -> time loop with adaptive steps -> fields, checkpoints, summary.

The loop solves each step with one SNES over the active blocks. A failed step (SNES divergence or a
non-finite state) is retried from the last good state with a smaller step; at dt_min the run stops
with a message naming the failure, keeps its last good checkpoint, and returns a non-zero status.
"""
from __future__ import annotations

import os
import signal
import sys
import time as wallclock
from pathlib import Path
from typing import Dict, List, Optional

from mpi4py import MPI

from . import fenicsx, frames
from .applicability import case_warnings
from .geometry import build_mesh
from .output import checkpoint
from .disk import WriteError, append_text, replace_text
from .output.fields import FieldWriter
from .output.run_folder import clear_previous_outputs
from .discharge import Discharge
from .filling import Feed
from .output.summary import StepLog, machine, write_summary
from .physics.model import Model
from .physics.segregation import omega_expression
from .coupling import SplitSolver
from .solver import NonlinearSolver
from .measures import StateMeasures
from .monitors import (Checkpoints, Conservation, Eta, FieldOutput, Monitor, Progress, StepRecord, StepRow,
                       StepStatistics, StopSignal, UnreadOptions)
from .stepper import TimeStepper
from .timestepping import StepController, StepFailure, StepInterrupted, finished


def output_expressions(model, names):
    """UFL expressions of the requested output fields at the state the model holds."""
    ctx, mix, case = model.ctx, model.mixture, model.case
    make = {"u": lambda: ctx.fields.u.now, "p": lambda: ctx.fields.p.now, "theta": lambda: ctx.fields.theta.now,
            "fluidity": lambda: ctx.fields.fluidity.now,
            "phi": lambda: ctx.fields.phi.now, "omega": lambda: omega_expression(ctx),
            "fines": lambda: ctx.fields.fines.now, "eta": lambda: mix.eta,
            "shear_rate": lambda: mix.shear, "inertial_number": mix.inertial_number,
            "mean_diameter": lambda: mix.diameter,
            "u_lab": lambda: frames.lab_velocity(
                ctx.fields.u.now, ctx.const(frames.tumbler_rotation(frames.solved_rotation_speed(case))), ctx.ops.x)}
    return {name: make[name]() for name in names}


class Run:
    def __init__(self, case, run_dir: Optional[Path] = None, comm=MPI.COMM_WORLD, quiet: bool = False,
                 mesh_cache: Optional[Path] = None, model: Optional[Model] = None, resume_hint: bool = True):
        """model: a prebuilt Model (verification problems on their own meshes); else built from the case.
        resume_hint: an interrupted run says on stderr how to continue it (a fit's trials leave that to the fit,
        whose own command continues it; run.log has the line either way)."""
        self.case, self.comm, self.quiet, self.resume_hint = case, comm, quiet, resume_hint
        self.extra_monitors: List[Monitor] = []     # a caller's, after the run's own (a verification's measure)
        if model is None and not quiet and comm.rank == 0:     # the silence of a new case's first seconds, named
            print(f"granflow run {case.name}: building the mesh and compiling the forms (a new form is compiled "
                  "once, then cached)", flush=True)
        self.run_dir = Path(run_dir) if run_dir is not None else case.run_dir
        self.wall0 = wallclock.time()
        self.load0 = os.getloadavg()[0]          # what else the machine ran (the summary's cost context)
        self.model = model if model is not None else Model(case, build_mesh(case, comm, mesh_cache))
        self.scene = self.model.scene
        if case.solver.coupling == "split" and "fines" in self.model.fields and len(self.model.fields) > 1:
            self.solver = SplitSolver(self.model, case)
        else:
            self.solver = NonlinearSolver(self.model, case)
        self.controller = StepController.from_case(case.time, case.output.interval)
        m = self.model
        self.measures = StateMeasures(m, comm)
        self.cells = comm.allreduce(m.mesh.topology.index_map(2).size_local, op=MPI.SUM)
        self.dofs = m.W.dofmap.index_map.size_global * m.W.dofmap.index_map_bs
        self.prepared = model is not None      # a prebuilt model arrives with its initial state set
        self.counted_before: Dict[str, int] = {}     # the linear solves' counts of the run before a resume
        self.cost_before = {"wall_time": 0.0, "cpu_time": 0.0}   # the parts before a resume, to their checkpoint

    # -- helpers ------------------------------------------------------------------------------------
    def log(self, text: str, end: str = "\n", error: bool = False) -> None:
        """A message for the terminal (unless quiet; an `error` goes to stderr even then) and, always, for
        run.log in the run folder."""
        if self.comm.rank != 0:
            return
        if error:
            sys.stdout.flush()
            sys.stderr.write(text.strip() + "\n")
            sys.stderr.flush()
        elif not self.quiet:
            sys.stdout.write(text + end)
            sys.stdout.flush()
        if text.strip():
            append_text(self.run_dir / "run.log", f"[wall {wallclock.time() - self.wall0:9.1f} s] {text.strip()}\n")

    def linear_counts(self) -> Dict[str, int]:
        """The linear solves' counts of the whole run (the parts before a resume included)."""
        return {k: v + self.counted_before.get(k, 0) for k, v in self.solver.linear_counts().items()}

    def cost(self) -> Dict[str, float]:
        """Wall and CPU time (every rank's, summed) of the whole run: this part's and, after a resume, the
        earlier parts' up to the checkpoint it resumed from (what came after that is computed again)."""
        return {"wall_time": self.cost_before["wall_time"] + wallclock.time() - self.wall0,
                "cpu_time": self.cost_before["cpu_time"] + self.comm.allreduce(wallclock.process_time(), op=MPI.SUM)}

    # -- the run ------------------------------------------------------------------------------------
    def execute(self, resume: bool = False) -> int:
        """The run: the stepper advances the model one accepted step at a time and the monitors
        (monitors.py) do, each, one job after every step; then the last checkpoint and the summary."""
        case, m = self.case, self.model
        warnings = self._open(resume)
        stepper = TimeStepper(m, self.solver, self.controller, case.solver.predictor, self.measures.inadmissible,
                              self.measures.max_speed, m.ctx.h_min, self.log, case.solver.max_acceleration)
        state = self._restore(stepper, resume)
        steplog = StepLog(self.run_dir / "steps.csv", self.comm.rank,
                          resume_step=stepper.step if state is not None else None)
        writer = FieldWriter(self.run_dir / ("fields.xdmf" if state is None else f"fields_from_{stepper.step}.xdmf"),
                             m.mesh, output_expressions(m, case.output.fields), case.output.fields)
        monitors = self._monitors(stepper, state, steplog, writer)
        signals = next(monitor for monitor in monitors if isinstance(monitor, StopSignal))
        stepper.interrupted = signals.any_received
        status, stop_reason, message, write_error = self._loop(stepper, monitors, signals)
        if write_error is None:
            try:
                self._save_checkpoint(stepper, monitors)
            except WriteError as exc:
                write_error = exc
        if write_error is not None:     # the last good checkpoint stays the one before the failed write
            status, stop_reason = "failed", "write_error"
            message = f"cannot write {write_error.filename}: {write_error.strerror}"
        writer.close()
        steplog.close()
        self.solver.close()
        summary = self._summary(stepper, monitors, status, message, stop_reason, warnings)
        for write in (lambda: self.log(f"{status}: {message} (t = {stepper.t:.6g} s, {stepper.step} steps, "
                                       f"{stepper.rejected_total} rejected)"),
                      lambda: write_summary(self.run_dir / "summary.json", self.comm.rank, summary)):
            try:
                write()
            except WriteError:
                if write_error is None:
                    raise
        if write_error is not None:
            raise write_error
        if status == "interrupted":
            self.log(f"granflow: {message}; checkpoint written. Continue with: granflow run --resume {self.run_dir}",
                     error=self.resume_hint)
            return 128 + signals.shared
        if status != "completed":
            self.log(f"granflow: run failed: {message}. Last good state: {self.run_dir / 'checkpoint'}", error=True)
            return 3
        return 0

    def _open(self, resume: bool):
        """The run folder (cleared of a previous run's outputs unless resuming), its case.yaml, the first
        log line and the case's warnings (returned); the initial state."""
        case, m = self.case, self.model
        if self.comm.rank == 0:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            if not resume:
                clear_previous_outputs(self.run_dir)
            replace_text(self.run_dir / "case.yaml", case.to_yaml())
        self.log(f"granflow run {case.name}: {self.cells} cells, {self.dofs} dofs, {self.comm.size} rank(s), "
                 f"blocks {', '.join(b.name for b in m.blocks)}")
        warnings = case_warnings(case)
        for text in warnings:
            self.log(f"granflow: warning: {case.source}: {text}", error=True)
        self.comm.Barrier()
        if not self.prepared:
            m.initial_state()
        return warnings

    def _restore(self, stepper: TimeStepper, resume: bool) -> Optional[Dict[str, object]]:
        """A resumed run's checkpoint (None for a new run or without one): the states and the counters."""
        m = self.model
        state = checkpoint.read(self.run_dir, self.comm, m.w_n, m.w_nm1) if resume else None
        if state is not None:
            stepper.restore(state)
            self.counted_before = state.get("linear_counts", {})
            self.cost_before = state.get("cost", self.cost_before)
            m.w_n.x.scatter_forward()
            m.w_nm1.x.scatter_forward()
            self.log(f"resumed from {self.run_dir / 'checkpoint'} at t = {stepper.t:g} s, step {stepper.step}")
        elif resume:
            self.log(f"no checkpoint in {self.run_dir}: starting from t = 0")
        m.w.x.array[:] = m.w_n.x.array
        return state

    def _monitors(self, stepper: TimeStepper, state, steplog: StepLog, writer: FieldWriter) -> List[Monitor]:
        """The run's monitors in the order they act on a step (monitors.py): the statistics, the PETSc
        options' check, a silo's feed and discharge, the conserved volumes, the signals, the ETA, steps.csv, the fields, the periodic
        checkpoint, the progress line; then the caller's (extra_monitors)."""
        case, m, comm, measures = self.case, self.model, self.comm, self.measures
        silo = case.is_silo and "phi" in m.index
        kept = comm.bcast(steplog.kept if comm.rank == 0 else None, root=0) if state is not None else []
        monitors: List[Monitor] = [StepStatistics(measures, state, kept),
                                   UnreadOptions(self.solver.unused_user_options, lambda text: self.log(text, error=True))]
        if silo and m.schedule.feeds:
            monitors.append(Feed(case, m, measures, self.run_dir, comm.rank, state, stepper.t))
        discharge = Discharge(case, m, measures, self.run_dir, comm.rank, state, stepper.t) if silo else None
        monitors += [discharge] if discharge is not None else []
        monitors.append(Conservation(measures, state, discharge))
        monitors += [StopSignal(comm), Eta(case.time.end_time, discharge), StepRow(steplog, measures),
                     FieldOutput(writer, case.output.interval, state),
                     Checkpoints(lambda: self._save_checkpoint(stepper, monitors), case.output.checkpoint_steps,
                                 case.output.checkpoint_minutes)]
        if not self.quiet and comm.rank == 0:
            monitors.append(Progress(case.time.end_time, m.schedule.names not in (["discharge"], ["rotation"]),
                                     sys.stdout.isatty() and not fenicsx.under_launcher()))
        return monitors + self.extra_monitors

    def _loop(self, stepper: TimeStepper, monitors: List[Monitor], signals: StopSignal):
        """Step to the end time or a monitor's stop: (status, stop_reason, message, the WriteError that ended
        the run or None)."""
        case, m = self.case, self.model
        t_end = case.time.end_time
        try:
            for monitor in monitors:
                monitor.begin()
            while not finished(stepper.t, t_end):
                stage_end = m.schedule.next_end(stepper.t)
                result = stepper.advance(min(t_end, stage_end))       # a step never crosses a stage's end
                if finished(result.t, stage_end):
                    # a stage's end switches the feed or the outlet at once: the next step restarts as the
                    # first one, BDF1 (BDF2 would carry the feed's last increment on, half a step's feed into
                    # the rest) at dt_initial (an orifice that opens starts the bed from rest, as at t = 0)
                    stepper.restart(case.time.dt_initial)
                record = StepRecord(result, self.measures.granular_volume(), m.schedule.stage_at(result.t),
                                    wallclock.time() - self.wall0, finished(result.t, min(t_end, stage_end)))
                for monitor in monitors:
                    monitor.after_step(record)
                if record.stop is not None:
                    return (*record.stop, None)
            return "completed", "end_time", "reached the end time", None
        except StepFailure as exc:
            m.w.x.array[:] = m.w_n.x.array
            return "failed", "failed", self._failure_message(exc, stepper), None
        except StepInterrupted as exc:
            m.w.x.array[:] = m.w_n.x.array
            return "interrupted", "interrupted", f"interrupted by {signal.Signals(signals.shared).name} {exc}", None
        except FloatingPointError as exc:
            return "failed", "failed", str(exc), None
        except WriteError as exc:
            return "failed", "write_error", "", exc
        finally:
            signals.restore()

    def _failure_message(self, exc: StepFailure, stepper: TimeStepper) -> str:
        failure = stepper.failure
        if not failure:
            return str(exc)
        hot = self.solver.residual_hotspot()
        message = (f"{exc}: SNES {failure['reason']} after {failure['iterations']} iterations at "
                   f"t = {failure['time']:.6g} s; largest residual in {hot.get('field')} at x = {hot.get('x')}")
        if failure["runaway"]:
            message += ("; if the rise is a time-step instability, smaller steps pass it: resume with a smaller "
                        "time.dt_max and solver.max_acceleration raised for a short time, then with the case "
                        "(docs/calibration.md#solver-max-acceleration)")
        return message

    def _save_checkpoint(self, stepper: TimeStepper, monitors: List[Monitor]) -> None:
        m = self.model
        parts = [stepper.state(), {"linear_counts": self.linear_counts(), "cost": self.cost()}]
        parts += [monitor.state() for monitor in monitors]
        checkpoint.write(self.run_dir, self.comm, m.w_n, m.w_nm1, {k: v for p in parts for k, v in p.items()})

    def _summary(self, stepper: TimeStepper, monitors: List[Monitor], status: str, message: str, stop_reason: str,
                 warnings) -> Dict[str, object]:
        """summary.json: the run's outcome and cost, then each monitor's part (monitors.py)."""
        case, m = self.case, self.model
        summary = {
            "status": status, "message": message, "stop_reason": stop_reason, "case": case.name, "time": stepper.t,
            "end_time": case.time.end_time, **self.cost(), "machine": machine(self.load0),
            "cells": self.cells, "dofs": self.dofs, "ranks": self.comm.size, "blocks": [b.name for b in m.blocks],
            "steps": stepper.step, "rejected_steps": stepper.rejected_total,
            "rejected_attempts": stepper.rejections,         # by kind: attempts and the Newton iterations they took
            "newton_iterations_total": stepper.newton_total, **self.linear_counts(),
            "air_viscosity": case.material.air_viscosity, "warnings": warnings}
        statistics = next(monitor for monitor in monitors if isinstance(monitor, StepStatistics))
        if case.is_silo and m.schedule.names != ["discharge"]:
            summary["stages"] = [dict(row, steps=statistics.stage_steps.get(row["name"], 0))
                                 for row in m.schedule.rows()]
            summary["stage"] = m.schedule.stage_at(stepper.t)
        for monitor in monitors:
            summary.update(monitor.summary())
        return summary
