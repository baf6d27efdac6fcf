"""Closures of the nonlocal fluidity law (Kamrin & Koval 2012; Henann & Kamrin 2013): the viscosity p/g,
the local fluidity g_loc and the smoothed |mu - mu_s|. Pure functions of UFL expressions and case values.
|mu - mu_s| and (mu - mu_s)+ are smoothed over a width delta of the stress ratio (physics.rheology.
yield_smoothing): their kinks at yield stall Newton."""
from __future__ import annotations

import ufl

from .rheology import positive_part


def smooth_abs(x, delta):
    return ufl.sqrt(x * x + delta * delta)


def slope(rh) -> float:
    """b = (mu_2 - mu_s)/I_0, the slope of Jop et al.'s mu(I) at I = 0 (Henann & Kamrin 2013: b = 0.9377 for
    glass beads, the same constants)."""
    return (rh.mu_2 - rh.mu_s) / rh.I_0


def local_fluidity(mu, p_plus, diameter, particle_density, rh, const):
    """g_loc = sqrt(p+/(rho_p d^2)) (mu - mu_s)+ / (b mu): the fluidity of steady homogeneous flow, so that
    gamma_dot = mu g_loc gives I = (mu - mu_s)/b, the linearised mu(I). mu in the denominator is bounded
    below by mu_s (g_loc vanishes below yield anyway)."""
    mu_s = const(rh.mu_s)
    over = positive_part(mu - mu_s, const(rh.yield_smoothing))
    return ufl.sqrt(p_plus / particle_density) / diameter * over / (const(slope(rh)) * ufl.max_value(mu, mu_s))


def viscosity(g, p_plus, fluidity_floor, eta_max):
    """eta_g = 1/(1/eta_max + g+/p+): p/g where the material flows (gamma_dot = mu g), eta_max where g -> 0.
    g+ is the smooth positive part of g over `fluidity_floor` (g >= 0 in the exact problem)."""
    return 1.0 / (1.0 / eta_max + positive_part(g, fluidity_floor) / p_plus)              # (F1a)
