"""The closed tumbler's air pressure relief (M1a) decided by the last accepted step's phi
(solver.air_relief_lagged): the continuity rows, -q div u - (1 - phi_s(phi_n/phi_r)) p q / zeta_a, are then
linear in the step's unknowns, so one exact Newton step (full step, no line search) leaves them at
round-off, whatever the momentum, temperature and level-set rows still carry. Decided by the new phi they
are not: the relief weight moves with phi inside Newton and the rows keep a residual."""
import numpy as np
from mpi4py import MPI

from granflow import fenicsx
from granflow.physics.model import Model
from granflow.solver import NonlinearSolver
from verification import rectangle_scene, tumbler_case

N = 16                     # cells per side of the box
EPS = 0.5 / N              # eps_phi = h/2
DT = 0.05                  # s


def sloped_surface(x):
    """A surface at 30 % of the box's height tilted by 0.3 across it: it slumps under gravity."""
    level = 0.3 + 0.3 * (x[0] - 0.5)
    return 1.0 / (1.0 + np.exp(np.clip((x[1] - level) / EPS, -200, 200)))


def continuity_residual_after_one_newton_step(lagged):
    case = tumbler_case(
        material={"air_viscosity": 1e-3},
        physics={"segregation": False, "interface_params": {"thickness": EPS}},
        operation={"rotation_speed": 0.0},
        time={"dt_initial": DT},
        solver={"air_relief_lagged": lagged})
    scene = rectangle_scene(N, N, width=1.0, height=1.0)
    model = Model(case, scene)
    model.initial_state()
    for state in (model.w_n, model.w_nm1, model.w):
        model.assign("phi", sloped_surface, state)
    model.set_time(DT)
    model.ctx.ddt.set(DT, None, 1)
    solver = NonlinearSolver(model, case, options={"snes_max_it": 1, "snes_linesearch_type": "basic",
                                                   "snes_atol": 1e-30, "snes_rtol": 1e-30})
    p_rows = model.owned_dofs("p")
    comm = MPI.COMM_WORLD

    def p_norm():
        solver._residual(solver.snes, fenicsx.petsc_vec(model.w), solver.b)
        local = solver.b.array_r[p_rows]
        return np.sqrt(comm.allreduce(float(local @ local), op=MPI.SUM))
    before = p_norm()
    solver.solve()                 # one Newton iteration (it reports max_it: no convergence test is met)
    after = p_norm()
    solver.close()
    return before, after


def test_lagged_relief_makes_the_continuity_linear():
    before, after = continuity_residual_after_one_newton_step(lagged=True)
    assert before > 0
    assert after < 1e-10 * before         # round-off of an LU solve: the rows are linear


def test_new_phi_relief_leaves_a_continuity_residual():
    before, after = continuity_residual_after_one_newton_step(lagged=False)
    assert after > 1e-6 * before          # the relief weight moved with phi inside the step
