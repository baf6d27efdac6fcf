"""Scene geometry: one outline builder per family, one gmsh mesher for all.

`scene_outline(case)` is pure geometry (exact measures, used by validation and tests);
`build_mesh(case, comm)` returns the distributed, tagged mesh (cached under meshes/<case name>/).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from . import double_cone, drum, silo
from .mesher import SceneMesh, build_scene_mesh, mesh_measures, write_xdmf  # noqa: F401
from .shapes import BOUNDARY_IDS, Outline  # noqa: F401


def scene_outline(case) -> Outline:
    sc = case.scene
    if sc.family == "drum":
        return drum.outline(sc.geometry)
    if sc.family in ("sdc", "adc"):
        return double_cone.outline(sc.geometry, sc.family)
    return silo.outline(sc.geometry, sc.family, sc.axisymmetric)


def build_mesh(case, comm, cache_dir: Optional[Path] = None) -> SceneMesh:
    cache = Path(cache_dir) if cache_dir is not None else Path("meshes") / case.name
    return build_scene_mesh(scene_outline(case), case.scene.mesh, cache, case.scene_hash(), comm)
