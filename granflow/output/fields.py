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

class FieldWriter:
    def __init__(self, path: Path, mesh, expressions: Dict[str, object], names: List[str]):
        self.mesh = mesh
        V1 = fenicsx.lagrange_space(mesh, 1)
        Vv = fenicsx.lagrange_space(mesh, 1, vector=True)
        self.items = []
        for name in names:
            expr = expressions[name]
            V = Vv if len(ufl.shape(expr)) == 1 else V1
            f = fem.Function(V, name=name)
            self.items.append((f, fenicsx.expression(expr, V)))
        self.file = XDMFFile(mesh.comm, str(path), "w")
        self.file.write_mesh(mesh)

    def write(self, t: float) -> None:
        for f, expr in self.items:
            f.interpolate(expr)
            if not np.all(np.isfinite(f.x.array)):
                raise FloatingPointError(f"field {f.name} is not finite at t = {t:g}: not written")
        for f, _ in self.items:
            self.file.write_function(f, t)

    def close(self) -> None:
        self.file.close()
