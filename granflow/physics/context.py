"""What a physics block sees: the mesh, measures, operators, case parameters as constants, the time
discretisation and the fields (physics/state.py: each solved for or imposed)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Optional

import numpy as np
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc

from .. import fenicsx
from ..geometry.shapes import BOUNDARY_IDS
from .operators import Operators
from .state import Fields


@dataclass
class Scales:
    """Reference scales: `length`, `velocity` = sqrt(g L), `density`, `gravity` make each block's
    residual dimensionless (docs/solver-notes.md); `flow_velocity` is the scene's own speed (tumbler rim
    2|omega|R, silo mean discharge velocity; 0 for a tumbler at rest), the default reinitialisation speed
    of L1."""
    length: float
    velocity: float
    density: float
    gravity: float
    flow_velocity: float


class TimeDerivative:
    """Variable-step BDF1/BDF2: df/dt ~ (a0 f + a1 f_n + a2 f_nm1) / dt, coefficients as Constants."""

    def __init__(self, mesh):
        self.a0 = fem.Constant(mesh, PETSc.ScalarType(1.0))
        self.a1 = fem.Constant(mesh, PETSc.ScalarType(-1.0))
        self.a2 = fem.Constant(mesh, PETSc.ScalarType(0.0))
        self.dt = fem.Constant(mesh, PETSc.ScalarType(1e-3))

    def set(self, dt: float, dt_prev: Optional[float], order: int) -> None:
        self.dt.value = dt
        if order == 1 or dt_prev is None:
            self.a0.value, self.a1.value, self.a2.value = 1.0, -1.0, 0.0
        else:
            r = dt / dt_prev
            self.a0.value = (1 + 2 * r) / (1 + r)
            self.a1.value = -(1 + r)
            self.a2.value = r * r / (1 + r)

    def __call__(self, f, f_n, f_nm1):
        return (self.a0 * f + self.a1 * f_n + self.a2 * f_nm1) / self.dt


@dataclass
class Context:
    case: Any                      # the resolved case (case.Case)
    mesh: dmesh.Mesh
    facet_tags: fenicsx.MeshTags
    ops: Operators
    scales: Scales
    ddt: TimeDerivative
    time: fem.Constant
    gravity: fem.Constant
    quadrature_degree: int
    fields: Fields = field(default_factory=Fields)     # each solved or imposed, at the three time levels
    h: object = None            # mesh size (cell diameter)
    h_min: float = 0.0          # smallest cell size (for eps_phi defaults and CFL)
    outlet_velocity: object = None   # silos: the plug-flow outlet velocity Function (set by set_time)
    feed: object = None              # a fill stage's feed source (physics/feed.py)
    # {unknown state w: its copy at the current Newton iterate}: an expression with w replaced by the copy
    # has the same value but no derivative (Newton's Jacobian then skips it: Mixture's viscosity)
    linearisation_point: Dict[object, object] = field(default_factory=dict)
    # {unknown state w: the last accepted state w_n}: an expression with w replaced by it is evaluated on the
    # last step (the fines' discontinuity capturing, a coefficient of the step's linear problem)
    last_state: Dict[object, object] = field(default_factory=dict)
    # callables t -> None the model runs in set_time, before each step's solve (from the last accepted state)
    time_hooks: list = field(default_factory=list)
    subscale_velocity: object = None     # equal_order: u' (M1s, physics/flow.py), built once per model

    def at_last_step(self, expr):
        """expr on the last accepted step: the solved state w by w_n, each imposed field by its previous
        value (so a split coupling's sub-models see the same last step as the model that solved it)."""
        mapping = dict(self.last_state)
        for name in self.fields.names():
            f = self.fields.get(name)
            if f is not None and isinstance(f.now, fem.Function) and f.now is not f.prev:
                mapping.setdefault(f.now, f.prev)
        return ufl.replace(expr, mapping)

    @property
    def down(self):
        """g_hat = g/|g|: "down", which rotates with gravity in tumblers."""
        return self.gravity / ufl.sqrt(ufl.dot(self.gravity, self.gravity))

    @property
    def dx(self):
        return ufl.dx(domain=self.mesh, metadata={"quadrature_degree": self.quadrature_degree})

    @property
    def dx_lumped(self):
        """Vertex quadrature: lumps mass-like terms (keeps theta positive, docs/solver-notes.md)."""
        return ufl.dx(domain=self.mesh, metadata={"quadrature_rule": "vertex", "quadrature_degree": 1})

    def ds(self, name: Optional[str] = None):
        measure = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags,
                              metadata={"quadrature_degree": self.quadrature_degree})
        return measure if name is None else measure(BOUNDARY_IDS[name])

    def const(self, value) -> fem.Constant:
        return fem.Constant(self.mesh, PETSc.ScalarType(value) if np.isscalar(value)
                            else np.asarray(value, dtype=PETSc.ScalarType))

    def has_boundary(self, name: str) -> bool:
        local = int(np.any(self.facet_tags.values == BOUNDARY_IDS[name]))
        return self.mesh.comm.allreduce(local, op=MPI.MAX) > 0
