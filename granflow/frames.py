"""Frames of reference for tumblers (model.md, Frames; thesis eqs. 3.8-3.9).

operation.frame tumbler: the tumbler is solved in its own frame, walls at rest, with gravity rotating:
    g(t) = |g| (sin(omega t), -cos(omega t)).
That is the lab's downward gravity seen from a tumbler turning at angle -omega t, i.e. the tumbler's
angular velocity in the lab is Omega = -omega e_z (clockwise for omega > 0). The lab velocity is
u_lab = u + Omega x x; exact rigid rotation adds the Coriolis force -2 rho Omega x u and the
centrifugal force -rho Omega x (Omega x x) = rho omega^2 x.

operation.frame lab (a circular drum): gravity is (0, -|g|), the wall turns in itself at Omega x x (a
tangential wall velocity), u is the lab velocity, and a rolling bed's free surface stands still on the
mesh. `solved_rotation_speed` is the rate at which the solved frame's axes turn against the lab's: omega
in the tumbler frame, 0 in the lab.
"""
from __future__ import annotations

import math

import numpy as np
import ufl


def gravity_vector(t: float, omega: float, g: float) -> np.ndarray:
    """g(t) in the tumbler frame (eq. 3.8-3.9 with model.md's sign); omega = 0 gives (0, -g)."""
    return np.array([g * math.sin(omega * t), -g * math.cos(omega * t)])


def solved_rotation_speed(case) -> float:
    """The rotation speed of the frame the case is solved in, against the lab (0 for operation.frame lab)."""
    return case.operation.rotation_speed if case.operation.frame == "tumbler" else 0.0


def wall_rotation(case) -> float:
    """z-component of the wall's angular velocity in the solved frame: the tumbler's Omega_z less the solved
    frame's own, so 0 in the tumbler frame and Omega_z = -omega in the lab's."""
    return tumbler_rotation(case.operation.rotation_speed) - tumbler_rotation(solved_rotation_speed(case))


def wall_velocity(case, x):
    """The wall's velocity in the solved frame, wall_rotation e_z x x (a UFL vector; 0 in the tumbler frame)."""
    return cross_z(wall_rotation(case), x)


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
