"""Newton's divergence test (solver.divergence_tolerance): the solver's own convergence test replaces
PETSc's, divtol included, so it applies it itself. A diverging attempt (in the funnel silo's crater phase
the residual grew by tens of orders of magnitude before MUMPS ran out of workspace) stops once its
residual exceeds divtol times its first one, or times atol's where the first one is below it; a residual
that grows less, as accepted steps' do (within two orders there), keeps Newton iterating."""
import json

import pytest

from petsc4py import PETSc

from conftest import CASES, run_cli

from granflow.physics.model import Model
from granflow.solver import NonlinearSolver
from test_air_relief import EPS, N
from verification import rectangle_scene, tumbler_case

Reason = PETSc.SNES.ConvergedReason


def solver_for(divtol):
    case = tumbler_case(physics={"segregation": False, "interface_params": {"thickness": EPS}},
                        operation={"rotation_speed": 0.0}, solver={"divergence_tolerance": divtol})
    model = Model(case, rectangle_scene(N, N, width=1.0, height=1.0))
    model.initial_state()
    solver = NonlinearSolver(model, case)
    solver._update_negligible = lambda snes: False     # no Newton update exists outside a solve
    return solver


def test_newton_stops_once_the_residual_grows_past_divtol():
    solver = solver_for(1e4)
    floor = solver.atol * solver.norm_scale          # atol's residual 2-norm
    f0 = 1e3 * floor                                 # a first residual above atol's
    assert solver._converged(solver.snes, 0, (0, 0, f0)) == Reason.CONVERGED_ITERATING
    assert solver._converged(solver.snes, 1, (0, 0, 41 * f0)) == Reason.CONVERGED_ITERATING
    assert solver._converged(solver.snes, 2, (0, 0, 2e4 * f0)) == Reason.DIVERGED_DTOL
    # a first residual below atol's: the growth counts from atol's, not from round-off
    tiny = 1e-6 * floor
    assert solver._converged(solver.snes, 0, (0, 0, tiny)) == Reason.CONVERGED_ITERATING  # min_iterations 1
    assert solver._converged(solver.snes, 1, (0, 0, 1e3 * floor)) == Reason.CONVERGED_ITERATING
    assert solver._converged(solver.snes, 2, (0, 0, 2e4 * floor)) == Reason.DIVERGED_DTOL
    solver.close()


def line_search_type(snes, tmp_path):
    """The SNES's own line search type, as SNESView prints it (this petsc4py has no getLineSearch)."""
    path = tmp_path / "snes.txt"
    viewer = PETSc.Viewer().createASCII(str(path))
    snes.view(viewer)
    viewer.destroy()
    lines = path.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if "SNESLineSearch Object" in line)
    return lines[at + 1].split("type:")[1].strip()


def test_careful_newton_has_no_divergence_test_and_restores_the_case_s_line_search(tmp_path):
    solver = solver_for(1e2)
    f0 = 1e3 * solver.atol * solver.norm_scale
    solver.options["snes_linesearch_type"] = "basic"          # as the drum case sets it
    PETSc.Options()[solver._prefix + "snes_linesearch_type"] = "basic"
    solver.snes.setFromOptions()
    assert line_search_type(solver.snes, tmp_path) == "basic"
    solver.set_careful(True)
    assert line_search_type(solver.snes, tmp_path) == "l2"
    assert solver._converged(solver.snes, 0, (0, 0, f0)) == Reason.CONVERGED_ITERATING
    assert solver._converged(solver.snes, 1, (0, 0, 1e6 * f0)) == Reason.CONVERGED_ITERATING
    solver.set_careful(False)
    assert line_search_type(solver.snes, tmp_path) == "basic"
    assert solver._converged(solver.snes, 1, (0, 0, 1e6 * f0)) == Reason.DIVERGED_DTOL
    solver.close()


@pytest.mark.slow
def test_a_step_failed_at_dt_min_is_retried_carefully(tmp_path):
    """End to end, a hard case: the drum case's full Newton step (line search basic) and divergence test at
    3 rad/s on a coarse mesh (Fr = Omega^2 R/g = 0.092, the thesis's fastest drum) failed at every step size
    down to dt_min at t = 0.635 s; the last resort, the same step at dt_min with the l2 line search and no
    divergence test, passes it, and the run completes its second."""
    out = tmp_path / "fast"
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet", "--set", "operation.rotation_speed=3.0",
             "--set", "scene.mesh.size=0.009", "--set", "time.end_time=1.0"], cwd=tmp_path)
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    assert "retrying at dt_min with the l2 line search and no divergence test" in (out / "run.log").read_text()
