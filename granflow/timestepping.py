"""Adaptive time step: BDF2 (BDF1 on the first step and after a restart without history), the step
grown after easy steps, cut after a failed one (the step is retried from the last good state), within
[dt_min, dt_max] and an optional CFL bound."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional


class StepFailure(RuntimeError):
    """A step failed at dt_min: the run stops (with its last good checkpoint kept)."""


@dataclass
class StepController:
    dt: float
    dt_min: float
    dt_max: float
    growth: float
    cut: float
    target_iterations: int
    cfl: Optional[float] = None
    rejected: int = 0

    @classmethod
    def from_case(cls, time) -> "StepController":
        return cls(dt=time.dt_initial, dt_min=time.dt_min, dt_max=time.dt_max, growth=time.growth,
                   cut=time.cut, target_iterations=time.target_iterations, cfl=time.cfl)

    def propose(self, t: float, t_end: float, speed: float, h: float) -> float:
        """The next step: the controller's dt, bounded by CFL and so as to land on t_end."""
        dt = self.dt
        if self.cfl is not None and speed > 0:
            dt = min(dt, max(self.dt_min, self.cfl * h / speed))
        remaining = t_end - t
        if dt >= remaining - 1e-9 * t_end:
            dt = remaining
        elif dt > 0.5 * remaining:
            dt = 0.5 * remaining      # avoid a sliver of a last step
        return dt

    def accepted(self, dt: float, iterations: int) -> None:
        """After a converged step of size dt: grow when easy, shrink when Newton needed many iterations."""
        if iterations <= max(1, self.target_iterations // 2):
            factor = self.growth
        elif iterations <= self.target_iterations:
            factor = 1.0
        else:
            factor = max(self.cut, self.target_iterations / iterations)
        self.dt = min(self.dt_max, max(self.dt_min, dt * factor))

    def rejected_step(self, dt: float) -> float:
        """After a failed step of size dt: the smaller step to retry with, or StepFailure at dt_min."""
        self.rejected += 1
        if dt <= self.dt_min * (1 + 1e-12):
            raise StepFailure(f"the step failed at dt_min = {self.dt_min:g} s")
        self.dt = max(self.dt_min, dt * self.cut)
        return self.dt


def finished(t: float, t_end: float) -> bool:
    """t has reached t_end (up to the round-off of summed steps)."""
    return t >= t_end * (1 - 1e-9)


def bdf_order(step_in_history: int) -> int:
    """BDF1 until two accepted states exist, then BDF2."""
    return 1 if step_in_history < 1 else 2
