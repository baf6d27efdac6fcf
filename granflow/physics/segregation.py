"""Fines transport (S1, S2) in conservative form:
    d omega/dt + div(u omega + J_s) - r omega div u = div(D_omega grad omega),
    J_s = phi omega v_s(|gamma_dot|, omega) g_hat,
with v_s the named percolation law, g_hat = g/|g| (it rotates with gravity in tumblers), no
percolation into air (the phi weight), J_s.n = 0 and no diffusive flux on walls (natural), convective
outflow omega u.n at an outlet. r is the air pressure-relief weight (1 in pure air, 0 wherever there is
granular material): the relieved air is compressible, and without the r term the conservative form
concentrated the (meaningless) omega of the air without bound. Where granular, the form is exactly
conservative: int omega changes only through the outlet and the pure-air region."""
from __future__ import annotations

import ufl

from ..closures.percolation import percolation_velocity

# |u| is regularised as sqrt(u.u + (SPEED_FLOOR U)^2), U the velocity scale, so u u/|u| is defined at rest.
SPEED_FLOOR = 1e-6


def residual(ctx, mix):
    case = ctx.case
    mat, seg = case.material, case.physics.segregation_params
    omega, s = ctx.now["omega"], ctx.tests["omega"]
    u = ctx.now["u"]
    w = ctx.ops.weight
    g_hat = ctx.gravity / ufl.sqrt(ufl.dot(ctx.gravity, ctx.gravity))
    v_s = percolation_velocity(seg.percolation.law, mix.shear, omega, mat.fine_diameter, mat.coarse_diameter,
                               case.physics.gravity, seg.percolation)
    flux_s = mix.phi * omega * v_s * g_hat                                              # (S2)
    D = ctx.const(seg.diffusivity)
    # Streamline-upwind diffusion c h (u u/|u| + v_s g g): along the two transport directions only, so
    # the pattern is not smeared crosswind; it keeps omega bounded at cell Peclet numbers >> 1.
    c_up = ctx.const(seg.upwind_factor)
    speed = ufl.sqrt(ufl.dot(u, u) + ctx.const((SPEED_FLOOR * ctx.scales.velocity) ** 2))
    D_upwind = c_up * ctx.h * (ufl.outer(u, u) / speed + mix.phi * v_s * ufl.outer(g_hat, g_hat))
    diffusive_flux = D * ufl.grad(omega) + ufl.dot(D_upwind, ufl.grad(omega))
    relief = mix.air_relief if mix.air_relief is not None else 0.0
    F = ((ctx.ddt(omega, ctx.prev["omega"], ctx.older["omega"]) - relief * omega * ctx.ops.div(u)) * s
         - ufl.dot(u * omega + flux_s, ufl.grad(s))
         + ufl.dot(diffusive_flux, ufl.grad(s))) * w * ctx.dx                            # (S1)
    if ctx.has_boundary("outlet"):
        F += omega * ufl.dot(u, ufl.FacetNormal(ctx.mesh)) * s * w * ctx.ds("outlet")
    return (ctx.scales.length / ctx.scales.velocity) * F
