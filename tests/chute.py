"""Steady chute flow for the rheology tests: a layer of depth h down a plane at zeta, x along the slope, y
normal to it; the bed (y = 0) a Navier-slip wall, the surface (y = h) traction free, the two ends loaded by
the traction of uniform flow (an unbounded chute)."""
import math

import numpy as np
import ufl
from dolfinx import fem

from granflow import fenicsx
from granflow.physics.model import Model
from granflow.solver import NonlinearSolver
from verification import l2_norm, rectangle_scene, tumbler_case

JOP = {"mu_s": 0.38, "mu_2": 0.64, "I_0": 0.279}
RHO, NU, D = 1500.0, 0.6, 1.0e-3          # bulk density, solid fraction, diameter
RHO_A, G = 1.0e-6, 9.81


def chute_weight(zeta):
    """The buoyant weight normal to the bed: p = weight (h - y)."""
    return (RHO - RHO_A) * G * math.cos(zeta)


def end_tractions(ctx, zeta, h, side_wall=None, depth=None):
    """The ends carry the traction sigma.n of uniform flow, which statics fixes whatever the rheology:
    sigma = -p I + tau (e_x e_y + e_y e_x), p = weight (h - y), tau = p (tan(zeta) - mu_w (h - y)/W) (the
    side walls' friction mu_w p 2/W integrated from the surface; 0 without them). Opposite on the two ends,
    they stand for an unbounded chute (periodic in x) and leave the velocity free, so the interior tests
    the rheology and not an imposed profile. Scaled as flow.residual scales the momentum balance."""
    y = ctx.ops.x[1]
    p = chute_weight(zeta) * (h - y)
    ratio = math.tan(zeta) - (side_wall * (h - y) / depth if side_wall else 0.0)
    sigma = ufl.as_matrix([[-p, p * ratio], [p * ratio, -p]])
    n = ufl.FacetNormal(ctx.mesh)
    sc = ctx.scales
    return -(1.0 / (sc.density * sc.gravity)) * ufl.dot(ufl.dot(sigma, n), ctx.fields.u.test) * ctx.ds("outlet")


def solve_chute(n, zeta, h, slip_ratio, rheology, ys, profile, fluidity=None, side_wall=None, depth=None,
                solver=None):
    """The steady chute on n x n cells with the case's `rheology` section; (ys, profile) the reference
    velocity, (x 0.8) the initial guess, as `fluidity` (ys, g) is for g; the ends carry uniform flow's traction."""
    material = {"density": RHO, "solid_fraction": NU, "diameter": D, "slip_ratio": slip_ratio,
                "air_density": RHO_A}
    operation = {"rotation_speed": 0.0}
    if side_wall is not None:
        material["side_wall_friction"] = side_wall
        material["side_wall_slip_speed"] = 1e-6      # u/|u| exact to 1e-8 where u >= u_slip ~ 1 cm/s
        operation["planar_depth"] = depth
    case = tumbler_case(
        physics={"interface": False, "rheology": dict(pressure_floor=1e-4, shear_rate_floor=1e-4, **rheology)},
        operation=operation, material=material,
        solver={"quadrature_degree": 6, "atol": 1e-12, "rtol": 1e-12, **(solver or {})})
    scene = rectangle_scene(n, n, h, h, markers={
        "wall": lambda x: np.isclose(x[1], 0.0),
        "top": lambda x: np.isclose(x[1], h),
        "outlet": lambda x: np.isclose(x[0], 0.0) | np.isclose(x[0], h)})
    model = Model(case, scene, extra=lambda ctx: end_tractions(ctx, zeta, h, side_wall, depth))
    model.gravity.value[:] = [G * math.sin(zeta), -G * math.cos(zeta)]

    def reference(x):
        return np.vstack([np.interp(x[1], ys, profile), np.zeros(x.shape[1])])

    model.initial_state()
    model.assign("p", lambda x: chute_weight(zeta) * (h - x[1]), model.w)
    model.assign("u", lambda x: 0.8 * reference(x), model.w)
    if fluidity is not None:
        model.assign("fluidity", lambda x: 0.8 * np.interp(x[1], *fluidity), model.w)
    model.ctx.ddt.set(1e9, None, 1)                  # one implicit step with an enormous dt: the steady problem
    result = NonlinearSolver(model, case, {"snes_max_it": 80}).solve()
    assert result.converged, result
    return model


def relative_error(model, ys, profile):
    """L2 error of u against the reference profile (interpolated to degree 6)."""
    mesh = model.mesh
    V = fenicsx.lagrange_space(mesh, 6, vector=True)
    ue = fem.Function(V)
    ue.interpolate(lambda x: np.vstack([np.interp(x[1], ys, profile), np.zeros(x.shape[1])]))
    u = model.extract("u", model.w)
    return l2_norm(mesh, u - ue) / l2_norm(mesh, ue)
