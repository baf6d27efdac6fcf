"""rate: the outlet velocity of an imposed volumetric rate, operation.outlet_rate (the thesis's silos, 5.2:
a regime's default for the silo families; a user geometry states it)."""
from __future__ import annotations

from . import OutletMode, register


class ImposedRate(OutletMode):
    name = "rate"
    description = "the outlet velocity of an imposed rate, operation.outlet_rate"
    rate_given = True

    def rate(self, case, outline) -> float:
        return case.operation.outlet_rate

    def check(self, case, outline, fail) -> None:
        if case.operation.outlet_rate is None:
            fail("operation.outlet_rate", "required for a user geometry with operation.outlet_mode rate (the "
                 "default rates belong to the silo families' outlets), a number > 0 (m^3/s); or outlet_mode: "
                 "free or beverloo")


register(ImposedRate())
