"""A run: case -> mesh -> model -> time loop with adaptive steps -> fields, checkpoints, summary.

The loop solves each step with one SNES over the active blocks. A failed step (SNES divergence or a
non-finite state) is retried from the last good state with a smaller step; at dt_min the run stops
with a message naming the failure, keeps its last good checkpoint, and returns a non-zero status.
"""
from __future__ import annotations

import math
import os
import sys
import time as wallclock
from pathlib import Path
from typing import Dict, Optional

import numpy as np
import ufl
from mpi4py import MPI

from . import fenicsx, frames
from .applicability import case_warnings
from .geometry import build_mesh
from .output import checkpoint
from .output.disk import WriteError, append_text, replace_text
from .output.fields import FieldWriter
from .output.run_folder import clear_previous_outputs
from .discharge import Discharge
from .filling import Feed
from .output.summary import StepLog, machine, write_summary
from .physics.model import Model
from .physics.outlet import volume_depth
from .physics.segregation import omega_expression
from .solver import NonlinearSolver
from .monitors import Checkpoints, FieldOutput, StepRow, StepStatistics, StopSignal, UnreadOptions
from .stepper import TimeStepper
from .timestepping import StepController, StepFailure, finished


PROGRESS_SECONDS = 10.0                # between progress lines when the output is not a terminal
ETA_STEPS = 20                         # the ETA's pace is this part's since its ETA_STEPS-th step (remaining_time)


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
        if model is None and not quiet and comm.rank == 0:     # the silence of a new case's first seconds, named
            print(f"granflow run {case.name}: building the mesh and compiling the forms (a new form is compiled "
                  "once, then cached)", flush=True)
        self.run_dir = Path(run_dir) if run_dir is not None else case.run_dir
        self.wall0 = wallclock.time()
        self.load0 = os.getloadavg()[0]          # what else the machine ran (the summary's cost context)
        self._last_progress = -math.inf
        self._part_steps, self._anchor = 0, None     # this part's steps; (wall, t, discharged) at its ETA_STEPS-th
        self.eta: Optional[float] = None             # seconds to the end (remaining_time), after a step
        self.model = model if model is not None else Model(case, build_mesh(case, comm, mesh_cache))
        self.scene = self.model.scene
        if case.solver.coupling == "split" and "fines" in self.model.fields and len(self.model.fields) > 1:
            from .coupling import SplitSolver
            self.solver = SplitSolver(self.model, case)
        else:
            self.solver = NonlinearSolver(self.model, case)
        self.controller = StepController.from_case(case.time, case.output.interval)
        m = self.model
        self.phi_volume = ufl.as_ufl(m.ctx.fields.phi.now) if m.ctx.fields.phi is not None else None
        self.cells = comm.allreduce(m.mesh.topology.index_map(2).size_local, op=MPI.SUM)
        self.dofs = m.W.dofmap.index_map.size_global * m.W.dofmap.index_map_bs
        self.omega_tolerance = case.solver.fraction_tolerance
        self.imposed_speed = 0.0               # max |u| of an imposed velocity (for the CFL bound)
        self.prepared = model is not None      # a prebuilt model arrives with its initial state set
        limit = case.solver.max_speed
        self.speed_limit = limit if limit is not None else 20 * m.ctx.scales.velocity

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

    @property
    def depth(self) -> float:
        """What the 2D integrals are multiplied by to be real volumes (physics.outlet.volume_depth)."""
        return volume_depth(self.case, self.scene.outline)

    def fines_volume(self) -> float:
        """Fines volume int c dV (c = phi omega, the transported fines volume fraction)."""
        return self.model.integral(self.model.ctx.fields.fines.now)

    def _fines_values(self, in_bed: bool):
        """(values, their positions in the fines field's dofs, phi there): omega = c/phi well inside the
        granular material (in_bed: phi >= 0.9; in the interface a small undershoot of c is a large one of
        c/phi), or c at every vertex. Without a level set phi is 1."""
        m = self.model
        c = m.w.x.array[m.dofs("fines")]
        phi = m.w.x.array[m.dofs("phi")] if "phi" in m.index else np.ones_like(c)
        where = np.flatnonzero(phi >= 0.9) if in_bed else np.arange(c.size)
        return (c[where] / phi[where] if in_bed else c[where]), where, phi[where]

    def omega_range(self):
        """(min, max) of omega = c/phi in the bed (_fines_values), over ranks."""
        return self._global_range(self._fines_values(in_bed=True)[0])

    def worst_fines(self, in_bed: bool) -> Dict[str, object]:
        """The vertex whose omega in the bed (in_bed) or whose c anywhere lies furthest outside [0, 1], over
        ranks: the value, phi there and x (for the message of a refused step: a vertex whose phi crosses 0.9
        with c already out of bounds is refused at any step size)."""
        best = {"excess": -math.inf, "value": None, "phi": None, "x": None}
        values, where, phi = self._fines_values(in_bed)
        if where.size:
            excess = np.maximum(-values, values - 1.0)
            k = int(np.argmax(excess))
            x = self.model.space("fines").tabulate_dof_coordinates()[where[k]]
            best = {"excess": float(excess[k]), "value": float(values[k]), "phi": float(phi[k]),
                    "x": [float(v) for v in x[:2]]}
        return max(self.comm.allgather(best), key=lambda r: r["excess"])

    def _global_range(self, a: np.ndarray):
        """(min, max) of the local values `a` over all ranks (a rank may hold none)."""
        lo = self.comm.allreduce(float(a.min()) if a.size else math.inf, op=MPI.MIN)
        hi = self.comm.allreduce(float(a.max()) if a.size else -math.inf, op=MPI.MAX)
        return lo, hi

    def granular_volume(self) -> float:
        if self.phi_volume is None:
            return self.model.integral(1.0)
        return self.model.integral(self.phi_volume)

    def field_range(self, field: str, granular_only: bool = False):
        """(min, max) of a P1 field of the current state; granular_only: where phi >= 1/2."""
        if field not in self.model.index:
            return (math.nan, math.nan)
        a = self.model.w.x.array[self.model.dofs(field)]
        if granular_only and "phi" in self.model.index:
            a = a[self.model.w.x.array[self.model.dofs("phi")] >= 0.5]
        return self._global_range(a)

    def max_speed(self, w=None) -> float:
        """The largest |u| of the state w (the current iterate by default)."""
        if "u" not in self.model.index:
            return self.imposed_speed
        w = self.model.w if w is None else w
        u = w.x.array[self.model.dofs("u")].reshape(-1, 2)
        local = float(np.max(np.linalg.norm(u, axis=1))) if u.size else 0.0
        return self.comm.allreduce(local, op=MPI.MAX)

    def inadmissible(self) -> Optional[str]:
        """Why a converged Newton state is not physical (theta < 0 or omega outside [0, 1] where granular,
        a runaway speed), or None."""
        # theta drifts slightly below 0 where it decays to 0 (air, cold static bed); below theta_min the
        # viscosity no longer depends on it, so only a fall past solver.theta_floor marks a broken state.
        if "theta" in self.model.index and \
                self.field_range("theta", granular_only=True)[0] < self.case.solver.theta_floor:
            return "a negative granular temperature"
        if "fines" in self.model.index:
            lo, hi = self.omega_range()
            c_lo, c_hi = self.field_range("fines")
            c_bound = self.case.solver.fines_volume_bound
            in_bed = lo < -self.omega_tolerance or hi > 1 + self.omega_tolerance
            if in_bed or c_lo < -c_bound or c_hi > 1 + c_bound:
                worst = self.worst_fines(in_bed)
                where = (f"; the worst {'omega' if in_bed else 'c'} {worst['value']:.6g} at x = {worst['x']}, "
                         f"phi {worst['phi']:.5g}" if worst["x"] is not None else "")
                return (f"a fines fraction outside [0, 1] (omega {lo:.3g} to {hi:.3g} in the bed, "
                        f"c {c_lo:.3g} to {c_hi:.3g}{where})")
        if "u" in self.model.index and "p" in self.model.index:
            speed = self.max_speed()
            if not speed <= self.speed_limit:
                return f"a speed of {speed:.3g} m/s (limit {self.speed_limit:.3g} m/s)"
        return None

    # -- the loop -----------------------------------------------------------------------------------
    def execute(self, resume: bool = False) -> int:
        """The run: the stepper advances the model one accepted step at a time and the monitors do, each, one
        job after every step (statistics, step log, discharge, signals, fields, checkpoints)."""
        case, m = self.case, self.model
        rank = self.comm.rank
        if rank == 0:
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
        volume0 = self.granular_volume()
        has_fines = "fines" in m.index
        fines0 = self.fines_volume() if has_fines else None
        stepper = TimeStepper(m, self.solver, self.controller, case.solver.predictor, self.inadmissible,
                              self.max_speed, m.ctx.h_min, self.log, case.solver.max_acceleration)
        state = checkpoint.read(self.run_dir, self.comm, m.w_n, m.w_nm1) if resume else None
        counted_before = {}                   # the linear solves' counts of the run before a resume
        cost_before = {"wall_time": 0.0, "cpu_time": 0.0}   # the parts before a resume, to their checkpoint
        if state is not None:
            stepper.restore(state)
            volume0 = state["volume0"]
            counted_before = state.get("linear_counts", {})
            cost_before = state.get("cost", cost_before)
            m.w_n.x.scatter_forward()
            m.w_nm1.x.scatter_forward()
            m.w.x.array[:] = m.w_n.x.array
            self.log(f"resumed from {self.run_dir / 'checkpoint'} at t = {stepper.t:g} s, step {stepper.step}")
        elif resume:
            self.log(f"no checkpoint in {self.run_dir}: starting from t = 0")
        schedule = m.schedule
        silo = case.is_silo and "phi" in m.index
        opens = schedule.start("discharge")
        # the discharge starts its outlet log when the outlet opens (at t = 0 without fill and rest stages)
        discharge = Discharge(self, volume0, fines0, state, stepper.t) \
            if silo and (finished(stepper.t, opens) or state is not None and "discharge_start" in state) else None
        feed = Feed(self, state, stepper.t) if silo and schedule.feeds else None
        writer = FieldWriter(self.run_dir / ("fields.xdmf" if state is None else f"fields_from_{stepper.step}.xdmf"),
                             m.mesh, output_expressions(m, case.output.fields), case.output.fields)
        fields = FieldOutput(writer, case.output.interval, state)
        steplog = StepLog(self.run_dir / "steps.csv", rank, resume_step=stepper.step if state is not None else None)
        statistics = StepStatistics(self, state, steplog)
        m.w.x.array[:] = m.w_n.x.array
        t_end = case.time.end_time
        status, message, stop_reason = "completed", "reached the end time", "end_time"
        volume = volume0

        def linear_counts():
            return {k: v + counted_before.get(k, 0) for k, v in self.solver.linear_counts().items()}

        def cost():
            """Wall and CPU time (every rank's, summed) of the whole run: this part's and, after a resume, the
            earlier parts' up to the checkpoint it resumed from (what came after that is computed again)."""
            return {"wall_time": cost_before["wall_time"] + wallclock.time() - self.wall0,
                    "cpu_time": cost_before["cpu_time"] + self.comm.allreduce(wallclock.process_time(), op=MPI.SUM)}

        def save_checkpoint():
            parts = [stepper.state(), fields.state(), statistics.state(), {"volume0": volume0},
                     {"linear_counts": linear_counts()}, {"cost": cost()}]
            parts += [monitor.state() for monitor in (discharge, feed) if monitor is not None]
            checkpoint.write(self.run_dir, self.comm, m.w_n, m.w_nm1, {k: v for p in parts for k, v in p.items()})

        signals = StopSignal(self.comm)
        ending = [monitor for monitor in (discharge, signals) if monitor is not None]   # may end the run
        checkpoints = Checkpoints(save_checkpoint, case.output.checkpoint_steps, case.output.checkpoint_minutes)
        rows, options = StepRow(self, steplog), UnreadOptions(self)
        write_error = None
        try:
            if state is None:
                fields.write_initial()
            while not finished(stepper.t, t_end):
                stage_end = schedule.next_end(stepper.t)
                result = stepper.advance(min(t_end, stage_end))       # a step never crosses a stage's end
                statistics.after_step(result)
                options.after_step(result)
                volume = self.granular_volume()
                if feed is not None:
                    feed.after_step(result, volume)
                for monitor in ending:
                    monitor.after_step(result, volume)
                self._timed(result.t, t_end, discharge)
                rows.after_step(result, volume)
                stop = next((monitor.stop for monitor in ending if monitor.stop), None)
                fields.after_step(result, last=stop is not None or finished(result.t, min(t_end, stage_end)))
                if finished(result.t, stage_end):
                    # a stage's end switches the feed or the outlet at once: the next step restarts as the
                    # first one, BDF1 (BDF2 would carry the feed's last increment on, half a step's feed into
                    # the rest) at dt_initial (an orifice that opens starts the bed from rest, as at t = 0)
                    stepper.restart(case.time.dt_initial)
                if discharge is None and silo and finished(result.t, opens):       # the outlet opens now
                    discharge = Discharge(self, volume, self.fines_volume() if has_fines else None, None, result.t)
                    ending.insert(0, discharge)
                checkpoints.after_step(result)
                self._progress(result.t, t_end, result.dt, result.iterations, result.step,
                               discharge.fraction_discharged if discharge is not None else None)
                if stop:
                    status, stop_reason, message = stop
                    break
        except StepFailure as exc:
            status, stop_reason = "failed", "failed"
            failure = stepper.failure
            hot = self.solver.residual_hotspot() if failure else {}
            message = (f"{exc}: SNES {failure['reason']} after {failure['iterations']} iterations at "
                       f"t = {failure['time']:.6g} s; largest residual in {hot.get('field')} at "
                       f"x = {hot.get('x')}" if failure else str(exc))
            if failure and failure["runaway"]:
                message += ("; if the rise is a time-step instability, smaller steps pass it: resume with a smaller "
                            "time.dt_max and solver.max_acceleration raised for a short time, then with the case "
                            "(docs/calibration.md#solver-max-acceleration)")
            m.w.x.array[:] = m.w_n.x.array
        except FloatingPointError as exc:
            status, message, stop_reason = "failed", str(exc), "failed"
        except WriteError as exc:
            write_error = exc
        finally:
            signals.restore()
        if write_error is None:
            try:
                save_checkpoint()
            except WriteError as exc:
                write_error = exc
        if write_error is not None:     # the last good checkpoint stays the one before the failed write
            status, stop_reason = "failed", "write_error"
            message = f"cannot write {write_error.filename}: {write_error.strerror}"
        writer.close()
        steplog.close()
        self.solver.close()
        t, step = stepper.t, stepper.step
        try:
            self.log(f"{status}: {message} (t = {t:.6g} s, {step} steps, {stepper.rejected_total} rejected)")
        except WriteError:
            if write_error is None:
                raise
        summary = {
            "status": status, "message": message, "stop_reason": stop_reason, "case": case.name, "time": t,
            "end_time": t_end,
            **cost(),
            "machine": machine(self.load0),
            "cells": self.cells, "dofs": self.dofs,
            "ranks": self.comm.size, "blocks": [b.name for b in m.blocks], "steps": step,
            "rejected_steps": stepper.rejected_total,
            "rejected_attempts": stepper.rejections,         # by kind: attempts and the Newton iterations they took
            "newton_iterations_total": stepper.newton_total,
            **linear_counts(),
            **statistics.summary(),
            # closed scenes: the drift of the conserved granular volume; a silo's balance (below) counts
            # what left through the outlet
            "granular_volume": {"initial": volume0, "final": volume} if discharge is not None else
            {"initial": volume0, "final": volume, "relative_error": (volume - volume0) / volume0},
            "air_viscosity": case.material.air_viscosity,
            "warnings": warnings,
        }
        if silo and schedule.names != ["discharge"]:
            summary["stages"] = [dict(row, steps=statistics.stage_steps.get(row["name"], 0)) for row in schedule.rows()]
            summary["stage"] = schedule.stage_at(t)
        if feed is not None:
            summary["fill"] = feed.summary()
        if discharge is not None:
            summary.update(discharge.summary(volume))
        if has_fines:
            fines = self.fines_volume()
            summary["fines_volume"] = {"initial": fines0, "final": fines, "relative_error": (fines - fines0) / fines0}
            summary.update(statistics.fines_summary())
        try:
            write_summary(self.run_dir / "summary.json", rank, summary)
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

    def _timed(self, t: float, t_end: float, discharge) -> None:
        """The ETA after a step: "—" (None) for the part's first 2 ETA_STEPS steps (the first ETA_STEPS set
        the anchor, past the start's small steps), then remaining_time's."""
        entry = (wallclock.time(), t, discharge.fraction_discharged if discharge is not None else None)
        self._part_steps += 1
        if self._part_steps == ETA_STEPS:
            self._anchor = entry
        self.eta = remaining_time(self._anchor, entry, t_end, discharge.stop_at if discharge is not None else 1.0) \
            if self._part_steps >= 2 * ETA_STEPS else None

    def _progress(self, t, t_end, dt, its, step, discharged=None):
        """The progress line: rewritten in place on a terminal, a full line every PROGRESS_SECONDS when the
        output is a file or pipe. A silo's line shows the fraction discharged; the ETA is the step's
        (remaining_time, "—" until it can be estimated; steps.csv logs it)."""
        if self.quiet or self.comm.rank != 0:
            return
        now = wallclock.time()
        # in place on a terminal; whole lines into a file, a pipe, or under mpirun (Open MPI hands its ranks a pty
        # even when mpirun's own output is redirected to a log)
        tty = sys.stdout.isatty() and not fenicsx.under_launcher()
        if not tty and now - self._last_progress < PROGRESS_SECONDS:
            return
        self._last_progress = now
        elapsed = now - self.wall0
        eta = self.eta
        text = f"t = {t:9.4f} / {t_end:g} s  dt = {dt:8.2e} s  Newton {its:2d}  step {step:6d}"
        if self.model.schedule.names not in (["discharge"], ["rotation"]):
            text += f"  {self.model.schedule.stage_at(t):9s}"
        if discharged is not None:
            text += f"  discharged {100 * discharged:5.1f} %"
        text += f"  wall {elapsed:7.1f} s  ETA " + ("      —" if eta is None else f"{eta:7.0f} s")
        sys.stdout.write(("\r" + text + " ") if tty else (text + "\n"))
        sys.stdout.flush()
