"""Mass and momentum (M1, M2) with Navier slip on walls (Nitsche), rotating-frame forces for tumblers,
and the silo boundaries (plug-flow outlet, traction-free open top, symmetry axis)."""
from __future__ import annotations

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from .. import fenicsx

from .. import frames, outlet_modes
from ..geometry.shapes import BOUNDARY_IDS
from .block import Block, FieldSpec
from .operators import regularised_speed


def residual(ctx, mix):
    """The momentum and continuity residuals, each made dimensionless by its scale."""
    case, ops = ctx.case, ctx.ops
    u, p = ctx.fields.u.now, ctx.fields.p.now
    v, q = ctx.fields.u.test, ctx.fields.p.test
    w, dx = ops.weight, ctx.dx
    rho = mix.rho

    sigma = mix.stress(u, p)
    acceleration = ctx.ddt(u, ctx.fields.u.prev, ctx.fields.u.older) + ufl.grad(u) * u
    # Buoyant weight: p is the pressure above the air's hydrostatic pressure, so air at rest carries
    # no load (and the air pressure relief below cannot make it fall).
    body = (rho - mix.rho_a) * ctx.gravity
    if case.is_tumbler:             # the solved frame's own rotation: 0 in the lab frame, which is inertial
        omega_z = ctx.const(frames.tumbler_rotation(frames.solved_rotation_speed(case)))
        if case.physics.coriolis:
            body += frames.coriolis_force(rho, omega_z, u)
        if case.physics.centrifugal:
            body += frames.centrifugal_force(rho, omega_z, ops.x)
    F_momentum = (rho * ufl.dot(acceleration, v) + ufl.inner(sigma, ops.strain(v))
                  - ufl.dot(body, v)) * w * dx                                        # (M2)
    F_momentum += wall_slip(ctx, mix, u, p, v, q)
    if case.material.side_wall_friction is not None:
        F_momentum += ufl.dot(side_wall_friction(ctx, mix, u), v) * w * dx                 # (M2w)

    F_mass = -q * ops.div(u) * w * dx                                                 # (M1)
    if case.solver.flow_element == "equal_order":
        # (M1s) the subscale velocity u' = -tau (grad p - Pi grad p_n) carries volume too: div(u + u') = 0
        F_mass += ufl.dot(subscale_velocity(ctx, mix), ufl.grad(q)) * w * dx
    if case.is_tumbler and ctx.fields.phi is not None:
        # Closed tumbler: pure air (phi < phi_r) relieves pressure, p = -zeta_a div u, so p stays at the
        # gauge zero in the air and its level is fixed without a point that is always air. Mixture films
        # (phi >= phi_r) stay incompressible: relieved, a film at a wall lost its pressure, hence its
        # dissipation, and lubricated the bed into a runaway.
        zeta_a = ctx.const(case.material.air_bulk_viscosity)
        F_mass -= mix.air_relief / zeta_a * p * q * w * dx

    s = ctx.scales
    return (1.0 / (s.density * s.gravity)) * F_momentum + (s.length / s.velocity) * F_mass


class PressureGradientProjection:
    """xi = Pi(grad p_n): the last accepted pressure's gradient projected onto continuous P1 vectors (the
    lumped L2 projection, a weighted average of the cells' gradients at each vertex), updated by the
    model's time hook before each step. In equilibrium at a linear pressure (hydrostatics) grad p = xi: the
    stabilisation vanishes, and wherever the pressure is smooth it is O(h) (Codina & Blasco 1997)."""

    def __init__(self, ctx):
        mesh, w = ctx.mesh, ctx.ops.weight
        V = fenicsx.lagrange_space(mesh, 1, vector=True)
        self.xi = fem.Function(V, name="pressure_gradient_projection")
        psi = ufl.TestFunction(V)
        p_n = ctx.fields.p.prev
        self._load = fem.form(ufl.dot(ufl.grad(p_n), psi) * w * ctx.dx)
        self._mass = fem.form(ufl.dot(ufl.as_vector([1.0] * mesh.geometry.dim), psi) * w * ctx.dx)
        self._b, self._m = fenicsx.create_vector(self._load), fenicsx.create_vector(self._mass)
        self._assemble(self._m, self._mass)
        ctx.time_hooks.append(self.update)

    @staticmethod
    def _assemble(vec, form):
        with vec.localForm() as local:
            local.set(0.0)
        fenicsx.assemble_vector(vec, form)
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)

    def update(self, t: float) -> None:
        self._assemble(self._b, self._load)
        fenicsx.petsc_vec(self.xi).pointwiseDivide(self._b, self._m)
        self.xi.x.scatter_forward()


def pspg_parameter(ctx, mix):
    """tau = alpha [(2 rho_g/dt)^2 + (2 rho_g |u|/h)^2 + (4 eta/h^2)^2]^(-1/2) (Tezduyar 1992's with the
    granular density rho_g, and eta, |u| of the last accepted step: a coefficient of the step, so Newton's
    Jacobian does not differentiate it). With the mixture's density tau was 1e3 times the bed's in the air,
    and so was the subscale velocity there: it carried phi and c across the free surface (the funnel silo
    failed at 0.14 s with omega at -0.1)."""
    rho = mix.rho_g
    eta = ctx.at_last_step(mix.eta)
    speed = ctx.at_last_step(regularised_speed(ctx, ctx.fields.u.now))
    h, dt = ctx.h, ctx.ddt.dt
    alpha = ctx.const(ctx.case.solver.pspg_scale)
    return alpha / ufl.sqrt((2 * rho / dt) ** 2 + (2 * rho * speed / h) ** 2 + (4 * eta / h ** 2) ** 2)


def subscale_velocity(ctx, mix):
    """u' = -tau (grad p - Pi grad p_n) (M1s): the velocity the equal-order element's continuity adds to u.
    Built once per model (its projection and its expression), so the continuity and the transports (L1, S2)
    share one u'."""
    if ctx.subscale_velocity is None:
        xi = PressureGradientProjection(ctx).xi
        ctx.subscale_velocity = -pspg_parameter(ctx, mix) * (ufl.grad(ctx.fields.p.now) - xi)
    return ctx.subscale_velocity


def transport_velocity(ctx, mix):
    """The velocity that carries phi and c (L1, S2): u, plus the equal-order element's subscale velocity,
    so that a uniform phase stays uniform wherever the discrete continuity holds (div(u + u') = 0 against
    every P1 test function, as Taylor-Hood's div u = 0 is)."""
    u = ctx.fields.u.now
    if ctx.case.solver.flow_element != "equal_order" or ctx.fields.p is None:
        return u
    return u + subscale_velocity(ctx, mix)


def side_wall_friction(ctx, mix, u):
    """The friction of the front and back walls of a quasi-2D cell of depth W on the depth-averaged flow
    (Jop, Forterre & Pouliquen 2005): a force per volume mu_w p+ (2/W) u/|u| against the motion relative
    to the walls (in a tumbler's frame the walls turn with it, so relative to them is u), where granular.
    |u| is regularised by the slip speed u_s: below it the friction is a drag mu_w p+ (2/W) u/u_s."""
    mat = ctx.case.material
    mu_w = ctx.const(mat.side_wall_friction)
    depth = ctx.const(ctx.case.operation.planar_depth)
    u_s = ctx.const(mat.side_wall_slip_speed)
    direction = u / ufl.sqrt(ufl.dot(u, u) + u_s ** 2)
    return mix.phi * mu_w * mix.p_plus * (2.0 / depth) * direction


def wall_slip(ctx, mix, u, p, v, q):
    """Navier slip (u - u_w)_t = lambda du_t/dn with (u - u_w).n = 0 by symmetric Nitsche on `wall` facets,
    its penalty beta eta_p/h on the viscosity solver.nitsche_viscosity names (the granular one but for mu_I).

    The tangential traction is -(eta/lambda) (u - u_w)_t, so slip vanishes where granular (eta large) and
    the wall is free slip where only air touches it (eta -> eta_a). u_w is the wall's velocity in the solved
    frame (frames.wall_velocity): 0, or a lab-frame drum's Omega x x. On the mesh's polygon Omega x x.n is
    not 0 (it is linear along a chord of the circle, 0 at its midpoint, so no facet carries a net flux): the
    wall turns as the polygon would, and a rigidly turning bed satisfies the condition exactly.
    """
    case, ops = ctx.case, ctx.ops
    n2 = ufl.FacetNormal(ctx.mesh)
    n = ufl.as_vector([n2[0], n2[1], 0.0]) if ops.axisymmetric else n2
    ds = ctx.ds("wall")
    w = ops.weight

    slip = u - frames.wall_velocity(case, ops.x)            # the velocity relative to the wall
    un, vn = ufl.dot(slip, n2), ufl.dot(v, n2)
    ut, vt = slip - un * n2, v - vn * n2
    sigma_nn = ufl.dot(n, ufl.dot(mix.stress(u, p), n))
    tau_nn = ufl.dot(n, ufl.dot(mix.stress(v, q), n))
    slip_length = ctx.const(case.material.slip_ratio) * mix.diameter
    beta = ctx.const(case.solver.nitsche_penalty)
    # (M2n) the penalty holds u.n = 0 with the granular viscosity wherever the wall is (the default but for
    # mu_I): the mixture's is the air's where air touches the wall, and let air through it
    eta_penalty = mix.eta_g if case.solver.nitsche_viscosity == "granular" else mix.eta
    return (-sigma_nn * vn - tau_nn * un + beta * eta_penalty / ctx.h * un * vn
            + mix.eta / slip_length * ufl.dot(ut, vt)) * w * ds


def dirichlet_conditions(ctx, W, flow_index: int):
    """Strong conditions: plug-flow outlet velocity (silos with an imposed or Beverloo rate; a free
    orifice is traction free, sigma.n = 0, its natural condition) and u_r = 0 on the symmetry axis."""
    case = ctx.case
    bcs = []
    fdim = ctx.mesh.topology.dim - 1
    Wu = W.sub(flow_index)
    if ctx.has_boundary("axis"):
        facets = ctx.facet_tags.indices[ctx.facet_tags.values == BOUNDARY_IDS["axis"]]
        dofs = fem.locate_dofs_topological(Wu.sub(0), fdim, facets)
        bcs.append(fem.dirichletbc(PETSc.ScalarType(0.0), dofs, Wu.sub(0)))
    if case.is_silo and ctx.has_boundary("outlet") and outlet_modes.of(case).imposed:
        facets = ctx.facet_tags.indices[ctx.facet_tags.values == BOUNDARY_IDS["outlet"]]
        Vu, _ = Wu.collapse()
        u_out = fem.Function(Vu)
        ctx.outlet_velocity = u_out
        dofs = fem.locate_dofs_topological((Wu, Vu), fdim, facets)
        bcs.append(fem.dirichletbc(u_out, dofs, Wu))
    return bcs


def stage_conditions(ctx, W, flow_index: int):
    """The strong conditions a stage switches (stages.py): {"gate": u = 0 on a traction-free orifice while
    it is closed (the fill and rest stages)}; the imposed outlets close by their own speed's scale. Each is in
    the model's conditions only while its stage is on."""
    case = ctx.case
    out = {}
    if not outlet_modes.of(case).imposed and case.operation.stages[0] != "discharge":
        fdim = ctx.mesh.topology.dim - 1
        Wu = W.sub(flow_index)
        Vu, _ = Wu.collapse()
        facets = ctx.facet_tags.indices[ctx.facet_tags.values == BOUNDARY_IDS["outlet"]]
        out["gate"] = fem.dirichletbc(fem.Function(Vu), fem.locate_dofs_topological((Wu, Vu), fdim, facets), Wu)
    return out


class Flow(Block):
    """Mass and momentum: u (P2 vector) and p (P1), Taylor-Hood; or both P1, stabilised by orthogonal
    subscales (solver.flow_element: equal_order, M1s)."""

    name = "flow"
    fields = (FieldSpec("u", degree=2, vector=True), FieldSpec("p"))

    def field_specs(self, case):
        if case.solver.flow_element == "equal_order":
            return (FieldSpec("u", degree=1, vector=True), FieldSpec("p"))
        return self.fields

    residual = staticmethod(residual)

    def dirichlet_conditions(self, ctx, W, index):
        return dirichlet_conditions(ctx, W, index["u"])

    def value_scales(self, ctx):
        sc = ctx.scales
        return {"u": sc.velocity, "p": sc.density * sc.gravity * sc.length}

    def initial_values(self, case, level, solved):
        """At rest in the tumbler (a lab-frame drum: turning with its wall, Omega x x), the pressure
        hydrostatic below the fill level."""
        rho, g = case.material.density, case.physics.gravity
        omega_z = frames.wall_rotation(case) if case.is_tumbler else 0.0          # at rest relative to the wall
        return {"u": lambda x: omega_z * np.vstack([-x[1], x[0]]),
                "p": lambda x: rho * g * np.maximum(level - x[1], 0.0)}
