"""Conservative level set with built-in reinitialisation (L1, Olsson & Kreiss 2005):
    dphi/dt + div(u phi) = gamma_r div(eps grad phi - phi (1 - phi) n),   n = grad phi / |grad phi|,
with n taken from the last accepted step (so the step stays a smooth nonlinear problem). Zero flux at
walls; at an outlet and where air leaves through the open top the flux is phi u.n; air enters the top
with phi = 0. A fill stage's feed is a source S of granular volume (physics/feed.py). phi = 1 is granular,
0 air."""
from __future__ import annotations

import numpy as np
import ufl

from ..closures import rheology
from .block import Block, FieldSpec
from .flow import transport_velocity
from .outlet import outflow_velocity

# phi (1 - phi) below this counts as a pure phase in the escape flux's mixing measure m.
MIXED_FLOOR = 1e-3


def thickness(case) -> float:
    """eps_phi (the resolved case sets half the bulk element size where the file leaves it null)."""
    return case.physics.interface_params.thickness


def fall_speed(case) -> float:
    """sqrt(g d): a grain's fall over its own size."""
    return (case.physics.gravity * case.material.diameter) ** 0.5


def reinit_speed(ctx) -> float:
    """gamma_r: the case's, or the scene's own speed (tumbler rim 2|omega|R, silo mean discharge velocity)
    but at least reinit_speed_min; a scene without one, a tumbler at rest, takes the grains' fall speed
    sqrt(g d). As gamma_r -> 0 L1 keeps no profile against the spurious currents at the surface (a drum at
    rest failed at 1.3-3 s with 1e-4 and 1e-3 m/s, and reached phi -0.22 and 1.10 at the floor)."""
    params = ctx.case.physics.interface_params
    if params.reinit_speed is not None:
        return params.reinit_speed
    if ctx.scales.flow_velocity == 0:
        return fall_speed(ctx.case)
    return max(ctx.scales.flow_velocity, params.reinit_speed_min)


def escape_speed(ctx) -> float:
    v = ctx.case.physics.interface_params.escape_speed
    return v if v is not None else fall_speed(ctx.case)


def last_normal(ctx):
    """n = grad phi_n / sqrt(|grad phi_n|^2 + (delta/eps)^2), phi_n the last accepted step."""
    eps = ctx.const(thickness(ctx.case))
    delta = ctx.const(ctx.case.physics.interface_params.normal_regularisation)
    grad_n = ufl.grad(ctx.fields.phi.prev)
    return grad_n / ufl.sqrt(ufl.dot(grad_n, grad_n) + (delta / eps) ** 2)


def escape_flux(ctx):
    """J_e = v_e m phi (1 - phi) g_hat (L1e): the drift (Kynch) flux of grains falling through air, air
    rising out, acting only as far as the phases are mixed more than a resolved interface explains,
        m = max(0, 1 - eps |grad phi_n| / (phi_n (1 - phi_n) + MIXED_FLOOR)),  phi_n the last accepted step.
    Across L1's equilibrium profile eps |grad phi| = phi (1 - phi), so m ~ 0: a resolved surface's band
    is not a mixture and is left (nearly: test_air_escape) where it is. In air films thinner than that profile
    (the air a moving contact line entrains) and in a phi ~ 1/2 mush, m -> 1 and they drain: a continuum
    bed at eta ~ 1e5 Pa s otherwise holds such air for ever, where real grains fall into the void at
    ~ sqrt(g d). The fines drift with the grains, omega J_e (it vanishes in the air, where c/phi is
    noise). Zero normal flux at walls (natural): int phi is unchanged."""
    phi = ctx.fields.phi.now
    v = escape_speed(ctx)
    if v == 0.0:
        return 0.0 * ctx.gravity
    phi_n = rheology.clamp01(ctx.fields.phi.prev)
    grad_n = ufl.grad(phi_n)
    eps = ctx.const(thickness(ctx.case))
    m = ufl.max_value(1 - eps * ufl.sqrt(ufl.dot(grad_n, grad_n)) / (phi_n * (1 - phi_n) + MIXED_FLOOR), 0.0)
    return ctx.const(v) * m * phi * (1 - phi) * ctx.down


def reinitialisation_flux(ctx, q=None):
    """F(q) = -gamma_r (eps grad q - q (1 - phi) n), n from the last accepted step. For q = phi it is L1's
    flux, dphi/dt + div(u phi + F(phi)) = 0; for the fines volume fraction q = c = omega phi it equals
    omega F(phi) at uniform omega, so the fines follow the interface, and it is linear in c."""
    phi = ctx.fields.phi.now
    q = phi if q is None else q
    eps = ctx.const(thickness(ctx.case))
    gamma = ctx.const(reinit_speed(ctx))
    return -gamma * (eps * ufl.grad(q) - q * (1 - phi) * last_normal(ctx))


def top_outflow(ctx, mix):
    """The transport's outflow speed through an open top, max(u.n, 0): what leaves carries phi, inflow
    (air drawn in as the bed sinks) carries phi = 0."""
    return ufl.max_value(ufl.dot(transport_velocity(ctx, mix), ufl.FacetNormal(ctx.mesh)), 0.0)


def residual(ctx, mix):
    phi, s = ctx.fields.phi.now, ctx.fields.phi.test
    u = transport_velocity(ctx, mix)
    w = ctx.ops.weight
    F = (ctx.ddt(phi, ctx.fields.phi.prev, ctx.fields.phi.older) * s
         - ufl.dot(u * phi + reinitialisation_flux(ctx) + escape_flux(ctx), ufl.grad(s))) * w * ctx.dx  # (L1, L1e)
    if ctx.has_boundary("outlet"):
        F += phi * outflow_velocity(ctx) * s * w * ctx.ds("outlet")
    if ctx.has_boundary("top"):
        F += phi * top_outflow(ctx, mix) * s * w * ctx.ds("top")
    if ctx.feed is not None:               # the fill stage's feed: granular volume created at the rate S
        F -= ctx.feed.rate * s * w * ctx.dx                                                   # (L1f)
    return (ctx.scales.length / ctx.scales.velocity) * F


def initial_profile(level: float, eps: float):
    """phi_0 = 1 / (1 + exp((y - level)/eps)): the equilibrium profile of L1 across a flat surface."""
    def profile(x):
        return 1.0 / (1.0 + np.exp(np.clip((x[1] - level) / eps, -200, 200)))
    return profile


class Interface(Block):
    """The level set phi (P1): the granular phase's indicator, its free surface at phi = 1/2."""

    name = "interface"
    fields = (FieldSpec("phi"),)

    residual = staticmethod(residual)

    def value_scales(self, ctx):
        return {"phi": 1.0}

    def initial_values(self, case, level, solved):
        return {"phi": initial_profile(level, thickness(case))}
