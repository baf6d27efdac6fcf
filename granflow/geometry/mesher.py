"""Outline -> gmsh mesh -> distributed dolfinx mesh with named cell and facet tags.

gmsh runs on rank 0 only; dolfinx distributes the mesh. Meshes are cached as .msh files keyed by the
hash of the scene section, so a run reuses a mesh whose scene parameters are unchanged.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional

import numpy as np

from ..gmsh_api import module, session
from ..disk import replace_text
from .shapes import BOUNDARY_IDS, DOMAIN_ID, Outline
from .user_file import open_in_gmsh


@dataclass
class SceneMesh:
    """A distributed mesh with its tags and the outline it was built from."""
    mesh: object
    cell_tags: object
    facet_tags: object
    outline: Outline
    msh_path: Optional[Path] = None
    from_cache: bool = False

    def boundary_id(self, name: str) -> int:
        return BOUNDARY_IDS[name]


def _size_fields(model, outline: Outline, mesh_opts, curves_by_name: Dict[str, list]) -> None:
    """Background size: `size` in the bulk, graded refinement at walls, outlet and the initial surface."""
    h = mesh_opts.size
    fields = []

    def threshold_to(curves, size_min):
        dist = model.mesh.field.add("Distance")
        model.mesh.field.setNumbers(dist, "CurvesList", curves)
        model.mesh.field.setNumber(dist, "NumPointsPerCurve", 400)
        thr = model.mesh.field.add("Threshold")
        model.mesh.field.setNumber(thr, "InField", dist)
        model.mesh.field.setNumber(thr, "SizeMin", size_min)
        model.mesh.field.setNumber(thr, "SizeMax", h)
        model.mesh.field.setNumber(thr, "DistMin", 0.0)
        model.mesh.field.setNumber(thr, "DistMax", mesh_opts.transition)
        fields.append(thr)

    if mesh_opts.wall_size is not None and curves_by_name.get("wall"):
        threshold_to(curves_by_name["wall"], mesh_opts.wall_size)
    if mesh_opts.outlet_size is not None and curves_by_name.get("outlet"):
        threshold_to(curves_by_name["outlet"], mesh_opts.outlet_size)
    if mesh_opts.surface_size is not None:
        hs, ys, w = mesh_opts.surface_size, outline.fill_level + outline.offset[1], mesh_opts.transition
        f = model.mesh.field.add("MathEval")
        model.mesh.field.setString(f, "F", f"{hs} + ({h} - {hs}) * Min(1, Fabs(y - ({ys})) / {w})")
        fields.append(f)
    const = model.mesh.field.add("MathEval")
    model.mesh.field.setString(const, "F", f"{h}")
    fields.append(const)
    fmin = model.mesh.field.add("Min")
    model.mesh.field.setNumbers(fmin, "FieldsList", fields)
    model.mesh.field.setAsBackgroundMesh(fmin)


def tag_boundaries(mesh, markers: Dict[str, object]):
    """Facet tags for a dolfinx-built mesh: markers maps a boundary name to a function x -> bool."""
    from dolfinx import mesh as dmesh

    fdim = mesh.topology.dim - 1
    mesh.topology.create_connectivity(fdim, mesh.topology.dim)
    indices, values = [], []
    for name, marker in markers.items():
        facets = dmesh.locate_entities_boundary(mesh, fdim, marker)
        indices.append(facets)
        values.append(np.full(len(facets), BOUNDARY_IDS[name], dtype=np.int32))
    indices = np.concatenate(indices).astype(np.int32)
    values = np.concatenate(values)
    order = np.argsort(indices)
    tags = dmesh.meshtags(mesh, fdim, indices[order], values[order])
    tags.name = "boundaries"
    return tags


def generate_msh(outline: Outline, mesh_opts, path: Path) -> None:
    """Build the outline in gmsh, mesh it with triangles and write `path` (.msh). Rank 0 only."""

    with session() as gmsh:
        gmsh.model.add(outline.family)
        geo = gmsh.model.geo
        h = mesh_opts.size
        curves_by_name: Dict[str, list] = {}
        if outline.source_file is not None:
            open_in_gmsh(gmsh, outline.source_file)
            curves_by_name = _file_curves(gmsh.model)
            surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
            gmsh.model.removePhysicalGroups()
            # the case's sizes and triangles: the file's transfinite and recombine settings are dropped
            gmsh.model.mesh.removeConstraints()
            gmsh.option.setNumber("Mesh.RecombineAll", 0)
        elif outline.is_circle:
            r = outline.radius
            c = geo.addPoint(0, 0, 0, h)
            pts = [geo.addPoint(r * math.cos(a), r * math.sin(a), 0, h) for a in np.arange(4) * math.pi / 2]
            curves = [geo.addCircleArc(pts[i], c, pts[(i + 1) % 4]) for i in range(4)]
            curves_by_name["wall"] = curves
        else:
            pts = [geo.addPoint(x, y, 0, h) for x, y in outline.vertices]
            curves = [geo.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
            for curve, name in zip(curves, outline.edge_names):
                curves_by_name.setdefault(name, []).append(curve)
        if outline.source_file is None:
            loop = geo.addCurveLoop(curves)
            surfaces = [geo.addPlaneSurface([loop])]
            geo.synchronize()
        for name, cs in curves_by_name.items():
            gmsh.model.addPhysicalGroup(1, cs, BOUNDARY_IDS[name])
            gmsh.model.setPhysicalName(1, BOUNDARY_IDS[name], name)
        gmsh.model.addPhysicalGroup(2, surfaces, DOMAIN_ID)
        gmsh.model.setPhysicalName(2, DOMAIN_ID, "domain")
        _size_fields(gmsh.model, outline, mesh_opts, curves_by_name)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)   # Frontal-Delaunay: well-shaped triangles
        gmsh.model.mesh.generate(2)
        if 3 in gmsh.model.mesh.getElementTypes(2):   # quadrangles a user file's Recombine still made
            gmsh.model.mesh.splitQuadrangles()
        gmsh.model.mesh.optimize("Laplace2D")
        path.parent.mkdir(parents=True, exist_ok=True)
        # a name of this process's own: sweep members building the same cached mesh at once must not
        # move each other's file away (the atomic replace leaves one complete copy either way)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.msh")
        try:
            gmsh.write(str(tmp))
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)


def _file_curves(model) -> Dict[str, list]:
    """boundary name -> curve tags of a user file's physical curve groups (checked by geometry.user_file)."""
    out: Dict[str, list] = {}
    for dim, group in model.getPhysicalGroups(1):
        out.setdefault(model.getPhysicalName(dim, group), []).extend(
            int(c) for c in model.getEntitiesForPhysicalGroup(dim, group))
    return out


def load_msh(path: Path, comm) -> tuple:
    """Read a .msh on rank 0 with gmsh and distribute it (one path on every release: 0.5.2's read_from_msh is
    broken)."""
    from .. import fenicsx

    with session() if comm.rank == 0 else contextlib.nullcontext(module()) as gmsh:
        if comm.rank == 0:
            gmsh.merge(str(path))
        mesh, cell_tags, facet_tags = fenicsx.gmsh_to_mesh(gmsh.model, comm, 0, gdim=2)
    cell_tags.name = "domain"
    facet_tags.name = "boundaries"
    return mesh, cell_tags, facet_tags


def build_scene_mesh(outline: Outline, mesh_opts, cache_dir: Path, key: str, comm) -> SceneMesh:
    """The scene mesh from the cache under `cache_dir`, or newly generated there."""
    path = Path(cache_dir) / f"mesh-{key}.msh"
    from_cache = path.is_file()
    if comm.rank == 0 and not from_cache:
        generate_msh(outline, mesh_opts, path)
        replace_text(Path(cache_dir) / f"mesh-{key}.json", json.dumps(outline.summary(), indent=2))
    comm.Barrier()
    mesh, cell_tags, facet_tags = load_msh(path, comm)
    if outline.offset != (0.0, 0.0):                 # a user tumbler: its rotation centre to the origin
        mesh.geometry.x[:, 0] -= outline.offset[0]
        mesh.geometry.x[:, 1] -= outline.offset[1]
    return SceneMesh(mesh, cell_tags, facet_tags, outline, path, from_cache)


def write_xdmf(scene: SceneMesh, path: Path) -> None:
    """Mesh with cell and facet tags as XDMF (ParaView shows the tag values; names in the .json)."""
    from dolfinx.io import XDMFFile

    from .. import fenicsx

    mesh = scene.mesh
    mesh.topology.create_connectivity(mesh.topology.dim - 1, mesh.topology.dim)
    with XDMFFile(mesh.comm, str(path), "w") as xdmf:
        xdmf.write_mesh(mesh)
        fenicsx.write_meshtags(xdmf, scene.cell_tags, mesh)
        fenicsx.write_meshtags(xdmf, scene.facet_tags, mesh)
    if mesh.comm.rank == 0:
        names = {"boundaries": BOUNDARY_IDS, "domain": {"domain": DOMAIN_ID}}
        replace_text(Path(path).with_suffix(".tags.json"), json.dumps(names, indent=2))


def mesh_measures(scene: SceneMesh) -> Dict[str, object]:
    """Area, boundary lengths, volume of revolution, fill area and minimum angle of the mesh (MPI-safe)."""
    import ufl
    from dolfinx import fem
    from mpi4py import MPI

    mesh, outline = scene.mesh, scene.outline
    comm = mesh.comm
    x = ufl.SpatialCoordinate(mesh)
    ds = ufl.Measure("ds", domain=mesh, subdomain_data=scene.facet_tags)

    def integral(form):
        return comm.allreduce(fem.assemble_scalar(fem.form(form)), op=MPI.SUM)

    below = ufl.conditional(ufl.lt(x[1], outline.fill_level), 1.0, 0.0)
    dxq = ufl.dx(domain=mesh, metadata={"quadrature_degree": 10})
    out: Dict[str, object] = {
        "area": integral(1.0 * ufl.dx(domain=mesh)),
        "fill_area": integral(below * dxq),
        "boundary_lengths": {name: integral(1.0 * ds(i)) for name, i in BOUNDARY_IDS.items()
                             if name in outline.boundary_lengths()},
        "min_angle_deg": min_angle(mesh),
        "cells": comm.allreduce(mesh.topology.index_map(2).size_local, op=MPI.SUM),
        "vertices": comm.allreduce(mesh.topology.index_map(0).size_local, op=MPI.SUM),
    }
    if outline.axisymmetric:
        out["volume"] = integral(2 * math.pi * x[0] * ufl.dx(domain=mesh))
        out["fill_volume"] = integral(2 * math.pi * x[0] * below * dxq)
    return out


def min_angle(mesh) -> float:
    """Smallest interior angle (degrees) over all triangles, reduced over ranks."""
    from mpi4py import MPI

    from .. import fenicsx

    n = mesh.topology.index_map(2).size_local
    geo = fenicsx.geometry_cells(mesh)[:n]
    p = mesh.geometry.x[geo][:, :, :2]
    worst = 180.0
    if n:
        angles = []
        for i in range(3):
            a, b, c = p[:, i], p[:, (i + 1) % 3], p[:, (i + 2) % 3]
            u, v = b - a, c - a
            cos = np.sum(u * v, axis=1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
            angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
        worst = float(np.min(angles))
    return mesh.comm.allreduce(worst, op=MPI.MIN)
