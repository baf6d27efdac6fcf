"""The silo's wall holds air as well as grains (M2n, u.n = 0 by Nitsche): over the coarse funnel silo's first
second, the volume flux through the wall, int |u.n| dA, stays below 1 % of the outlet's discharge. The
bound was set before measuring. A penalty on the mixture's viscosity (solver.nitsche_viscosity: mixture) is
as weak as the air's viscosity where air touches the wall, and leaked 1.9 % of the discharge there."""
from pathlib import Path

import ufl
from dolfinx import fem
from mpi4py import MPI

from granflow.case import load_case
from granflow.simulation import Run

ROOT = Path(__file__).resolve().parents[1]
COARSE = ["time.end_time=1.0", "scene.mesh.size=0.008", "scene.mesh.outlet_size=0.003", "output.interval=0.5"]


def wall_leak(model):
    """int |u.n| dA over the wall (2 pi r weight when axisymmetric, as Model.outlet_flux's), over ranks."""
    ctx = model.ctx
    un = ufl.dot(ctx.fields.u.now, ufl.FacetNormal(model.mesh))
    form = fem.form(abs(un) * ctx.ops.volume_weight * ctx.ds("wall"))
    return MPI.COMM_WORLD.allreduce(fem.assemble_scalar(form), op=MPI.SUM)


def test_the_wall_does_not_leak_where_air_touches_it(tmp_path):
    case = load_case(ROOT / "cases" / "silo_funnel.yaml", COARSE)
    run = Run(case, tmp_path / "silo", quiet=True)
    assert run.execute() == 0
    leak = wall_leak(run.model)
    discharge = run.model.outlet_flux(1.0)
    print(f"wall |u.n| flux {leak:.3e}, outlet flux {discharge:.3e}: {leak / discharge:.2e} of the discharge")
    assert discharge > 0
    assert leak < 0.01 * discharge


def test_the_penalty_viscosity_is_the_laws_unless_the_case_states_it():
    silo = ROOT / "cases" / "silo_funnel.yaml"
    resolved = {law: load_case(silo, [f"physics.rheology.law={law}"]).solver.nitsche_viscosity
                for law in ("artoni_theta", "mu_I", "nonlocal_fluidity")}
    assert resolved == {"artoni_theta": "granular", "mu_I": "mixture", "nonlocal_fluidity": "granular"}
    stated = load_case(silo, ["physics.rheology.law=mu_I", "solver.nitsche_viscosity=granular"])
    assert stated.solver.nitsche_viscosity == "granular"
