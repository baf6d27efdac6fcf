"""Reading fields.h5 (P1 vertex values written by output/fields.py) and sampling them."""
from __future__ import annotations

from pathlib import Path
from typing import Dict

import h5py
import numpy as np


class FieldSeries:
    """The mesh and the time series of a run's fields.h5."""

    def __init__(self, run_dir: Path):
        self.path = Path(run_dir) / "fields.h5"
        with h5py.File(self.path, "r") as h5:
            self.x = h5["Mesh/mesh/geometry"][:, :2]
            self.cells = h5["Mesh/mesh/topology"][:].astype(np.int64)
            self.names = list(h5["Function"].keys())
            first = self.names[0]
            self.keys = sorted(h5[f"Function/{first}"].keys(), key=lambda k: float(k.replace("_", ".")))
        self.times = [float(k.replace("_", ".")) for k in self.keys]

    def at(self, index: int) -> Dict[str, np.ndarray]:
        """{field: vertex values} at output `index` (vectors as (N, 2))."""
        key = self.keys[index]
        out = {}
        with h5py.File(self.path, "r") as h5:
            for name in self.names:
                if key in h5[f"Function/{name}"]:
                    v = h5[f"Function/{name}/{key}"][:]
                    out[name] = v[:, :2] if v.shape[1] > 1 else v[:, 0]
        return out


def cell_areas(x: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Areas of the P1 triangles `cells` (vertex indices into x)."""
    p = x[cells]
    return 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))


def cell_mean(values: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """The vertex mean of a P1 field (scalar or vector) on each triangle."""
    return values[cells].mean(axis=1)


def level_segments(x: np.ndarray, cells: np.ndarray, values: np.ndarray, level: float) -> np.ndarray:
    """Marching triangles: the segments (M, 2, 2) of the contour values = level of a P1 field."""
    v = values[cells] - level
    segments = []
    for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        # triangles where vertex a is alone on its side
        alone = (np.sign(v[:, a]) != np.sign(v[:, b])) & (np.sign(v[:, b]) == np.sign(v[:, c])) & (v[:, a] != 0)
        idx = np.where(alone)[0]
        if idx.size == 0:
            continue
        pa, pb, pc = x[cells[idx, a]], x[cells[idx, b]], x[cells[idx, c]]
        tb = (v[idx, a] / (v[idx, a] - v[idx, b]))[:, None]
        tc = (v[idx, a] / (v[idx, a] - v[idx, c]))[:, None]
        segments.append(np.stack([pa + tb * (pb - pa), pa + tc * (pc - pa)], axis=1))
    return np.concatenate(segments) if segments else np.zeros((0, 2, 2))


def superlevel_area(x: np.ndarray, cells: np.ndarray, values: np.ndarray, level: float) -> float:
    """Exact area of {values > level} for a P1 field: in each triangle the region is the triangle, none
    of it, or the sub-triangle cut off by the contour (the complement of one), the region whose
    boundary `level_segments` draws."""
    v = values[cells] - level
    above = v > 0
    count = above.sum(axis=1)
    fraction = (count == 3).astype(float)
    for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        # vertex a alone on its side: the corner triangle at a spans t_b t_c of the cell
        alone = (above[:, a] != above[:, b]) & (above[:, b] == above[:, c])
        t = (v[alone, a] / (v[alone, a] - v[alone, b])) * (v[alone, a] / (v[alone, a] - v[alone, c]))
        fraction[alone] = np.where(above[alone, a], t, 1.0 - t)
    return float((fraction * cell_areas(x, cells)).sum())


def rotation_matrix(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def interpolator(x: np.ndarray, cells: np.ndarray, values: np.ndarray):
    """Linear interpolation of a P1 field at arbitrary points (NaN outside the mesh)."""
    import matplotlib.tri as mtri

    tri = mtri.Triangulation(x[:, 0], x[:, 1], cells)
    if values.ndim == 1:
        f = mtri.LinearTriInterpolator(tri, values)
        return lambda p: np.ma.filled(f(p[:, 0], p[:, 1]), np.nan)
    fs = [mtri.LinearTriInterpolator(tri, values[:, i]) for i in range(values.shape[1])]
    return lambda p: np.stack([np.ma.filled(f(p[:, 0], p[:, 1]), np.nan) for f in fs], axis=1)

