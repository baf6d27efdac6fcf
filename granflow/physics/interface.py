"""Conservative level set with built-in reinitialisation (L1, Olsson & Kreiss 2005):
    dphi/dt + div(u phi) = gamma_r div(eps grad phi - phi (1 - phi) n),   n = grad phi / |grad phi|,
with n taken from the last accepted step (so the step stays a smooth nonlinear problem). Zero flux at
walls; at an outlet and where air leaves through the open top the flux is phi u.n; air enters the top
with phi = 0. phi = 1 is granular, 0 air."""
from __future__ import annotations

import numpy as np
import ufl


def thickness(case) -> float:
    """eps_phi: the case value, or half the bulk element size."""
    eps = case.physics.interface_params.thickness
    return eps if eps is not None else 0.5 * case.scene.mesh.size


def reinit_speed(ctx) -> float:
    gamma = ctx.case.physics.interface_params.reinit_speed
    return gamma if gamma is not None else ctx.scales.flow_velocity


def reinitialisation_flux(ctx, q=None):
    """F(q) = -gamma_r (eps grad q - q (1 - phi) n), n from the last accepted step. For q = phi it is L1's
    flux, dphi/dt + div(u phi + F(phi)) = 0; for the fines volume fraction q = c = omega phi it equals
    omega F(phi) at uniform omega, so the fines follow the interface, and it is linear in c."""
    phi = ctx.now["phi"]
    q = phi if q is None else q
    eps = ctx.const(thickness(ctx.case))
    gamma = ctx.const(reinit_speed(ctx))
    delta = ctx.const(ctx.case.physics.interface_params.normal_regularisation)
    grad_n = ufl.grad(ctx.prev["phi"])
    normal = grad_n / ufl.sqrt(ufl.dot(grad_n, grad_n) + (delta / eps) ** 2)
    return -gamma * (eps * ufl.grad(q) - q * (1 - phi) * normal)


def residual(ctx, mix):
    phi, s = ctx.now["phi"], ctx.tests["phi"]
    u = ctx.now["u"]
    w = ctx.ops.weight
    F = (ctx.ddt(phi, ctx.prev["phi"], ctx.older["phi"]) * s
         - ufl.dot(u * phi + reinitialisation_flux(ctx), ufl.grad(s))) * w * ctx.dx           # (L1)
    nf = ufl.FacetNormal(ctx.mesh)
    if ctx.has_boundary("outlet"):
        F += phi * ufl.dot(u, nf) * s * w * ctx.ds("outlet")
    if ctx.has_boundary("top"):
        F += phi * ufl.max_value(ufl.dot(u, nf), 0.0) * s * w * ctx.ds("top")   # inflow carries phi = 0
    return (ctx.scales.length / ctx.scales.velocity) * F


def initial_profile(level: float, eps: float):
    """phi_0 = 1 / (1 + exp((y - level)/eps)): the equilibrium profile of L1 across a flat surface."""
    def profile(x):
        return 1.0 / (1.0 + np.exp(np.clip((x[1] - level) / eps, -200, 200)))
    return profile
