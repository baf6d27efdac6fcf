"""mu_I: the local mu(I) law of Jop, Forterre & Pouliquen (2006) with Barker & Gray's (2017) partial
regularisation, eta_g = mu(I) p+/|gamma_dot| capped at eta_max (R2; closures/mu_of_I.py)."""
from __future__ import annotations

from ..closures import mu_of_I
from ..param import F, S
from . import RheologyLaw, register

REGULARISATIONS = ("barker_gray", "none")


class MuOfI(RheologyLaw):
    name = "mu_I"
    description = "the local mu(I) law (R2) with no temperature field"
    source = "Jop, Forterre & Pouliquen 2006; Barker & Gray 2017"
    defaults = {"eta_min": 0.03, "eta_max": 1.0e4}
    # its eta_g is the cap in the air (a small shear rate): as the walls' penalty that stalled Newton
    nitsche_viscosity = "mixture"
    params = {
        "mu_infinity": F(0.0, "-", "mu_I: coefficient of the I^2 term of Barker & Gray's extended curve "
                         "(mu_s I_0 + mu_2 I + mu_inf I^2)/(I_0 + I); 0 = Jop et al.'s law", ge=0,
                         source="Barker & Gray (2017) eq. 6.2 (they use 0.05 for well-posedness at high I)"),
        "regularisation": S("barker_gray", "mu_I: below the well-posed range (I < I_1) mu(I) = sqrt(alpha/ln(A/I)) "
                            "(barker_gray: no yield, exponentially slow creep below mu_s) or the unregularised law "
                            "(none: a yield stress held by the eta_max cap)", choices=REGULARISATIONS,
                            source="Barker & Gray (2017), eqs 6.3-6.4"),
        "regularisation_alpha": F(1.9, "-", "mu_I: alpha of the partial regularisation", gt=0,
                                  source="Barker & Gray (2017)"),
    }

    def check(self, case, fail) -> None:
        rh = case.physics.rheology
        if not rh.mu_s < rh.mu_2:
            fail("physics.rheology.mu_2", f"must exceed physics.rheology.mu_s ({rh.mu_s:g}): mu(I) rises from mu_s "
                 "to mu_2")
        if rh.regularisation == "barker_gray":
            try:
                mu_of_I.regularisation_constants(rh.mu_s, rh.mu_2, rh.I_0, rh.mu_infinity, rh.regularisation_alpha)
            except ValueError as exc:
                fail("physics.rheology.regularisation", f"{exc}; use regularisation: none")

    def viscosity(self, mix):
        rh = mix.ctx.case.physics.rheology
        eta = mu_of_I.viscosity(mix.shear, mix.p_plus, mix.diameter, mix.particle_density, rh, mix.eta_max)  # (R2)
        return mix.eta_min + mix.damped_derivative(eta)


register(MuOfI())
