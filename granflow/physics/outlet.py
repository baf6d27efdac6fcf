"""The silo outlet: the discharge rate Q (imposed, or Beverloo's law) and the plug-flow speed it sets.

Beverloo (Nedderman 2005): circular orifice Q = C sqrt(g) (D_o - k d)^(5/2); planar slot of width b
and depth L: Q = C sqrt(g) L (b - k d)^(3/2). In planar runs a volumetric rate is per
`operation.planar_depth` (which a planar silo must state), so the 2D speed is Q / (b L)."""
from __future__ import annotations

import math

import numpy as np
import ufl


def planar_depth(case) -> float:
    """The depth L of a planar silo (case validation requires it); 1 for a tumbler, whose measures are
    per unit depth."""
    depth = case.operation.planar_depth
    return depth if depth is not None else 1.0


def volume_depth(case, outline) -> float:
    """What the 2D integrals are multiplied by to be real volumes: 1 axisymmetric (they carry 2 pi r), the
    planar depth otherwise (1 for a tumbler)."""
    return 1.0 if outline.axisymmetric else planar_depth(case)


def discharge_rate(case, outline) -> float:
    """Volumetric discharge rate Q [m^3/s]: imposed (rate), or Beverloo's law (beverloo; and for a free
    orifice, whose rate the flow sets, Beverloo's estimate: the scale of its stall and stagnation criteria).
    The orifice's width is the outline's outlet."""
    op, g = case.operation, case.physics.gravity
    if op.outlet_mode == "rate":
        return op.outlet_rate
    b = beverloo_width(case, outline)
    if b <= 0:
        raise ValueError("Beverloo: outlet narrower than k d; impose operation.outlet_rate instead")
    if outline.axisymmetric:
        return op.beverloo_C * math.sqrt(g) * b ** 2.5
    return op.beverloo_C * math.sqrt(g) * planar_depth(case) * b ** 1.5


def beverloo_width(case, outline) -> float:
    """D_o - k d (a slot: b - k d): the orifice's width less Beverloo's empty annulus, the width that flows
    (none where it is <= 0; the case check refuses that)."""
    return outline.outlet()[1] - case.operation.beverloo_k * case.material.diameter


def outflow_velocity(ctx):
    """u.n on the outlet as the transport sees it: a free orifice (outlet_mode free) may draw air in, and
    what enters carries no grains (phi = c = 0), so the outflow is max(u.n, 0); an imposed outlet only
    discharges, u.n >= 0."""
    un = ufl.dot(ctx.fields.u.now, ufl.FacetNormal(ctx.mesh))
    return ufl.max_value(un, 0.0) if ctx.case.operation.outlet_mode == "free" else un


def section_area(case, outline, width: float) -> float:
    """Cross-section of a section `width` wide: a disc (axisymmetric) or width x planar depth."""
    return math.pi * (width / 2) ** 2 if outline.axisymmetric else width * planar_depth(case)


def outlet_area(case, outline) -> float:
    return section_area(case, outline, outline.outlet()[1])


def mean_cylinder_velocity(case, outline) -> float:
    """Q over the silo's cross-section at the fill level: the speed of a mass-flow free surface."""
    return discharge_rate(case, outline) / section_area(case, outline, outline.width_at(outline.fill_level))


def outlet_profile(case, outline):
    """Centre speed U0 and the profile x -> U0 (1 - (|x - x_c|/a)^k) whose integral is the discharge rate:
    axisymmetric int 2 pi r U dr = U0 pi a^2 k/(k+2); planar L int U dx = U0 2 a L k/(k+1)."""
    k = case.operation.outlet_profile_exponent
    x_c, width = outline.outlet()
    a = 0.5 * width
    Q = discharge_rate(case, outline)
    if outline.axisymmetric:
        u0 = Q * (k + 2) / (k * math.pi * a * a)
    else:
        u0 = Q * (k + 1) / (k * 2 * a * planar_depth(case))
    return u0, (lambda x: u0 * (1.0 - np.minimum(np.abs(x - x_c) / a, 1.0) ** k))
