"""granflow/fenicsx.py, the one module that knows how the dolfinx releases differ: each function gives the
same answer on every release (these tests run on Debian 12's 0.5.2, Debian 13's 0.9 and PyPI's 0.11), with
values known exactly on a unit square of 2 x 2 squares cut in two (9 vertices, 8 triangles)."""
import dolfinx
import numpy as np
import pytest
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc

from granflow import fenicsx


@pytest.fixture(scope="module")
def square():
    return dmesh.create_unit_square(MPI.COMM_SELF, 2, 2)


def test_elements_and_spaces_have_their_dofs(square):
    p1 = fenicsx.lagrange_space(square, 1)
    p2v = fenicsx.lagrange_space(square, 2, vector=True)
    taylor_hood = fenicsx.function_space(square, fenicsx.mixed([fenicsx.lagrange(square, 2, vector=True),
                                                                fenicsx.lagrange(square, 1)]))
    size = lambda V: V.dofmap.index_map.size_global * V.dofmap.index_map_bs  # noqa: E731
    assert size(p1) == 9                  # the vertices
    assert size(p2v) == 2 * 25            # 5 x 5 nodes, two components
    assert size(taylor_hood) == 59
    velocity, u_dofs = fenicsx.collapse(taylor_hood.sub(0))
    pressure, p_dofs = fenicsx.collapse(taylor_hood.sub(1))
    assert size(velocity) == 50 and size(pressure) == 9
    # each subspace's dofs are its own places in the mixed space's array, together all of them once
    assert u_dofs.ndim == 1 and u_dofs.size == 50 and p_dofs.size == 9
    assert np.array_equal(np.sort(np.concatenate([u_dofs, p_dofs])), np.arange(59))
    assert fenicsx.mixed([fenicsx.lagrange(square, 1)]) == fenicsx.lagrange(square, 1)


def test_cell_tables_index_the_vertices(square):
    cells = fenicsx.geometry_cells(square)
    V = fenicsx.lagrange_space(square, 1)
    dofs = fenicsx.dof_cells(V)
    assert cells.shape == (8, 3) and dofs.shape == (8, 3)
    # each cell's P1 dofs sit on its geometry nodes
    np.testing.assert_allclose(V.tabulate_dof_coordinates()[dofs], square.geometry.x[cells], atol=1e-15)
    # the cells' sizes: every triangle's longest edge is a half square's diagonal
    np.testing.assert_allclose(fenicsx.cell_sizes(square, np.arange(8, dtype=np.int32)), np.sqrt(2) / 2, rtol=1e-14)


def test_interpolation_points_and_expressions(square):
    V = fenicsx.lagrange_space(square, 1)
    assert fenicsx.interpolation_points(V).shape == (3, 2)   # a P1 triangle's vertices
    f = fem.Function(V)
    x = ufl.SpatialCoordinate(square)
    f.interpolate(fenicsx.expression(2 * x[0] + x[1], V))
    coords = V.tabulate_dof_coordinates()
    np.testing.assert_allclose(f.x.array, 2 * coords[:, 0] + coords[:, 1], atol=1e-14)
    # the PETSc vector shares the values
    fenicsx.petsc_vec(f).set(3.0)
    assert np.all(f.x.array == 3.0)


def test_the_shared_csr_matrix_is_petscs_and_reads_dolfinx_values(square):
    V = fenicsx.lagrange_space(square, 1)
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    a = fem.form(u * v * ufl.dx)
    shared = fenicsx.SharedCSR(a, MPI.COMM_SELF)
    shared.zero()
    shared.assemble([])
    shared.mat.assemble()
    reference = fenicsx.create_matrix(a)
    fenicsx.assemble_matrix(reference, a, [])
    reference.assemble()
    assert (shared.mat - reference).norm(PETSc.NormType.INFINITY) < 1e-16
    assert abs(shared.mat.getValuesCSR()[2].sum() - 1.0) < 1e-14      # the mass matrix sums to the area
    # what dolfinx writes is what PETSc reads, without a copy: the arrays are one
    shared.csr.data[:] = 7.0
    shared.mat.assemble()
    assert np.all(shared.mat.getValuesCSR()[2] == 7.0)
    shared.zero()
    shared.mat.assemble()
    assert shared.mat.norm(PETSc.NormType.INFINITY) == 0.0


def test_lifting_and_strong_conditions_set_alpha_times_g_minus_x0(square):
    """The residual path of the Newton solver: b = alpha (g - x0) at the constrained dofs."""
    V = fenicsx.lagrange_space(square, 1)
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    boundary = dmesh.locate_entities_boundary(square, 1, lambda x: np.isclose(x[0], 0.0))
    dofs = fem.locate_dofs_topological(V, 1, boundary)
    bc = fem.dirichletbc(PETSc.ScalarType(2.0), dofs, V)
    L = fem.form(fem.Constant(square, PETSc.ScalarType(0.0)) * v * ufl.dx)
    a = fem.form(ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx)
    b = fenicsx.create_vector(L)
    x0 = fenicsx.create_vector(L)
    x0.set(0.5)
    with b.localForm() as local:
        local.set(0.0)
    fenicsx.assemble_vector(b, L)
    fenicsx.apply_lifting(b, a, [bc], x0, alpha=-1.0)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    fenicsx.set_bc(b, [bc], x0, alpha=-1.0)
    np.testing.assert_allclose(b.array[dofs], -1.0 * (2.0 - 0.5), rtol=1e-14)
    # the lifting: b = -alpha A (g - x0) on the free rows next to the boundary = +1.5 A[free, bc] . 1
    A = fenicsx.create_matrix(a)
    fenicsx.assemble_matrix(A, a, [])
    A.assemble()
    free = np.setdiff1d(np.arange(9), dofs)
    column = A.getValues(free.astype(PETSc.IntType), dofs.astype(PETSc.IntType)).sum(axis=1)
    np.testing.assert_allclose(b.array[free], 1.5 * column, atol=1e-14)


def test_an_unsupported_release_is_refused(monkeypatch, capsys):
    assert fenicsx.main() == 0
    assert f"dolfinx {dolfinx.__version__}" in capsys.readouterr().out
    monkeypatch.setattr(dolfinx, "__version__", "0.3.0")
    assert fenicsx.main() == 2
    said = capsys.readouterr().err
    assert "dolfinx 0.3 is not a release granflow supports" in said and "0.5, 0.9, 0.11" in said
