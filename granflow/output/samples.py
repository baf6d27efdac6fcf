"""Outlet samples: the discharged stream cut into samples, as an experiment collects it.

Two ways (`output.samples_mode`):
- `fixed_volume`: consecutive samples of `output.sample_volume` each (the thesis mimics its experiments'
  18 x 55 ml), complete ones only, at most `output.samples`; x = the sample's midpoint as a fraction of
  the fill;
- `equal_mass`: everything discharged cut into `output.samples` samples of equal mass (as ASTM D6940 and
  the DEM reference cut them); x = the midpoint as a fraction of the total discharged.
Their statistics: the variance sigma^2 (thesis eq. 4.1) and Poole's mixing index (eq. 4.3).
Both cut the cumulative discharge curve (volume V(t), fines volume F(t) at each accepted step), with the
fines uniform within a step: the fines of a sample are F interpolated linearly in V at its edges.
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..schema import SAMPLES_MODES


def complete_samples(discharged: float, sample_volume: float, count: int) -> int:
    """How many consecutive fixed_volume samples of sample_volume the volume discharged fills, at most count
    (a relative 1e-12 forgives the round-off of the summed outflow)."""
    return min(count, int(discharged / sample_volume * (1 + 1e-12)))


def cut(cumulative_volume: Sequence[float], cumulative_fines: Sequence[float], mode: str, count: int,
        sample_volume: float, fill_volume: float, density: float,
        omega0: Optional[float]) -> List[Dict[str, object]]:
    """The samples of a discharge curve (V, F from 0 at the opening, in m^3); rows for samples.csv."""
    V = np.maximum.accumulate(np.asarray(cumulative_volume, dtype=float))
    F = np.asarray(cumulative_fines, dtype=float)
    total = float(V[-1]) if V.size else 0.0
    if total <= 0:
        return []
    if mode == "equal_mass":
        edges = np.linspace(0.0, total, count + 1)
        basis = total
    elif mode == "fixed_volume":
        complete = complete_samples(total, sample_volume, count)
        edges = sample_volume * np.arange(complete + 1)
        basis = fill_volume
    else:
        raise ValueError(f"samples mode {mode!r}: allowed {', '.join(SAMPLES_MODES)}")
    if edges.size < 2:
        return []
    fines = np.diff(np.interp(edges, V, F))
    volumes = np.diff(edges)
    rows = []
    for i, (dv, df) in enumerate(zip(volumes, fines)):
        middle = 0.5 * (edges[i] + edges[i + 1])
        omega = float(df / dv)
        rows.append({"sample": i + 1, "samples_mode": mode, "fraction_discharged": float(middle / basis),
                     "fraction_of_fill": float(middle / fill_volume), "mass": float(density * dv),
                     "fines_fraction": omega,
                     "normalized_fines_fraction": omega / omega0 if omega0 else float("nan")})
    return rows


def sample_variance(fractions: Sequence[float], omega0: float) -> float:
    """sigma^2 = sum (y_i - mu)^2 / N with mu the known (initial) fines fraction (eq. 4.1)."""
    y = np.asarray(fractions, dtype=float)
    return float(np.mean((y - omega0) ** 2)) if y.size else float("nan")


def poole_random_deviation(omega0: float, sample_mass: float, fine_particle_mass: float,
                           coarse_particle_mass: float) -> float:
    """sigma_R of a random binary mixture of unequal particles (Poole et al. 1964):
    sigma_R^2 = p q (p w_q + q w_p) / W, p = fines fraction, w_p, w_q the particle masses, W the sample mass."""
    p, q = omega0, 1.0 - omega0
    return math.sqrt(p * q * (p * coarse_particle_mass + q * fine_particle_mass) / sample_mass)


def mixing_index(fractions: Sequence[float], omega0: float, sigma_random: float) -> float:
    """MI = sigma_R / s (eq. 4.3): 1 for a random mixture, -> 0 as the samples segregate."""
    s = math.sqrt(sample_variance(fractions, omega0))
    return sigma_random / s if s > 0 else float("inf")


def sample_statistics(case, samples: Sequence[Dict[str, float]]) -> Dict[str, float]:
    """sample_variance (eq. 4.1) and mixing_index (eq. 4.3) of the samples' fines fractions, with Poole's
    sigma_R for samples of their mean mass (particle density rho_g / solid_fraction)."""
    mat = case.material
    rho_p = mat.density / mat.solid_fraction

    def particle(d):
        return rho_p * math.pi * d ** 3 / 6

    omega0 = case.bed_omega
    fractions = [s["fines_fraction"] for s in samples]
    sample_mass = float(np.mean([s["mass"] for s in samples]))
    sigma_r = poole_random_deviation(omega0, sample_mass, particle(mat.fine_diameter), particle(mat.coarse_diameter))
    return {"sample_variance": sample_variance(fractions, omega0),
            "mixing_index": mixing_index(fractions, omega0, sigma_r)}
