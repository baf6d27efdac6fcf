"""constant_friction: a rigid-plastic material of constant friction, eta_g = mu_s p+/|gamma_dot| capped
smoothly at eta_max (R3): the I -> 0 limit of the mu(I) law (Jop, Forterre & Pouliquen 2006), a
Drucker-Prager yield criterion with no rate dependence. It has no parameter of its own: mu_s is the yield
friction of the mu(I) constants; the bounds eta_min and eta_max are those of the mu(I) law."""
from __future__ import annotations

from . import RheologyLaw, register


class ConstantFriction(RheologyLaw):
    name = "constant_friction"
    description = "eta_g = mu_s p/|gamma_dot|, constant friction (R3), mu(I)'s I -> 0 limit"
    source = "Jop, Forterre & Pouliquen 2006 (the I -> 0 limit of mu(I))"
    defaults = {"eta_min": 0.03, "eta_max": 1.0e4}
    nitsche_viscosity = "mixture"      # as mu_I: its eta_g is the cap in the air

    def viscosity(self, mix):
        mu_s = mix.ctx.const(mix.ctx.case.physics.rheology.mu_s)
        eta = 1.0 / (1.0 / mix.eta_max + mix.shear / (mu_s * mix.p_plus))                  # (R3)
        return mix.eta_min + mix.damped_derivative(eta)


register(ConstantFriction())
