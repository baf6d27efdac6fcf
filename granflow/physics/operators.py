"""Differential operators for planar (x, y) and axisymmetric (r, z) problems.

In axisymmetric form vectors are (u_r, u_z), the strain rate carries the hoop term u_r/r, the
divergence du_r/dr + u_r/r + du_z/dz, and every integral the weight r (the constant 2 pi cancels in
residuals; measures of volume include it).
"""
from __future__ import annotations

import math

import ufl

# |u| is regularised as sqrt(u.u + (SPEED_FLOOR U)^2), U the velocity scale, so u u/|u| is defined at rest.
SPEED_FLOOR = 1e-6


def regularised_speed(ctx, u):
    """|u| = sqrt(u.u + (SPEED_FLOOR U)^2): smooth at rest, so Newton's Jacobian exists there."""
    return ufl.sqrt(ufl.dot(u, u) + ctx.const((SPEED_FLOOR * ctx.scales.velocity) ** 2))


def streamline_diffusion(ctx, u):
    """h u u/|u|: the streamline-upwind diffusion tensor (times an upwind factor) that keeps a
    transported P1 field bounded at cell Peclet numbers >> 1 without smearing it crosswind."""
    return ctx.h * ufl.outer(u, u) / regularised_speed(ctx, u)


def crosswind_diffusion(ctx, u):
    """h |u| (I - u u/|u|^2): diffusion across the streamlines only, scaled like the upwind term."""
    speed = regularised_speed(ctx, u)
    return ctx.h * (speed * ufl.Identity(len(u)) - ufl.outer(u, u) / speed)


class Operators:
    def __init__(self, mesh, axisymmetric: bool):
        self.mesh = mesh
        self.axisymmetric = axisymmetric
        self.x = ufl.SpatialCoordinate(mesh)

    @property
    def weight(self):
        """Integration weight: r for axisymmetric problems (times 2 pi in `volume_weight`), else 1."""
        return self.x[0] if self.axisymmetric else 1.0

    @property
    def volume_weight(self):
        return 2 * math.pi * self.x[0] if self.axisymmetric else 1.0

    def hoop(self, u):
        """u_r / r, with its limit du_r/dr on the axis (output nodes lie on r = 0; quadrature points never)."""
        r = self.x[0]
        return ufl.conditional(ufl.gt(r, 0.0), u[0] / r, u[0].dx(0))

    def strain(self, u):
        """D(u) = (grad u + grad u^T)/2; 3x3 with the hoop term u_r/r when axisymmetric."""
        d = ufl.sym(ufl.grad(u))
        if not self.axisymmetric:
            return d
        return ufl.as_tensor([[d[0, 0], d[0, 1], 0.0],
                              [d[1, 0], d[1, 1], 0.0],
                              [0.0, 0.0, self.hoop(u)]])

    def div(self, u):
        return ufl.div(u) + (self.hoop(u) if self.axisymmetric else 0.0)

    def identity(self):
        return ufl.Identity(3 if self.axisymmetric else 2)
