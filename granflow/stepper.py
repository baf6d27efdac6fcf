"""The time stepper: one accepted step of the model per `advance()`.

A step is proposed by the StepController (BDF2 after the first, grown after easy steps), started from the
linear extrapolation of the last two states (the predictor), solved, and checked for admissibility (the
run's physical bounds, and the largest speed's rise since the last state: `runaway`). With
`time.error_tolerance` the step's local truncation error is estimated from the distance to the quadratic
extrapolation of the last three states (LocalError) and a step above the tolerance is rejected too. A
failed, inadmissible or inaccurate step is retried from the last good state with a smaller step; at
dt_min the controller raises StepFailure and `failure` says what failed last. A step whose Newton failed at
dt_min is first tried once more there carefully (NonlinearSolver.set_careful: the l2 line search, no
divergence test): the full Newton step and the divergence test are speed levers, never what stops a run.
A failure no step size mends (MUMPS out of its memory or settings: SolveResult.step_independent) stops
the run at once.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Optional

import numpy as np
from mpi4py import MPI

from .timestepping import StepController, StepFailure, StepInterrupted, bdf_order


class LocalError:
    """BDF2's local truncation error, estimated as in a predictor-corrector pair (Milne's device): the
    quadratic extrapolation of w_n-2, w_n-1, w_n to the new time has the error dt^3 w_ttt (constant steps),
    BDF2 -(2/9) dt^3 w_ttt, so the new state's own error is (2/11) |w - w_extrapolated|. Measured per field
    as the RMS over its dofs divided by the field's scale; the largest field's is the step's error."""

    CONSTANT = 2.0 / 11.0

    def __init__(self, model):
        self.model = model
        scales = model.field_scales()
        self.fields = [(f, model.owned_dofs(f), scales[f]) for f in model.fields]
        self.w_nm2 = None                  # the state before w_n-1
        self.dt_nm1 = None                 # t_n-1 - t_n-2
        self.field = None                  # the field whose error the last estimate is

    def reset(self) -> None:
        self.w_nm2 = None

    def ready(self, history: int) -> bool:
        return self.w_nm2 is not None and self.dt_nm1 is not None and history >= 2

    def estimate(self, dt: float, dt_prev: float) -> float:
        m = self.model
        s1, s2 = dt + dt_prev, dt + dt_prev + self.dt_nm1      # Lagrange weights at t_n + dt
        a = s1 * s2 / (dt_prev * (dt_prev + self.dt_nm1))
        b = -dt * s2 / (dt_prev * self.dt_nm1)
        c = dt * s1 / (self.dt_nm1 * (dt_prev + self.dt_nm1))
        gap = m.w.x.array - (a * m.w_n.x.array + b * m.w_nm1.x.array + c * self.w_nm2)
        local = np.array([[float(gap[d] @ gap[d]), d.size] for _, d, _ in self.fields])
        total = m.mesh.comm.allreduce(local, op=MPI.SUM)
        errors = {f: self.CONSTANT * np.sqrt(sq / max(n, 1)) / scale for (sq, n), (f, _, scale) in zip(total, self.fields)}
        self.field = max(errors, key=errors.get)          # the field that sets the step
        return float(errors[self.field])

    def shift(self, dt_prev: Optional[float]) -> None:
        """Before the accepted step moves w_n-1 on: keep it as w_n-2 (with the step that led to it)."""
        m = self.model
        if self.w_nm2 is None:
            self.w_nm2 = np.empty_like(m.w_nm1.x.array)
        self.w_nm2[:] = m.w_nm1.x.array
        self.dt_nm1 = dt_prev


@dataclass
class StepResult:
    """An accepted step: it reached t with size dt after `rejected` failed attempts."""
    t: float
    dt: float
    step: int
    iterations: int
    rejected: int
    error: Optional[float] = None         # the local error estimate (time.error_tolerance), if made
    error_field: Optional[str] = None     # the field whose error it is


class TimeStepper:
    def __init__(self, model, solver, controller: StepController, predictor: bool,
                 inadmissible: Callable[[], Optional[str]], speed: Callable[..., float], h: float,
                 log: Callable[[str], None], max_acceleration: Optional[float] = None):
        self.model, self.solver, self.controller = model, solver, controller
        self.predictor, self.inadmissible, self.speed, self.h, self.log = predictor, inadmissible, speed, h, log
        self.max_acceleration = max_acceleration
        self.t, self.step, self.history, self.dt_prev = 0.0, 0, 0, None
        self.local_error = LocalError(model) if controller.error_tolerance is not None else None
        self.newton_total, self.rejected_total = 0, 0
        self.failure: Optional[Dict[str, object]] = None     # the last failed attempt
        self.careful = False          # the step's last resort at dt_min is in use (NonlinearSolver.set_careful)
        # the rejected attempts by kind (SNES's reason, inadmissible, inaccurate): attempts and their iterations
        self.rejections: Dict[str, Dict[str, int]] = {}
        # asked after each rejected attempt (every rank together): a signal ends the retries at once
        self.interrupted: Callable[[], int] = lambda: 0

    def restore(self, state: Dict[str, object]) -> None:
        """Continue from a checkpoint's counters (the states w_n, w_nm1 are restored by the caller)."""
        self.t, self.step, self.history, self.dt_prev = state["t"], state["step"], state["history"], state["dt_prev"]
        if self.local_error is not None:       # w_n-2 is not checkpointed: no estimate for two steps
            self.local_error.reset()
        self.controller.dt = state["dt"]
        self.newton_total, self.rejected_total = state["newton_total"], state["rejected"]
        self.rejections = {k: dict(v) for k, v in state.get("rejections", {}).items()}

    def state(self) -> Dict[str, object]:
        return {"t": self.t, "step": self.step, "history": self.history, "dt_prev": self.dt_prev,
                "dt": self.controller.dt, "newton_total": self.newton_total, "rejected": self.rejected_total,
                "rejections": self.rejections}

    def restart(self, dt: float) -> None:
        """The next step starts afresh: BDF1 from the last state, with a step no larger than dt."""
        self.history = 0
        if self.local_error is not None:
            self.local_error.reset()
        self.controller.dt = min(self.controller.dt, dt)

    def runaway(self, dt: float, speed_n: float) -> Optional[str]:
        """Why a converged state is a runaway: its largest speed risen from the last state's speed_n faster
        than solver.max_acceleration; None otherwise. A start from rest or a stage's restart (history 0) may
        jump to an imposed speed in one step, so its first step is not tested."""
        if self.max_acceleration is None or self.history == 0:
            return None
        rise = (self.speed() - speed_n) / dt
        if rise > self.max_acceleration:
            return (f"the largest speed rising at {rise:.3g} m/s^2 (solver.max_acceleration "
                    f"{self.max_acceleration:g} m/s^2: a runaway)")
        return None

    def advance(self, t_end: float) -> StepResult:
        """Solve the next step towards t_end, retrying smaller until it is accepted (StepFailure at dt_min)."""
        speed_n = self.speed(self.model.w_n)       # between steps w holds w_n: the CFL bound's speed too
        dt = self.controller.propose(self.t, t_end, speed_n, self.h)
        self.careful = False
        try:
            return self._advance(dt, speed_n)
        finally:
            if self.careful:
                self.solver.set_careful(False)

    def _advance(self, dt: float, speed_n: float) -> StepResult:
        """advance() from the proposed dt: the attempts until one is accepted."""
        m, ctl = self.model, self.controller
        rejected = 0
        while True:
            m.set_time(self.t + dt)
            m.ctx.ddt.set(dt, self.dt_prev, bdf_order(self.history))
            if self.predictor and self.history >= 1 and self.dt_prev:
                r = dt / self.dt_prev
                m.w.x.array[:] = m.w_n.x.array + r * (m.w_n.x.array - m.w_nm1.x.array)
            else:
                m.w.x.array[:] = m.w_n.x.array
            result = self.solver.solve()
            self.newton_total += result.iterations
            problem = None if not result.converged else self.inadmissible()
            runaway = self.runaway(dt, speed_n) if result.converged and problem is None else None
            problem = problem or runaway
            error = None
            if result.converged and problem is None and self.local_error is not None \
                    and self.local_error.ready(self.history):
                error = self.local_error.estimate(dt, self.dt_prev)
            inaccurate = ctl.too_inaccurate(error)
            if result.converged and problem is None and not inaccurate:
                break
            if inaccurate:
                reason = f"local error {error:.3g} above time.error_tolerance {ctl.error_tolerance:g}"
                kind = "inaccurate"
            else:
                reason = result.reason_name if problem is None else f"converged to {problem}"
                kind = result.snes_reason if problem is None else "inadmissible"
            tally = self.rejections.setdefault(kind, {"attempts": 0, "newton_iterations": 0})
            tally["attempts"] += 1
            tally["newton_iterations"] += result.iterations
            m.w.x.array[:] = m.w_n.x.array
            self.failure = {"time": self.t + dt, "dt": dt, "reason": reason, "iterations": result.iterations,
                            "runaway": runaway is not None}
            rejected += 1
            self.rejected_total += 1
            failed = f"\n  step at t = {self.t + dt:.6g} s, dt = {dt:.3g} s failed ({reason} after " \
                     f"{result.iterations} its)"
            if result.step_independent:
                self.log(failed)
                raise StepFailure(f"the step failed for a reason a smaller step cannot mend, at dt = {dt:.3g} s")
            if self.interrupted():
                self.log(f"{failed}: not retried, the run was interrupted")
                raise StepInterrupted(f"while the step from t = {self.t:.6g} s was being retried")
            if not result.converged and ctl.at_dt_min(dt) and not self.careful:
                self.careful = True                   # the last resort: the same step, Newton damped and let run
                self.solver.set_careful(True)
                self.log(f"{failed}: retrying at dt_min with the l2 line search and no divergence test")
                continue
            self.log(f"{failed}: retrying smaller")
            dt = ctl.rejected_for_error(dt, error) if inaccurate else ctl.rejected_step(dt)
        if self.local_error is not None:
            self.local_error.shift(self.dt_prev)
        m.w_nm1.x.array[:] = m.w_n.x.array
        m.w_n.x.array[:] = m.w.x.array
        self.t += dt
        self.step += 1
        self.history += 1
        self.dt_prev = dt
        ctl.accepted(dt, result.iterations, error)
        return StepResult(self.t, dt, self.step, result.iterations, rejected, error,
                          self.local_error.field if error is not None else None)
