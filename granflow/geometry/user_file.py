"""User geometries (scene.family: gmsh): the domain of a gmsh .geo file as an Outline.

The file holds one planar surface in z = 0 (y up, against gravity) whose boundary is one closed loop of
curves, each in exactly one physical curve group named after its boundary condition (wall, outlet, top,
axis). The loop becomes the Outline's polygon, for the measures and checks: straight lines exactly, other curves
(circle arcs, splines) sampled at a quarter of the finest element size. The mesher meshes the file itself
(its curves, with the case's sizes). A tumbler's outline, and its mesh, are shifted so that its rotation
centre is at the origin (the rotating frame turns about it).

Every check raises FileGeometryError with a message that names the group, the curve and what is
allowed; the case turns it into a CaseError on scene.geometry.file before anything is meshed.
"""
from __future__ import annotations

import math
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

from ..gmsh_api import session
from ..param import F, S
from .family import SceneFamily, register
from .shapes import Outline, polygon_area

# The boundary names a file may use, per equipment.
ALLOWED = {"silo": ("wall", "outlet", "top", "axis"), "tumbler": ("wall",)}
SAMPLES_PER_SIZE = 4      # a curved boundary is sampled at a quarter of the finest element size
LENGTH_SAMPLES = 400      # points of the polyline that measures a curve's length


class FileGeometryError(ValueError):
    """The file does not describe a domain granflow can mesh (the message says why)."""


def outline(g, axisymmetric: bool, finest_size: float) -> Outline:
    """The Outline of the case's geometry section g (file, equipment, fill, rotation centre)."""
    path = Path(g.file)
    shape = _read(str(path), path.stat().st_mtime_ns, g.equipment, axisymmetric, finest_size)
    vertices, names = shape
    if g.equipment == "tumbler":
        cx, cy = g.rotation_centre_x, g.rotation_centre_y
        vertices = [(x - cx, y - cy) for x, y in vertices]
    offset = (g.rotation_centre_x, g.rotation_centre_y) if g.equipment == "tumbler" else (0.0, 0.0)
    out = Outline("gmsh", vertices=list(vertices), edge_names=list(names), axisymmetric=axisymmetric,
                  source_file=str(path), offset=offset)
    if g.equipment == "tumbler":
        out.fill_level = out.level_for_fraction(g.fill_fraction)
    else:
        out.fill_level = g.fill_level
    return out


@lru_cache(maxsize=8)
def _read(path: str, mtime_ns: int, equipment: str, axisymmetric: bool,
          finest_size: float) -> Tuple[Tuple[Tuple[float, float], ...], Tuple[str, ...]]:
    """(vertices, edge names) of the file's boundary loop, counter-clockwise; cached per file version."""

    with session(readConfigFiles=False) as gmsh:
        try:
            open_in_gmsh(gmsh, path)
        except Exception as exc:                       # gmsh raises a bare Exception with its last error
            raise FileGeometryError(f"gmsh cannot read it: {exc}") from None
        model = gmsh.model
        if model.getDimension() == 3:
            raise FileGeometryError("it is a 3D model (it has volumes); granflow solves a planar or axisymmetric "
                                    "2D section: give one surface in z = 0")
        surfaces = model.getEntities(2)
        if len(surfaces) != 1:
            raise FileGeometryError(f"it has {len(surfaces)} surfaces; granflow needs exactly one (a Plane Surface "
                                    "whose Curve Loop is the whole boundary)")
        names = _curve_names(model, equipment)
        boundary = [abs(tag) for _, tag in model.getBoundary(surfaces, oriented=False, combined=False)]
        for curve in names:
            if curve not in boundary:
                raise FileGeometryError(f"physical curve '{names[curve]}' holds curve {curve}, which is not on the "
                                        "domain's boundary (every named curve must bound the surface)")
        for curve in boundary:
            if curve not in names:
                a, b = _end_points(model, curve)
                raise FileGeometryError(f"boundary curve {curve} (from {_fmt(a)} to {_fmt(b)}) is in no physical "
                                        "curve group: name every boundary, one of "
                                        + ", ".join(ALLOWED[equipment]))
        points = {c: _sample(model, c, finest_size) for c in boundary}
    vertices, edge_names = _loop(points, names)
    if polygon_area(vertices) < 0:                     # clockwise: reverse, keeping each edge's name
        n = len(vertices)
        edge_names = [edge_names[(n - 2 - i) % n] for i in range(n)]
        vertices = vertices[::-1]
    _check_shape(vertices, edge_names, equipment, axisymmetric)
    return tuple(vertices), tuple(edge_names)


def open_in_gmsh(gmsh, path: str) -> None:
    """gmsh.open(path), except that a file whose last line has no newline is read from a copy that has one:
    gmsh 4.8 reads only the first statement of such a line (measured: the physical groups after it vanished)."""
    text = Path(path).read_bytes()
    if text.endswith(b"\n"):
        gmsh.open(path)
        return
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / Path(path).name
        copy.write_bytes(text + b"\n")
        gmsh.open(str(copy))


def _curve_names(model, equipment: str) -> Dict[int, str]:
    """curve tag -> boundary name from the physical curve groups (each name allowed, each curve once)."""
    names: Dict[int, str] = {}
    for dim, group in model.getPhysicalGroups(1):
        name = model.getPhysicalName(dim, group)
        if name == "inlet":
            raise FileGeometryError("physical curve 'inlet': granflow feeds a fill stage by a source on the heap "
                                    "(operation.fill_width), not through a boundary, and user geometries start "
                                    "filled; name it wall or top")
        if name not in ALLOWED[equipment]:
            shown = f"'{name}'" if name else f"number {group} (no name)"
            raise FileGeometryError(f"physical curve {shown} is not a boundary a {equipment} has; allowed: "
                                    + ", ".join(ALLOWED[equipment]))
        for curve in model.getEntitiesForPhysicalGroup(dim, group):
            curve = int(curve)
            if curve in names and names[curve] != name:
                raise FileGeometryError(f"curve {curve} is in both physical curves '{names[curve]}' and '{name}'")
            names[curve] = name
    if not names:
        raise FileGeometryError("it has no physical curves: name every boundary curve, one of "
                                + ", ".join(ALLOWED[equipment]))
    return names


def _end_points(model, curve: int):
    lo, hi = model.getParametrizationBounds(1, curve)
    xyz = np.array(model.getValue(1, curve, [lo[0], hi[0]])).reshape(-1, 3)
    return xyz[0], xyz[1]


def _sample(model, curve: int, finest_size: float) -> np.ndarray:
    """Points along the curve from its start to its end (x, y); a straight line is its two ends."""
    lo, hi = model.getParametrizationBounds(1, curve)
    fine = np.array(model.getValue(1, curve, list(np.linspace(lo[0], hi[0], LENGTH_SAMPLES)))).reshape(-1, 3)
    if np.max(np.abs(fine[:, 2])) > 1e-12 * max(1.0, float(np.max(np.abs(fine[:, :2])))):
        raise FileGeometryError(f"curve {curve} leaves the plane z = 0; the domain must lie in it")
    if model.getType(1, curve) == "Line":
        return fine[[0, -1], :2]
    length = float(np.sum(np.linalg.norm(np.diff(fine[:, :2], axis=0), axis=1)))
    n = max(8, int(math.ceil(length / (finest_size / SAMPLES_PER_SIZE))))
    return np.array(model.getValue(1, curve, list(np.linspace(lo[0], hi[0], n + 1)))).reshape(-1, 3)[:, :2]


def _loop(points: Dict[int, np.ndarray], names: Dict[int, str]) -> Tuple[List[Tuple[float, float]], List[str]]:
    """Chain the curves end to end into one closed polygon; a hole or a gap is an error."""
    scale = max(float(np.max(np.abs(p))) for p in points.values())
    tol = 1e-9 * scale
    left = dict(points)
    first = min(left)
    chain = [(first, left.pop(first))]
    while left:
        end = chain[-1][1][-1]
        nxt = None
        for curve, p in left.items():
            if np.linalg.norm(p[0] - end) < tol:
                nxt = (curve, p)
            elif np.linalg.norm(p[-1] - end) < tol:
                nxt = (curve, p[::-1])
            if nxt:
                break
        if nxt is None:
            if np.linalg.norm(end - chain[0][1][0]) < tol:
                raise FileGeometryError(f"the boundary has more than one loop (curves {sorted(left)} are not on the "
                                        "outer one): holes are not supported")
            raise FileGeometryError(f"the boundary is open at {_fmt(end)}: no curve continues from the end of "
                                    f"curve {chain[-1][0]}")
        del left[nxt[0]]
        chain.append(nxt)
    if np.linalg.norm(chain[-1][1][-1] - chain[0][1][0]) >= tol:
        raise FileGeometryError(f"the boundary is open at {_fmt(chain[-1][1][-1])}: the loop does not close")
    vertices: List[Tuple[float, float]] = []
    edge_names: List[str] = []
    for curve, p in chain:
        for a in p[:-1]:
            vertices.append((float(a[0]), float(a[1])))
            edge_names.append(names[curve])
    return vertices, edge_names


def _check_shape(vertices, edge_names, equipment: str, axisymmetric: bool) -> None:
    shape = Outline("gmsh", vertices=list(vertices), edge_names=list(edge_names), axisymmetric=axisymmetric)
    xs = [x for x, _ in vertices]
    scale = max(abs(v) for p in vertices for v in p)
    tol = 1e-9 * scale
    present = set(edge_names)
    if equipment == "silo":
        if "outlet" not in present:
            raise FileGeometryError("a silo needs a physical curve 'outlet' (where the grains leave)")
        outlet = shape.named_edges("outlet")
        ys = [y for a, b in outlet for y in (a[1], b[1])]
        if max(ys) - min(ys) > tol:
            raise FileGeometryError("the outlet must be horizontal (one straight segment at one height y: the "
                                    "outlet's plug flow and Beverloo's rate are for a horizontal orifice)")
        x_lo = min(x for a, b in outlet for x in (a[0], b[0]))
        x_hi = max(x for a, b in outlet for x in (a[0], b[0]))
        if abs(sum(abs(b[0] - a[0]) for a, b in outlet) - (x_hi - x_lo)) > tol:
            raise FileGeometryError("the outlet must be one straight segment (its curves leave a gap)")
    if axisymmetric:
        if min(xs) < -tol:
            raise FileGeometryError(f"an axisymmetric section lies in x = r >= 0; the file reaches x = {min(xs):g}")
        axis = shape.named_edges("axis")
        if not axis or any(abs(a[0]) > tol or abs(b[0]) > tol for a, b in axis):
            raise FileGeometryError("an axisymmetric section needs its physical curve 'axis' on x = 0 (and only "
                                    "there)")
        if equipment == "silo" and min(a[0] for a, b in shape.named_edges("outlet")) > tol:
            raise FileGeometryError("an axisymmetric silo's outlet must start on the axis (a central orifice)")
    elif "axis" in present:
        raise FileGeometryError("physical curve 'axis' is for axisymmetric sections: set scene.axisymmetric: "
                                "true, or name the curve wall")


def _fmt(point) -> str:
    return f"({point[0]:.6g}, {point[1]:.6g})"



class UserGeometry(SceneFamily):
    """scene.family gmsh: the user's .geo file, a silo or a tumbler as its scene.geometry.equipment says."""
    name = "gmsh"
    params = {
        "file": S(None, "a gmsh .geo file (path relative to the case file) of one planar surface in z = 0 (y up, "
                  "against gravity); its physical curves name every boundary: wall, outlet, top, axis "
                  "(docs/scenes.md)", required=True),
        "equipment": S(None, "silo (discharges through its `outlet`; `top` open) or tumbler (closed by `wall` "
                       "only, turning about the rotation centre)", choices=tuple(ALLOWED), required=True),
        "fill_level": F(None, "m", "silos: initial fill height y in the file's coordinates (granular below)",
                        optional=True),
        "fill_fraction": F(None, "-", "tumblers: filled fraction of the section", gt=0, lt=1, optional=True),
        "rotation_centre_x": F(0.0, "m", "tumblers: x of the rotation axis in the file's coordinates (the "
                               "domain is shifted so that the axis is at the origin)"),
        "rotation_centre_y": F(0.0, "m", "tumblers: y of the rotation axis in the file's coordinates"),
    }

    def outline(self, case) -> Outline:
        sc = case.scene
        m = sc.mesh
        finest = min(s for s in (m.size, m.wall_size, m.outlet_size, m.surface_size) if s is not None)
        return outline(sc.geometry, sc.axisymmetric, finest)

    def check(self, case, fail, named_file) -> None:
        """The file is there and describes a domain granflow can mesh (read with gmsh, not meshed), with the
        keys its equipment needs; the file's path is made absolute (the case is a draft still)."""
        super().check(case, fail, named_file)
        sc, g = case.scene, case.scene.geometry
        path = named_file("scene.geometry.file", g.file)
        if path.suffix != ".geo":
            fail("scene.geometry.file", f"{g.file!r}: a gmsh .geo file is needed (its physical curves name the "
                 "boundaries); a .msh cannot take the case's element sizes")
        g["file"] = str(path.resolve())
        if sc.mesh.size is None:
            fail("scene.mesh.size", "required for a user geometry (family gmsh): the element size in the bulk, a "
                 "number > 0 (m)")
        needed = "fill_fraction" if g.equipment == "tumbler" else "fill_level"
        if g[needed] is None:
            fail(f"scene.geometry.{needed}", f"required for a {g.equipment} (a number"
                 + (" in (0, 1))" if needed == "fill_fraction" else ", m)"))
        try:
            shape = self.outline(case)
        except FileGeometryError as exc:
            fail("scene.geometry.file", f"{path.name}: {exc}")
        if g.equipment == "silo":
            _, y_lo, _, y_hi = shape.bounds()
            outlet_y = shape.named_edges("outlet")[0][0][1]
            if not y_lo < g.fill_level < y_hi or g.fill_level <= outlet_y:
                fail("scene.geometry.fill_level", f"must lie above the outlet (y = {outlet_y:g} m) and below the "
                     f"top of the domain (y = {y_hi:g} m)")


register(UserGeometry())
