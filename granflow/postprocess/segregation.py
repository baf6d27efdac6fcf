"""Segregation measures of a tumbler bed (thesis ch. 4-5): the radial core. In the rolling regime the
fines gather in a core around the centre of the bed's circulation and the surface layer is depleted."""
from __future__ import annotations

from typing import Dict

import numpy as np

from .fields import cell_areas, cell_mean
from .tumbler import main_surface, to_lab


def radial_core(x, cells, values: Dict[str, np.ndarray], t: float, omega_rot: float,
                core_fraction: float = 0.35, surface_fraction: float = 0.2) -> Dict[str, float]:
    """Mean fines fraction (area-weighted, granular cells phi > 1/2) in a disk about the bed centroid of
    radius core_fraction x the bed depth at mid-chord, and in the band below the free surface that is
    surface_fraction x that depth thick."""
    xl, _ = to_lab(x, {}, t, omega_rot)
    surface = main_surface(xl, cells, values["phi"])
    area, centre = cell_areas(xl, cells), cell_mean(xl, cells)
    omega, phi = cell_mean(values["omega"], cells), cell_mean(values["phi"], cells)
    bed = phi > 0.5
    centroid = (area[bed, None] * centre[bed]).sum(axis=0) / area[bed].sum()
    mid = surface.upper + 0.5 * surface.length * surface.tangent
    depth_mid = float((centroid - mid) @ surface.normal) * 2.0        # the centroid sits near half depth
    below = (centre - surface.upper) @ surface.normal                 # depth below the surface line
    core = bed & (np.linalg.norm(centre - centroid, axis=1) < core_fraction * depth_mid)
    band = bed & (below > 0) & (below < surface_fraction * depth_mid)

    def mean(mask):
        return float((area[mask] * omega[mask]).sum() / area[mask].sum()) if mask.any() else float("nan")

    return {"t": t, "core_omega": mean(core), "surface_omega": mean(band), "bed_omega": mean(bed),
            "bed_depth_estimate": depth_mid, "core_cells": int(core.sum()), "surface_cells": int(band.sum())}
