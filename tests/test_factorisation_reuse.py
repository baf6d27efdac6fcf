"""Newton-Krylov on the last LU factorisation (solver.reuse_factorisation): GMRES preconditioned with factors
kept across a step's Newton iterations solves the same Newton systems, so a slumping bed's first steps
reach the same state as a new LU every iteration, with fewer factorisations. The factorisations are
counted by PETSc's own log (MatLUFactorNum), so the count cannot drift from what PETSc did: SNES sets the
preconditioner's reuse flag itself after each Jacobian, and a flag set on the KSP is overwritten."""
import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from granflow.physics.model import Model
from granflow.solver import NonlinearSolver
from test_air_relief import DT, EPS, N, sloped_surface
from verification import rectangle_scene, tumbler_case

STEPS = 4
ATOL = 1e-10               # residual density both solves reach
# GMRES solves each Newton system to 1e-10 here (the case's default, 1e-4, makes Newton inexact: its state
# then differs by what the residual tolerance leaves free, 5e-8 of the state's scale in this bed, measured).
# Both then take the same Newton steps, and their states agree within 1e-8 of the state's scale (set
# before measuring).
KRYLOV_RTOL = 1e-10
STATE_TOLERANCE = 1e-8


def slump(reuse):
    """STEPS BDF1 steps of a slumping bed: the final state, the Newton iterations, the solver's counts and
    PETSc's count of LU factorisations."""
    PETSc.Log.begin()
    case = tumbler_case(
        material={"air_viscosity": 1e-3},
        physics={"segregation": False, "interface_params": {"thickness": EPS}},
        operation={"rotation_speed": 0.0},
        time={"dt_initial": DT},
        solver={"reuse_factorisation": reuse, "krylov_rtol": KRYLOV_RTOL, "atol": ATOL, "rtol": 1e-12})
    model = Model(case, rectangle_scene(N, N, width=1.0, height=1.0))
    model.initial_state()
    for state in (model.w_n, model.w_nm1, model.w):
        model.assign("phi", sloped_surface, state)
    solver = NonlinearSolver(model, case)
    lu = PETSc.Log.Event("MatLUFactorNum")
    lu0 = lu.getPerfInfo()["count"]
    iterations = 0
    for k in range(STEPS):
        model.set_time(DT * (k + 1))
        model.ctx.ddt.set(DT, None, 1)
        result = solver.solve()
        assert result.converged, (reuse, k, result.reason_name)
        iterations += result.iterations
        model.w_nm1.x.array[:] = model.w_n.x.array
        model.w_n.x.array[:] = model.w.x.array
    counts = solver.linear_counts()
    factorised = lu.getPerfInfo()["count"] - lu0
    state = model.w.x.array[:model.W.dofmap.index_map.size_local * model.W.dofmap.index_map_bs].copy()
    solver.close()
    return state, iterations, counts, factorised


def test_reused_factors_reach_the_same_state_with_fewer_factorisations():
    fresh, fresh_its, fresh_counts, fresh_lu = slump(reuse=False)
    kept, kept_its, kept_counts, kept_lu = slump(reuse=True)
    comm = MPI.COMM_WORLD
    scale = comm.allreduce(float(np.max(np.abs(fresh))), op=MPI.MAX)
    gap = comm.allreduce(float(np.max(np.abs(kept - fresh))), op=MPI.MAX)
    assert gap < STATE_TOLERANCE * scale
    # a new LU for every Newton iteration without reuse, and PETSc did what the solver counted
    assert fresh_lu == fresh_counts["lu_factorisations"] == fresh_its
    assert fresh_counts["krylov_iterations"] == fresh_its          # preonly: one application each
    assert STEPS <= kept_lu == kept_counts["lu_factorisations"] < kept_its   # each step's first iteration factorises
    assert kept_counts["krylov_iterations"] > kept_its             # GMRES works for the kept factors
