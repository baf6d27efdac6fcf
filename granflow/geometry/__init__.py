"""Scene geometry: the scene families (family.py: one registered object per family, from its module here),
one gmsh mesher for all.

`scene_outline(case)` is pure geometry (exact measures, used by validation and tests);
`build_mesh(case, comm)` returns the distributed, tagged mesh (cached under meshes/<case name>/).
"""
from __future__ import annotations

import importlib
import math
import pkgutil
from pathlib import Path
from typing import Optional

from ..gmsh_api import module
from .family import FAMILIES, family  # noqa: F401 (the registry, for the case and the schema)
from . import drum, double_cone, silo, user_file  # noqa: F401,E402 (the built-in families register, in this order)
from .mesher import SceneMesh, build_scene_mesh, mesh_measures, write_xdmf  # noqa: F401
from .shapes import BOUNDARY_IDS, Outline  # noqa: F401


def scene_outline(case) -> Outline:
    return family(case.scene.family).outline(case)


TRIANGLE_AREA = math.sqrt(3) / 4     # area of an equilateral triangle of side 1
MIN_CELLS = 200                      # below this no field of the model is resolved


def cell_estimate(outline: Outline, mesh_opts) -> int:
    """Cells gmsh will make, from the sizes alone: the area over an equilateral triangle of the bulk size,
    plus each refined band (walls, outlet, initial surface) where the size grows linearly from its own to
    the bulk's over `transition`: int_0^w L ds / (a h(s)^2) = L w / (a h_f h), less the bulk's share."""
    h, w = mesh_opts.size, mesh_opts.transition
    area = outline.area()
    n = area / (TRIANGLE_AREA * h * h)
    lengths = outline.boundary_lengths()
    x0, _, x1, _ = outline.bounds()
    bands = [(mesh_opts.wall_size, lengths.get("wall", 0.0)), (mesh_opts.outlet_size, lengths.get("outlet", 0.0)),
             (mesh_opts.surface_size, 2 * (x1 - x0))]          # the surface is refined on both sides
    for h_f, length in bands:
        if h_f is not None and h_f < h and length > 0:
            band = min(length * w, area)
            n += band / w / TRIANGLE_AREA * (w / (h_f * h) - w / (h * h))
    return int(round(n))


def build_mesh(case, comm, cache_dir: Optional[Path] = None) -> SceneMesh:
    gmsh = module()
    cache = Path(cache_dir) if cache_dir is not None else Path("meshes") / case.name
    # gmsh's version is part of the key: another gmsh meshes the same scene differently (4.8 and 4.13 differ)
    key = f"{case.scene_hash()}-gmsh{gmsh.__version__}"
    return build_scene_mesh(scene_outline(case), case.scene.mesh, cache, key, comm)


for _module in pkgutil.iter_modules(__path__):      # and any other module's families after them
    importlib.import_module(f"{__name__}.{_module.name}")
