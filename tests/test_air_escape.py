"""Air escape flux (L1e) with the velocity held at zero in a closed box under gravity: an air film in
the bed, thinner than a resolved interface (what a bed holds after a moving contact line entrained
air), drains, while a resolved surface (L1's equilibrium profile) is left where it is. Both conserve
int phi exactly."""
import numpy as np
import pytest
import ufl
from dolfinx import fem
from mpi4py import MPI

from granflow.physics.model import Model
from granflow.simulation import Run
from verification import rectangle_scene, tumbler_case

N = 24                   # cells per side of the unit box
EPS = 0.5 / N            # eps_phi = h/2
T_END = 3.0              # s: v_e T = 3 box heights at v_e = 1 m/s


def settle(initial, escape_speed, tmp_path):
    dt = 0.02
    case = tumbler_case(
        physics={"flow": False, "temperature": False, "interface": True,
                 "interface_params": {"thickness": EPS, "reinit_speed": 1.0, "escape_speed": escape_speed}},
        operation={"rotation_speed": 0.0},                                   # gravity (0, -g)
        time={"end_time": T_END, "dt_initial": dt, "dt_min": dt, "dt_max": dt},
        output={"fields": ["phi"], "interval": T_END, "checkpoint_steps": 10 ** 6},
        solver={"predictor": False})
    scene = rectangle_scene(N, N)
    model = Model(case, scene, imposed={"u": fem.Constant(scene.mesh, np.zeros(2))})
    for state in (model.w_n, model.w_nm1, model.w):
        model.assign("phi", initial, state)
    phi0 = model.extract("phi", model.w_n).x.array.copy()
    run = Run(case, tmp_path / f"run_{escape_speed}", quiet=True, model=model)
    run.measures.imposed_speed = 1.0
    assert run.execute() == 0
    phi = model.extract("phi", model.w_n)
    mass = [MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form(f * ufl.dx)), op=MPI.SUM)
            for f in (model.extract("phi", model.w_nm1), phi)]
    mixed = MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form(
        ufl.conditional(ufl.And(ufl.gt(phi, 0.1), ufl.lt(phi, 0.9)), 1.0, 0.0) * ufl.dx)), op=MPI.SUM)
    y = model.space("phi").tabulate_dof_coordinates()[:, 1]
    return phi0, phi.x.array.copy(), mixed, mass, y


def film(x):
    """A resolved surface at y = 0.7 over a bed holding an air film at y = 0.35 whose centre is phi = 1/2:
    the film is one eps wide, thinner than a resolved interface pair can be."""
    return surface_at(x, 0.7) - 0.5 * np.exp(-((x[1] - 0.35) / EPS) ** 2)


def surface_at(x, level):
    return 1.0 / (1.0 + np.exp(np.clip((x[1] - level) / EPS, -200, 200)))


def surface(x):
    return surface_at(x, 0.4)


@pytest.mark.parametrize("escape_speed", [0.0, 1.0])
def test_resolved_surface_stays(tmp_path, escape_speed):
    phi0, phi, mixed, mass, _ = settle(surface, escape_speed, tmp_path)
    change = np.abs(phi - phi0).max()
    print(f"v_e = {escape_speed}: max |phi - phi0| {change:.2e}, mixed area {mixed:.4f}")
    assert change < 0.05               # measured 0.014 without escape, 0.022 with
    assert abs(mass[1] - mass[0]) < 1e-12


def test_entrained_film_drains(tmp_path):
    results = {v: settle(film, v, tmp_path) for v in (0.0, 1.0)}
    for v, (phi0, phi, mixed, mass, y) in results.items():
        inside = (y > 0.2) & (y < 0.5)
        print(f"v_e = {v}: film min phi {phi0[inside].min():.3f} -> {phi[inside].min():.3f}, "
              f"mixed area {mixed:.4f}, mass change {mass[1] - mass[0]:.1e}")
        assert abs(mass[1] - mass[0]) < 1e-12
        assert phi.min() > -0.02 and phi.max() < 1.02
    kept, drained = (results[v][1][(results[v][4] > 0.2) & (results[v][4] < 0.5)].min() for v in (0.0, 1.0))
    assert kept < 0.8                  # L1 alone keeps the film in the bed
    assert drained > 0.9               # the escape flux lets its air out (measured 0.938 at 3 s)
