"""Drum: a circle of diameter D about the rotation axis at the origin (docs/scenes.md)."""
from __future__ import annotations

from ..param import F
from .family import TumblerFamily, register
from .shapes import Outline


def outline(g) -> Outline:
    shape = Outline("drum", radius=0.5 * g.diameter)
    shape.fill_level = shape.level_for_fraction(g.fill_fraction)
    return shape


class Drum(TumblerFamily):
    name = "drum"
    lab_frame = True               # its wall turns in itself
    mesh_size = 0.006
    params = {
        "diameter": F(0.2, "m", "drum inner diameter D", gt=0,
                      source="assumption (docs/scenes.md): Fr = 9e-4 at 0.3 rad/s gives R = 0.1 m"),
        "fill_fraction": F(0.35, "-", "filled fraction of the cross-section", gt=0, lt=1,
                           source="thesis table 3.2"),
    }

    def outline(self, case) -> Outline:
        return outline(case.scene.geometry)


register(Drum())
