"""The heap a fill stage builds (stages.py), measured on the run's fields at the end of the last stage before
the discharge (or at the run's last output): heap.json and plots/heap.png.

- the heap's angle on each flank: a straight line fitted to the phi = 1/2 surface (the upper contour at
  each x) between 20 % and 80 % of the way from the feed's edge to the wall, against the law's angle of
  repose, the arctangent of the law's static friction (rheology_laws: RheologyLaw.repose_friction);
- the segregation across the heap (Fan et al. 2014, bounded heaps: fines-rich under the feed, coarse at the
  foot): the mean fines fraction of the granular material (phi > 1/2) in the columns under the feed
  (within a quarter of the way to the wall) and at the foot (the outer quarter), area- (axisymmetric:
  volume-) weighted.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Dict, Optional

import numpy as np

from .. import rheology_laws
from ..geometry import scene_outline
from ..output import json_text
from ..disk import replace_text
from .fields import FieldSeries, cell_areas, cell_mean, level_segments

FLANK_WINDOW = (0.2, 0.8)       # of the way from the feed's edge to the wall: the flank's straight part
FEED_QUARTER = 0.25


def repose_angle(case) -> float:
    return math.degrees(math.atan(rheology_laws.law(case.physics.rheology.law).repose_friction(case)))


def heap_measures(x, cells, phi, omega, centre: float, half_feed: float, walls, axisymmetric: bool):
    """Angles of the flanks and the fines under the feed and at the foot (module docstring). walls: the x
    of the side walls at the heap's height (axisymmetric: the wall's radius only)."""
    seg = level_segments(x, cells, phi, 0.5)
    mid = seg.mean(axis=1) if len(seg) else np.zeros((0, 2))
    out: Dict[str, object] = {}
    sides = [("right", walls[-1])] if axisymmetric else [("left", walls[0]), ("right", walls[-1])]
    angles = []
    for side, wall in sides:
        sign = 1.0 if wall > centre else -1.0
        reach = abs(wall - centre) - half_feed
        d = sign * (mid[:, 0] - centre) - half_feed            # distance out from the feed's edge
        sel = (d >= FLANK_WINDOW[0] * reach) & (d <= FLANK_WINDOW[1] * reach)
        if sel.sum() < 3:
            out[f"angle_{side}_deg"] = None
            continue
        # the upper surface: the highest contour point in each bin of d
        bins = np.linspace(FLANK_WINDOW[0] * reach, FLANK_WINDOW[1] * reach, 17)
        pts = []
        for lo, hi in zip(bins[:-1], bins[1:]):
            b = sel & (d >= lo) & (d < hi)
            if b.any():
                k = np.argmax(np.where(b, mid[:, 1], -np.inf))
                pts.append((d[k], mid[k, 1]))
        pts = np.array(pts)
        slope = np.polyfit(pts[:, 0], pts[:, 1], 1)[0] if len(pts) >= 3 else math.nan
        angle = math.degrees(math.atan(-slope)) if math.isfinite(slope) else None
        out[f"angle_{side}_deg"] = angle
        out[f"points_{side}"] = int(len(pts))
        if angle is not None:
            angles.append(angle)
    out["angle_mean_deg"] = float(np.mean(angles)) if angles else None
    if omega is not None:
        area = cell_areas(x, cells)
        centroid = x[cells].mean(axis=1)
        if axisymmetric:
            area = area * 2 * math.pi * centroid[:, 0]
        granular = cell_mean(phi, cells) > 0.5
        w_cell = cell_mean(omega, cells)
        dist = np.abs(centroid[:, 0] - centre)
        reach = max(abs(w - centre) for _, w in sides)
        for name, sel in (("omega_under_feed", dist <= FEED_QUARTER * reach),
                          ("omega_at_foot", dist >= (1 - FEED_QUARTER) * reach)):
            s = granular & sel
            out[name] = float(np.sum(w_cell[s] * area[s]) / np.sum(area[s])) if s.any() else None
    return out


def heap_report(run_dir: Path, case) -> Optional[Dict[str, object]]:
    """heap.json (and plots/heap.png) of a run with a fill stage; None for other runs."""
    run_dir = Path(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    stages = summary.get("stages")
    if not stages or stages[0]["name"] != "fill":
        return None
    opens = next((s["start"] for s in stages if s["name"] == "discharge"), None)
    series = FieldSeries(run_dir)
    times = np.array(series.times)
    i = int(np.argmin(np.abs(times - opens))) if opens is not None and opens <= times[-1] else len(times) - 1
    values = series.at(i)
    outline = scene_outline(case)
    op = case.operation
    centre = 0.0 if outline.axisymmetric else op.fill_centre
    x0, _, x1, _ = outline.bounds()
    omega = values.get("omega")
    out = {"t": float(times[i]), "stage": "end of " + (stages[-2]["name"] if opens is not None else stages[-1]["name"]),
           "repose_angle_deg": repose_angle(case), "law": case.physics.rheology.law,
           "fill_omega": case.operation.fill_omega}
    out.update(heap_measures(series.x, series.cells, values["phi"], omega, centre, 0.5 * op.fill_width,
                             [x0, x1], outline.axisymmetric))
    if out.get("angle_mean_deg") is not None:
        out["angle_minus_repose_deg"] = out["angle_mean_deg"] - out["repose_angle_deg"]
    replace_text(run_dir / "heap.json", json_text.dumps(out))
    _plot(run_dir, series.x, series.cells, values, out)
    return out


def _plot(run_dir: Path, x, cells, values, out) -> None:
    from .plots import pyplot, save
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    phi = values["phi"]
    field = values.get("omega")
    if field is not None:
        shown = np.where(phi > 0.5, field, np.nan)
        tpc = ax.tripcolor(x[:, 0], x[:, 1], cells, shown, shading="gouraud", cmap="viridis")
        fig.colorbar(tpc, ax=ax, label="fines fraction omega (phi > 1/2)")
    ax.tricontour(x[:, 0], x[:, 1], cells, phi, levels=[0.5], colors="k", linewidths=1)
    angle = out.get("angle_mean_deg")
    ax.set_title(f"heap at t = {out['t']:.2f} s: angle {angle:.1f} deg (repose {out['repose_angle_deg']:.1f})"
                 if angle is not None else f"heap at t = {out['t']:.2f} s")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    save(fig, run_dir, "heap.png")
