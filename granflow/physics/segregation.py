"""Fines transport (S1, S2) in conservative form:
    d omega/dt + div(u omega + J_s) = div(D_omega grad omega),   J_s = phi omega v_s(|gamma_dot|, omega) g_hat,
with v_s the named percolation law, g_hat = g/|g| (it rotates with gravity in tumblers), no
percolation into air (the phi weight), J_s.n = 0 and no diffusive flux on walls (natural), and
convective outflow omega u.n at an outlet. With the conservative form int omega is conserved exactly in
a closed domain and changes only by the outlet flux in a silo."""
from __future__ import annotations

import ufl

from ..closures.percolation import percolation_velocity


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
    F = (ctx.ddt(omega, ctx.prev["omega"], ctx.older["omega"]) * s
         - ufl.dot(u * omega + flux_s, ufl.grad(s))
         + D * ufl.dot(ufl.grad(omega), ufl.grad(s))) * w * ctx.dx                       # (S1)
    if ctx.has_boundary("outlet"):
        F += omega * ufl.dot(u, ufl.FacetNormal(ctx.mesh)) * s * w * ctx.ds("outlet")
    return (ctx.scales.length / ctx.scales.velocity) * F
