"""artoni_theta: the thesis's law, eta_g = eta0 rho_g d^2 exp(theta*/theta) with the granular temperature
theta of its own equation (T1), capped smoothly at eta_max and bounded below by eta_min (R1)."""
from __future__ import annotations

from ..closures import rheology
from . import RheologyLaw, register


class ArtoniTheta(RheologyLaw):
    name = "artoni_theta"
    description = "eta_g(theta) with the granular temperature T1 (the thesis's model, R1)"
    source = "thesis ch. 2"
    block = "temperature"
    needs_pressure = False
    pressure_band = False
    defaults = {"eta_min": 1.0, "eta_max": 1.0e5}

    def viscosity(self, mix):
        return rheology.granular_viscosity(mix.theta, mix.diameter, mix.rho_g, mix.eta0, mix.theta_star,
                                          mix.eta_max, mix.theta_min, mix.eta_min)              # (R1)

    def repose_friction(self, case) -> float:
        return case.material.friction


register(ArtoniTheta())
