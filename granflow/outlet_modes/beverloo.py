"""beverloo: the outlet velocity of Beverloo's rate (Nedderman 2005): circular orifice
Q = C sqrt(g) (D_o - k d)^(5/2); planar slot of width b and depth L: Q = C sqrt(g) L (b - k d)^(3/2),
with C operation.beverloo_C and k operation.beverloo_k."""
from __future__ import annotations

import math

from . import OutletMode, register


def flowing_width(case, outline) -> float:
    """D_o - k d (a slot: b - k d): the orifice's width less Beverloo's empty annulus, the width that flows."""
    return outline.outlet()[1] - case.operation.beverloo_k * case.material.diameter


def beverloo_rate(case, outline) -> float:
    op, g, b = case.operation, case.physics.gravity, flowing_width(case, outline)
    if b <= 0:
        raise ValueError("Beverloo: outlet narrower than k d; impose operation.outlet_rate instead")
    if outline.axisymmetric:
        return op.beverloo_C * math.sqrt(g) * b ** 2.5
    depth = op.planar_depth if op.planar_depth is not None else 1.0      # a planar silo states it (case check)
    return op.beverloo_C * math.sqrt(g) * depth * b ** 1.5


def check_orifice(case, outline, fail, why: str) -> None:
    """Beverloo's law needs an orifice wider than its empty annulus k d; why: what the mode uses it for."""
    op = case.operation
    if flowing_width(case, outline) <= 0:
        width, annulus = outline.outlet()[1], op.beverloo_k * case.material.diameter
        key = "scene.geometry.outlet_width" if "outlet_width" in case.scene.geometry else "operation.outlet_mode"
        fail(key, f"the outlet, {width:g} m wide, is no wider than Beverloo's empty annulus k d = "
             f"{op.beverloo_k:g} x {case.material.diameter:g} m = {annulus:g} m (operation.beverloo_k, "
             f"material.diameter), so by Beverloo's law it does not flow ({why}): widen the outlet, or impose a "
             "rate with outlet_mode: rate and operation.outlet_rate")


class Beverloo(OutletMode):
    name = "beverloo"
    description = "the outlet velocity of Beverloo's law's rate"

    def rate(self, case, outline) -> float:
        return beverloo_rate(case, outline)

    def check(self, case, outline, fail) -> None:
        check_orifice(case, outline, fail, "outlet_mode beverloo imposes that law's rate")


register(Beverloo())
