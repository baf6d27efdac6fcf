"""The silo outlet: the discharge rate Q of its mode (outlet_modes/: imposed, Beverloo's law, a free
orifice) and the plug-flow speed it sets. In planar runs a volumetric rate is per `operation.planar_depth`
(which a planar silo must state), so the 2D speed is Q / (b L)."""
from __future__ import annotations

import math

import numpy as np
import ufl

from .. import outlet_modes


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
    """Volumetric discharge rate Q [m^3/s] of the case's outlet mode (outlet_modes/): imposed, Beverloo's,
    or for a free orifice, whose rate the flow sets, Beverloo's estimate (the scale of its stall and
    stagnation criteria)."""
    return outlet_modes.of(case).rate(case, outline)


def outflow_velocity(ctx):
    """u.n on the outlet as the transport sees it: a free orifice (outlet_mode free) may draw air in, and
    what enters carries no grains (phi = c = 0), so the outflow is max(u.n, 0); an imposed outlet only
    discharges, u.n >= 0."""
    un = ufl.dot(ctx.fields.u.now, ufl.FacetNormal(ctx.mesh))
    return un if outlet_modes.of(ctx.case).imposed else ufl.max_value(un, 0.0)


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


def set_outlet_velocity(u_out, profile, scale: float) -> None:
    """u = scale U(x) n_out with n_out = (0, -1) on the horizontal outlet (profile: outlet_profile)."""
    u_out.interpolate(lambda x: np.vstack([np.zeros(x.shape[1]), -scale * profile(x[0])]))


def imposed_outlet(ctx, case, outline, opens: float, flux):
    """An imposed outlet's velocity (ctx.outlet_velocity, the flow block's strong condition): outlet_profile
    scaled so that its interpolant's real volume flux, flux(u), is the discharge rate Q exactly (unscaled it
    fell 0.16 % short on P2 nodes, 8 % on P1 ones, with 4 cells across the outlet's half-width); returns the
    time hook t -> None that sets it: closed (u = 0) before the discharge stage opens at `opens`, then
    ramped linearly to the full speed over operation.outlet_ramp."""
    _, profile = outlet_profile(case, outline)
    set_outlet_velocity(ctx.outlet_velocity, profile, 1.0)
    factor = discharge_rate(case, outline) / flux(ctx.outlet_velocity)
    ramp = case.operation.outlet_ramp

    def hook(t: float) -> None:
        opened = float(np.clip((t - opens) / ramp, 0.0, 1.0)) if ramp > 0 else float(t > opens)
        set_outlet_velocity(ctx.outlet_velocity, profile, factor * opened)
    return hook
