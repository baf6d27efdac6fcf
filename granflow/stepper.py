"""The time stepper: one accepted step of the model per `advance()`.

A step is proposed by the StepController (BDF2 after the first, grown after easy steps), started from the
linear extrapolation of the last two states (the predictor), solved, and checked for admissibility (the
run's physical bounds). A failed or inadmissible step is retried from the last good state with a smaller
step; at dt_min the controller raises StepFailure and `failure` says what failed last.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Optional

from .timestepping import StepController, bdf_order


@dataclass
class StepResult:
    """An accepted step: it reached t with size dt after `rejected` failed attempts."""
    t: float
    dt: float
    step: int
    iterations: int
    rejected: int


class TimeStepper:
    def __init__(self, model, solver, controller: StepController, predictor: bool,
                 inadmissible: Callable[[], Optional[str]], speed: Callable[[], float], h: float,
                 log: Callable[[str], None]):
        self.model, self.solver, self.controller = model, solver, controller
        self.predictor, self.inadmissible, self.speed, self.h, self.log = predictor, inadmissible, speed, h, log
        self.t, self.step, self.history, self.dt_prev = 0.0, 0, 0, None
        self.newton_total, self.rejected_total = 0, 0
        self.failure: Optional[Dict[str, object]] = None     # the last failed attempt

    def restore(self, state: Dict[str, object]) -> None:
        """Continue from a checkpoint's counters (the states w_n, w_nm1 are restored by the caller)."""
        self.t, self.step, self.history, self.dt_prev = state["t"], state["step"], state["history"], state["dt_prev"]
        self.controller.dt = state["dt"]
        self.newton_total, self.rejected_total = state["newton_total"], state["rejected"]

    def state(self) -> Dict[str, object]:
        return {"t": self.t, "step": self.step, "history": self.history, "dt_prev": self.dt_prev,
                "dt": self.controller.dt, "newton_total": self.newton_total, "rejected": self.rejected_total}

    def restart(self, dt: float) -> None:
        """The next step starts afresh: BDF1 from the last state, with a step no larger than dt."""
        self.history = 0
        self.controller.dt = min(self.controller.dt, dt)

    def advance(self, t_end: float) -> StepResult:
        """Solve the next step towards t_end, retrying smaller until it is accepted (StepFailure at dt_min)."""
        m, ctl = self.model, self.controller
        dt = ctl.propose(self.t, t_end, self.speed(), self.h)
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
            if result.converged and problem is None:
                break
            reason = result.reason_name if problem is None else f"converged to {problem}"
            m.w.x.array[:] = m.w_n.x.array
            self.failure = {"time": self.t + dt, "dt": dt, "reason": reason, "iterations": result.iterations}
            rejected += 1
            self.rejected_total += 1
            self.log(f"\n  step at t = {self.t + dt:.6g} s, dt = {dt:.3g} s failed "
                     f"({reason} after {result.iterations} its): retrying smaller")
            dt = ctl.rejected_step(dt)
        m.w_nm1.x.array[:] = m.w_n.x.array
        m.w_n.x.array[:] = m.w.x.array
        self.t += dt
        self.step += 1
        self.history += 1
        self.dt_prev = dt
        ctl.accepted(dt, result.iterations)
        return StepResult(self.t, dt, self.step, result.iterations, rejected)
