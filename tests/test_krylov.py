"""The Krylov path (solver.linear_solver: fieldsplit, granflow/block_preconditioner.py) solves the same
Newton systems as the direct LU: the same answer to the Newton tolerance."""
import json

import pytest

from conftest import CASES, run_cli
from test_flow_verification import solve_mms
from test_run_cli import last_fields, relative_difference


@pytest.mark.parametrize("element", ["taylor_hood", "equal_order"])
def test_the_manufactured_flow_has_the_direct_solvers_errors(element):
    """The manufactured flow + temperature (slip field) on 8 and 16 cells, both solved to atol = rtol = 1e-10:
    the L2 errors of u, grad u, p and theta with FGMRES and the block preconditioner equal the LU's to 1e-6
    of themselves (at the default 1e-6 the two differ by ~2e-7 of the solution, the Newton tolerance's
    share), so the observed orders are the same."""
    tight = {"atol": 1e-10, "rtol": 1e-10}
    for n in (8, 16):
        direct = solve_mms(n, True, element, **tight)
        krylov = solve_mms(n, True, element, linear_solver="fieldsplit", **tight)
        for field in direct:
            assert krylov[field] == pytest.approx(direct[field], rel=1e-6), (n, field, direct, krylov)


def test_the_drum_takes_the_same_steps_on_either_path(tmp_path):
    """The coarse drum's first 0.2 s (Taylor-Hood, 18 steps): the same steps and Newton iterations, and the
    fields equal to 1e-4 of their largest value (Newton stops at atol 1e-6, as the split coupling's test
    holds); the summary counts the FGMRES iterations and no LU. The preconditioner's quality: at most 40
    FGMRES iterations a Newton iteration (measured 24.7; with the Schur complement's 1/eta mass matrix of the
    wrong sign, 103)."""
    runs = {}
    for path in ("direct", "fieldsplit"):
        out = tmp_path / path
        run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet", "--set", "time.end_time=0.2",
                 "--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null",
                 "--set", "solver.flow_element=taylor_hood", "--set", "solver.reuse_factorisation=false",
                 "--set", f"solver.linear_solver={path}"], cwd=tmp_path)
        runs[path] = json.loads((out / "summary.json").read_text()), last_fields(out)
    (direct, fd), (krylov, fk) = runs["direct"], runs["fieldsplit"]
    assert direct["status"] == krylov["status"] == "completed"
    assert (krylov["steps"], krylov["newton_iterations_total"]) == (direct["steps"], direct["newton_iterations_total"])
    assert krylov["lu_factorisations"] == 0 and 0 < krylov["krylov_iterations"] <= 40 * krylov["newton_iterations_total"]
    for name in ("u", "p", "theta", "phi"):
        assert relative_difference(fd[name], fk[name]) <= 1e-4, name


def test_the_split_coupling_runs_its_fines_solve_on_the_krylov_path(tmp_path):
    """With segregation and the split coupling (the default) the fines solve has no flow block: FGMRES on
    ILU of its system. The coarse segregation drum's first 0.1 s takes the direct path's steps and Newton
    iterations, no LU, and conserves the fines to the Newton tolerance (atol 1e-6; measured 4.9e-10)."""
    runs = {}
    for path in ("direct", "fieldsplit"):
        out = tmp_path / path
        run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet", "--set", "time.end_time=0.1",
                 "--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null",
                 "--set", "physics.segregation=true", "--set", "material.fine_diameter=0.45e-3",
                 "--set", "material.coarse_diameter=0.9e-3", "--set", f"solver.linear_solver={path}"], cwd=tmp_path)
        runs[path] = json.loads((out / "summary.json").read_text())
    direct, krylov = runs["direct"], runs["fieldsplit"]
    assert krylov["status"] == "completed"
    assert (krylov["steps"], krylov["newton_iterations_total"]) == (direct["steps"], direct["newton_iterations_total"])
    assert krylov["lu_factorisations"] == 0 and krylov["krylov_iterations"] > 0
    assert abs(krylov["fines_volume"]["relative_error"]) < 1e-6
