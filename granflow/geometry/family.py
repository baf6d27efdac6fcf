"""Scene families: the registry. A family's module in this package (drum.py, double_cone.py, silo.py,
user_file.py) registers one `SceneFamily` per family it builds, which owns everything about it: its keys of
scene.geometry (`params`) and the regimes' defaults of them, its default element size, its equipment
(tumbler or silo), its outline (exact geometry, shapes.py) and its checks of a case. A new family is one
new module here (with its section in docs/scenes.md and its test); geometry/__init__.py imports every
module of the package."""
from __future__ import annotations

from typing import Any, Callable, Dict, Optional

from ..param import Param
from ..registry import Registry
from .shapes import Outline

Fail = Callable[[str, str], None]            # fail(key, message): refuse the case


class SceneFamily:
    name: str = ""
    equipment: Optional[str] = None    # "tumbler" or "silo"; None: the case's scene.geometry.equipment says
    params: Dict[str, Param] = {}      # the family's keys of scene.geometry
    regime_defaults: Dict[str, Dict[str, Any]] = {}     # scene.regime -> geometry defaults (silo families)
    mesh_size: Optional[float] = None  # scene.mesh.size's default (m); None: the case must state it
    fill_stage: bool = False           # a fill stage can build its bed (operation.stages fill)

    def equipment_of(self, geometry) -> str:
        return self.equipment if self.equipment is not None else geometry.get("equipment")

    def outline(self, case) -> Outline:
        raise NotImplementedError

    def check(self, case, fail: Fail, named_file: Callable[[str, str], Any]) -> None:
        """Refuse a case the family cannot build (fail(key, message)); named_file(key, name): the file a key
        names, found as the case's files are (case.named_file)."""
        if case.scene.regime is not None and not self.regime_defaults:
            fail("scene.regime", f"selects the geometry defaults of the silo families; family {self.name!r} "
                 "takes none: remove it")


class TumblerFamily(SceneFamily):
    """A planar tumbler turning about the origin; only a wall that turns in itself (a drum) can be solved in
    the lab frame."""
    equipment = "tumbler"
    lab_frame = False

    def check(self, case, fail, named_file) -> None:
        super().check(case, fail, named_file)
        if case.scene.axisymmetric:
            fail("scene.axisymmetric", f"tumblers are planar; family {self.name!r} cannot be axisymmetric")
        if case.operation.frame == "lab":
            if not self.lab_frame:
                fail("operation.frame", f"lab needs a wall that turns in itself, a circular drum (scene.family "
                     f"drum); family {self.name!r} turns its walls through the lab: use frame tumbler")
            for key in ("coriolis", "centrifugal"):
                if case.physics[key]:
                    fail(f"physics.{key}", "a tumbler frame's force; operation.frame lab is inertial: remove it")


FAMILIES: Registry[SceneFamily] = Registry("scene families")
register = FAMILIES.register
family = FAMILIES.__getitem__
