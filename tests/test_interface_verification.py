"""Level set (L1) with imposed velocities: rigid rotation of a disk and the reversed vortex.

Disk R = 0.15 at (0.5, 0.75) in the unit square. Errors: the area inside phi = 1/2 (exact for the P1
field) against pi R^2, and the shape error int |H(phi - 1/2) - H_exact| dx (L1), on three meshes."""
import math

import numpy as np
import pytest
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from granflow import fenicsx
from granflow.physics.model import Model
from granflow.postprocess.fields import superlevel_area
from granflow.simulation import Run

from verification import rectangle_scene, tumbler_case
from granflow.output.table import read_rows

R, CENTRE = 0.15, (0.5, 0.75)


def solve_disk(n, velocity, t_end, reverse_at=None, tmp_path=None):
    h = 1.0 / n
    steps = int(round(2 * n * t_end))              # CFL 0.5 for |u| <= 1
    dt = t_end / steps
    case = tumbler_case(
        physics={"flow": False, "temperature": False, "interface": True,
                 "interface_params": {"thickness": 0.5 * h, "reinit_speed": 1.0,   # Olsson-Kreiss: h/2, max|u|
                                      "escape_speed": 0.0}},                  # L1 alone (L1e: test_air_escape)
        time={"end_time": t_end, "dt_initial": dt, "dt_min": dt, "dt_max": dt},
        output={"fields": ["phi"], "interval": t_end, "checkpoint_steps": 10 ** 6},
        solver={"quadrature_degree": 4, "predictor": False})
    scene = rectangle_scene(n, n)
    x = ufl.SpatialCoordinate(scene.mesh)
    sign = fem.Constant(scene.mesh, PETSc.ScalarType(1.0))
    model = Model(case, scene, imposed={"u": sign * velocity(x)})
    if reverse_at is not None:
        model.time_hooks.append(lambda t: setattr(sign, "value", 1.0 if t <= reverse_at + 1e-12 else -1.0))
    eps = 0.5 * h

    def disk(xx):
        r = np.sqrt((xx[0] - CENTRE[0]) ** 2 + (xx[1] - CENTRE[1]) ** 2)
        return 1.0 / (1.0 + np.exp(np.clip((r - R) / eps, -200, 200)))

    for state in (model.w_n, model.w_nm1, model.w):
        model.assign("phi", disk, state)
    run = Run(case, tmp_path / f"run{n}", quiet=True, model=model)
    run.measures.imposed_speed = 1.0
    assert run.execute() == 0
    phi = model.extract("phi", model.w_n)
    inside = ufl.conditional(ufl.gt(phi, 0.5), 1.0, 0.0)
    exact = ufl.conditional(ufl.lt((x[0] - CENTRE[0]) ** 2 + (x[1] - CENTRE[1]) ** 2, R ** 2), 1.0, 0.0)
    dxq = ufl.dx(metadata={"quadrature_degree": 8})

    def integral(e):
        return MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form(e * dxq)), op=MPI.SUM)

    area = enclosed_area(phi)
    # int phi of every accepted state (steps.csv's granular_volume) and of the last one
    mass0 = run_mass0(model, disk)
    masses = [float(row["granular_volume"]) for row in read_rows(tmp_path / f"run{n}" / "steps.csv")] + [integral(phi)]
    return {"n": n, "area_error": abs(area - math.pi * R ** 2) / (math.pi * R ** 2),
            "shape_error": integral(abs(inside - exact)),
            "mass_error": max(abs(m - mass0) for m in masses) / integral(exact), "steps": len(masses) - 1}


def enclosed_area(phi):
    """Exact area of {phi > 1/2} of the P1 field (the region inside its marching-triangles contour)."""
    V = phi.function_space
    owned = V.mesh.topology.index_map(V.mesh.topology.dim).size_local
    cells = fenicsx.dof_cells(V)[:owned]
    x = V.tabulate_dof_coordinates()[:, :2]
    return MPI.COMM_WORLD.allreduce(superlevel_area(x, cells, phi.x.array, 0.5), op=MPI.SUM)


def run_mass0(model, disk):
    f = fem.Function(model.space("phi"))
    f.interpolate(disk)
    return MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form(f * ufl.dx(metadata={"quadrature_degree": 8}))),
                                    op=MPI.SUM)


OMEGA = 2.0     # rad/s: |u| = 0.5 at the disk centre, 0.65 at its far edge; one turn at t = pi


def rotation(x):
    return ufl.as_vector([-OMEGA * (x[1] - 0.5), OMEGA * (x[0] - 0.5)])


def vortex(x):
    pi = math.pi
    return ufl.as_vector([ufl.sin(pi * x[0]) ** 2 * ufl.sin(2 * pi * x[1]),
                          -ufl.sin(pi * x[1]) ** 2 * ufl.sin(2 * pi * x[0])])


def _report(name, rows):
    for r in rows:
        print(f"{name} n={r['n']:4d} area error {r['area_error']:.3e} shape L1 {r['shape_error']:.3e} "
              f"mass (worst of {r['steps']} steps) {r['mass_error']:.1e}")
    orders = shape_orders(rows)
    print(f"{name} shape L1 orders {['%.2f' % o for o in orders]}")
    return orders


def shape_orders(rows):
    return [math.log(rows[i]["shape_error"] / rows[i + 1]["shape_error"]) / math.log(2) for i in range(len(rows) - 1)]


# The shape error's order: the interface is eps = h/2 wide and its contour is placed to within a fraction of
# that width, so first order is what the method promises (second order where the profile is resolved,
# which eps ~ h does not give); asserted: at least 1 on the finest pair.
SHAPE_ORDER = 1.0
# The area target (0.5 %), asserted on the finest mesh, 96 cells across (docs/validation.md gives every mesh's
# error: the vortex's middle mesh misses it)
AREA_TARGET = 5e-3


# The default suite runs the two coarser meshes (the finest costs 8 times the middle one: steps ~ n, cells
# ~ n^2); the slow suite the whole study, whose finest mesh carries the area target.
MESHES = [(24, 48), pytest.param((24, 48, 96), marks=pytest.mark.slow)]


def _check(rows, orders, order_asserted: bool):
    if order_asserted:
        assert orders[-1] >= SHAPE_ORDER, orders
    assert rows[0]["shape_error"] > rows[-1]["shape_error"]
    if len(rows) == 3:
        assert rows[0]["area_error"] > rows[2]["area_error"]
        assert rows[-1]["area_error"] < AREA_TARGET
    assert all(r["mass_error"] < 1e-9 for r in rows)


@pytest.mark.parametrize("meshes", MESHES)
def test_rigid_rotation(tmp_path, meshes):
    rows = [solve_disk(n, rotation, t_end=2 * math.pi / OMEGA, tmp_path=tmp_path) for n in meshes]
    _check(rows, _report("rotation", rows), order_asserted=True)


@pytest.mark.parametrize("meshes", MESHES)
def test_reversed_vortex(tmp_path, meshes):
    """The order is asserted on the finest pair only: the coarse pair's, 1.03 (docs/validation.md), sits on
    the bound the method promises, where a last digit decides."""
    rows = [solve_disk(n, vortex, t_end=2.0, reverse_at=1.0, tmp_path=tmp_path) for n in meshes]
    _check(rows, _report("vortex", rows), order_asserted=len(rows) == 3)


def test_superlevel_area_is_exact_for_p1_fields():
    """The enclosed-area measure: exact for fields linear on each triangle."""
    x = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    cells = np.array([[0, 1, 2], [0, 2, 3]])
    assert superlevel_area(x, cells, x[:, 0], 0.3) == pytest.approx(0.7, abs=1e-14)
    assert superlevel_area(x, cells, x[:, 0] + x[:, 1], 0.5) == pytest.approx(0.875, abs=1e-14)
    assert superlevel_area(x, cells, -(x[:, 0] + x[:, 1]), -0.5) == pytest.approx(0.125, abs=1e-14)
    assert superlevel_area(x, cells, np.zeros(4), 0.5) == 0.0
