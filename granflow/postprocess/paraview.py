"""Views of a run's fields for ParaView, made from its HDF5 files after the run.

dolfinx writes each function as its own temporal grid, so ParaView opens fields.xdmf as one block per
field, and a resumed run's later part goes to fields_from_<step>.h5. This module rewrites fields.xdmf as one
time series whose every step is one grid carrying all fields (over all the run's parts), and, for
tumblers, writes fields_lab.xdmf: the same series in the lab frame (the mesh turned with the drum, gravity
pointing down, u_lab in lab axes; the vertex coordinates and u_lab of each time are in fields_lab.h5, the
scalar fields are read from the run's own files).

The HDF5 layout read here is dolfinx's XDMFFile's (the same on 0.5.2, 0.9 and 0.11), named once in
postprocess/fields.py: /Mesh/mesh/{geometry,
topology} and /Function/<name>/<time key> with vertex values (vectors padded to three components).
"""
from __future__ import annotations

import io
from pathlib import Path
from typing import List, Optional
from xml.sax.saxutils import quoteattr

import h5py
import numpy as np

from ..disk import replace_bytes, replace_text
from .fields import FUNCTIONS, GEOMETRY, TOPOLOGY, FieldSeries, function_dataset
from .tumbler import to_lab


def _attribute(name: str, shape, ref: str) -> str:
    kind = "Vector" if len(shape) > 1 and shape[1] > 1 else "Scalar"
    dims = " ".join(str(n) for n in shape)
    return (f'        <Attribute Name={quoteattr(name)} AttributeType="{kind}" Center="Node">\n'
            f'          <DataItem Dimensions="{dims}" Format="HDF">{ref}</DataItem>\n        </Attribute>\n')


def _grid(t: float, topo_ref: str, topo_shape, geom_ref: str, geom_shape, attributes: str) -> str:
    return (f'      <Grid Name="fields" GridType="Uniform">\n        <Time Value="{t!r}" />\n'
            f'        <Topology TopologyType="Triangle" NumberOfElements="{topo_shape[0]}" NodesPerElement="3">\n'
            f'          <DataItem Dimensions="{topo_shape[0]} 3" NumberType="Int" Format="HDF">{topo_ref}'
            f'</DataItem>\n        </Topology>\n        <Geometry GeometryType="XY">\n'
            f'          <DataItem Dimensions="{geom_shape[0]} 2" Format="HDF">{geom_ref}</DataItem>\n'
            f'        </Geometry>\n{attributes}      </Grid>\n')


def _document(grids: List[str]) -> str:
    return ('<?xml version="1.0"?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n<Xdmf Version="3.0">\n  <Domain>\n'
            '    <Grid Name="fields" GridType="Collection" CollectionType="Temporal">\n' + "".join(grids)
            + "    </Grid>\n  </Domain>\n</Xdmf>\n")


def write_views(run_dir: Path, rotation_speed: Optional[float] = None,
                series: Optional[FieldSeries] = None) -> List[Path]:
    """Rewrite fields.xdmf as one grid per time with every field; for a tumbler (rotation_speed given)
    also fields_lab.xdmf and fields_lab.h5. `series`: the run's FieldSeries, where the caller has read it.
    Returns the files written."""
    run_dir = Path(run_dir)
    series = (series or FieldSeries(run_dir)).entries
    if not series:
        return []
    grids = []
    lab_h5 = run_dir / "fields_lab.h5"
    # fields_lab.h5 is built in memory and written as one file (disk.replace_bytes: a full disk is one
    # WriteError, and no half-written HDF5 file is left to h5py's closing)
    lab = io.BytesIO() if rotation_speed is not None else None
    lab_grids = _lab_and_grids(series, grids, lab, lab_h5.name, rotation_speed)
    written = [run_dir / "fields.xdmf"]
    replace_text(written[0], _document(grids))
    if lab_grids is not None:
        replace_bytes(lab_h5, lab.getvalue())
        replace_text(run_dir / "fields_lab.xdmf", _document(lab_grids))
        written += [run_dir / "fields_lab.xdmf", lab_h5]
    return written


def _lab_and_grids(series, grids: List[str], lab_file, lab_name: str,
                   rotation_speed: Optional[float]) -> Optional[List[str]]:
    """grids <- each time's grid of the run's own files; with a rotation speed, the lab frame's HDF5 file
    (fields_lab.h5, named lab_name in the grids) written into lab_file and its grids returned (else None)."""
    lab_grids = []
    lab = h5py.File(lab_file, "w") if rotation_speed is not None else None
    try:
        for i, (t, part, key) in enumerate(series):
            with h5py.File(part, "r") as h5:
                fields = {n: h5[function_dataset(n, key)].shape for n in h5[FUNCTIONS] if key in h5[f"{FUNCTIONS}/{n}"]}
                topo, geom = h5[TOPOLOGY].shape, h5[GEOMETRY].shape
                attrs = "".join(_attribute(n, s, f"{part.name}:/{function_dataset(n, key)}")
                                for n, s in sorted(fields.items()))
                grids.append(_grid(t, f"{part.name}:/{TOPOLOGY}", topo,
                                   f"{part.name}:/{GEOMETRY}", geom, attrs))
                if lab is None:
                    continue
                x = h5[GEOMETRY][:, :2]
                vectors = {n: h5[function_dataset(n, key)][:, :2] for n, s in fields.items() if n == "u_lab"}
                xl, vl = to_lab(x, vectors, t, rotation_speed)
                lab.create_dataset(f"geometry/{i}", data=xl)
                lab_attrs = ""
                for n, s in sorted(fields.items()):
                    if n == "u":             # the tumbler-frame velocity has no meaning in the lab's axes
                        continue
                    if n in vl:
                        padded = np.zeros((vl[n].shape[0], 3))
                        padded[:, :2] = vl[n]
                        lab.create_dataset(f"{n}/{i}", data=padded)
                        lab_attrs += _attribute(n, padded.shape, f"{lab_name}:/{n}/{i}")
                    else:
                        lab_attrs += _attribute(n, s, f"{part.name}:/{function_dataset(n, key)}")
                lab_grids.append(_grid(t, f"{part.name}:/{TOPOLOGY}", topo, f"{lab_name}:/geometry/{i}",
                                       xl.shape, lab_attrs))
    finally:
        if lab is not None:
            lab.close()
    return lab_grids if lab is not None else None
