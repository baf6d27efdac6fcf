"""Fines transport (S1, S2) on a column under imposed uniform shear: no flow solve, only omega.

Two shocks (flux S omega (1 - omega) along gravity, S = K d_c (1 - d*) gamma_dot): a lower one (pure
fines below) rises at S omega0, an upper one (pure coarse above) falls at S (1 - omega0); they meet at
t = H/S at height omega0 H. Steady profile with diffusion: omega = 1/(1 + C exp(Pe z/H)), Pe = S H/D."""
import math

import numpy as np
import pytest
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from granflow.physics.model import Model
from granflow.simulation import Run

from verification import rectangle_scene, tumbler_case

H, WIDTH = 0.1, 0.0125
DIAGONAL = "crossed"      # the "right" diagonal gives an O(h) side-wall error on a 2-cell strip
GAMMA_DOT, K, D_C, D_F = 10.0, 2.0, 2e-3, 1e-3
S = K * D_C * (1 - D_F / D_C) * GAMMA_DOT           # 0.02 m/s: shocks meet at H/S = 5 s


def column(ny, omega0, diffusivity, t_end, dt, gravity=None, tmp_path=None, fixed_dt=True, width=WIDTH, nx=2):
    case = tumbler_case(
        material={"fine_diameter": D_F, "coarse_diameter": D_C},
        physics={"temperature": False, "interface": False, "segregation": True,
                 "segregation_params": {"omega0": omega0, "diffusivity": diffusivity,
                                        "percolation": {"law": "thesis_linear", "K": K}}},
        operation={"rotation_speed": 0.0},
        time={"end_time": t_end, "dt_initial": dt, "dt_min": dt if fixed_dt else dt * 1e-3,
              "dt_max": dt if fixed_dt else t_end / 4, "growth": 1.5},
        output={"fields": ["omega"], "interval": t_end, "checkpoint_steps": 10 ** 6},
        solver={"predictor": False, "atol": 1e-11})   # measures discretisation error, not solver error
    scene = rectangle_scene(nx, ny, width, H, diagonal=DIAGONAL)
    mesh = scene.mesh
    zero = ufl.as_vector([fem.Constant(mesh, PETSc.ScalarType(0.0))] * 2)
    shear = fem.Constant(mesh, PETSc.ScalarType(GAMMA_DOT))
    model = Model(case, scene, imposed={"u": zero, "p": fem.Constant(mesh, PETSc.ScalarType(0.0)),
                                        "shear_rate": shear})
    if gravity is not None:
        model.time_hooks.append(lambda t: model.gravity.value.__setitem__(slice(None), gravity))
    for state in (model.w_n, model.w_nm1, model.w):
        model.assign("omega", lambda x: np.full(x.shape[1], omega0), state)
    run = Run(case, tmp_path / f"col{ny}_{diffusivity:g}", quiet=True, model=model)
    mass0 = model.integral(model.ctx.now["omega"])
    assert run.execute() == 0
    return model, mass0


def two_shock_exact(z, t, omega0):
    lower, upper = S * omega0 * t, H - S * (1 - omega0) * t
    return np.where(z < lower, 1.0, np.where(z > upper, 0.0, omega0))


def test_two_shocks(tmp_path):
    omega0, t_end = 0.3, 0.5 * H / S
    rows = []
    for ny in (25, 50, 100, 200):
        h = H / ny
        model, mass0 = column(ny, omega0, diffusivity=S * h, t_end=t_end, dt=0.5 * h / S,
                              tmp_path=tmp_path)
        omega = model.extract("omega", model.w_n)
        x = ufl.SpatialCoordinate(model.mesh)
        lower, upper = S * omega0 * t_end, H - S * (1 - omega0) * t_end
        exact = ufl.conditional(ufl.lt(x[1], lower), 1.0, ufl.conditional(ufl.gt(x[1], upper), 0.0, omega0))
        form = fem.form(abs(omega - exact) * ufl.dx(metadata={"quadrature_degree": 6}))
        l1 = MPI.COMM_WORLD.allreduce(fem.assemble_scalar(form), op=MPI.SUM) / WIDTH
        mass = model.integral(model.ctx.now["omega"])
        values = omega.x.array
        rows.append({"ny": ny, "l1": l1, "mass": abs(mass - mass0) / mass0,
                     "over": max(values.max() - 1.0, 0.0), "under": max(-values.min(), 0.0)})
    for r in rows:
        print(f"two shocks ny={r['ny']:4d} L1 {r['l1']:.3e} mass {r['mass']:.1e} "
              f"overshoot {r['over']:.1e} undershoot {r['under']:.1e}")
    orders = [math.log(rows[i]["l1"] / rows[i + 1]["l1"]) / math.log(2) for i in range(len(rows) - 1)]
    print("two shocks observed L1 orders", ["%.2f" % o for o in orders])
    assert all(rows[i]["l1"] > rows[i + 1]["l1"] for i in range(len(rows) - 1))
    assert all(r["mass"] < 1e-10 for r in rows)
    assert rows[-1]["over"] < 1e-3 and rows[-1]["under"] < 1e-3


def steady_constant(pe, omega0):
    """C of omega = 1/(1 + C exp(Pe z/H)) with mean omega0: int_0^1 omega = 1 - ln((1 + C e^Pe)/(1 + C))/Pe."""
    lo, hi = -60.0, 60.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        c = math.exp(mid)
        mean = 1 - math.log((1 + c * math.exp(pe)) / (1 + c)) / pe
        lo, hi = (mid, hi) if mean > omega0 else (lo, mid)
    return math.exp(0.5 * (lo + hi))


@pytest.mark.parametrize("pe", [5.0, 20.0])
def test_steady_profile_with_diffusion(tmp_path, pe):
    omega0 = 0.3
    diffusivity = S * H / pe
    C = steady_constant(pe, omega0)
    errors = []
    for ny in (20, 40, 80):
        t_end = 40 * max(H * H / diffusivity, H / S)
        model, mass0 = column(ny, omega0, diffusivity, t_end=t_end, dt=0.1 * H / S / ny, tmp_path=tmp_path,
                              fixed_dt=False)
        omega = model.extract("omega", model.w_n)
        x = ufl.SpatialCoordinate(model.mesh)
        exact = 1 / (1 + C * ufl.exp(pe * x[1] / H))
        dxq = ufl.dx(metadata={"quadrature_degree": 8})
        err = math.sqrt(MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form((omega - exact) ** 2 * dxq)),
                                                 op=MPI.SUM))
        norm = math.sqrt(MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form(exact ** 2 * dxq)), op=MPI.SUM))
        errors.append(err / norm)
        assert abs(model.integral(model.ctx.now["omega"]) - mass0) < 1e-10 * mass0
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(len(errors) - 1)]
    print(f"steady Pe={pe:g}: L2 errors {['%.2e' % e for e in errors]}, orders {['%.2f' % o for o in orders]}")
    assert orders[-1] >= 1.5


def test_rotated_gravity_settles_fines_towards_new_down(tmp_path):
    """Gravity turned by 90 degrees (pointing to -x): the fines move to the x = 0 side of a closed box."""
    model, mass0 = column(20, 0.3, diffusivity=S * H / 40, t_end=0.2 * H / S, dt=0.25 * H / 20 / S,
                          gravity=[-9.81, 0.0], tmp_path=tmp_path, width=H, nx=20)
    omega = model.extract("omega", model.w_n)
    x = ufl.SpatialCoordinate(model.mesh)
    mean_x = model.integral(omega * x[0]) / model.integral(omega)
    mean_y = model.integral(omega * x[1]) / model.integral(omega)
    print(f"rotated gravity: fines centroid ({mean_x / H:.3f}, {mean_y / H:.3f}) H, from (0.5, 0.5) H")
    assert mean_x < 0.45 * H                                # fines shifted towards x = 0 (the new down)
    assert abs(mean_y - 0.5 * H) < 1e-6 * H                 # and not along the old gravity
    assert abs(model.integral(omega) - mass0) < 1e-10 * mass0
