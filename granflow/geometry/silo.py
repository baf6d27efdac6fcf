"""Silos (short `silo`, `tall_silo`): a cylinder on a conical hopper, or on a flat bottom, with a
central outlet at y = 0 and an open top (docs/scenes.md). Planar: the full section x in [-R, R];
axisymmetric: the half-section r in [0, R] with an `axis` boundary at r = 0.
"""
from __future__ import annotations

import math

from ..param import F
from .family import SceneFamily, register
from .shapes import Outline


def hopper_height(g) -> float:
    """Height of the hopper (0 for a flat bottom: hopper_half_angle 90, or null)."""
    angle = g.get("hopper_half_angle")
    if angle is None or angle >= 90.0:
        return 0.0
    return 0.5 * (g.diameter - g.outlet_width) / math.tan(math.radians(angle))


def silo_height(g) -> float:
    return hopper_height(g) + g.cylinder_height


def outline(g, family: str, axisymmetric: bool) -> Outline:
    r, a = 0.5 * g.diameter, 0.5 * g.outlet_width
    hh, top = hopper_height(g), silo_height(g)
    if axisymmetric:
        if hh > 0:
            vertices = [(0.0, 0.0), (a, 0.0), (r, hh), (r, top), (0.0, top)]
            names = ["outlet", "wall", "wall", "top", "axis"]
        else:
            vertices = [(0.0, 0.0), (a, 0.0), (r, 0.0), (r, top), (0.0, top)]
            names = ["outlet", "wall", "wall", "top", "axis"]
    else:
        if hh > 0:
            vertices = [(-a, 0.0), (a, 0.0), (r, hh), (r, top), (-r, top), (-r, hh)]
            names = ["outlet", "wall", "wall", "top", "wall", "wall"]
        else:
            vertices = [(-a, 0.0), (a, 0.0), (r, 0.0), (r, top), (-r, top), (-r, 0.0)]
            names = ["outlet", "wall", "wall", "top", "wall", "wall"]
    return Outline(family, vertices=vertices, edge_names=names, fill_level=g.fill_level,
                   axisymmetric=axisymmetric)


class SiloFamily(SceneFamily):
    equipment = "silo"
    fill_stage = True

    def outline(self, case) -> Outline:
        sc = case.scene
        return outline(sc.geometry, self.name, sc.axisymmetric)

    def check(self, case, fail, named_file) -> None:
        super().check(case, fail, named_file)
        g = case.scene.geometry
        if g.outlet_width >= g.diameter:
            fail("scene.geometry.outlet_width", f"must be smaller than the diameter ({g.diameter:g} m)")
        top = silo_height(g)
        if g.fill_level >= top:
            fail("scene.geometry.fill_level", f"must lie below the silo top at {top:g} m")


class ShortSilo(SiloFamily):
    name = "silo"
    mesh_size = 0.004
    params = {
        "diameter": F(0.1, "m", "cylinder diameter (planar: width)", gt=0,
                      source="assumption (docs/scenes.md)"),
        "cylinder_height": F(0.2, "m", "height of the vertical section above the hopper", gt=0,
                             source="assumption: room for ~1 L of fill plus air"),
        "hopper_half_angle": F(60.0, "deg", "hopper half-angle from the vertical; 90 = flat bottom", gt=0, le=90,
                               source="assumption (docs/scenes.md): 60 funnel, 15 mass"),
        "outlet_width": F(0.012, "m", "outlet diameter (planar: width)", gt=0,
                          source="assumption (docs/scenes.md): 12 mm funnel, 25 mm mass"),
        "fill_level": F(0.153, "m", "initial fill height above the outlet", gt=0,
                        source="assumption: ~1 L in the axisymmetric silo (18 x 55 ml discharged)"),
    }
    regime_defaults = {
        "funnel": {"hopper_half_angle": 60.0, "outlet_width": 0.012, "cylinder_height": 0.2,
                   "fill_level": 0.153},
        "mass": {"hopper_half_angle": 15.0, "outlet_width": 0.025, "cylinder_height": 0.12,
                 "fill_level": 0.206},
    }


class TallSilo(SiloFamily):
    name = "tall_silo"
    mesh_size = 0.008
    params = {
        "diameter": F(0.15, "m", "cylinder diameter (planar: width)", gt=0,
                      source="assumption (docs/scenes.md)"),
        "cylinder_height": F(0.6, "m", "height of the vertical section above the hopper", gt=0,
                             source="assumption (docs/scenes.md)"),
        "hopper_half_angle": F(None, "deg", "hopper half-angle from the vertical; 90 or null = flat bottom",
                               gt=0, le=90, optional=True,
                               source="assumption (docs/scenes.md): funnel flat bottom, mass 15 deg"),
        "outlet_width": F(0.02, "m", "outlet diameter (planar: width)", gt=0,
                          source="assumption (docs/scenes.md): 20 mm funnel, 30 mm mass"),
        "fill_level": F(0.5, "m", "initial fill height above the outlet", gt=0,
                        source="assumption: 0.1 m of air above the fill in the cylinder"),
    }
    regime_defaults = {
        "funnel": {"hopper_half_angle": None, "outlet_width": 0.02, "fill_level": 0.5},
        "mass": {"hopper_half_angle": 15.0, "outlet_width": 0.03, "fill_level": 0.724},
    }


register(ShortSilo())
register(TallSilo())
