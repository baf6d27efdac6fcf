"""The silo's wall holds air as well as grains (M2n, u.n = 0 by Nitsche): on every step of the coarse funnel
silo's first second, the volume flux through the wall, int |u.n| dA, stays below 0.2 % of the outlet's
discharge rate Q. A penalty on the mixture's viscosity (solver.nitsche_viscosity: mixture) is
as weak as the air's viscosity where air touches the wall and leaks about 2 % there: the test runs it too
and requires it to exceed the bound, so the bound separates the two."""
from pathlib import Path

import ufl
from dolfinx import fem
from mpi4py import MPI

from granflow.case import load_case
from granflow.monitors import Monitor
from granflow.simulation import Run

ROOT = Path(__file__).resolve().parents[1]
COARSE = ["time.end_time=1.0", "scene.mesh.size=0.008", "scene.mesh.outlet_size=0.003", "output.interval=0.5"]
BOUND = 2e-3     # the granular penalty's worst step measured 5.4e-4 Q: a margin of 3.7x


class WallLeak(Monitor):
    """After every step: int |u.n| dA over the wall (the body's 2 pi r dA) over the discharge rate Q."""

    def __init__(self, model, rate):
        self.rate, self.ratios = rate, []
        un = ufl.dot(model.ctx.fields.u.now, ufl.FacetNormal(model.mesh))
        self.form = fem.form(abs(un) * model.ctx.ops.volume_weight * model.ctx.ds("wall"))

    def after_step(self, record) -> None:
        self.ratios.append(MPI.COMM_WORLD.allreduce(fem.assemble_scalar(self.form), op=MPI.SUM) / self.rate)


def leaks(tmp_path, penalty):
    case = load_case(ROOT / "cases" / "silo_funnel.yaml", COARSE + [f"solver.nitsche_viscosity={penalty}"])
    run = Run(case, tmp_path / penalty, quiet=True)
    monitor = WallLeak(run.model, case.operation.outlet_rate)
    run.extra_monitors.append(monitor)
    assert run.execute() == 0
    print(f"{penalty}: {len(monitor.ratios)} steps, worst wall leak {max(monitor.ratios):.2e} Q")
    return monitor.ratios


def test_the_wall_does_not_leak_where_air_touches_it(tmp_path):
    ratios = leaks(tmp_path, "granular")
    assert len(ratios) >= 10
    assert max(ratios) < BOUND


def test_the_mixture_penalty_leaks_above_the_bound(tmp_path):
    assert max(leaks(tmp_path, "mixture")) > BOUND


def test_the_penalty_viscosity_is_the_laws_unless_the_case_states_it():
    silo = ROOT / "cases" / "silo_funnel.yaml"
    resolved = {law: load_case(silo, [f"physics.rheology.law={law}"]).solver.nitsche_viscosity
                for law in ("artoni_theta", "mu_I", "nonlocal_fluidity")}
    assert resolved == {"artoni_theta": "granular", "mu_I": "mixture", "nonlocal_fluidity": "granular"}
    stated = load_case(silo, ["physics.rheology.law=mu_I", "solver.nitsche_viscosity=granular"])
    assert stated.solver.nitsche_viscosity == "granular"
