"""How the fines ride on the level set's operators (physics.segregation_params.interface_transport), at
rest in a closed box: a bed under a resolved surface whose fines fraction varies across the box,
omega = omega0 + a cos(2 pi x), with no flow, no percolation (shear rate zero) and no diffusion.

- volume: c takes L1's reinitialisation flux as its own, F(c) = -gamma_r (eps grad c - c (1 - phi) n);
  with c = omega phi it is omega F(phi) - gamma_r eps phi grad omega, so omega obeys
  phi d(omega)/dt = d/dx (gamma_r eps phi d(omega)/dx) on every horizontal line: the mode decays as
  exp(-gamma_r eps k^2 t), k = 2 pi (P1's eigenvalue is (1 + (kh)^2/12) times that: 0.6 % here);
- fraction: the fines flux is omega F(phi) plus F(c)'s diffusion of omega weighted by 4 phi (1 - phi), which
  is ~3e-4 of it 0.2 below the surface: the bed's omega does not change (to 1e-4).
Both conserve the fines volume exactly (a flux form with zero normal flux at the walls)."""
import math

import numpy as np
import pytest
from dolfinx import fem

from granflow.physics.model import Model
from granflow.simulation import Run
from verification import rectangle_scene, tumbler_case

N = 24
EPS = 0.5 / N                  # eps_phi = h/2
GAMMA_R = 1.0                  # m/s
T_END, DT = 0.5, 0.02
OMEGA0, AMPLITUDE, K = 0.2, 0.1, 2 * math.pi
SURFACE = 0.7


def bed(x):
    return 1.0 / (1.0 + np.exp(np.clip((x[1] - SURFACE) / EPS, -200, 200)))


def omega_initial(x):
    return OMEGA0 + AMPLITUDE * np.cos(K * x[0])


def mode_amplitude(model, state):
    """The cos(k x) amplitude of omega = c/phi at the dofs well inside the bed (y < 0.5), least squares."""
    c = model.extract("fines", state).x.array
    phi = model.extract("phi", state).x.array
    xy = model.space("fines").tabulate_dof_coordinates()[:, :2]
    inside = xy[:, 1] < 0.5
    A = np.c_[np.cos(K * xy[inside, 0]), np.ones(inside.sum())]
    coef = np.linalg.lstsq(A, c[inside] / phi[inside], rcond=None)[0]
    return coef[0]


def rest(transport, tmp_path):
    case = tumbler_case(
        material={"fine_diameter": 1e-3, "coarse_diameter": 2e-3},
        physics={"temperature": False, "interface": True, "segregation": True,
                 "interface_params": {"thickness": EPS, "reinit_speed": GAMMA_R, "escape_speed": 0.0},
                 "segregation_params": {"omega0": OMEGA0, "diffusivity": 0.0, "upwind_factor": 0.0,
                                        "crosswind_factor": 0.0, "interface_transport": transport}},
        operation={"rotation_speed": 0.0},
        time={"end_time": T_END, "dt_initial": DT, "dt_min": DT, "dt_max": DT},
        output={"fields": ["phi", "fines"], "interval": T_END, "checkpoint_steps": 10 ** 6},
        solver={"predictor": False, "atol": 1e-11, "coupling": "monolithic"})
    scene = rectangle_scene(N, N)
    mesh = scene.mesh
    model = Model(case, scene, imposed={"u": fem.Constant(mesh, np.zeros(2)), "p": fem.Constant(mesh, 0.0),
                                        "shear_rate": fem.Constant(mesh, 0.0)})
    for state in (model.w_n, model.w_nm1, model.w):
        model.assign("phi", bed, state)
        model.assign("fines", lambda x: omega_initial(x) * bed(x), state)
    a0 = mode_amplitude(model, model.w_n)
    c0 = model.integral(model.ctx.fields.fines.prev)
    assert Run(case, tmp_path / transport, quiet=True, model=model).execute() == 0
    return a0, mode_amplitude(model, model.w_n), c0, model.integral(model.ctx.fields.fines.prev)


@pytest.mark.parametrize("transport", ["volume", "fraction"])
def test_fines_at_rest_under_a_surface(tmp_path, transport):
    a0, a, c0, c = rest(transport, tmp_path)
    ratio = a / a0
    expected = math.exp(-GAMMA_R * EPS * K ** 2 * T_END) if transport == "volume" else 1.0
    print(f"{transport}: mode amplitude ratio {ratio:.5f} (expected {expected:.5f}), fines volume change "
          f"{(c - c0) / c0:.1e}")
    assert abs((c - c0) / c0) < 1e-10
    if transport == "volume":
        # the decay rate to P1's 0.6 % and BDF2's O((lambda dt)^2) = 3e-4: 1 % on the rate
        assert math.log(ratio) == pytest.approx(math.log(expected), rel=1e-2)
    else:
        assert abs(ratio - 1.0) < 1e-3
