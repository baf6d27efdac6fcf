"""Local material state shared by the blocks: phase fraction, mixture density and viscosity (P1, P2),
granular viscosity (R1), strain rate, shear rate, positive pressure and particle diameter."""
from __future__ import annotations

import ufl

from .. import rheology_laws
from ..closures import rheology
from .segregation import omega_expression


class Mixture:
    def __init__(self, ctx):
        case, ops = ctx.case, ctx.ops
        mat, rh = case.material, case.physics.rheology
        self.ctx = ctx
        c = ctx.const
        self.rho_g, self.rho_a = c(mat.density), c(mat.air_density)
        self.eta_a = c(mat.air_viscosity)
        self.mu = c(mat.friction)
        self.theta_star, self.eta0 = c(mat.theta_star), c(mat.eta0)
        self.eta_max, self.eta_min, self.theta_min = c(rh.eta_max), c(rh.eta_min), c(rh.theta_min)
        p_floor = rh.pressure_floor
        if p_floor is None:
            p_floor = mat.density * case.physics.gravity * mat.diameter   # one grain layer
        self.shear_floor, self.p_floor = c(rh.shear_rate_floor), c(p_floor)
        self.k0 = c(mat.k0)

        f = ctx.fields
        self.phi = rheology.phase_indicator(f.phi.now) if f.phi is not None else 1.0
        if f.fines is not None and mat.mixture_diameter:
            omega = rheology.clamp01(omega_expression(ctx))
            self.diameter = omega * c(mat.fine_diameter) + (1 - omega) * c(mat.coarse_diameter)
        else:
            self.diameter = c(mat.diameter)
        self.rho = rheology.mixture_density(self.phi, self.rho_g, self.rho_a)           # (P1)
        u = f.u.now
        self.D = ops.strain(u)
        # An imposed shear rate (a verification column sheared uniformly, no flow solve) replaces D(u)'s.
        self.shear = f.shear_rate.now if f.shear_rate is not None else rheology.shear_rate(self.D, self.shear_floor)
        if f.theta is not None:
            self.theta = f.theta.now
        else:
            self.theta = c(rh.theta_initial)
        p_s = self.p_floor
        band = rh.interface_pressure_band * case.physics.interface_params.thickness
        if f.phi is not None and rheology_laws.law(rh.law).pressure_band and band > mat.diameter:
            # The band's pressure is unresolved below its weight: where the band is thicker than a grain
            # the floor rises to the band's weight.
            p_s = p_s + c(mat.density * case.physics.gravity * (band - mat.diameter)) * (1 - self.phi)
        self.p_plus = rheology.positive_part(f.p.now, p_s) if f.p is not None else None
        self.particle_density = c(mat.density / mat.solid_fraction)
        law = rheology_laws.law(rh.law)
        # a law of the pressure has no viscosity without the flow block
        self.eta_g = None if law.needs_pressure and self.p_plus is None else law.viscosity(self)
        self.eta = None if self.eta_g is None else rheology.mixture_viscosity(self.phi, self.eta_g, self.eta_a)  # (P2)
        self.conductivity = self.k0 * self.rho_g * self.diameter ** 2                    # k' = k0 rho_g d^2
        # Closed tumblers: the weight of the air pressure relief (flow.py): 1 in pure air (phi < phi_r),
        # 0 where there is granular material.
        self.air_relief = None
        if case.is_tumbler and f.phi is not None:
            phi_r = c(mat.air_relief_fraction)
            # (M1a) where air is relieved: the last accepted step's phi (solver.air_relief_lagged), so the
            # continuity rows are linear in the step's unknowns, or the new phi
            phi = f.phi.prev if case.solver.air_relief_lagged else f.phi.now
            self.air_relief = 1 - rheology.phase_indicator(phi / phi_r)

    def damped_derivative(self, expr):
        """expr with its derivative scaled by alpha = solver.viscosity_derivative in Newton's Jacobian, its
        value unchanged: expr(w_k) + alpha (expr(w) - expr(w_k)), w_k the current iterate. alpha = 1 is
        Newton; 0 freezes expr at the iterate (Picard for the viscosity: the Jacobian keeps eta D(du) only)."""
        alpha = self.ctx.case.solver.viscosity_derivative
        if alpha == 1.0 or not self.ctx.linearisation_point:
            return expr
        frozen = ufl.replace(expr, self.ctx.linearisation_point)
        return frozen + self.ctx.const(alpha) * (expr - frozen)

    @property
    def stress_ratio(self):
        """mu = eta_g |gamma_dot| / p+: the granular shear stress over the pressure."""
        return self.eta_g * self.shear / self.p_plus

    def stress(self, u, p):
        """sigma = -p I + 2 eta D(u) (tension positive)."""
        return -p * self.ctx.ops.identity() + 2 * self.eta * self.ctx.ops.strain(u)

    def inertial_number(self):
        return rheology.inertial_number(self.shear, self.diameter, self.p_plus, self.rho_g)
