"""Join the active physics blocks (physics/block.py) into one mixed space, one residual, one Jacobian.

Each block brings its fields: u (P2 vector; P1 with solver.flow_element: equal_order) and p (P1) for `flow`,
theta (P1) for `temperature`, the granular fluidity g (P1) for `fluidity`, phi (P1) for `interface`,
c = phi omega, the fines volume fraction (P1), for `segregation` (omega = c/phi is derived). A field that
is not solved for is either imposed (a given UFL expression or Function, used by verification tests) or
absent (phi = 1, theta = theta_initial): the blocks see them through ctx.fields (physics/state.py)."""
from __future__ import annotations

import math
from typing import Dict, List, Optional

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from .. import fenicsx
from .. import frames
from .. import stages
from . import flow
from .block import Block
from .context import Context, Scales, TimeDerivative
from .flow import Flow
from .fluidity import Fluidity
from .interface import Interface, top_outflow
from .segregation import Segregation
from .state import Field, Fields
from .temperature import Temperature
from .mixture import Mixture
from .operators import Operators
from .feed import FeedSource, fill_volume
from .outlet import imposed_outlet, mean_cylinder_velocity, outflow_velocity, volume_depth

# Every equation block, in the order of the mixed space; a case switches each on by physics.<name>
BLOCKS: List[Block] = [Flow(), Temperature(), Fluidity(), Interface(), Segregation()]


def scene_scales(case, outline) -> Scales:
    xmin, ymin, xmax, ymax = outline.bounds()
    g = case.physics.gravity
    if case.is_tumbler:
        length = max(abs(xmin), abs(xmax), abs(ymin), abs(ymax))
        flow_velocity = 2 * abs(case.operation.rotation_speed) * length
    else:
        length = xmax - xmin if not outline.axisymmetric else 2 * xmax
        flow_velocity = mean_cylinder_velocity(case, outline)
    return Scales(length=length, velocity=math.sqrt(g * length), density=case.material.density,
                  gravity=g, flow_velocity=flow_velocity)


class Model:
    """The discrete problem: space W, states w (new), w_n, w_nm1, residual F and Jacobian J, bcs."""

    def __init__(self, case, scene, imposed: Optional[Dict[str, object]] = None, extra=None):
        """imposed: fields given instead of solved for (name -> UFL expression or Function, or a tuple
        (now, previous, older) of them); extra: a callable
        ctx -> form added to the residual (manufactured sources in verification)."""
        self.case, self.scene = case, scene
        mesh = scene.mesh
        self.mesh = mesh
        imposed = dict(imposed or {})
        # the case's blocks, but for those whose fields are all imposed
        self.blocks = [b for b in BLOCKS if case.physics[b.name] and not all(f.name in imposed for f in b.fields)]
        specs = [f for b in self.blocks for f in b.field_specs(case)]
        self.fields = [f.name for f in specs]
        self.W = fenicsx.function_space(mesh, fenicsx.mixed([f.element(mesh) for f in specs]))
        self.w, self.w_n, self.w_nm1 = (fem.Function(self.W, name=n) for n in ("w", "w_n", "w_nm1"))
        self.index = {f: i for i, f in enumerate(self.fields)}

        ops = Operators(mesh, scene.outline.axisymmetric)
        tdim = mesh.topology.dim
        num_cells = mesh.topology.index_map(tdim).size_local
        local_h = fenicsx.cell_sizes(mesh, np.arange(num_cells, dtype=np.int32)) if num_cells else [np.inf]
        h_min = mesh.comm.allreduce(float(np.min(local_h)), op=MPI.MIN)
        self.time = fem.Constant(mesh, PETSc.ScalarType(0.0))
        self.gravity = fem.Constant(mesh, np.array([0.0, -case.physics.gravity], dtype=PETSc.ScalarType))
        ctx = Context(case=case, mesh=mesh, facet_tags=scene.facet_tags, ops=ops,
                      scales=scene_scales(case, scene.outline), ddt=TimeDerivative(mesh), time=self.time,
                      gravity=self.gravity, quadrature_degree=case.solver.quadrature_degree,
                      h=ufl.CellDiameter(mesh), h_min=h_min)
        self.ctx = ctx
        self.w_iterate = fem.Function(self.W, name="w_iterate")      # w at the current Newton iterate
        ctx.linearisation_point[self.w] = self.w_iterate
        ctx.last_state[self.w] = self.w_n                              # the last accepted step
        if len(self.fields) == 1:
            now, prev, older, tests = [self.w], [self.w_n], [self.w_nm1], [ufl.TestFunction(self.W)]
        else:
            now, prev, older = ufl.split(self.w), ufl.split(self.w_n), ufl.split(self.w_nm1)
            tests = ufl.TestFunctions(self.W)
        ctx.fields = Fields()
        for f, a, b, c, t in zip(self.fields, now, prev, older, tests):
            ctx.fields.set(f, Field(a, b, c, t))
        for f, value in imposed.items():
            # a value, or (now, previous, older) when the imposed field has a history (split coupling)
            ctx.fields.set(f, Field(*value) if isinstance(value, tuple) else Field(value, value, value))
        self._collapsed = {f: fenicsx.collapse(self.W.sub(i)) if len(self.fields) > 1 else (self.W, None)
                           for f, i in self.index.items()}
        self._dofs = {}
        for f, (V, dof_map) in self._collapsed.items():
            index = (np.arange((V.dofmap.index_map.size_local + V.dofmap.index_map.num_ghosts) * V.dofmap.index_map_bs)
                     if dof_map is None else np.asarray(dof_map))
            index.setflags(write=False)
            self._dofs[f] = index
        self.mixture = Mixture(ctx)
        self.schedule = stages.schedule(case, fill_volume(case, scene.outline))
        if self.schedule.feeds:
            ctx.feed = FeedSource(ctx, case, scene.outline, self._phi_space())  # placed before each step

        F = 0
        self.bcs = []
        for block in self.blocks:
            F += block.residual(ctx, self.mixture)
            self.bcs += block.dirichlet_conditions(ctx, self.W, self.index)
        if extra is not None:
            F += extra(ctx)
        self.F = F
        self._forms = {}          # the scalar forms _scalar compiled
        self.time_hooks = list(ctx.time_hooks)   # callables t -> None, run by set_time (time-dependent data)
        self._stage_bcs = flow.stage_conditions(ctx, self.W, self.index["u"]) \
            if "u" in self.index and self.schedule.names != ["discharge"] else {}
        if ctx.feed is not None or self._stage_bcs:
            self.time_hooks.append(self.set_stage)
        if ctx.outlet_velocity is not None:
            n = ufl.FacetNormal(mesh)
            self.time_hooks.append(imposed_outlet(
                ctx, case, scene.outline, self.schedule.start("discharge"),
                lambda u: self._scalar("imposed outlet flux", u, lambda v: ufl.dot(v, n) * ops.volume_weight
                                       * ctx.ds("outlet")) * volume_depth(case, scene.outline)))
        self.J = ufl.derivative(F, self.w, ufl.TrialFunction(self.W))
        # only a damped viscosity derivative (Mixture.damped_derivative) puts the iterate's copy in the forms
        self._iterate_used = any(c is self.w_iterate for c in ufl.algorithms.extract_coefficients(F))

    # -- access to the fields of a state ------------------------------------------------------------
    def field_scales(self) -> Dict[str, float]:
        """The scale of each field's values (Newton's update criterion, the step's error estimate)."""
        return {f: s for b in self.blocks for f, s in b.value_scales(self.ctx).items()}

    def space(self, field: str):
        return self._collapsed[field][0]

    def dofs(self, field: str) -> np.ndarray:
        """Indices of `field`'s dofs in the local (owned + ghost) array of a state (read-only)."""
        return self._dofs[field]

    def owned_dofs(self, field: str) -> np.ndarray:
        """The indices of dofs(field) that this rank owns (its entries of a PETSc vector's local array)."""
        n_owned = self.W.dofmap.index_map.size_local * self.W.dofmap.index_map_bs
        return self._dofs[field][self._dofs[field] < n_owned]

    def extract(self, field: str, state: Optional[fem.Function] = None) -> fem.Function:
        state = self.w_n if state is None else state
        V = self.space(field)
        f = fem.Function(V, name=field)
        f.x.array[:] = state.x.array[self.dofs(field)]
        return f

    def assign(self, field: str, values, state: fem.Function) -> None:
        """Set `field` in `state` from a callable (interpolated) or a Function on the collapsed space."""
        V = self.space(field)
        f = values if isinstance(values, fem.Function) else fem.Function(V)
        if not isinstance(values, fem.Function):
            f.interpolate(values)
        state.x.array[self.dofs(field)] = f.x.array

    # -- initial state ------------------------------------------------------------------------------
    def initial_state(self) -> None:
        """Each block's initial values (at rest, hydrostatic p below the fill, theta_0, phi from the fill level,
        omega_0), at every time level."""
        # a silo filled by its fill stage starts empty (all air): the level below everything
        level = -math.inf if self.schedule.feeds else self.scene.outline.fill_level
        values = {}
        for block in self.blocks:
            values.update(block.initial_values(self.case, level, self.fields))
        for f in self.fields:
            self.assign(f, values[f], self.w_n)
        self.w_n.x.scatter_forward()
        self.w_nm1.x.array[:] = self.w_n.x.array
        self.w.x.array[:] = self.w_n.x.array

    def set_stage(self, t: float) -> None:
        """The stage's conditions at time t (stages.py): the feed placed on the heap (its rate 0 outside the
        fill); a free orifice's gate until the discharge."""
        if self.ctx.feed is not None:
            if self.schedule.feeding(t):
                self.ctx.feed.place(*self._previous_phi())
            else:
                self.ctx.feed.stop()          # nothing to place: no scan of phi in every later step
        bc = self._stage_bcs.get("gate")
        if bc is not None:
            present = any(b is bc for b in self.bcs)
            if not self.schedule.outlet_open(t) and not present:
                self.bcs.append(bc)
            elif self.schedule.outlet_open(t) and present:
                self.bcs[:] = [b for b in self.bcs if b is not bc]

    def _phi_space(self):
        """phi's space: this model's collapsed subspace, or the imposed phi's (the split coupling's fines model
        is given the flow model's phi)."""
        return self.space("phi") if "phi" in self.index else self.ctx.fields.phi.prev.function_space

    def _previous_phi(self):
        """(values, coordinates) of phi at the last accepted state, on _phi_space's dofs."""
        if not hasattr(self, "_phi_coords"):        # the mesh does not move: tabulated once
            self._phi_coords = self._phi_space().tabulate_dof_coordinates()
        values = self.w_n.x.array[self.dofs("phi")] if "phi" in self.index else self.ctx.fields.phi.prev.x.array
        return values, self._phi_coords

    def at_iterate(self) -> None:
        """Record the Newton iterate w (the solver calls this whenever it sets w): w_iterate = w, where the
        forms use it."""
        if self._iterate_used:
            self.w_iterate.x.array[:] = self.w.x.array

    def set_time(self, t: float) -> None:
        """Time-dependent data at the new time level t: rotating gravity (eq. 3.8-3.9)."""
        self.time.value = t
        if self.case.is_tumbler:
            self.gravity.value[:] = frames.gravity_vector(t, frames.solved_rotation_speed(self.case),
                                                          self.case.physics.gravity)
        for hook in self.time_hooks:      # after gravity: imposed data may override it
            hook(t)

    def _scalar(self, kind: str, expr, build) -> float:
        """The reduced value of the scalar form build(expr), compiled once per (kind, expr): the run asks
        for the same few integrals every step (a compile lookup cost ~3 ms each)."""
        key = (kind, float(expr)) if isinstance(expr, (int, float)) else (kind, id(expr))
        cached = self._forms.get(key)
        if cached is None or (not isinstance(expr, (int, float)) and cached[0] is not expr):
            cached = (expr, fem.form(build(expr)))
            self._forms[key] = cached
        return self.mesh.comm.allreduce(fem.assemble_scalar(cached[1]), op=MPI.SUM)

    def outlet_flux(self, expr) -> float:
        """int expr u.n over the outlet (2 pi r weight when axisymmetric), reduced over ranks; u.n the
        transport's outflow velocity (what enters a free orifice carries no grains)."""
        return self._scalar("outlet", expr, lambda e: e * outflow_velocity(self.ctx) * self.ctx.ops.volume_weight
                            * self.ctx.ds("outlet"))

    def top_flux(self, expr) -> float:
        """int expr u.n over the open top where it flows out (interface.top_outflow), 0 without a top."""
        if not self.ctx.has_boundary("top"):
            return 0.0
        return self._scalar("top", expr, lambda e: e * top_outflow(self.ctx, self.mixture)
                            * self.ctx.ops.volume_weight * self.ctx.ds("top"))

    def integral(self, expr) -> float:
        """int expr dV over the domain (2 pi r weight when axisymmetric), reduced over ranks."""
        return self._scalar("volume", expr, lambda e: e * self.ctx.ops.volume_weight * self.ctx.dx)
