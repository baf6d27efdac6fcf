"""A silo's fill stage during a run (stages.py): the feed (physics/feed.py), accumulated as the BDF balance
needs it, fill.csv (one row per step of the fill and the rest), and at the end of the fill the granular and
fines balances of the feed against what the silo holds. Volumes are real volumes (planar: times the
planar depth)."""
from __future__ import annotations

from pathlib import Path
from typing import Dict, Optional

from dolfinx import fem
from mpi4py import MPI

from .monitors import Monitor
from .output.outlet_log import BoundaryVolume
from .output.table import RowLog


class Feed(Monitor):
    """The fill stage's accounting as a monitor (monitors.py)."""

    COLUMNS = ["t", "dt", "stage", "granular_mass_rate", "fines_mass_rate", "fed_mass", "fed_fines_mass",
               "granular_mass_inside", "fines_mass_inside"]

    def __init__(self, case, model, measures, run_dir: Path, rank: int, state: Optional[Dict[str, object]],
                 t: float):
        m = model
        self.case, self.model, self.measures, self.depth = case, model, measures, measures.depth
        self.comm = measures.comm
        self.density = case.material.density
        self.has_fines = "fines" in m.index
        ctx = m.ctx
        inflow = ctx.feed.rate * ctx.ops.volume_weight * ctx.dx          # int S dV (physics/feed.py)
        self._rate = fem.form(inflow)
        self._fines_rate = fem.form(ctx.const(case.operation.fill_omega) * inflow) if self.has_fines else None
        self.volume, self.fines = BoundaryVolume(), BoundaryVolume()
        self.balance: Optional[Dict[str, object]] = None          # set at the end of the fill
        self.fill_end = m.schedule.end("fill")
        if state is not None and "feed" in state:
            self.volume.restore(state["feed"]["volume"])
            self.fines.restore(state["feed"]["fines"])
            self.balance = state["feed"]["balance"]
        self.log = RowLog(run_dir / "fill.csv", self.COLUMNS, rank,
                          None if state is None else ("t", t))

    def _assemble(self, form) -> float:
        return self.comm.allreduce(fem.assemble_scalar(form), op=MPI.SUM) if form is not None else 0.0

    def after_step(self, record) -> None:
        """Account the step's feed (a monitors.StepRecord)."""
        m, result, stage = self.model, record.result, record.stage
        if stage == "discharge":
            return
        a0, a2 = float(m.ctx.ddt.a0.value), float(m.ctx.ddt.a2.value)
        rate = self.depth * self._assemble(self._rate)
        fines_rate = self.depth * self._assemble(self._fines_rate)
        self.volume.add(rate, result.dt, a0, a2)
        self.fines.add(fines_rate, result.dt, a0, a2)
        inside = self.depth * record.volume
        fines_inside = self.depth * self.measures.fines_volume() if self.has_fines else 0.0
        rho = self.density
        self.log.add({"t": result.t, "dt": result.dt, "stage": stage, "granular_mass_rate": rho * rate,
                      "fines_mass_rate": rho * fines_rate, "fed_mass": rho * self.volume.total,
                      "fed_fines_mass": rho * self.fines.total, "granular_mass_inside": rho * inside,
                      "fines_mass_inside": rho * fines_inside})
        if self.balance is None and result.t >= self.fill_end * (1 - 1e-9):
            self.balance = self._balance(inside, fines_inside)

    def _balance(self, inside: float, fines_inside: float) -> Dict[str, object]:
        rho, fed = self.density, self.volume.total
        out = {"fed_mass": rho * fed, "inside_mass": rho * inside, "relative_error": (inside - fed) / fed}
        if self.has_fines:
            fines = self.fines.total
            out = {"granular_balance": out,
                   "fines_balance": {"fed_mass": rho * fines, "inside_mass": rho * fines_inside,
                                     "relative_error": (fines_inside - fines) / fines if fines > 0 else None}}
        else:
            out = {"granular_balance": out}
        return out

    def state(self) -> Dict[str, object]:
        return {"feed": {"volume": self.volume.state(), "fines": self.fines.state(), "balance": self.balance}}

    def summary(self) -> Dict[str, object]:
        """summary.json's "fill" (closes fill.csv)."""
        self.log.close()
        out = {"fill_rate": self.case.operation.fill_rate, "fill_omega": self.case.operation.fill_omega,
               "duration": self.fill_end, "fed_mass": self.density * self.volume.total,
               "fed_fines_mass": self.density * self.fines.total}
        if self.balance is not None:
            out.update(self.balance)
        else:
            out["note"] = "the run ended before the fill did: no balance at its end"
        return {"fill": out}
