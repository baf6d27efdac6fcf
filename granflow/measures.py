"""The model's current state measured over all ranks: the granular and fines volumes, a field's range,
the largest speed, and whether a converged state is physical (the stepper's admissibility test).

Volumes are integrals of the 2D model (with 2 pi r when axisymmetric); `depth` is what they are multiplied
by to be real volumes (physics.outlet.volume_depth)."""
from __future__ import annotations

import math
from typing import Dict, Optional

import numpy as np
import ufl
from mpi4py import MPI

from .physics.outlet import volume_depth


class StateMeasures:
    def __init__(self, model, comm):
        self.model, self.comm, self.case = model, comm, model.case
        self.depth = volume_depth(model.case, model.scene.outline)
        phi = model.ctx.fields.phi
        self._phi_volume = ufl.as_ufl(phi.now) if phi is not None else None
        self.imposed_speed = 0.0               # max |u| of an imposed velocity (for the CFL bound)
        limit = model.case.solver.max_speed
        self.speed_limit = limit if limit is not None else 20 * model.ctx.scales.velocity

    def granular_volume(self) -> float:
        """int phi dV (the whole domain without a level set)."""
        return self.model.integral(1.0 if self._phi_volume is None else self._phi_volume)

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
        index, solver = self.model.index, self.case.solver
        # theta drifts slightly below 0 where it decays to 0 (air, cold static bed); below theta_min the
        # viscosity no longer depends on it, so only a fall past solver.theta_floor marks a broken state.
        if "theta" in index and self.field_range("theta", granular_only=True)[0] < solver.theta_floor:
            return "a negative granular temperature"
        if "fines" in index:
            lo, hi = self.omega_range()
            c_lo, c_hi = self.field_range("fines")
            tolerance, c_bound = solver.fraction_tolerance, solver.fines_volume_bound
            in_bed = lo < -tolerance or hi > 1 + tolerance
            if in_bed or c_lo < -c_bound or c_hi > 1 + c_bound:
                worst = self.worst_fines(in_bed)
                where = (f"; the worst {'omega' if in_bed else 'c'} {worst['value']:.6g} at x = {worst['x']}, "
                         f"phi {worst['phi']:.5g}" if worst["x"] is not None else "")
                return (f"a fines fraction outside [0, 1] (omega {lo:.3g} to {hi:.3g} in the bed, "
                        f"c {c_lo:.3g} to {c_hi:.3g}{where})")
        if "u" in index and "p" in index:
            speed = self.max_speed()
            if not speed <= self.speed_limit:
                return f"a speed of {speed:.3g} m/s (limit {self.speed_limit:.3g} m/s)"
        return None
