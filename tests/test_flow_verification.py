"""Flow (M1, M2, Navier slip by Nitsche) and temperature (T1) against exact and manufactured solutions."""
import math

import numpy as np
import pytest
import ufl
from dolfinx import fem
from petsc4py import PETSc

from granflow import fenicsx
from granflow.closures import rheology
from granflow.physics.model import Model
from granflow.solver import NonlinearSolver

from verification import l2_norm, pin_velocity, rectangle_scene, tumbler_case


def steady_solve(model, case):
    """One implicit step with an enormous dt: the steady problem. With the equal-order flow element the
    stabilisation's pressure-gradient projection is the last accepted state's (M1s): the steps repeat, each
    from the last, until the projection stops changing (the steady problem's own fixed point)."""
    model.ctx.ddt.set(1e9, None, 1)
    solver = NonlinearSolver(model, case, {"snes_max_it": 30})
    try:
        if case.solver.flow_element != "equal_order":
            result = solver.solve()
            assert result.converged, result
            return result
        p_dofs = model.dofs("p")
        for sweep in range(100):
            for hook in model.ctx.time_hooks:            # the projection from w_n
                hook(0.0)
            result = solver.solve()
            assert result.converged, result
            change = np.max(np.abs(model.w.x.array[p_dofs] - model.w_n.x.array[p_dofs]))
            model.w_n.x.array[:] = model.w.x.array
            # 1e-9 of p: far below the discretisation errors the tests measure (>= 1e-5 here)
            if sweep > 0 and change <= 1e-9 * max(np.max(np.abs(model.w.x.array[p_dofs])), 1e-30):
                return result
        raise AssertionError(f"the projection's fixed point not reached in 100 sweeps (last change {change:.2e})")
    finally:
        solver.close()        # PETSc's options database holds 512 entries for the whole test session


def pin_pressure(model, value_at_origin):
    V, _ = model.W.sub(model.index["p"]).collapse()
    dofs = fem.locate_dofs_geometrical((model.W.sub(model.index["p"]), V),
                                       lambda x: np.isclose(x[0], 0.0) & np.isclose(x[1], 0.0))
    pin = fem.Function(V)
    pin.x.array[:] = value_at_origin
    model.bcs.append(fem.dirichletbc(pin, dofs, model.W.sub(model.index["p"])))


# ------------------------------------------------------------------------------------------------
# Body-force channel with Navier slip on both walls: u = -(f/2 eta) [x (H - x) + lambda H] e_y
# ------------------------------------------------------------------------------------------------
H, LENGTH = 0.05, 0.1
MATERIAL = {"density": 1500.0, "diameter": 1.0e-3, "slip_ratio": 5.0, "air_density": 1.2}
THETA0 = 1.5


def constant_theta_flow(**sections):
    """A flow-only case at theta = THETA0 (so eta is a constant) and its (eta, buoyant weight f, slip
    length lambda)."""
    case = tumbler_case(
        physics={"temperature": False, "interface": False, "rheology": {"theta_initial": THETA0}},
        operation={"rotation_speed": 0.0}, material=MATERIAL, **sections)
    mat, rh = case.material, case.physics.rheology
    eta = float(rheology.granular_viscosity(THETA0, mat.diameter, mat.density, mat.eta0, mat.theta_star,
                                            rh.eta_max, rh.theta_min, rh.eta_min))
    return case, eta, (mat.density - mat.air_density) * case.physics.gravity, mat.slip_ratio * mat.diameter


@pytest.mark.parametrize("n", [4, 8, 16])
def test_slip_channel_exact(n):
    case, eta, f, lam = constant_theta_flow()
    scene = rectangle_scene(n, 2 * n, H, LENGTH, markers={
        "wall": lambda x: np.isclose(x[0], 0.0) | np.isclose(x[0], H),
        "outlet": lambda x: np.isclose(x[1], 0.0) | np.isclose(x[1], LENGTH)})
    model = Model(case, scene)

    def exact(x):
        return np.vstack([np.zeros(x.shape[1]), -(f / (2 * eta)) * (x[0] * (H - x[0]) + lam * H)])

    pin_velocity(model, 2, exact)
    pin_pressure(model, 0.0)
    model.initial_state()
    model.assign("p", lambda x: np.zeros(x.shape[1]), model.w)
    steady_solve(model, case)
    u = model.extract("u", model.w)
    x = ufl.SpatialCoordinate(scene.mesh)
    u_ex = ufl.as_vector([0.0, -(f / (2 * eta)) * (x[0] * (H - x[0]) + lam * H)])
    rel = l2_norm(scene.mesh, u - u_ex) / l2_norm(scene.mesh, u_ex)
    print(f"channel n={n}: relative L2 error {rel:.2e} (u_wall/u_max = {lam * H / (H * H / 4 + lam * H):.3f})")
    # The exact profile is quadratic, inside the P2 space: Nitsche slip is consistent, so the discrete
    # solution is exact up to round-off on every mesh (a stronger statement than a convergence order).
    assert rel < 1e-8


# ------------------------------------------------------------------------------------------------
# Axisymmetric: Poiseuille flow down a pipe of radius R with Navier slip at its wall,
# u_z = -(f/4 eta) (R^2 - r^2 + 2 lambda R), u_r = 0, p = 0: the weight r, the axis condition u_r = 0 and
# the weighted Nitsche slip
# ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [4, 8])
def test_axisymmetric_pipe_flow_with_slip_exact(n):
    case, eta, f, lam = constant_theta_flow()
    R = H
    scene = rectangle_scene(n, 2 * n, R, LENGTH, axisymmetric=True, markers={
        "wall": lambda x: np.isclose(x[0], R), "axis": lambda x: np.isclose(x[0], 0.0),
        "outlet": lambda x: np.isclose(x[1], 0.0) | np.isclose(x[1], LENGTH)})
    model = Model(case, scene)

    def exact(x):
        return np.vstack([np.zeros(x.shape[1]), -(f / (4 * eta)) * (R * R - x[0] ** 2 + 2 * lam * R)])

    pin_velocity(model, 2, exact)
    pin_pressure(model, 0.0)
    model.initial_state()
    model.assign("p", lambda x: np.zeros(x.shape[1]), model.w)
    steady_solve(model, case)
    u, p = model.extract("u", model.w), model.extract("p", model.w)
    x = ufl.SpatialCoordinate(scene.mesh)
    u_ex = ufl.as_vector([0.0, -(f / (4 * eta)) * (R * R - x[0] ** 2 + 2 * lam * R)])
    rel = l2_norm(scene.mesh, u - u_ex) / l2_norm(scene.mesh, u_ex)
    # p against the scale of a pressure that would carry the weight, f L over the section
    p_rel = l2_norm(scene.mesh, p) / (f * LENGTH * math.sqrt(R * LENGTH))
    print(f"pipe n={n}: relative L2 error of u {rel:.2e}, of p {p_rel:.2e}")
    # u is quadratic in r, inside P2, p = 0, and the weighted Nitsche slip is consistent: exact up to
    # round-off. The planar equations, with the ends' velocity pinned to this profile, need a pressure
    # gradient -f/2 instead (checked: p error 0.29).
    assert rel < 1e-8 and p_rel < 1e-8


# Axisymmetric stagnation flow u = (a r, -2 a z): divergence free only with the hoop term u_r/r, a constant
# strain rate (hoop component a), so the viscous stress is divergence free and inertia sets the pressure,
# p = -rho a^2 (r^2/2 + 2 z^2) - f z. p is quadratic: its P1 L2 error is O(h^2), and Taylor-Hood is not
# pressure robust, so that error enters u (in P2 itself) at the velocity's L2 rate, O(h^3).
STAGNATION_RATE = 2.0       # 1/s


def test_axisymmetric_stagnation_flow_converges():
    a, errors = STAGNATION_RATE, []
    for n in (4, 8, 16):
        case, _, f, _ = constant_theta_flow()
        scene = rectangle_scene(n, 2 * n, H, LENGTH, axisymmetric=True, markers={
            "axis": lambda x: np.isclose(x[0], 0.0),
            "outlet": lambda x: np.isclose(x[0], H) | np.isclose(x[1], 0.0) | np.isclose(x[1], LENGTH)})
        model = Model(case, scene)
        rho = case.material.density

        def exact(x):
            return np.vstack([a * x[0], -2 * a * x[1]])

        pin_velocity(model, 2, exact)
        pin_pressure(model, 0.0)
        model.initial_state()
        model.assign("u", exact, model.w)
        steady_solve(model, case)
        u, p = model.extract("u", model.w), model.extract("p", model.w)
        x = ufl.SpatialCoordinate(scene.mesh)
        u_ex = ufl.as_vector([a * x[0], -2 * a * x[1]])
        p_ex = -rho * a * a * (x[0] ** 2 / 2 + 2 * x[1] ** 2) - f * x[1]
        errors.append((l2_norm(scene.mesh, u - u_ex) / l2_norm(scene.mesh, u_ex),
                       l2_norm(scene.mesh, p - p_ex) / l2_norm(scene.mesh, p_ex)))
    u_orders, p_orders = ([math.log2(errors[i][k] / errors[i + 1][k]) for i in range(2)] for k in (0, 1))
    print("stagnation flow: u errors", [f"{e[0]:.1e}" for e in errors], "orders", [f"{o:.2f}" for o in u_orders],
          "; p errors", [f"{e[1]:.2e}" for e in errors], "orders", [f"{o:.2f}" for o in p_orders])
    # without the hoop term (planar div) this u is not divergence free and no pressure balances it: the
    # errors are O(1) and grow (checked)
    assert all(2.7 < o < 3.5 for o in u_orders) and all(1.8 < o < 2.5 for o in p_orders)


# ------------------------------------------------------------------------------------------------
# The tumbler frame's forces on exact states: Coriolis on a plug flow, centrifugal on a fluid at rest
# ------------------------------------------------------------------------------------------------
OMEGA = 2.0          # rad/s, the tumbler's rotation speed (its angular velocity in the lab is -OMEGA e_z)


def rotating_channel(n, v0, coriolis, centrifugal, element="taylor_hood"):
    """The slip channel in a tumbler's frame, free slip (slip length 1e12 m) on the walls, the ends pinned
    to the plug flow (0, v0), p pinned to 0 at the origin; steady."""
    case = tumbler_case(
        physics={"temperature": False, "interface": False, "rheology": {"theta_initial": THETA0},
                 "coriolis": coriolis, "centrifugal": centrifugal},
        operation={"rotation_speed": OMEGA}, material=dict(MATERIAL, slip_ratio=1e15),
        solver={"flow_element": element})
    scene = rectangle_scene(n, 2 * n, H, LENGTH, markers={
        "wall": lambda x: np.isclose(x[0], 0.0) | np.isclose(x[0], H),
        "outlet": lambda x: np.isclose(x[1], 0.0) | np.isclose(x[1], LENGTH)})
    model = Model(case, scene)
    pin_velocity(model, 2, lambda x: np.vstack([np.zeros(x.shape[1]), np.full(x.shape[1], v0)]))
    pin_pressure(model, 0.0)
    model.initial_state()
    model.assign("u", lambda x: np.vstack([np.zeros(x.shape[1]), np.full(x.shape[1], v0)]), model.w)
    model.assign("p", lambda x: np.zeros(x.shape[1]), model.w)
    steady_solve(model, case)
    return model, case


def test_equal_order_plug_flow_and_linear_pressure_are_exact():
    """The equal-order element (M1s) holds the Coriolis plug flow and its linear pressure to round-off too:
    P1 holds both, and the stabilisation, grad p minus its P1 projection, vanishes at a linear pressure (a
    pressure-Laplacian stabilisation without the projection would not: it would leave an O(tau grad p) error)."""
    v0 = 0.1
    model, case = rotating_channel(4, v0, coriolis=True, centrifugal=False, element="equal_order")
    mat, g = case.material, case.physics.gravity
    x = ufl.SpatialCoordinate(model.mesh)
    p_exact = -2 * mat.density * OMEGA * v0 * x[0] - (mat.density - mat.air_density) * g * x[1]
    p, u = model.extract("p", model.w), model.extract("u", model.w)
    assert l2_norm(model.mesh, p - p_exact) / l2_norm(model.mesh, p_exact) < 1e-8
    assert l2_norm(model.mesh, u - ufl.as_vector([0 * x[0], v0 + 0 * x[0]])) < 1e-8 * v0 * math.sqrt(H * LENGTH)


def test_equal_order_transport_velocity_is_discretely_solenoidal():
    """A closed box of grains turning with the tumbler's frame, one step from rest: the centrifugal load's
    quadratic pressure makes the equal-order element's subscale velocity u' non-zero. The velocity that
    carries phi and c (M1s), u + u', is discretely solenoidal: the continuity row of each P1 test function s
    whose support does not touch the boundary is -int s div u + int u'.grad s = int (u + u').grad s = 0,
    which is the transport of a uniform phase there, so phi = 1 stays 1. (At a wall the rows differ by the
    wall's own leak, the Nitsche term, as under Taylor-Hood.) Checked to round-off on the interior
    vertices, against u alone, which is not solenoidal."""
    case = tumbler_case(
        physics={"temperature": False, "interface": False, "rheology": {"theta_initial": THETA0},
                 "coriolis": True, "centrifugal": True},
        operation={"rotation_speed": OMEGA}, material=dict(MATERIAL, slip_ratio=1e15),
        solver={"flow_element": "equal_order", "atol": 1e-13, "rtol": 1e-13, "min_iterations": 2})
    model = Model(case, rectangle_scene(8, 16, H, LENGTH))
    pin_pressure(model, 0.0)
    model.initial_state()
    dt = 0.01
    model.set_time(dt)
    model.ctx.ddt.set(dt, None, 1)
    solver = NonlinearSolver(model, case)
    result = solver.solve()
    solver.close()
    assert result.converged, result
    from granflow.physics import flow
    V = model.space("p")
    s = ufl.TestFunction(V)

    def rows(velocity):
        vec = fem.petsc.assemble_vector(fem.form(ufl.dot(velocity, ufl.grad(s)) * model.ctx.dx))
        return vec.array.copy()
    x = V.tabulate_dof_coordinates()
    away = (x[:, 0] > 1e-9) & (x[:, 0] < H - 1e-9) & (x[:, 1] > 1e-9) & (x[:, 1] < LENGTH - 1e-9)
    carried = rows(flow.transport_velocity(model.ctx, model.mixture))[away]
    alone = rows(model.ctx.fields.u.now)[away]
    subscale = rows(flow.subscale_velocity(model.ctx, model.mixture))[away]
    scale = np.max(np.abs(subscale))
    assert scale > 0 and np.max(np.abs(alone)) > 0.1 * scale      # u alone is not solenoidal here
    assert np.max(np.abs(carried)) < 1e-8 * scale


def test_coriolis_force_on_a_plug_flow_is_exact():
    """A plug flow (0, V) across the tumbler's frame turning at Omega = -omega e_z: -2 rho Omega x u =
    (-2 rho omega V, 0) is held by the pressure, p = -2 rho omega V x - (rho - rho_a) g y (typed in here,
    not from the code's frames), linear, so P2/P1 hold it to round-off; the flow stays the plug."""
    v0 = 0.1
    model, case = rotating_channel(4, v0, coriolis=True, centrifugal=False)
    mat, g = case.material, case.physics.gravity

    def p_exact(mesh):
        x = ufl.SpatialCoordinate(mesh)
        return -2 * mat.density * OMEGA * v0 * x[0] - (mat.density - mat.air_density) * g * x[1]

    x = ufl.SpatialCoordinate(model.mesh)
    p = model.extract("p", model.w)
    u = model.extract("u", model.w)
    assert l2_norm(model.mesh, p - p_exact(model.mesh)) / l2_norm(model.mesh, p_exact(model.mesh)) < 1e-8
    assert l2_norm(model.mesh, u - ufl.as_vector([0 * x[0], v0 + 0 * x[0]])) < 1e-8 * v0 * math.sqrt(H * LENGTH)
    # and without the force the pressure has no such slope: the term is what the test sees
    off, _ = rotating_channel(4, v0, coriolis=False, centrifugal=False)
    slope = l2_norm(off.mesh, off.extract("p", off.w) - p_exact(off.mesh)) / math.sqrt(H * LENGTH)
    assert slope > 0.1 * 2 * mat.density * OMEGA * v0 * H


def test_centrifugal_force_on_a_fluid_at_rest_converges():
    """A fluid at rest in the tumbler's frame (turning with it): rho omega^2 x is held by p = rho omega^2
    (x^2 + y^2)/2 - (rho - rho_a) g y (typed in here). The quadratic part is outside P1: the pressure's L2
    error converges at order 2 (expected, set before measuring: P1 interpolation), and the spurious
    velocity with it."""
    p_errors, u_sizes = [], []
    for n in (4, 8, 16):
        model, case = rotating_channel(n, 0.0, coriolis=True, centrifugal=True)
        mat, g = case.material, case.physics.gravity
        x = ufl.SpatialCoordinate(model.mesh)
        p_exact = mat.density * OMEGA ** 2 * (x[0] ** 2 + x[1] ** 2) / 2 - (mat.density - mat.air_density) * g * x[1]
        p_errors.append(l2_norm(model.mesh, model.extract("p", model.w) - p_exact) / l2_norm(model.mesh, p_exact))
        u_sizes.append(l2_norm(model.mesh, model.extract("u", model.w)))
    orders = [math.log(p_errors[i] / p_errors[i + 1]) / math.log(2) for i in range(2)]
    print(f"centrifugal: p errors {['%.2e' % e for e in p_errors]}, orders {['%.2f' % o for o in orders]}, "
          f"|u| {['%.1e' % v for v in u_sizes]}")
    assert orders[-1] > 1.8, orders
    assert u_sizes[-1] < u_sizes[0]


# ------------------------------------------------------------------------------------------------
# Manufactured steady solution of flow + temperature with the full eta(theta) law and dissipation
# ------------------------------------------------------------------------------------------------
MMS_MATERIAL = {"density": 10.0, "diameter": 0.1, "theta_star": 1.0, "eta0": 4.0, "k0": 4.0,
                "friction": 0.5, "slip_ratio": 1.0, "air_density": 1.0}
MMS_RHEOLOGY = {"eta_max": 1e12, "eta_min": 0.0, "theta_min": 0.05, "pressure_floor": 1e-3, "shear_rate_floor": 1e-3,
                "theta_inertia": 0.5}                      # c_theta != 1: T1c's transport carries it
U0, P0, T0 = 0.1, 10.0, 1.0


def mms_fields(x, slip=False):
    """u, p, theta. Without slip u vanishes on the whole boundary; with slip u = curl psi of
    psi = sin(pi x) sin(pi y): u.n = 0 but u_t != 0 on every side, so the Navier slip term carries load."""
    pi = math.pi
    if slip:
        u = U0 * ufl.as_vector([ufl.sin(pi * x[0]) * ufl.cos(pi * x[1]), -ufl.cos(pi * x[0]) * ufl.sin(pi * x[1])])
    else:
        u = U0 * ufl.as_vector([pi * ufl.sin(pi * x[0]) ** 2 * ufl.sin(2 * pi * x[1]),
                                -pi * ufl.sin(2 * pi * x[0]) * ufl.sin(pi * x[1]) ** 2])
    p = P0 * (1 + 0.5 * ufl.cos(pi * x[0]) * ufl.sin(pi * x[1]))
    theta = T0 * (1 + 0.3 * ufl.cos(pi * x[0]) * ufl.cos(pi * x[1]))
    return u, p, theta


def mms_sources(ctx, slip):
    """Strong residuals of M2 and T1 at the exact fields, and the boundary terms the weak form drops:
    the tangential traction the Navier slip condition replaces, t_t + (eta/lambda) u_t (zero for the exact
    solution of a slip problem; here the source supplies it). Every closure is written here from
    docs/model.md, not taken from the code: eta = eta0 rho d^2 exp(theta*/theta) (R1, its eta_max cap at
    1e12 is 1e-12 of it), p+ = (p + sqrt(p^2 + p_s^2))/2, |gamma_dot| = sqrt(2 D:D + gamma_dot_0^2),
    k = k0 rho d^2, lambda = slip_ratio d."""
    mat, rh = MMS_MATERIAL, MMS_RHEOLOGY
    x = ctx.ops.x
    u, p, theta = mms_fields(x, slip)
    rho, d = mat["density"], mat["diameter"]
    eta = mat["eta0"] * rho * d ** 2 * ufl.exp(mat["theta_star"] / theta)
    D = ufl.sym(ufl.grad(u))
    sigma = -p * ufl.Identity(2) + 2 * eta * D
    shear = ufl.sqrt(2 * ufl.inner(D, D) + rh["shear_rate_floor"] ** 2)
    p_plus = 0.5 * (p + ufl.sqrt(p * p + rh["pressure_floor"] ** 2))
    k = mat["k0"] * rho * d ** 2
    R_m = rho * ufl.grad(u) * u - ufl.div(sigma) - (rho - mat["air_density"]) * ctx.gravity
    capacity = rh["theta_inertia"] * 1.5 * rho
    R_t = (capacity * ufl.dot(u, ufl.grad(theta)) - ufl.div(k * ufl.grad(theta))
           - 2 * eta * ufl.inner(D, D) + mat["friction"] * p_plus * shear)
    n = ufl.FacetNormal(ctx.mesh)
    traction = ufl.dot(sigma, n)
    t_tan = traction - ufl.dot(traction, n) * n
    u_tan = u - ufl.dot(u, n) * n
    wall_load = t_tan + eta / (mat["slip_ratio"] * d) * u_tan
    v, s = ctx.fields.u.test, ctx.fields.theta.test
    sc = ctx.scales
    F_m = -ufl.dot(R_m, v) * ctx.dx - ufl.dot(wall_load, v) * ctx.ds("wall")
    F_t = -R_t * s * ctx.dx - k * ufl.dot(ufl.grad(theta), n) * s * ctx.ds("wall")
    return (1.0 / (sc.density * sc.gravity)) * F_m \
        + (1.0 / (mat["friction"] * sc.density * sc.gravity * sc.velocity)) * F_t


def solve_mms(n, slip, element="taylor_hood", **solver):
    case = tumbler_case(physics={"interface": False, "gravity": 0.1, "rheology": MMS_RHEOLOGY},
                        operation={"rotation_speed": 0.0}, material=MMS_MATERIAL,
                        solver={"quadrature_degree": 6, "flow_element": element, **solver})
    scene = rectangle_scene(n, n, diagonal="right")     # no symmetry: no superconvergence of p
    model = Model(case, scene, extra=lambda ctx: mms_sources(ctx, slip))
    x = ufl.SpatialCoordinate(scene.mesh)
    u_e, p_e, t_e = mms_fields(x, slip)
    for name, e in (("u", u_e), ("p", p_e), ("theta", t_e)):
        V = model.space(name)
        f = fem.Function(V)
        f.interpolate(fenicsx.expression(e, V))
        for state in (model.w, model.w_n, model.w_nm1):
            model.assign(name, f, state)
    pin_pressure(model, P0)
    steady_solve(model, case)
    u, p, theta = (model.extract(f, model.w) for f in ("u", "p", "theta"))
    mesh = scene.mesh
    return {"u": l2_norm(mesh, u - u_e) / l2_norm(mesh, u_e), "p": l2_norm(mesh, p - p_e) / l2_norm(mesh, p_e),
            "grad_u": l2_norm(mesh, ufl.grad(u - u_e)) / l2_norm(mesh, ufl.grad(u_e)),
            "theta": l2_norm(mesh, theta - t_e) / l2_norm(mesh, t_e)}


@pytest.mark.parametrize("slip", [False, True], ids=["no-slip field", "slip field"])
def test_manufactured_flow_temperature(slip):
    meshes = [8, 16, 32, 64]
    errors = [solve_mms(n, slip) for n in meshes]
    # P2 velocity alone would give order 3, but eta depends on the P1 temperature, whose O(h^2) error
    # perturbs the stress at O(h^2): the coupled system's velocity converges at order 2 in L2.
    theory = {"u": 2.0, "p": 2.0, "theta": 2.0}
    observed = {}
    for field, order in theory.items():
        e = [row[field] for row in errors]
        observed[field] = [math.log(e[i] / e[i + 1]) / math.log(2) for i in range(len(e) - 1)]
        print(f"MMS ({'slip' if slip else 'no slip'}) {field}: L2 errors {['%.3e' % v for v in e]}, observed "
              f"orders {['%.2f' % o for o in observed[field]]} (theory {order})")
    for field, order in theory.items():
        assert abs(observed[field][-1] - order) < 0.3, (field, observed[field])


def equal_order_orders(meshes):
    errors = [solve_mms(n, True, "equal_order") for n in meshes]
    observed = {}
    for field in ("u", "grad_u", "p", "theta"):
        e = [row[field] for row in errors]
        observed[field] = [math.log(e[i] / e[i + 1]) / math.log(meshes[i + 1] / meshes[i]) for i in range(len(e) - 1)]
        print(f"MMS equal order {field}: meshes {meshes}, L2 errors {['%.3e' % v for v in e]}, observed orders "
              f"{['%.2f' % o for o in observed[field]]}")
    return observed


def test_manufactured_flow_temperature_equal_order():
    """The same manufactured solution (slip field) on the equal-order element (M1s). The theory of
    stabilised equal-order elements guarantees the energy estimate, |u - u_h|_1 + ||p - p_h|| = O(h)
    (Codina & Blasco 1997): the velocity gradient of P1 converges at exactly 1 (within 0.15 on the finest
    pair, set before measuring: measured 1.00); theta's source holds eta D:D of that gradient, so theta
    converges at 1 at least (less 0.2). The pressure converges faster than its estimate on these
    structured meshes, at 2.9-3.0 on every pair here (falling to 2.35 by 128 cells: the slow test prints
    it): it is held to at least 2.5 on these meshes, a measured value with its margin. theta's order between 16 and
    32 cells is pre-asymptotic (0.4): the slow test below follows it to 128."""
    observed = equal_order_orders([8, 16, 32, 64])
    assert abs(observed["grad_u"][-1] - 1.0) < 0.15, observed["grad_u"]
    assert min(observed["p"]) > 2.5, observed["p"]
    assert observed["theta"][-1] > 1.0 - 0.2, observed["theta"]


@pytest.mark.slow
def test_equal_order_temperature_reaches_its_asymptotic_order():
    """theta on the equal-order element from 48 to 128 cells: its error's order rises with refinement
    (measured 1.45, 1.60, 1.70) towards the 2 that a source converging at O(h) in H^-1 gives in L2; each pair
    is above 1.3 and the orders do not fall, so the plateau at 16-32 cells is pre-asymptotic, not a
    stagnation."""
    observed = equal_order_orders([48, 64, 96, 128])["theta"]
    assert min(observed) > 1.3 and all(b > a - 0.05 for a, b in zip(observed, observed[1:])), observed


def test_solver_recovers_after_a_failed_factorisation():
    """A failed LU factorisation must not poison the retry: PETSc keeps a failed factorisation's error,
    and without a reset every later solve failed at once (DIVERGED_LINEAR_SOLVE after 0 iterations)."""
    case = tumbler_case(physics={"temperature": False, "interface": False},
                        operation={"rotation_speed": 0.0}, material=MATERIAL)
    model = Model(case, rectangle_scene(8, 16, H, LENGTH))
    model.initial_state()
    model.ctx.ddt.set(1e-3, None, 1)
    starving = {"mat_mumps_icntl_14": 0, "mat_mumps_icntl_23": 1}      # 1 MB for MUMPS: it must fail
    solver = NonlinearSolver(model, case, starving)
    first = solver.solve()
    assert not first.converged and first.snes_reason == "DIVERGED_LINEAR_SOLVE"
    assert first.factor_error == -19 and "mat_mumps_icntl_23" in first.reason_name     # MUMPS's own reason
    opts = PETSc.Options()
    for key in starving:
        opts[solver.snes.getOptionsPrefix() + key] = {"mat_mumps_icntl_14": 200, "mat_mumps_icntl_23": 0}[key]
    model.w.x.array[:] = model.w_n.x.array
    second = solver.solve()
    assert second.converged, second
