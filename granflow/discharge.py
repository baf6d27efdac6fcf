"""A silo's discharge during a run: the outlet log and samples, the criteria that end a discharge
(the stop fraction, an outflow that stalls or ends, averaged over operation.stall_window), the stagnant
fraction of the bed at given fractions discharged, and at the end the granular and fines mass balances
and the sample statistics.

Volumes are real volumes: the integrals carry 2 pi r in axisymmetric runs; planar runs multiply by the
planar depth.
"""
from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import ufl

from . import outlet_modes
from .monitors import Monitor
from .output.outlet_log import BoundaryVolume, OutletLog
from .output.samples import sample_statistics
from .physics.outlet import discharge_rate, outlet_area
from .timestepping import finished

STAGNANT_MARKS = (0.1, 0.3, 0.6)      # fractions discharged at which the stagnant fraction is measured
STAGNANT_SPEED = 0.01                 # "stagnant": slower than 1 % of the mean outlet speed
FUNNEL_STAGNANT = 0.1                 # funnel flow: more than this stagnant at 30 % discharged


class WindowedOutflow:
    """The granular outflow averaged over the last `window` seconds: the volume discharged over the window
    (the outlet log's cumulative volume, interpolated linearly between steps at its start) divided by it.
    A single step's outflow dips where air passes the outlet: the default funnel silo's fell to 1.8–2.2 %
    of the discharge rate for one step at 61.5–63.8 s, 90.6 % discharged, while over the last 0.25 s it
    was 6.3–6.8 %, and it flowed on at 7–9 % (docs/calibration.md#operation-stall-window)."""

    def __init__(self, window: float, history: Sequence[Sequence[float]]):
        self.window = window
        self.history: List[Tuple[float, float]] = [(float(t), float(v)) for t, v in history]   # (t, volume)

    def add(self, t: float, discharged: float) -> None:
        self.history.append((t, discharged))
        while len(self.history) > 2 and self.history[1][0] <= t - self.window:    # keep one before the window
            self.history.pop(0)

    def mean(self) -> Optional[float]:
        """The mean outflow over the window ending at the last step; None until a whole window is logged."""
        (t, v), (ta, va) = self.history[-1], self.history[0]
        start = t - self.window
        if self.window <= 0.0 or len(self.history) < 2 or ta > start:
            return None
        tb, vb = self.history[1]
        v_start = va + (vb - va) * (start - ta) / (tb - ta)
        return (v - v_start) / self.window


class Discharge(Monitor):
    """The discharge as a monitor (monitors.py): it starts when the outlet opens (at t = 0 without fill and
    rest stages), with the granular and fines volumes then; a resumed run starts from its checkpoint's."""

    def __init__(self, case, model, measures, run_dir: Path, rank: int, state: Optional[Dict[str, object]],
                 t: float):
        self.case, self.model, self.measures = case, model, measures
        self.run_dir, self.rank, self.depth = run_dir, rank, measures.depth
        self.has_fines = "fines" in model.index
        self.opens = model.schedule.start("discharge")
        self.reference_rate = discharge_rate(case, model.scene.outline)   # imposed, or Beverloo's
        self.log: Optional[OutletLog] = None      # the outlet log, from the opening on
        self.stop: Optional[Tuple[str, str, str]] = None   # (status, stop_reason, message) once it ends
        self.volume: Optional[float] = None       # the granular volume inside after the last step (per depth)
        if state is not None and "discharge_start" in state:
            self._start(*state["discharge_start"], state=state, t=t)
            self.volume = measures.granular_volume()
        elif finished(t, self.opens):
            self._start(measures.granular_volume(), self._fines_inside(), t)

    @property
    def started(self) -> bool:
        return self.log is not None

    def _fines_inside(self) -> Optional[float]:
        return self.measures.fines_volume() if self.has_fines else None

    def _start(self, volume0: float, fines0: Optional[float], t_open: float,
               state: Optional[Dict[str, object]] = None, t: Optional[float] = None) -> None:
        """volume0, fines0: the granular and fines volumes (per depth) when the outlet opened at t_open; a
        resumed run's state (its checkpoint, at time t)."""
        case = self.case
        self.volume0, self.fines0, self.t_open, self.volume = volume0, fines0, t_open, volume0
        self.fines_inside0 = self.depth * fines0 if self.has_fines else None
        self.log = OutletLog(self.run_dir, self.rank, case.material.density, self.depth * volume0,
                             case.output.samples_mode, case.output.sample_volume, case.output.samples,
                             case.bed_omega if self.has_fines else None,
                             resume_time=t if state is not None else None)
        self.stagnant: Dict[float, float] = {}
        if state is not None and "outlet" in state:
            self.log.restore(state["outlet"])
            self.stagnant = {float(k): v for k, v in state.get("stagnant", {}).items()}
        self.top = BoundaryVolume()               # phi carried out through an open top (interface.top_outflow)
        if state is not None and "top" in state:
            self.top.restore(state["top"])
        history = (state or {}).get("outflow_window") or [(t_open if t is None else t, self.log.discharged_volume)]
        self.outflow = WindowedOutflow(case.operation.stall_window, history)

    @property
    def fraction_discharged(self) -> float:
        return self.log.fraction_discharged

    @property
    def stop_at(self) -> float:
        """The fraction discharged at which the discharge will stop: operation.stop_fraction, or sooner,
        with operation.stop_when_sampled, where the last fixed-volume sample is complete (the ETA's goal)."""
        op, out = self.case.operation, self.case.output
        stop = op.stop_fraction
        if op.stop_when_sampled and self.log.omega0 is not None and out.samples_mode == "fixed_volume":
            stop = min(stop, out.samples * out.sample_volume / self.log.initial_volume)
        return stop

    def after_step(self, record) -> None:
        """Log the accepted step (a monitors.StepRecord); decide whether the discharge has ended."""
        t, dt = record.result.t, record.result.dt
        if not self.started:
            if finished(t, self.opens):
                self._start(record.volume, self._fines_inside(), t)
            return
        m = self.model
        self.volume = record.volume
        rate = self.depth * m.outlet_flux(m.ctx.fields.phi.now)
        nan = float("nan")
        self.log.add(t, dt, rate, self.depth * m.outlet_flux(m.ctx.fields.fines.now) if self.has_fines else nan,
                     self.depth * record.volume, self.depth * self._fines_inside() if self.has_fines else nan,
                     a0=float(m.ctx.ddt.a0.value), a2=float(m.ctx.ddt.a2.value))
        self.outflow.add(t, self.log.discharged_volume)
        self.top.add(self.depth * m.top_flux(m.ctx.fields.phi.now), dt, float(m.ctx.ddt.a0.value),
                     float(m.ctx.ddt.a2.value))
        f = record.discharged = self.fraction_discharged
        for mark in STAGNANT_MARKS:
            if mark not in self.stagnant and f >= mark:
                self.stagnant[mark] = self.stagnant_fraction()
        self.stop = self._ended(t, rate, f)
        if self.stop is not None:
            record.end(self.stop)

    def _ended(self, t: float, rate: float, f: float) -> Optional[Tuple[str, str, str]]:
        """Why the discharge ends after the step to t (rate: its outflow, f: the fraction discharged), or None."""
        op = self.case.operation
        if f >= op.stop_fraction:
            return ("completed", "stop_fraction", f"discharged {f:.3f} of the initial granular volume "
                                                  f"(operation.stop_fraction = {op.stop_fraction:g})")
        if op.stop_when_sampled and self.log.samples_complete:
            out = self.case.output
            return ("completed", "sampled", f"the {out.samples} samples of {out.sample_volume:g} m^3 are "
                                            f"complete at {f:.3f} discharged (operation.stop_when_sampled)")
        outflow = self.outflow.mean() if op.stall_window > 0 else rate
        after_ramp = t - self.t_open > op.outlet_ramp + op.stall_window
        if after_ramp and outflow is not None and outflow < op.stall_fraction * self.reference_rate:
            happened, reference, why = outlet_modes.of(self.case).stall_words
            over = f" over the last {op.stall_window:g} s" if op.stall_window > 0 else ""
            return ("completed", "stalled",
                    f"discharge {happened} at {f:.3f} discharged: the granular outflow{over} fell to "
                    f"{outflow / self.reference_rate:.1%} of the {reference} (operation.stall_fraction "
                    f"= {op.stall_fraction:g}); {why}")
        return None

    def stagnant_fraction(self) -> float:
        """Fraction of the granular volume moving slower than STAGNANT_SPEED of the mean outlet speed."""
        m = self.model
        u = m.ctx.fields.u.now
        limit = STAGNANT_SPEED * self.reference_rate / outlet_area(self.case, m.scene.outline)
        slow = ufl.conditional(ufl.lt(ufl.dot(u, u), limit ** 2), 1.0, 0.0)
        return m.integral(m.mixture.phi * slow) / m.integral(m.mixture.phi)

    def state(self) -> Dict[str, object]:
        if not self.started:
            return {}
        return {"outlet": self.log.state(), "stagnant": {f"{k:g}": v for k, v in self.stagnant.items()},
                "discharge_start": [self.volume0, self.fines0, self.t_open],
                "outflow_window": [list(p) for p in self.outflow.history], "top": self.top.state()}

    def summary(self) -> Dict[str, object]:
        """The discharge's part of summary.json (closes the outlet log and writes samples.csv): the balances
        with the volume inside after the last accepted step."""
        if not self.started:
            return {}
        rho, depth, volume = self.case.material.density, self.depth, self.volume
        samples = self.log.close()
        inside, out, top = depth * volume, self.log.discharged_volume, self.top.total
        initial = depth * self.volume0
        s: Dict[str, object] = {
            "granular_balance": {"initial_mass": rho * initial, "inside_mass": rho * inside,
                                 "discharged_mass": rho * out, "top_outflow_mass": rho * top,
                                 "relative_error": (inside + out + top - initial) / initial},
            "fraction_discharged": self.fraction_discharged}
        if self.has_fines:
            f_in, f_out = depth * self._fines_inside(), self.log.discharged_fines
            s["fines_balance"] = {"initial_mass": rho * self.fines_inside0, "inside_mass": rho * f_in,
                                  "discharged_mass": rho * f_out,
                                  "relative_error": (f_in + f_out - self.fines_inside0) / self.fines_inside0}
        s["samples"] = samples
        s["stagnant_fraction"] = {f"{k:g}": v for k, v in self.stagnant.items()}
        if self.stagnant:
            reference = self.stagnant.get(0.3, self.stagnant[max(self.stagnant)])
            s["flow_regime"] = "funnel" if reference > FUNNEL_STAGNANT else "mass"
        if samples:
            s.update(sample_statistics(self.case, samples))
        return s
