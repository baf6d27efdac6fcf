"""The granular fluidity g of the nonlocal fluidity law (Kamrin & Koval 2012; Henann & Kamrin 2013), F1:
    A^2 d^2 lap g = |mu - mu_s| (g - g_loc),   g_loc = sqrt(p+/(rho_p d^2)) (mu - mu_s)+ / (b mu),
with mu = eta_g |gamma_dot| / p+ the local stress ratio, b = (mu_2 - mu_s)/I_0 (the slope of mu(I) at
I = 0, so the local limit g = g_loc is the linearised mu(I) law), and eta_g = p+/g (closures.fluidity). The
cooperativity length xi = A d/sqrt(|mu - mu_s|) spreads flow into regions below yield (creep, wall-
distance effects). Solved as a steady constraint inside each step (quasi-static g), with zero flux at
every boundary (natural). |mu - mu_s| and (.)+ are smoothed over physics.rheology.yield_smoothing. The
reaction term carries the phase weight: in the air only the diffusion acts, so g there is the harmonic
extension of the bed's and the free surface is close to the papers' zero-flux surface (docs/calibration.md
has the measurement behind this choice). The reaction term is mass-lumped (vertex quadrature,
physics.rheology.fluidity_mass), g and g_loc alike: with the P1 Laplacian an M-matrix the discrete g then stays
>= 0 as the exact one does (with the consistent mass it undershot to -0.45 in the ADC's band, where
xi << h, and Newton failed at 0.035 s; lumping g alone left the air's vertices a source without its sink
at the interface, and the filled silo's fill failed at 0.043 s). The price is accuracy where g_loc is not
smooth: order 1.5 instead of 2 on the chute, whose g_loc ~ sqrt(h - y) (tests/test_fluidity.py)."""
from __future__ import annotations

import numpy as np
import ufl

from ..closures import fluidity as closure
from .block import Block, FieldSpec


def residual(ctx, mix):
    g, s = ctx.fields.fluidity.now, ctx.fields.fluidity.test
    rh = ctx.case.physics.rheology
    A = ctx.const(rh.nonlocal_amplitude)
    mu = mix.stress_ratio
    g_loc = closure.local_fluidity(mu, mix.p_plus, mix.diameter, mix.particle_density, rh, ctx.const)
    w = ctx.ops.weight
    rate = mix.phi * closure.smooth_abs(mu - ctx.const(rh.mu_s), ctx.const(rh.yield_smoothing))
    reaction = ctx.dx_lumped if rh.fluidity_mass == "lumped" else ctx.dx
    F = ((A * mix.diameter) ** 2 * ufl.dot(ufl.grad(g), ufl.grad(s)) * w * ctx.dx
         + rate * (g - g_loc) * s * w * reaction)                                                     # (F1)
    sc = ctx.scales
    return (1.0 / (ctx.case.physics.rheology.mu_s * sc.velocity / sc.length)) * F


class Fluidity(Block):
    """The granular fluidity g (P1) of the nonlocal fluidity law."""

    name = "fluidity"
    fields = (FieldSpec("fluidity"),)

    residual = staticmethod(residual)

    def value_scales(self, ctx):
        return {"fluidity": ctx.scales.velocity / ctx.scales.length}

    def initial_values(self, case, level, solved):
        return {"fluidity": lambda x: np.zeros(x.shape[1])}            # at rest
