"""Double-cone tumblers (SDC, ADC): the section through the cone axis (x), centred on the rotation axis.

A cylinder of diameter D and length L_c between two cones that close at a lid of diameter a. The SDC
has equal cones; the ADC a steep (long) cone on the -x side and a short one on the +x side (docs/scenes.md).
"""
from __future__ import annotations

import math

from ..param import F
from .family import TumblerFamily, register
from .shapes import Outline


def _cone_length(diameter: float, opening: float, half_angle_deg: float) -> float:
    return 0.5 * (diameter - opening) / math.tan(math.radians(half_angle_deg))


def outline(g, family: str) -> Outline:
    r, a, lc = 0.5 * g.cylinder_diameter, 0.5 * g.opening, 0.5 * g.cylinder_length
    if family == "sdc":
        left = right = g.cone_half_angle
    else:
        left, right = g.steep_cone_half_angle, g.short_cone_half_angle
    xl = -lc - _cone_length(g.cylinder_diameter, g.opening, left)
    xr = lc + _cone_length(g.cylinder_diameter, g.opening, right)
    # Counter-clockwise from the bottom of the left lid.
    vertices = [(xl, -a), (-lc, -r), (lc, -r), (xr, -a), (xr, a), (lc, r), (-lc, r), (xl, a)]
    if lc == 0:
        vertices = [(xl, -a), (0.0, -r), (xr, -a), (xr, a), (0.0, r), (xl, a)]
    shape = Outline(family, vertices=vertices, edge_names=["wall"] * len(vertices))
    shape.fill_level = shape.level_for_fraction(g.fill_fraction)
    return shape


# the keys both double cones have alike
CYLINDER_DIAMETER = F(0.16, "m", "cylinder diameter", gt=0, source="thesis ch. 4 mixer")
ENDS_AND_FILL = {
    "opening": F(0.025, "m", "diameter of the cone ends (closed by a lid)", gt=0,
                 source="assumption (docs/scenes.md)"),
    "fill_fraction": F(0.35, "-", "filled fraction of the cross-section", gt=0, lt=1, source="thesis table 3.2"),
}


class DoubleCone(TumblerFamily):
    mesh_size = 0.006

    def outline(self, case) -> Outline:
        return outline(case.scene.geometry, self.name)

    def check(self, case, fail, named_file) -> None:
        super().check(case, fail, named_file)
        g = case.scene.geometry
        if g.opening >= g.cylinder_diameter:
            fail("scene.geometry.opening", "must be smaller than scene.geometry.cylinder_diameter")


class SymmetricDoubleCone(DoubleCone):
    name = "sdc"
    params = {
        "cylinder_diameter": CYLINDER_DIAMETER,
        "cylinder_length": F(0.04, "m", "length of the cylindrical part", ge=0,
                             source="assumption (docs/scenes.md): gives ~1.86 L in 3D"),
        "cone_half_angle": F(45.0, "deg", "half-angle of both cones", gt=0, lt=90,
                             source="assumption (docs/scenes.md)"),
        **ENDS_AND_FILL,
    }


class AsymmetricDoubleCone(DoubleCone):
    name = "adc"
    params = {
        "cylinder_diameter": CYLINDER_DIAMETER,
        "cylinder_length": F(0.04, "m", "length of the cylindrical part", ge=0,
                             source="assumption (docs/scenes.md)"),
        "steep_cone_half_angle": F(20.0, "deg", "half-angle of the long, steep cone", gt=0, lt=90,
                                   source="assumption (docs/scenes.md): mass-flow hopper angle of ch. 4"),
        "short_cone_half_angle": F(45.0, "deg", "half-angle of the short cone", gt=0, lt=90,
                                   source="assumption (docs/scenes.md)"),
        **ENDS_AND_FILL,
    }


register(SymmetricDoubleCone())
register(AsymmetricDoubleCone())
