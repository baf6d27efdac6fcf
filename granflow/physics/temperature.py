"""Granular temperature (T1):
    c_theta (3/2) rho (dtheta/dt + u.grad theta) = 2 eta D:D + div(k' grad theta) - mu p+ |gamma_dot|.

c_theta (`physics.rheology.theta_inertia`, 1 in model.md) scales the fluctuation energy's storage and
transport, i.e. the theta relaxation time c_theta (3/2) rho theta/(mu p |gamma_dot|); docs/model.md (T1c).

The dissipation is written mu p+ |gamma_dot| theta/theta_n (linearly implicit in theta) and, with the
theta mass, lumped at the vertices: a sink proportional to theta cannot drive theta negative
(docs/solver-notes.md). Walls and the open top are insulated (natural condition)."""
from __future__ import annotations

import numpy as np
import ufl

from .block import Block, FieldSpec
from .operators import regularised_speed, streamline_diffusion


def residual(ctx, mix):
    ops = ctx.ops
    theta, s = ctx.fields.theta.now, ctx.fields.theta.test
    theta_n = ctx.fields.theta.prev
    u = ctx.fields.u.now
    w = ops.weight
    rho = mix.rho
    theta_ref = ufl.max_value(theta_n, mix.theta_min)
    capacity = ctx.const(ctx.case.physics.rheology.theta_inertia) * 1.5 * rho      # c_theta (3/2) rho (T1c)
    storage = capacity * ctx.ddt(theta, theta_n, ctx.fields.theta.older) * s * w * ctx.dx_lumped
    transport = capacity * ufl.dot(u, ufl.grad(theta)) * s * w * ctx.dx
    conduction = mix.conductivity * ufl.dot(ufl.grad(theta), ufl.grad(s)) * w * ctx.dx
    # Streamline upwinding of the transport, scaled by xi = Pe/sqrt(9 + Pe^2) of the cell Peclet number
    # Pe = c_theta (3/2) rho |u| h / 2k': full upwinding in the layer (Pe ~ 500), O(h^2) where conduction resolves.
    advection = capacity * regularised_speed(ctx, u) * ctx.h
    xi = advection / ufl.sqrt(advection ** 2 + (6 * mix.conductivity) ** 2)
    c_up = ctx.const(ctx.case.physics.rheology.theta_upwind_factor)
    upwind = (c_up * xi * capacity * ufl.dot(ufl.dot(streamline_diffusion(ctx, u), ufl.grad(theta)), ufl.grad(s))
              * w * ctx.dx)
    production = 2 * mix.eta * ufl.inner(mix.D, mix.D) * s * w * ctx.dx
    dissipation = mix.mu * mix.p_plus * mix.shear * theta / theta_ref * s * w * ctx.dx_lumped
    F = storage + transport + upwind + conduction - production + dissipation                  # (T1)
    sc = ctx.scales
    return (1.0 / (ctx.case.material.friction * sc.density * sc.gravity * sc.velocity)) * F


class Temperature(Block):
    """The granular temperature theta (P1) of the thesis's law (artoni_theta)."""

    name = "temperature"
    fields = (FieldSpec("theta"),)

    residual = staticmethod(residual)

    def value_scales(self, ctx):
        return {"theta": ctx.case.material.theta_star}

    def initial_values(self, case, level, solved):
        theta0 = case.physics.rheology.theta_initial
        return {"theta": lambda x: np.full(x.shape[1], theta0)}
