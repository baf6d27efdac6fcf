"""Rheology closures: the granular viscosity eta_g(theta) (R1) with its smooth cap, mixture properties
(P1, P2) and the regularised shear rate. Pure functions of UFL expressions and case values."""
from __future__ import annotations

import ufl


def clamp01(phi):
    """phi clamped to [0, 1] inside material properties (solver-notes.md)."""
    return ufl.min_value(ufl.max_value(phi, 0.0), 1.0)


def granular_viscosity(theta, diameter, density, eta0, theta_star, eta_max, theta_min):
    """eta_g = eta0 rho_g d^2 exp(theta*/theta), capped smoothly at eta_max (R1).

    Written as the harmonic combination 1 / (1/eta_max + exp(-theta*/theta) / (eta0 rho_g d^2)),
    which never overflows: exp(-theta*/theta) -> 0 as theta -> 0. theta is bounded below by theta_min.
    """
    theta_eff = ufl.max_value(theta, theta_min)
    prefactor = eta0 * density * diameter ** 2
    return 1.0 / (1.0 / eta_max + ufl.exp(-theta_star / theta_eff) / prefactor)


def mixture_density(phi, rho_g, rho_a):
    return rho_a + (rho_g - rho_a) * clamp01(phi)                           # (P1)


def mixture_viscosity(phi, eta_g, eta_a):
    return eta_a + (eta_g - eta_a) * clamp01(phi)                           # (P2)


def shear_rate(strain, floor):
    """|gamma_dot| = sqrt(2 D:D + gamma_dot_0^2)."""
    return ufl.sqrt(2.0 * ufl.inner(strain, strain) + floor ** 2)


def positive_part(p, scale):
    """Smooth p+ = (p + sqrt(p^2 + p_s^2)) / 2 (equals p for p >> p_s, 0 for p << -p_s)."""
    return 0.5 * (p + ufl.sqrt(p * p + scale * scale))


def inertial_number(shear, diameter, p_plus, density):
    """I = |gamma_dot| d / sqrt(p / rho_g) (thesis eq. 3.10)."""
    return shear * diameter / ufl.sqrt(p_plus / density)
