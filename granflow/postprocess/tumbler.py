"""Tumbler measures in the lab frame (model.md, Outputs; thesis chapter 3): the free surface phi = 1/2,
its chord and angle, surface-parallel velocity profiles along the surface normal at fractions of the
chord, and the active depth h (zero crossing of the surface-parallel lab velocity).

Lab frame: tumbler-frame coordinates and vectors turned by frames.lab_rotation_angle(t), so gravity
points down (-y)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from .. import frames
from ..geometry.shapes import Outline
from .fields import cell_areas, cell_mean, interpolator, level_segments, rotation_matrix


@dataclass
class Surface:
    upper: np.ndarray        # chord end at the top of the slope (lab frame)
    lower: np.ndarray
    tangent: np.ndarray      # unit, pointing down-slope
    normal: np.ndarray       # unit, pointing into the bed
    length: float
    angle_deg: float         # chord angle to the horizontal


def to_lab(x: np.ndarray, vectors: Dict[str, np.ndarray], t: float, omega: float):
    """Coordinates and vectors of a frame turning at omega (frames.solved_rotation_speed) in the lab's axes."""
    R = rotation_matrix(frames.lab_rotation_angle(t, omega))
    return x @ R.T, {k: v @ R.T for k, v in vectors.items()}


def main_surface(x: np.ndarray, cells: np.ndarray, phi: np.ndarray) -> Surface:
    """The longest connected piece of the phi = 1/2 contour and its chord."""
    segs = level_segments(x, cells, phi, 0.5)
    if len(segs) == 0:
        raise ValueError("no free surface (phi = 1/2) in the field")
    pts = np.round(segs.reshape(-1, 2), 10)
    _, ids = np.unique(pts, axis=0, return_inverse=True)
    ids = ids.reshape(-1, 2)
    parent = list(range(ids.max() + 1))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in ids:
        parent[find(a)] = find(b)
    roots = np.array([find(a) for a, _ in ids])
    lengths = {r: np.sum(np.linalg.norm(segs[roots == r, 1] - segs[roots == r, 0], axis=1)) for r in set(roots)}
    main = max(lengths, key=lengths.get)
    p = segs[roots == main].reshape(-1, 2)
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    i, j = np.unravel_index(np.argmax(d), d.shape)
    a, b = p[i], p[j]
    upper, lower = (a, b) if a[1] >= b[1] else (b, a)
    chord = lower - upper
    length = float(np.linalg.norm(chord))
    tangent = chord / length
    normal = np.array([tangent[1], -tangent[0]])
    if normal[1] > 0:            # into the bed = the side gravity points to
        normal = -normal
    angle = float(np.degrees(np.arcsin(min(1.0, abs(tangent[1])))))
    return Surface(upper, lower, tangent, normal, length, angle)


def chord_profile(surface: Surface, x, cells, u_lab, phi, fraction: float, samples: int = 200):
    """Surface-parallel lab velocity u_x' along the normal from the chord point at `fraction` of L
    (measured from the upper end) to the wall. Returns depths s [m], u_x' [m/s] and the bed depth."""
    start = surface.upper + fraction * surface.length * surface.tangent
    f_u, f_phi = interpolator(x, cells, u_lab), interpolator(x, cells, phi)
    reach = np.ptp(x[:, 0]) + np.ptp(x[:, 1])
    s = np.linspace(0.0, reach, 4 * samples)
    p = start[None, :] + s[:, None] * surface.normal[None, :]
    inside = np.isfinite(f_phi(p))
    if not inside.any():
        raise ValueError("chord point outside the mesh")
    depth = float(s[np.where(inside)[0][-1]]) if inside.all() else float(s[np.argmin(inside[1:]) ])
    s = np.linspace(0.0, depth, samples)
    p = start[None, :] + s[:, None] * surface.normal[None, :]
    ux = f_u(p) @ surface.tangent
    ok = np.isfinite(ux)
    return s[ok], ux[ok], depth


def active_depth(s: np.ndarray, ux: np.ndarray) -> Optional[float]:
    """Depth of the first sign change of u_x' from down-slope (+) to up-slope (-); None if none."""
    sign = ux > 0
    if not sign[0]:
        return None
    k = np.where(~sign)[0]
    if k.size == 0:
        return None
    i = k[0]
    return float(s[i - 1] + (s[i] - s[i - 1]) * ux[i - 1] / (ux[i - 1] - ux[i]))


def surface_measures(x, cells, values: Dict[str, np.ndarray], t: float, omega: float,
                     fractions=(0.2, 0.5, 0.8)) -> Dict[str, object]:
    """Chord, angle and the profiles' active depths at the given fractions, in the lab frame; omega is the
    rotation speed of the frame the fields were solved in (frames.solved_rotation_speed: 0 in the lab's)."""
    xl, vec = to_lab(x, {"u_lab": values["u_lab"]}, t, omega)
    surface = main_surface(xl, cells, values["phi"])
    out: Dict[str, object] = {"t": t, "chord_length": surface.length, "angle_deg": surface.angle_deg,
                              "profiles": []}
    for f in fractions:
        s, ux, depth = chord_profile(surface, xl, cells, vec["u_lab"], values["phi"], f)
        out["profiles"].append({"fraction": f, "depth": s.tolist(), "u_parallel": ux.tolist(),
                                "bed_depth": depth, "active_depth": active_depth(s, ux),
                                "surface_velocity": float(ux[0]) if len(ux) else float("nan")})
    return out


def profile_rows(measures: Dict[str, object]) -> List[Dict[str, float]]:
    rows = []
    for prof in measures["profiles"]:
        for s, u in zip(prof["depth"], prof["u_parallel"]):
            rows.append({"t": measures["t"], "fraction": prof["fraction"], "depth": s, "u_parallel": u})
    return rows


def axis_line_measures(x, cells, u_lab, phi, samples: int = 400) -> Dict[str, object]:
    """The DEM's measures (shared/reference/dem/README.md), in the lab frame with the axis at the origin:
    - dynamic_angle: the angle from the vertical of the line from the axis to the bed's centroid (for a
      flat surface the surface's inclination);
    - along that line, the free surface (phi = 1/2, first crossing from the axis), the flowing-layer depth
      delta (surface to the first zero of the surface-parallel velocity, positive down-slope) and the
      surface speed (the surface-parallel velocity at the surface).
    Returns those, and the profile: distance below the surface [m] and u_parallel [m/s]."""
    area = cell_areas(x, cells)
    granular = cell_mean(phi, cells) > 0.5
    centroid = (area[granular, None] * cell_mean(x, cells)[granular]).sum(axis=0) / area[granular].sum()
    n = centroid / np.linalg.norm(centroid)                   # from the axis into the bed
    tangent = np.array([n[1], -n[0]])
    if tangent[1] > 0:                                       # down-slope
        tangent = -tangent
    angle = float(np.degrees(np.arctan2(abs(n[0]), -n[1])))
    reach = float(np.max(np.linalg.norm(x, axis=1)))
    s = np.linspace(0.0, reach, samples)
    pts = s[:, None] * n[None, :]
    f_phi, f_u = interpolator(x, cells, phi), interpolator(x, cells, u_lab)
    phi_s = f_phi(pts)
    u_par = f_u(pts) @ tangent
    out = {"dynamic_angle": angle, "flowing_layer_depth": float("nan"), "surface_speed": float("nan"),
           "surface_distance": float("nan"), "depth": [], "u_parallel": []}
    above = np.where(np.isfinite(phi_s) & (phi_s >= 0.5))[0]
    if above.size == 0 or above[0] == 0:
        return out
    i = above[0]
    s_surf = s[i - 1] + (s[i] - s[i - 1]) * (0.5 - phi_s[i - 1]) / (phi_s[i] - phi_s[i - 1])
    below = (s >= s_surf) & np.isfinite(u_par)
    depth = np.concatenate([[0.0], s[below] - s_surf])
    u = np.concatenate([[float(np.interp(s_surf, s[np.isfinite(u_par)], u_par[np.isfinite(u_par)]))], u_par[below]])
    out.update(surface_distance=float(s_surf), surface_speed=float(u[0]), depth=depth.tolist(),
               u_parallel=u.tolist())
    delta = active_depth(depth, u)
    if delta is not None:
        out["flowing_layer_depth"] = delta
    return out


REGIMES = ((1e-3, "quasi-static"), (1e-1, "dense"), (float("inf"), "collisional"))    # thesis eq. 3.10


def inertial_regime(I: float) -> str:
    for bound, name in REGIMES:
        if I < bound:
            return name
    return "collisional"


def active_layer(x, cells, values: Dict[str, np.ndarray], surface: Surface,
                 omega: Optional[float] = None) -> Dict[str, float]:
    """Active region: granular cells (phi > 1/2) whose lab velocity points down-slope (u_lab . t > 0).
    Returns its area A_a, and the area-weighted mean theta, speed |u_lab| and inertial number in it.
    With the rotation speed omega, also the passive region's departure from rigid rotation,
    int |u_lab - Omega x x| dA / int |Omega| r dA over the rest of the bed (Omega from
    frames.tumbler_rotation): 0 when it turns with the tumbler, 1 when it stands still in the lab.
    x and u_lab in the lab frame (rotation about the origin)."""
    area = cell_areas(x, cells)
    phi = cell_mean(values["phi"], cells)
    u = cell_mean(values["u_lab"], cells)
    active = (phi > 0.5) & (u @ surface.tangent > 0)
    out = {"active_area": float(area[active].sum()), "granular_area": float(area[phi > 0.5].sum())}
    passive = (phi > 0.5) & ~active
    if omega and passive.any():
        xc = cell_mean(x, cells)
        w = frames.tumbler_rotation(omega)                               # Omega = w e_z in the lab
        rigid = w * np.column_stack([-xc[:, 1], xc[:, 0]])              # Omega x x
        rigid_speed = (area * abs(omega) * np.linalg.norm(xc, axis=1))[passive].sum()      # int |Omega| r dA
        out["passive_departure"] = float((area * np.linalg.norm(u - rigid, axis=1))[passive].sum() / rigid_speed)

    def mean(v):
        return float((area[active] * v[active]).sum() / area[active].sum()) if active.any() else float("nan")

    out["mean_speed"] = mean(np.linalg.norm(u, axis=1))
    if "theta" in values:
        out["mean_theta"] = mean(cell_mean(values["theta"], cells))
    if "inertial_number" in values:
        out["mean_inertial_number"] = mean(cell_mean(values["inertial_number"], cells))
    return out


def mixing_potential(active_fraction: float, theta: float, speed: float) -> float:
    """M_p = (A_a/A_0) theta^(1/2) / u_bar (thesis eq. 3.12)."""
    return active_fraction * np.sqrt(theta) / speed if speed > 0 else float("nan")


def segmental_angle(fill_fraction: float) -> float:
    """The filling's segmental angle alpha of a drum (thesis fig. 3.1), alpha - sin(alpha) = 2 pi f: from
    the level the drum outline finds for the fill, alpha = 2 acos(-level / R)."""
    return float(2 * np.arccos(-Outline("drum", radius=1.0).level_for_fraction(fill_fraction)))


def flow_rate_number(omega: float, diameter: float, particle: float, alpha: float, gravity: float) -> float:
    """Q' = Q_0 / (d sqrt(g d)) with the filled drum's Q_0 = omega D^2/8 (1 - sin(alpha)/alpha)
    (thesis eq. 3.2, 3.6)."""
    q0 = abs(omega) * diameter ** 2 / 8 * (1 - np.sin(alpha) / alpha)
    return float(q0 / (particle * np.sqrt(gravity * particle)))


def interface_spread(x, cells, phi: np.ndarray, chord_length: float, eps: float) -> float:
    """Area where 0.1 < phi < 0.9 over that of one clean free surface, the chord times the width of the
    level set's profile 1/(1 + exp(-s/eps)) between those values, 2 eps ln 9. About 1 for a sharp
    surface; air entrained into the bed and broken-up interfaces raise it."""
    mean = cell_mean(phi, cells)
    band = cell_areas(x, cells)[(mean > 0.1) & (mean < 0.9)].sum()
    return float(band / (chord_length * 2 * eps * np.log(9.0)))
