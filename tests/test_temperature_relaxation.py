"""Granular temperature (T1, T1c) under an imposed uniform simple shear at a fixed pressure: theta relaxes
to the Coulomb state eta(theta_c) gamma_dot = mu p, and a departure from it follows the scalar ODE
c_theta (3/2) rho dtheta/dt = eta(theta) gamma_dot^2 - mu p gamma_dot, whose time scale (linearised about
theta_c) is tau = c_theta (3/2) rho theta_c^2 / (mu p gamma_dot theta*)."""
import math

import numpy as np
import pytest
import ufl
from dolfinx import fem

from granflow.closures import rheology
from granflow.physics.model import Model
from granflow.solver import NonlinearSolver
from verification import rectangle_scene, tumbler_case

RHO, D, ETA0, THETA_STAR, MU = 1500.0, 1.0e-3, 4.0, 12.0, 0.5
P, GAMMA_DOT = 500.0, 5.0
ETA_C = MU * P / GAMMA_DOT                                            # 50 Pa s
THETA_C = THETA_STAR / math.log(ETA_C / (ETA0 * RHO * D ** 2))        # 1.33 m^2/s^2


def relax(theta_inertia, theta0, t_end, steps):
    case = tumbler_case(
        physics={"temperature": True, "interface": False,          # u, p imposed: theta alone
                 "rheology": {"theta_inertia": theta_inertia, "eta_max": 1e12, "eta_min": 0.0,
                              "pressure_floor": 1e-6, "shear_rate_floor": 1e-9}},
        material={"density": RHO, "diameter": D, "eta0": ETA0, "theta_star": THETA_STAR, "friction": MU},
        operation={"rotation_speed": 0.0})
    scene = rectangle_scene(4, 4)
    x = ufl.SpatialCoordinate(scene.mesh)
    u = ufl.as_vector([GAMMA_DOT * (x[1] - 0.5), 0.0])                 # 2 D:D = gamma_dot^2
    model = Model(case, scene, imposed={"u": u, "p": fem.Constant(scene.mesh, P)})
    assert model.fields == ["theta"]
    for state in (model.w, model.w_n, model.w_nm1):
        model.assign("theta", lambda y: np.full(y.shape[1], theta0), state)
    dt = t_end / steps
    solver = NonlinearSolver(model, case, {"snes_max_it": 30})
    for step in range(steps):
        model.ctx.ddt.set(dt, dt, 1 if step == 0 else 2)              # BDF1 start, then BDF2 as a run does
        result = solver.solve()
        assert result.converged, result
        model.w_nm1.x.array[:] = model.w_n.x.array
        model.w_n.x.array[:] = model.w.x.array
    theta = model.w.x.array
    assert np.ptp(theta) < 1e-10 * THETA_C                             # stays uniform
    return float(theta.mean())


def test_coulomb_state_is_the_steady_theta():
    eta = float(rheology.granular_viscosity(THETA_C, D, RHO, ETA0, THETA_STAR, 1e12, 0.05, 0.0))
    assert eta == pytest.approx(ETA_C, rel=1e-9)
    for start in (1.2, 1.5):
        theta = relax(1.0, start, t_end=20.0, steps=200)                # 75 relaxation times
        assert theta == pytest.approx(THETA_C, rel=1e-8), (start, theta)


def ode_reference(theta_inertia, theta0, t_end, steps=20000):
    """RK4 of the scalar T1 for a uniform theta (production eta(theta) gamma_dot^2, dissipation mu p gamma_dot)."""
    def rate(theta):
        eta = ETA0 * RHO * D ** 2 * math.exp(THETA_STAR / theta)
        return (eta * GAMMA_DOT ** 2 - MU * P * GAMMA_DOT) / (theta_inertia * 1.5 * RHO)
    theta, h = theta0, t_end / steps
    for _ in range(steps):
        k1 = rate(theta)
        k2 = rate(theta + 0.5 * h * k1)
        k3 = rate(theta + 0.5 * h * k2)
        k4 = rate(theta + h * k3)
        theta += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    return theta


@pytest.mark.parametrize("theta_inertia", [1.0, 0.1])
def test_relaxation_time_scales_with_the_capacity(theta_inertia):
    tau = theta_inertia * 1.5 * RHO * THETA_C ** 2 / (MU * P * GAMMA_DOT * THETA_STAR)
    delta0 = 0.05
    theta0 = THETA_C * (1 + delta0)
    theta = relax(theta_inertia, theta0, t_end=tau, steps=400)
    exact = ode_reference(theta_inertia, theta0, tau)
    decay, decay_exact = (theta - THETA_C) / (theta0 - THETA_C), (exact - THETA_C) / (theta0 - THETA_C)
    print(f"c_theta {theta_inertia}: tau {tau:.4f} s, decay over tau {decay:.5f}, ODE {decay_exact:.5f}, "
          f"linear exp(-1) {math.exp(-1):.5f}")
    assert decay == pytest.approx(decay_exact, rel=2e-3)
    assert 0.2 < decay_exact < 0.5                       # the scale tau is right: about exp(-1) of it is left
