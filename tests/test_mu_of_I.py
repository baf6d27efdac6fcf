"""The mu(I) law (R2): its partial regularisation, the steady Bagnold profile on an inclined plane and the
side-wall friction of a quasi-2D channel (M2w), each against an independent exact or quadrature value."""
import math

import numpy as np
import ufl
from dolfinx import fem

from granflow import fenicsx
from granflow.closures import mu_of_I

from chute import D, JOP, NU, RHO, chute_weight, relative_error, solve_chute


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


def chute(n, zeta_deg, h, slip_ratio, side_wall=None, depth=None, regularisation="barker_gray", solver=None):
    """The mu(I) chute (tests/chute.py) against its exact profile: I(y) from the stress ratio
    tan(zeta) - mu_w (h - y)/W (side walls) or tan(zeta), gamma_dot = I sqrt(p/rho_p)/d."""
    zeta = math.radians(zeta_deg)
    weight, rho_p = chute_weight(zeta), RHO / NU

    def local_I(y):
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
    rheology = dict(law="mu_I", regularisation=regularisation, eta_min=0.0, eta_max=1e8, **JOP)
    model = solve_chute(n, zeta, h, slip_ratio, rheology, ys, profile, side_wall=side_wall, depth=depth,
                        solver=solver)
    return model, local_I, (ys, profile)


def test_bagnold_profile_on_an_inclined_plane_converges():
    """The local law's steady chute flow: I = I(tan zeta) everywhere, u = u_slip + (2/3)(I/d) sqrt(nu g cos
    zeta) (h^1.5 - (h - y)^1.5). Order 2 in L2 expected, set before measuring: the profile's (h - y)^1.5
    at the free surface caps P2's order 3 at 2 (the first cell's interpolation error h^1.5 over a width
    h). The profile is also checked against its closed form."""
    zeta, h = 25.0, 0.02
    errors = []
    for n in (4, 8, 16):
        model, local_I, (ys, profile) = chute(n, zeta, h, slip_ratio=2.0)
        errors.append(relative_error(model, ys, profile))
    I, weight = local_I(0.0), chute_weight(math.radians(zeta))
    closed = 2 * D * I * math.sqrt(weight * h / (RHO / NU)) / D \
        + (2 / 3) * (I / D) * math.sqrt(weight / (RHO / NU)) * h ** 1.5
    assert abs(profile[-1] - closed) / closed < 1e-6          # the quadrature reproduces the Bagnold form
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(2)]
    print(f"Bagnold chute: L2 errors {['%.2e' % e for e in errors]}, orders {['%.2f' % o for o in orders]}")
    assert orders[-1] > 1.7, orders


def test_damped_viscosity_derivative_changes_the_path_not_the_solution():
    """solver.viscosity_derivative scales only the Jacobian's derivative of eta: the residual is the same,
    so Newton with 0.9 of the derivative converges to the same chute flow (to 1e-8 of the surface speed, far
    above the solves' 1e-12 tolerance times the problem's conditioning, set before measuring)."""
    full, _, _ = chute(8, 25.0, 0.02, slip_ratio=2.0)
    damped, _, _ = chute(8, 25.0, 0.02, slip_ratio=2.0, solver={"viscosity_derivative": 0.9})
    u_full, u_damped = full.w.x.array[full.dofs("u")], damped.w.x.array[damped.dofs("u")]
    assert np.max(np.abs(u_damped - u_full)) < 1e-8 * np.max(np.abs(u_full))


def test_side_wall_friction_sets_the_stress_ratio():
    """Jop et al. (2005): between walls W apart, steady flow has mu(I(y)) = tan zeta - mu_w (h - y)/W, so
    I falls with depth; the computed I at quarter, half and three-quarter depth against that relation
    (to 2 %, set before measuring: the P1 pressure and P2 shear rate on the 16-cell mesh), and the
    free-ended chute's velocity converges to the quadrature of that I(y) at order 2 (more than 1.7, as the
    Bagnold chute; measured 2.13, 2.06). eta_max is 1e8 here, so that the law's series cap (R2d) is the
    plain mu(I) to 1e-7: at the case default 1e4 the cap lowers the stress at the bed by 8e-4, where
    dI/dmu ~ 50/I, so I is 1.6 % higher there and the velocity error stalls at 0.66 % (measured)."""
    # 25 deg: I from 0.026 at the bed to 0.139 at the surface. (At 28 deg, h = 12 mm, whose surface flows at
    # I = 0.39, Newton diverges (DIVERGED_DTOL) on 4, 8 and 16 cells: measured, a robustness case.)
    zeta, h, mu_w, W = 25.0, 0.008, 0.4, 0.05
    errors = []
    for n in (4, 8, 16):
        model, local_I, (ys, profile) = chute(n, zeta, h, slip_ratio=2.0, side_wall=mu_w, depth=W)
        errors.append(relative_error(model, ys, profile))
    mix = model.mixture
    Vp = model.space("p")
    I_h = fem.Function(Vp)
    I_h.interpolate(fenicsx.expression(mix.shear * mix.diameter / ufl.sqrt(mix.p_plus / mix.particle_density), Vp))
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
