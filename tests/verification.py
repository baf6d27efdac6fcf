"""Helpers for verification problems on their own meshes (unit square, channels)."""
import numpy as np
from dolfinx import mesh as dmesh
from mpi4py import MPI

from granflow.case import resolve
from granflow.geometry.mesher import SceneMesh, tag_boundaries
from granflow.geometry.shapes import Outline


def rectangle_scene(nx, ny, width=1.0, height=1.0, markers=None, comm=MPI.COMM_WORLD, diagonal="crossed"):
    """A structured triangle mesh of [0, width] x [0, height], boundaries tagged by `markers`
    (default: every boundary facet is `wall`)."""
    mesh = dmesh.create_rectangle(comm, [np.array([0.0, 0.0]), np.array([width, height])], [nx, ny],
                                  dmesh.CellType.triangle, diagonal=getattr(dmesh.DiagonalType, diagonal))
    markers = markers or {"wall": lambda x: np.full(x.shape[1], True)}
    tags = tag_boundaries(mesh, markers)
    outline = Outline("drum", vertices=[(0, 0), (width, 0), (width, height), (0, height)],
                      edge_names=["wall"] * 4, fill_level=height)
    return SceneMesh(mesh, None, tags, outline)


def tumbler_case(**sections):
    """A resolved case of family drum (a closed box for the solver) with the given sections."""
    raw = {"name": "verification", "scene": {"family": "drum"}}
    for key, value in sections.items():
        raw[key] = value
    return resolve(raw, "<verification>")
