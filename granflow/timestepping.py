"""Adaptive time step: BDF2 (BDF1 on the first step and after a restart without history), the step
grown after easy steps, cut after a failed one (the step is retried from the last good state), within
[dt_min, dt_max] (and never above the field output's interval, so that every interval has its output) and
an optional CFL bound. With an error tolerance the step follows the estimate of
BDF2's local truncation error instead (grown or cut by 0.9 (tol/E)^(1/3), rejected when E > tol), and
Newton's iteration count only cuts it."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional


class StepFailure(RuntimeError):
    """A step failed at dt_min: the run stops (with its last good checkpoint kept)."""


class StepInterrupted(RuntimeError):
    """A signal came while a step was being retried: the run stops at its last accepted step."""


@dataclass
class StepController:
    dt: float
    dt_min: float
    dt_max: float
    growth: float
    cut: float
    target_iterations: int
    cfl: Optional[float] = None
    error_tolerance: Optional[float] = None
    rejected: int = 0
    SAFETY = 0.9          # of the error-based factor (the usual margin of embedded error control)

    @classmethod
    def from_case(cls, time, output_interval: Optional[float] = None) -> "StepController":
        """The case's time settings; a step no longer than output_interval either, so that the field
        output writes once in every interval (a longer step would skip the outputs it spans)."""
        dt_max = time.dt_max if output_interval is None else min(time.dt_max, output_interval)
        return cls(dt=min(time.dt_initial, dt_max), dt_min=time.dt_min, dt_max=dt_max, growth=time.growth,
                   cut=time.cut, target_iterations=time.target_iterations, cfl=time.cfl,
                   error_tolerance=time.error_tolerance)

    def error_factor(self, error: float) -> float:
        """0.9 (tol/E)^(1/3) (BDF2's local error is O(dt^3)), within [cut, growth]."""
        if error <= 0:
            return self.growth
        return min(self.growth, max(self.cut, self.SAFETY * (self.error_tolerance / error) ** (1.0 / 3.0)))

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

    def accepted(self, dt: float, iterations: int, error: Optional[float] = None) -> None:
        """After a converged step of size dt: grow when easy, shrink when Newton needed many iterations;
        with an error estimate (error control) grow or shrink by it, Newton's count only shrinking."""
        if iterations <= max(1, self.target_iterations // 2):
            factor = self.growth
        elif iterations <= self.target_iterations:
            factor = 1.0
        else:
            factor = max(self.cut, self.target_iterations / iterations)
        if error is not None and self.error_tolerance is not None:
            factor = min(factor if factor < 1.0 else self.growth, self.error_factor(error))
        self.dt = min(self.dt_max, max(self.dt_min, dt * factor))

    def at_dt_min(self, dt: float) -> bool:
        """dt is the smallest step (up to round-off): a failure there cannot be retried smaller."""
        return dt <= self.dt_min * (1 + 1e-12)

    def too_inaccurate(self, error: Optional[float]) -> bool:
        return error is not None and self.error_tolerance is not None and error > self.error_tolerance

    def rejected_for_error(self, dt: float, error: float) -> float:
        """After a step whose error estimate exceeds the tolerance: the smaller step to retry with."""
        self.rejected += 1
        if self.at_dt_min(dt):
            raise StepFailure(f"the step's local error {error:.3g} exceeds time.error_tolerance at dt_min = "
                              f"{self.dt_min:g} s")
        self.dt = max(self.dt_min, dt * self.error_factor(error))
        return self.dt

    def rejected_step(self, dt: float) -> float:
        """After a failed step of size dt: the smaller step to retry with, or StepFailure at dt_min."""
        self.rejected += 1
        if self.at_dt_min(dt):
            raise StepFailure(f"the step failed at dt_min = {self.dt_min:g} s")
        self.dt = max(self.dt_min, dt * self.cut)
        return self.dt


def finished(t: float, t_end: float) -> bool:
    """t has reached t_end (up to the round-off of summed steps)."""
    return t >= t_end * (1 - 1e-9)


def bdf_order(step_in_history: int) -> int:
    """BDF1 until two accepted states exist, then BDF2."""
    return 1 if step_in_history < 1 else 2
