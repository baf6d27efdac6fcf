"""The local mu(I) rheology (Jop, Forterre & Pouliquen 2006) with Barker & Gray's (2017) partial
regularisation, written as the effective viscosity of an incompressible flow.

    I = |gamma_dot| d / sqrt(p / rho_p)                                       (R2a)
    mu(I) = (mu_s I_0 + mu_2 I + mu_inf I^2) / (I_0 + I)          I >= I_1     (R2b)
    mu(I) = sqrt(alpha / ln(A / I))                               I <  I_1     (R2c)
    eta_g = mu(I) p / |gamma_dot|, capped smoothly at eta_max                (R2d)

rho_p is the particle (intrinsic) density, d the particle diameter, p the confining pressure. mu_inf = 0
is Jop et al.'s law. Below I_1, the smallest inertial number at which the unregularised law is well
posed (Barker et al. 2015, the root of C(I) below), the curve falls to zero as I -> 0 so that the
incompressible equations stay well posed; A makes mu continuous at I_1 (Barker & Gray 2017, eqs 6.3-6.4).
Consequence: there is no yield stress; a region loaded below mu_s creeps at I = A exp(-alpha/mu^2),
exponentially slowly. The cap eta_max bounds the viscosity where |gamma_dot| -> 0."""
from __future__ import annotations

import math

import ufl


def friction_law(I, mu_s, mu_2, I_0, mu_inf=0.0):
    """mu(I) of (R2b); works on floats and UFL expressions."""
    return (mu_s * I_0 + mu_2 * I + mu_inf * I * I) / (I_0 + I)


def _friction_slope(I, mu_s, mu_2, I_0, mu_inf):
    """d mu / d I of (R2b)."""
    return ((mu_2 + 2 * mu_inf * I) * (I_0 + I) - (mu_s * I_0 + mu_2 * I + mu_inf * I * I)) / (I_0 + I) ** 2


def well_posedness(I, mu_s, mu_2, I_0, mu_inf=0.0) -> float:
    """Barker et al. (2015) eq. 3.9 (as used by Barker & Gray 2017): with nu = I mu'/mu,
    C = 4 nu^2 - 4 nu + mu^2 (1 - nu/2)^2; the incompressible mu(I) equations are ill posed where C > 0."""
    mu = friction_law(I, mu_s, mu_2, I_0, mu_inf)
    nu = I * _friction_slope(I, mu_s, mu_2, I_0, mu_inf) / mu
    return 4 * nu * nu - 4 * nu + mu * mu * (1 - nu / 2) ** 2


def regularisation_constants(mu_s, mu_2, I_0, mu_inf, alpha):
    """(I_1, A) of the partial regularisation: I_1 the lower well-posedness bound of (R2b), the first
    root of C(I) coming from small I (bisection on a log scale), and A = I_1 exp(alpha / mu(I_1)^2)."""
    lo, hi = 1e-12, None
    I = lo
    if well_posedness(lo, mu_s, mu_2, I_0, mu_inf) <= 0:
        raise ValueError("mu(I) is well posed down to I = 1e-12: no regularisation needed (check mu_s, mu_2, I_0)")
    while I < 1e3:
        I *= 1.5
        if well_posedness(I, mu_s, mu_2, I_0, mu_inf) <= 0:
            hi = I
            break
        lo = I
    if hi is None:
        raise ValueError("mu(I) is ill posed at every I in [1e-12, 1e3] (check mu_s, mu_2, I_0, mu_inf)")
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if well_posedness(mid, mu_s, mu_2, I_0, mu_inf) > 0:
            lo = mid
        else:
            hi = mid
    I_1 = math.sqrt(lo * hi)
    mu_1 = friction_law(I_1, mu_s, mu_2, I_0, mu_inf)
    return I_1, I_1 * math.exp(alpha / mu_1 ** 2)


def regularised_friction(I, mu_s, mu_2, I_0, mu_inf, alpha, I_1, A):
    """mu(I) of (R2b, R2c) as a UFL expression; I must be > 0 (the shear-rate floor sees to it)."""
    low = ufl.sqrt(alpha / ufl.ln(A / ufl.min_value(I, I_1)))
    return ufl.conditional(ufl.lt(I, I_1), low, friction_law(I, mu_s, mu_2, I_0, mu_inf))


def inverse_friction(mu, mu_s, mu_2, I_0, mu_inf=0.0) -> float:
    """I with mu(I) = mu on the branch (R2b), for mu_s < mu < mu_2 (mu_inf = 0) : the steady inclined
    plane's I at tan(zeta) = mu."""
    if mu_inf == 0.0:
        if not mu_s < mu < mu_2:
            raise ValueError(f"mu = {mu} outside (mu_s, mu_2) = ({mu_s}, {mu_2})")
        return I_0 * (mu - mu_s) / (mu_2 - mu)
    # mu_inf I^2 + (mu_2 - mu) I + (mu_s - mu) I_0 = 0, positive root
    b, c = mu_2 - mu, (mu_s - mu) * I_0
    return (-b + math.sqrt(b * b - 4 * mu_inf * c)) / (2 * mu_inf)


def viscosity(shear, p_plus, diameter, particle_density, params, eta_max):
    """eta_g = 1 / (1/eta_max + |gamma_dot| / (mu(I) p+))  (R2d): mu(I) p/|gamma_dot| where that is
    below eta_max, eta_max where the material is (nearly) at rest. params: the case's rheology section."""
    I = shear * diameter / ufl.sqrt(p_plus / particle_density)                      # (R2a)
    mu_s, mu_2, I_0, mu_inf = params.mu_s, params.mu_2, params.I_0, params.mu_infinity
    if params.regularisation == "barker_gray":
        I_1, A = regularisation_constants(mu_s, mu_2, I_0, mu_inf, params.regularisation_alpha)
        mu = regularised_friction(I, mu_s, mu_2, I_0, mu_inf, params.regularisation_alpha, I_1, A)  # (R2b, R2c)
    else:
        mu = friction_law(I, mu_s, mu_2, I_0, mu_inf)                                 # (R2b)
    return 1.0 / (1.0 / eta_max + shear / (mu * p_plus))                              # (R2d)
