"""The mu(I) law (R2): its partial regularisation, the steady Bagnold profile on an inclined plane and the
side-wall friction of a quasi-2D channel (M2w), each against an independent exact or quadrature value."""
import math

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI

from granflow.closures import mu_of_I
from granflow.physics.model import Model
from granflow.solver import NonlinearSolver
from granflow.verification import rectangle_scene, tumbler_case

JOP = {"mu_s": 0.38, "mu_2": 0.64, "I_0": 0.279}
RHO, NU, D = 1500.0, 0.6, 1.0e-3          # bulk density, solid fraction, diameter
RHO_A, G = 1.0e-6, 9.81


def test_partial_regularisation_is_continuous_and_well_posed():
    for mu_inf in (0.0, 0.05):
        I_1, A = mu_of_I.regularisation_constants(*JOP.values(), mu_inf, 1.9)
        below = mu_of_I.well_posedness(I_1 * (1 - 1e-6), *JOP.values(), mu_inf)
        above = mu_of_I.well_posedness(I_1 * (1 + 1e-6), *JOP.values(), mu_inf)
        assert below > 0 > above                       # I_1 is the lower edge of the well-posed range
        mu_low = math.sqrt(1.9 / math.log(A / I_1))
        assert abs(mu_low - mu_of_I.friction_law(I_1, *JOP.values(), mu_inf)) < 1e-12   # continuous at I_1
    # Jop's glass beads: I_1 ~ 0.019, so the regularised branch covers the quasi-static range only
    assert 0.01 < mu_of_I.regularisation_constants(*JOP.values(), 0.0, 1.9)[0] < 0.03


def steady_solve(model, case):
    model.ctx.ddt.set(1e9, None, 1)
    result = NonlinearSolver(model, case, {"snes_max_it": 40}).solve()
    assert result.converged, result
    return result


def l2(mesh, e):
    form = fem.form(ufl.inner(e, e) * ufl.dx(domain=mesh, metadata={"quadrature_degree": 8}))
    return math.sqrt(mesh.comm.allreduce(fem.assemble_scalar(form), op=MPI.SUM))


def chute(n, zeta_deg, h, slip_ratio, side_wall=None, depth=None, regularisation="barker_gray"):
    """Steady flow of a layer of depth h down a plane at zeta: x along the slope, y normal to it, the bed
    (y = 0) a Navier-slip wall, the surface (y = h) traction free, the exact profile imposed at the two
    ends (it does not depend on x). Returns the model after the solve and the exact-profile function."""
    zeta = math.radians(zeta_deg)
    material = {"density": RHO, "solid_fraction": NU, "diameter": D, "slip_ratio": slip_ratio,
                "air_density": RHO_A}
    operation = {"rotation_speed": 0.0}
    if side_wall is not None:
        material["side_wall_friction"] = side_wall
        operation["planar_depth"] = depth
    case = tumbler_case(
        physics={"interface": False, "rheology": dict(law="mu_I", regularisation=regularisation, eta_min=0.0,
                                                      pressure_floor=1e-4, shear_rate_floor=1e-4, **JOP)},
        operation=operation, material=material, solver={"quadrature_degree": 6, "atol": 1e-12, "rtol": 1e-12})
    length = h
    scene = rectangle_scene(n, n, length, h, markers={
        "wall": lambda x: np.isclose(x[1], 0.0),
        "top": lambda x: np.isclose(x[1], h),
        "outlet": lambda x: np.isclose(x[0], 0.0) | np.isclose(x[0], length)})
    model = Model(case, scene)
    model.gravity.value[:] = [G * math.sin(zeta), -G * math.cos(zeta)]
    weight = (RHO - RHO_A) * G * math.cos(zeta)             # buoyant weight normal to the bed
    rho_p = RHO / NU
    mu = mu_of_I.friction_law

    def local_I(y):
        """I(y) from the stress ratio tan(zeta) - mu_w (h - y)/W (side walls) or tan(zeta)."""
        ratio = math.tan(zeta) - (side_wall * (h - y) / depth if side_wall else 0.0)
        return mu_of_I.inverse_friction(ratio, *JOP.values())

    def shear(y):
        return local_I(y) * math.sqrt(weight * (h - y) / rho_p) / D

    u_slip = slip_ratio * D * shear(0.0)
    # u(y) = u_slip + int_0^y gamma_dot: with s = sqrt(h - y) the integrand 2 s gamma_dot(h - s^2) is smooth
    s = np.linspace(0.0, math.sqrt(h), 4001)
    integrand = np.array([2 * si * shear(h - si * si) for si in s])
    from_surface = np.concatenate([[0.0], np.cumsum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(s))])
    ys = (h - s * s)[::-1]
    profile = (u_slip + from_surface[-1] - from_surface)[::-1]

    def exact(x):
        return np.vstack([np.interp(x[1], ys, profile), np.zeros(x.shape[1])])

    Wu = model.W.sub(model.index["u"])
    Vu, _ = Wu.collapse()
    u_end = fem.Function(Vu)
    u_end.interpolate(exact)
    ends = scene.facet_tags.indices[scene.facet_tags.values == 2]
    model.bcs.append(fem.dirichletbc(u_end, fem.locate_dofs_topological((Wu, Vu), 1, ends), Wu))
    model.initial_state()
    model.assign("p", lambda x: weight * (h - x[1]), model.w)
    model.assign("u", lambda x: 0.8 * exact(x), model.w)
    steady_solve(model, case)
    return model, exact, local_I, (ys, profile)


def relative_error(model, ys, profile):
    """L2 error of u against the exact profile (given on a fine grid, interpolated to degree 8 points)."""
    mesh = model.mesh
    V = fem.FunctionSpace(mesh, ufl.VectorElement("Lagrange", mesh.ufl_cell(), 6))
    ue = fem.Function(V)
    ue.interpolate(lambda x: np.vstack([np.interp(x[1], ys, profile), np.zeros(x.shape[1])]))
    u = model.extract("u", model.w)
    return l2(mesh, u - ue) / l2(mesh, ue)


def test_bagnold_profile_on_an_inclined_plane_converges():
    """The local law's steady chute flow: I = I(tan zeta) everywhere, u = u_slip + (2/3)(I/d) sqrt(nu g cos
    zeta) (h^1.5 - (h - y)^1.5). Order 2 in L2 expected, set before measuring: the profile's (h - y)^1.5
    at the free surface caps P2's order 3 at 2 (the first cell's interpolation error h^1.5 over a width
    h). The profile is also checked against its closed form."""
    zeta, h = 25.0, 0.02
    errors = []
    for n in (4, 8, 16):
        model, exact, local_I, (ys, profile) = chute(n, zeta, h, slip_ratio=2.0)
        errors.append(relative_error(model, ys, profile))
    I = local_I(0.0)
    closed = 2 * D * I * math.sqrt((RHO - RHO_A) * G * math.cos(math.radians(zeta)) * h / (RHO / NU)) / D \
        + (2 / 3) * (I / D) * math.sqrt((RHO - RHO_A) * G * math.cos(math.radians(zeta)) / (RHO / NU)) * h ** 1.5
    assert abs(profile[-1] - closed) / closed < 1e-6          # the quadrature reproduces the Bagnold form
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(2)]
    print(f"Bagnold chute: L2 errors {['%.2e' % e for e in errors]}, orders {['%.2f' % o for o in orders]}")
    assert orders[-1] > 1.7, orders
    assert errors[-1] < 2e-3


def test_side_wall_friction_sets_the_stress_ratio():
    """Jop et al. (2005): between walls W apart, steady flow has mu(I(y)) = tan zeta - mu_w (h - y)/W, so
    I falls with depth; the computed I at quarter, half and three-quarter depth against that relation
    (to 2 %, set before measuring: the P1 pressure and P2 shear rate on the 16-cell mesh), and the
    velocity profile converges to the quadrature of that I(y)."""
    zeta, h, mu_w, W = 28.0, 0.012, 0.4, 0.05
    errors = []
    for n in (4, 8, 16):
        model, exact, local_I, (ys, profile) = chute(n, zeta, h, slip_ratio=2.0, side_wall=mu_w, depth=W)
        errors.append(relative_error(model, ys, profile))
    mix = model.mixture
    Vp = model.space("p")
    I_h = fem.Function(Vp)
    I_h.interpolate(fem.Expression(mix.shear * mix.diameter / ufl.sqrt(mix.p_plus / mix.particle_density),
                                   Vp.element.interpolation_points()))
    coords = Vp.tabulate_dof_coordinates()
    for frac in (0.25, 0.5, 0.75):
        y = frac * h
        near = np.argmin(np.abs(coords[:, 1] - y) + np.abs(coords[:, 0] - 0.5 * h))
        computed, expected = I_h.x.array[near], local_I(coords[near, 1])
        print(f"side walls: y/h {coords[near, 1] / h:.3f}: I computed {computed:.4f}, Jop 2005 {expected:.4f}")
        assert abs(computed - expected) / expected < 0.02
    # without side walls the same slope gives the uniform I(tan zeta): the walls matter
    assert local_I(0.0) < 0.6 * mu_of_I.inverse_friction(math.tan(math.radians(zeta)), *JOP.values())
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(2)]
    print(f"side-wall chute: L2 errors {['%.2e' % e for e in errors]}, orders {['%.2f' % o for o in orders]}")
    assert orders[-1] > 1.7, orders
