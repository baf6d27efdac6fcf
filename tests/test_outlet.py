"""The silo outlet's rate laws (physics/outlet.py) against independent integrals and the literature."""
import math

import numpy as np
import pytest

from conftest import CASES
from granflow.case import load_case
from granflow.geometry import scene_outline
from granflow.physics.outlet import discharge_rate, outlet_profile


@pytest.mark.parametrize("axisymmetric", [True, False])
@pytest.mark.parametrize("k", [2.0, 8.0])
def test_outlet_profile_carries_the_discharge_rate(axisymmetric, k):
    """U0 (1 - (r/a)^k) integrated over the outlet (2 pi r dr, or L dx across the slot) by 20001-point
    Simpson is the imposed rate Q to 1e-9."""
    sets = [f"operation.outlet_profile_exponent={k}", "operation.outlet_rate=2.2e-5"]
    if not axisymmetric:
        sets += ["scene.axisymmetric=false", "operation.planar_depth=0.05"]
    case = load_case(CASES / "silo_funnel.yaml", sets)
    a = case.scene.geometry.outlet_width / 2
    _, U = outlet_profile(case, scene_outline(case))
    r = np.linspace(-a if not axisymmetric else 0.0, a, 20001)
    f = U(r) * (2 * math.pi * r if axisymmetric else 0.05)
    h = r[1] - r[0]
    integral = h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())
    assert integral == pytest.approx(2.2e-5, rel=1e-9)
    assert U(np.array([a]))[0] == 0.0 and U(np.array([2 * a]))[0] == 0.0


def test_beverloo_rate_against_nedderman():
    """Beverloo's law as Nedderman (2005, eq. 10.6 and the 2D slot form) writes it, W = C rho_b sqrt(g)
    (D - k d)^(5/2) for a circular orifice and W = C rho_b sqrt(g) L (b - k d)^(3/2) for a slot, with
    C = 0.58, k = 1.5, numbers typed in here: the volumetric rate times the bulk density."""
    sets = ["operation.outlet_mode=beverloo", "operation.beverloo_C=0.58", "operation.beverloo_k=1.5",
            "material.diameter=1e-3", "scene.geometry.outlet_width=0.012"]
    case = load_case(CASES / "silo_funnel.yaml", sets)
    rho = case.material.density
    assert rho * discharge_rate(case, scene_outline(case)) == pytest.approx(0.58 * rho * 9.81 ** 0.5 * (0.012 - 0.0015) ** 2.5, rel=1e-12)
    planar = load_case(CASES / "silo_funnel.yaml", sets + ["scene.axisymmetric=false", "operation.planar_depth=0.005"])
    assert rho * discharge_rate(planar, scene_outline(planar)) == pytest.approx(
        0.58 * rho * 9.81 ** 0.5 * 0.005 * (0.012 - 0.0015) ** 1.5, rel=1e-12)


@pytest.mark.parametrize("law,eta_min,eta_max", [("artoni_theta", 1.0, 1e5), ("mu_I", 0.03, 1e4),
                                                 ("nonlocal_fluidity", 0.03, 1e4)])
def test_each_law_gets_its_viscosity_bounds(law, eta_min, eta_max):
    """The viscosity bounds default per law (schema.LAW_DEFAULTS) and a value set in the case wins."""
    case = load_case(CASES / "drum.yaml", [f"physics.rheology.law={law}"])
    assert (case.physics.rheology.eta_min, case.physics.rheology.eta_max) == (eta_min, eta_max)
    mine = load_case(CASES / "drum.yaml", [f"physics.rheology.law={law}", "physics.rheology.eta_min=0.5"])
    assert mine.physics.rheology.eta_min == 0.5


@pytest.mark.parametrize("element", ["taylor_hood", "equal_order"])
@pytest.mark.parametrize("axisymmetric", [True, False])
def test_imposed_outlet_velocity_carries_the_rate_on_the_mesh(element, axisymmetric):
    """The imposed outlet velocity, fully open, carries the body's volume rate Q: its flux is integrated here
    with the body's own measure typed in (2 pi r ds for a body of revolution, planar_depth ds for a slot),
    not with the weight the model scaled the profile by, so a lost 2 pi or depth factor fails. Exact to
    round-off: the model scales the interpolant by its own flux."""
    import ufl
    from dolfinx import fem
    from mpi4py import MPI
    from granflow.geometry import build_mesh
    from granflow.physics.model import Model
    sets = [f"solver.flow_element={element}"]
    if not axisymmetric:
        sets += ["scene.axisymmetric=false", "operation.planar_depth=0.05"]
    case = load_case(CASES / "silo_funnel.yaml", sets)
    model = Model(case, build_mesh(case, MPI.COMM_WORLD, None))
    model.set_time(case.operation.outlet_ramp + 1.0)          # fully open
    x = ufl.SpatialCoordinate(model.mesh)
    measure = 2 * math.pi * x[0] if axisymmetric else 0.05     # m of the body per m of the section's outline
    u = model.ctx.outlet_velocity
    flux = MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form(
        ufl.dot(u, ufl.FacetNormal(model.mesh)) * measure * model.ctx.ds("outlet"))), op=MPI.SUM)
    assert flux == pytest.approx(case.operation.outlet_rate, rel=1e-12)
