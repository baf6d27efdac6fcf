"""free: an orifice open to the atmosphere, traction free (sigma.n = 0, the natural condition): the rate
emerges from the flow. What enters carries no grains (the transport's outflow is max(u.n, 0)); a gate
(u = 0) closes it during the fill and rest stages. Beverloo's rate is its estimate, the scale of the stall
and stagnation criteria."""
from __future__ import annotations

from . import OutletMode, register
from .beverloo import beverloo_rate, check_orifice


class FreeOrifice(OutletMode):
    name = "free"
    description = ("a free orifice open to the atmosphere (traction free, the rate emerges from the flow; air "
                   "drawn in carries no grains)")
    imposed = False
    stall_words = ("ended", "Beverloo estimate", "the rest stands in dead zones")

    def rate(self, case, outline) -> float:
        return beverloo_rate(case, outline)

    def check(self, case, outline, fail) -> None:
        check_orifice(case, outline, fail, "a free orifice's stall criteria are scaled by that law's rate")


register(FreeOrifice())
