"""fields.xdmf: one time series of the requested fields, interpolated to P1 (vectors to P1 vectors).

Names and units (README): u [m/s] (tumbler frame), u_lab [m/s], p [Pa], theta [m^2/s^2], phi [-],
eta [Pa s], shear_rate [1/s], inertial_number [-], omega [-], fines [-], mean_diameter [m]."""
from __future__ import annotations

from pathlib import Path
from typing import Dict, List

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.io import XDMFFile

from .. import fenicsx
from ..disk import quiet_hdf5, writing

class FieldWriter:
    """The file is closed between outputs (opened to append for each): a run killed at any moment, even by
    SIGKILL, leaves every output written before the current one readable, in the .h5 and the .xdmf. A write
    that fails (a full disk) is a disk.WriteError naming the .h5, HDF5's own report silenced."""

    def __init__(self, path: Path, mesh, expressions: Dict[str, object], names: List[str]):
        self.mesh, self.path = mesh, Path(path)
        V1 = fenicsx.lagrange_space(mesh, 1)
        Vv = fenicsx.lagrange_space(mesh, 1, vector=True)
        self.items = []
        for name in names:
            expr = expressions[name]
            V = Vv if len(ufl.shape(expr)) == 1 else V1
            f = fem.Function(V, name=name)
            self.items.append((f, fenicsx.expression(expr, V)))
        quiet_hdf5()
        with writing(self.path.with_suffix(".h5"), hdf5=True), XDMFFile(mesh.comm, str(self.path), "w") as xdmf:
            xdmf.write_mesh(mesh)

    def write(self, t: float) -> None:
        for f, expr in self.items:
            f.interpolate(expr)
            if not np.all(np.isfinite(f.x.array)):
                raise FloatingPointError(f"field {f.name} is not finite at t = {t:g}: not written")
        with writing(self.path.with_suffix(".h5"), hdf5=True), XDMFFile(self.mesh.comm, str(self.path), "a") as xdmf:
            for f, _ in self.items:
                xdmf.write_function(f, t)

    def close(self) -> None:
        """Nothing is held open between outputs."""
