"""nonlocal_fluidity: eta_g = p+/g with the granular fluidity g of the nonlocal PDE of Kamrin & Koval (2012)
and Henann & Kamrin (2013) (F1; the fluidity block, physics/fluidity.py; closures/fluidity.py)."""
from __future__ import annotations

from ..closures import fluidity
from ..param import F, S
from . import RheologyLaw, register

FLUIDITY_MASS = ("lumped", "consistent")


class NonlocalFluidity(RheologyLaw):
    name = "nonlocal_fluidity"
    description = "eta_g = p/g with the granular fluidity g of a nonlocal PDE (F1)"
    source = "Kamrin & Koval 2012; Henann & Kamrin 2013"
    block = "fluidity"
    defaults = {"eta_min": 0.03, "eta_max": 1.0e4}
    silo_interface_band = 2.0
    params = {
        "nonlocal_amplitude": F(0.48, "-", "nonlocal_fluidity: A of the cooperativity length "
                                "xi = A d/sqrt(|mu - mu_s|)", gt=0, source="Henann & Kamrin (2013), glass beads"),
        "fluidity_mass": S("lumped", "nonlocal_fluidity: how F1's reaction term |mu - mu_s| (g - g_loc) is "
                           "integrated: lumped (vertex quadrature: the discrete g stays >= 0, as the exact one) "
                           "or consistent (the full P1 mass, which undershoots where xi << h)",
                           choices=FLUIDITY_MASS,
                           source="measured: consistent failed the ADC at 0.035 s (g -0.45 in the band), lumped "
                                  "ran (docs/model.md, nonlocal_fluidity)"),
        "yield_smoothing": F(1.0e-2, "-", "nonlocal_fluidity: |mu - mu_s| and (mu - mu_s)+ of F1 are smoothed over "
                             "this width of the stress ratio (their kinks at yield stall Newton)", gt=0,
                             source="measured: 1e-3 stalled Newton on the thesis drum, 1e-2 ran "
                                    "(docs/calibration.md#physics-rheology-yield-smoothing)"),
    }

    def check(self, case, fail) -> None:
        rh = case.physics.rheology
        if not rh.mu_s < rh.mu_2:
            fail("physics.rheology.mu_2", f"must exceed physics.rheology.mu_s ({rh.mu_s:g}): the local fluidity's "
                 "slope b = (mu_2 - mu_s)/I_0 must be positive")

    def viscosity(self, mix):
        eta = fluidity.viscosity(mix.ctx.fields.fluidity.now, mix.p_plus, mix.shear_floor, mix.eta_max)  # (F1a)
        return mix.eta_min + mix.damped_derivative(eta)


register(NonlocalFluidity())
