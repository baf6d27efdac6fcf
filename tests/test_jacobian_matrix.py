"""The Jacobian's matrix (solver.JacobianMatrix): in serial dolfinx assembles into its own CSR arrays, which
the PETSc matrix MUMPS factorises shares; under MPI PETSc's own matrix. Either way the matrix must hold
exactly what PETSc's cell-by-cell insertion makes, strong conditions included (their rows and columns
zero, 1 on the diagonal), and a new assembly must reach the factorisation (PETSc refactorises only a
matrix it knows has changed; test_factorisation_reuse counts that for a whole solve)."""
import numpy as np
import pytest
from dolfinx import fem
from dolfinx.fem.petsc import assemble_matrix, create_matrix
from mpi4py import MPI
from petsc4py import PETSc

from granflow.geometry.mesher import BOUNDARY_IDS
from granflow.physics.model import Model
from granflow.solver import JacobianMatrix
from test_air_relief import sloped_surface
from verification import pin_velocity, rectangle_scene, tumbler_case

N = 8


def bed():
    case = tumbler_case(physics={"segregation": False}, operation={"rotation_speed": 0.0})
    model = Model(case, rectangle_scene(N, N))
    model.initial_state()
    for state in (model.w_n, model.w_nm1, model.w):
        model.assign("phi", sloped_surface, state)
    pin_velocity(model, BOUNDARY_IDS["wall"], lambda x: np.vstack([0.1 * x[1], 0.0 * x[0]]))  # a strong condition
    return model


def petsc_insertion(model, a):
    A = create_matrix(a)
    assemble_matrix(A, a, bcs=model.bcs)
    A.assemble()
    return A


def test_the_matrix_is_what_petsc_insertion_makes_and_its_factors_follow_new_values():
    model = bed()
    pinned = model.bcs[-1].dof_indices()[1]            # owned dofs of the strong condition
    assert MPI.COMM_WORLD.allreduce(pinned, op=MPI.SUM) > 0
    a = fem.form(model.J)
    J = JacobianMatrix(a, model.bcs, MPI.COMM_WORLD)
    assert (J.csr is not None) == (MPI.COMM_WORLD.size == 1)
    J.assemble()
    reference = petsc_insertion(model, a)
    # the same entries, bit for bit: the same cell kernels summed in the same order
    assert (J.mat - reference).norm(PETSc.NormType.INFINITY) == 0.0
    assert reference.norm() > 0.0
    rows = model.bcs[-1].dof_indices()[0][:pinned]          # local rows of the owned pinned dofs
    assert np.all(J.mat.getDiagonal().array[rows] == 1.0)

    ksp = PETSc.KSP().create(MPI.COMM_WORLD)
    ksp.setOptionsPrefix("jacobian_matrix_test_")
    opts = PETSc.Options()
    for key, value in {"ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"}.items():
        opts["jacobian_matrix_test_" + key] = value
    ksp.setOperators(J.mat)
    ksp.setFromOptions()
    b = J.mat.createVecLeft()
    b.set(1.0)
    x, r = b.duplicate(), b.duplicate()
    ksp.solve(b, x)
    # new values: the bed's surface moved, the Jacobian changes; the solve must use the new matrix
    model.assign("phi", lambda x: sloped_surface(x) + 0.1, model.w)
    J.assemble()
    changed = petsc_insertion(model, a)
    assert (J.mat - changed).norm(PETSc.NormType.INFINITY) == 0.0
    assert (changed - reference).norm(PETSc.NormType.INFINITY) > 0.0
    ksp.solve(b, x)
    changed.mult(x, r)
    r.axpy(-1.0, b)
    assert r.norm() < 1e-10 * b.norm()            # MUMPS's backward error on a 10^3-dof system is ~1e-14
    ksp.destroy()
    for key in ("ksp_type", "pc_type", "pc_factor_mat_solver_type"):
        opts.delValue("jacobian_matrix_test_" + key)


def test_the_shared_arrays_are_refused_on_more_than_one_rank():
    """The CSR arrays hold one rank's rows: asked for under MPI, JacobianMatrix says so; the PETSc path
    (shared_csr false) is available in serial too."""
    model = bed()
    a = fem.form(model.J)
    if MPI.COMM_WORLD.size > 1:
        with pytest.raises(ValueError, match="serial"):
            JacobianMatrix(a, model.bcs, MPI.COMM_WORLD, shared_csr=True)
    petsc = JacobianMatrix(a, model.bcs, MPI.COMM_WORLD, shared_csr=False)
    assert petsc.csr is None
    petsc.assemble()
    assert (petsc.mat - petsc_insertion(model, a)).norm(PETSc.NormType.INFINITY) == 0.0
