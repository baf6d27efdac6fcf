"""Frames of reference for tumblers (model.md, Frames; thesis eqs. 3.8-3.9).

The tumbler is solved in its own frame, walls at rest, with gravity rotating:
    g(t) = |g| (sin(omega t), -cos(omega t)).
That is the lab's downward gravity seen from a tumbler turning at angle -omega t, i.e. the tumbler's
angular velocity in the lab is Omega = -omega e_z (clockwise for omega > 0). The lab velocity is
u_lab = u + Omega x x; exact rigid rotation adds the Coriolis force -2 rho Omega x u and the
centrifugal force -rho Omega x (Omega x x) = rho omega^2 x.
"""
from __future__ import annotations

import math

import numpy as np
import ufl


def gravity_vector(t: float, omega: float, g: float) -> np.ndarray:
    """g(t) in the tumbler frame (eq. 3.8-3.9 with model.md's sign); omega = 0 gives (0, -g)."""
    return np.array([g * math.sin(omega * t), -g * math.cos(omega * t)])


def tumbler_rotation(omega: float) -> float:
    """z-component of the tumbler's angular velocity in the lab, Omega_z = -omega."""
    return -omega


def cross_z(omega_z, a):
    """Omega e_z x a for a 2D vector a."""
    return ufl.as_vector([-omega_z * a[1], omega_z * a[0]])


def coriolis_force(rho, omega_z, u):
    return -2.0 * rho * cross_z(omega_z, u)


def centrifugal_force(rho, omega_z, x):
    return -rho * cross_z(omega_z, cross_z(omega_z, x))


def lab_velocity(u, omega_z, x):
    """u_lab = u + Omega x x (in tumbler-frame components)."""
    return u + cross_z(omega_z, x)


def lab_rotation_angle(t: float, omega: float) -> float:
    """Angle that turns tumbler-frame coordinates into lab coordinates (gravity pointing down)."""
    return -omega * t
