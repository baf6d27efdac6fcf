"""The fill stage's feed (stages.py): a source S [1/s] of granular volume that sits on the heap under the
feed point, so the heap is built from its apex as a bounded heap is fed (Fan et al. 2014).

    S = S0 B(x - x_f; w/2) B(y - y_f; h_f/2) (1 - phi_n)+,   B(s; a) = (1 + tanh((a - |s|)/eps_phi)) / 2,

a smoothed box of the feed's width w (operation.fill_width) and height h_f (HEIGHT_CELLS bulk mesh sizes),
centred at x_f (operation.fill_centre; the axis when axisymmetric) and at y_f = y_heap + h_f/2: its lower
edge on the heap's top under the feed, y_heap, the highest point within the feed's width where phi >=
HEAP_PHI, below the source's middle (the floor of an empty silo), weighted by the room left, 1 - phi_n at
the last accepted state: no grains are made where the bed is full. S0 makes its volume integral the feed
rate, Q / L (planar, L the planar depth) or Q (axisymmetric, with 2 pi r). It enters the level set (S)
and the fines (omega_feed S), not the continuity: the grains it makes replace air at rest and fall onto
the heap. The stream's fall from a real inlet is not modelled (docs/model.md, L1f, says why neither a
volume source in the continuity nor an inflow through the top is used). Placed from
the last accepted state before each step (a time hook), S0 and y_f are fixed during the step's Newton
iterations; outside the fill S0 = 0.
"""
from __future__ import annotations

import math

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from .outlet import planar_depth, volume_depth

HEIGHT_CELLS = 4.0              # the source's height h_f in bulk mesh sizes
HEAP_PHI = 0.9                  # the heap is where phi >= this: the falling grains under the source are not
                                # (at 1/2 the source would count them and climb on them)


def fill_volume(case, outline) -> float:
    """The real volume of the bed below the fill level, what a fill stage feeds (planar: times the planar
    depth)."""
    if outline.axisymmetric:
        return outline.fill_volume()
    return outline.fill_area() * planar_depth(case)


class FeedSource:
    def __init__(self, ctx, case, outline, phi_space):
        self.case, self.outline, self.ctx = case, outline, ctx
        mesh = ctx.mesh
        op = case.operation
        self.centre = 0.0 if outline.axisymmetric else op.fill_centre
        self.half_width = 0.5 * op.fill_width
        self.height = HEIGHT_CELLS * case.scene.mesh.size
        self.floor = outline.bounds()[1]
        self.y_f = fem.Constant(mesh, PETSc.ScalarType(self.floor + 0.5 * self.height))
        self.strength = fem.Constant(mesh, PETSc.ScalarType(0.0))
        eps = ctx.const(case.physics.interface_params.thickness)
        x = ctx.ops.x

        def box(s, a):
            return 0.5 * (1 + ufl.tanh((a - abs(s)) / eps))

        # the air the source may fill, 1 - phi at the last accepted state (set by place, fixed during the step
        # and in the step's balance): no grains are made where the bed is already full
        self.room = fem.Function(phi_space)
        self.shape = box(x[0] - self.centre, self.half_width) * box(x[1] - self.y_f, 0.5 * self.height) \
            * self.room
        self.rate = self.strength * self.shape                                   # S [1/s]
        self._shape_volume = fem.form(self.shape * ctx.ops.volume_weight * ctx.dx)
        self.depth = volume_depth(case, outline)

    def stop(self) -> None:
        """No feed (outside the fill stage): S = 0, wherever the source stands."""
        self.strength.value = 0.0

    def heap_top(self, phi_values: np.ndarray, coords: np.ndarray) -> float:
        """The highest point with phi >= HEAP_PHI within the feed's width and below the source's middle (the
        floor if there is none), over ranks: the grains the source has just made are not yet the heap, and
        counting them would lift the source by its own height every step; so the source climbs at most half
        its height per step, as the heap reaches it."""
        under = (np.abs(coords[:, 0] - self.centre) <= self.half_width) & (phi_values >= HEAP_PHI) \
            & (coords[:, 1] < float(self.y_f.value))
        local = float(coords[under, 1].max()) if under.any() else -math.inf
        top = self.ctx.mesh.comm.allreduce(local, op=MPI.MAX)
        return top if math.isfinite(top) else self.floor

    def place(self, phi_values, coords) -> None:
        """Put the source on the heap's top, where there is air, and scale it to the feed rate."""
        self.y_f.value = self.heap_top(phi_values, coords) + 0.5 * self.height
        self.room.x.array[:] = np.clip(1.0 - phi_values, 0.0, 1.0)
        volume = self.ctx.mesh.comm.allreduce(fem.assemble_scalar(self._shape_volume), op=MPI.SUM)
        self.strength.value = self.case.operation.fill_rate / (self.depth * volume)
