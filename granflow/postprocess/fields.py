"""Reading a run's fields (P1 vertex values written by output/fields.py, every part of a resumed run) and
sampling them."""
from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, List, Tuple

import h5py
import numpy as np


# Where dolfinx's XDMFFile puts the mesh and the functions in its HDF5 file (the layout every reader here
# goes through): the vertex coordinates, the cells' vertices, and one dataset per function and output time.
GEOMETRY = "Mesh/mesh/geometry"
TOPOLOGY = "Mesh/mesh/topology"
FUNCTIONS = "Function"


def function_dataset(name: str, key: str) -> str:
    """The dataset of function `name` at the output whose key is `key` (its time, as dolfinx writes it)."""
    return f"{FUNCTIONS}/{name}/{key}"


def field_files(run_dir: Path) -> List[Path]:
    """fields.h5 and a resumed run's parts fields_from_<step>.h5, in the order they were written."""
    run_dir = Path(run_dir)
    later = sorted(run_dir.glob("fields_from_*.h5"), key=lambda p: int(re.findall(r"\d+", p.stem)[-1]))
    return [p for p in [run_dir / "fields.h5"] + later if p.is_file()]


def readable(path: Path) -> bool:
    """The HDF5 file opens and holds its mesh (not one a kill damaged while it was being written)."""
    try:
        with h5py.File(path, "r") as h5:
            return GEOMETRY in h5 and TOPOLOGY in h5
    except OSError:
        return False


class FieldSeries:
    """The mesh and the time series of a run's fields, over every part of a resumed run (a later part's
    output at a time overrides an earlier one's). A part that cannot be read (a run killed while writing
    it) is left out and named in `lost`."""

    def __init__(self, run_dir: Path):
        parts = field_files(run_dir)
        if not parts:
            raise FileNotFoundError(f"{run_dir}: no fields.h5")
        files = [p for p in parts if readable(p)]
        self.lost = [p for p in parts if p not in files]
        if not files:
            raise FileNotFoundError(f"{run_dir}: no readable field file ({', '.join(p.name for p in parts)} damaged)")
        self.path = files[0]
        with h5py.File(self.path, "r") as h5:
            self.x = h5[GEOMETRY][:, :2]
            self.cells = h5[TOPOLOGY][:].astype(np.int64)
        by_time: Dict[float, Tuple[float, Path, str]] = {}
        names: List[str] = []
        for part in files:
            with h5py.File(part, "r") as h5:
                if part != self.path and not np.array_equal(h5[GEOMETRY][:, :2], self.x):
                    raise ValueError(f"{part}: its mesh differs from {self.path.name}'s (resumed on other ranks?)")
                if FUNCTIONS not in h5:
                    continue
                names += [n for n in h5[FUNCTIONS] if n not in names]
                # an output is there when every field of the part has it (a write that failed or was killed
                # midway leaves some fields of its time written)
                keys = set.intersection(*(set(h5[f"{FUNCTIONS}/{n}"]) for n in h5[FUNCTIONS]))
                for key in keys:
                    t = float(key.replace("_", "."))
                    by_time[round(t, 12)] = (t, part, key)
        self.names = names
        self.entries = [by_time[k] for k in sorted(by_time)]     # (time, h5 file, time key) per output
        self.times = [e[0] for e in self.entries]

    def at(self, index: int) -> Dict[str, np.ndarray]:
        """{field: vertex values} at output `index` (vectors as (N, 2))."""
        _, part, key = self.entries[index]
        out = {}
        with h5py.File(part, "r") as h5:
            for name in self.names:
                if name in h5[FUNCTIONS] and key in h5[f"{FUNCTIONS}/{name}"]:
                    v = h5[function_dataset(name, key)][:]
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


_TRIANGULATION = {}           # the last mesh's triangulation, whose point locator costs 3 ms to build


def triangulation(x: np.ndarray, cells: np.ndarray):
    """matplotlib's Triangulation of the mesh, reused while the same vertices and cells come again (a
    report interpolates several fields on each frame's mesh: its point locator is built once a frame)."""
    import matplotlib.tri as mtri

    last = _TRIANGULATION.get("last")
    if last is not None and np.array_equal(last[0], x) and np.array_equal(last[1], cells):
        return last[2]
    tri = mtri.Triangulation(x[:, 0], x[:, 1], cells)
    _TRIANGULATION["last"] = (x.copy(), cells.copy(), tri)
    return tri


def interpolator(x: np.ndarray, cells: np.ndarray, values: np.ndarray):
    """Linear interpolation of a P1 field at arbitrary points (NaN outside the mesh)."""
    import matplotlib.tri as mtri

    tri = triangulation(x, cells)
    if values.ndim == 1:
        f = mtri.LinearTriInterpolator(tri, values)
        return lambda p: np.ma.filled(f(p[:, 0], p[:, 1]), np.nan)
    fs = [mtri.LinearTriInterpolator(tri, values[:, i]) for i in range(values.shape[1])]
    return lambda p: np.stack([np.ma.filled(f(p[:, 0], p[:, 1]), np.nan) for f in fs], axis=1)

