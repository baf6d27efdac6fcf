"""`granflow report RUN_DIR` for tumbler runs: the chapter-3 measures at every output time, read from the
run folder (case.yaml, fields.h5), written as tumbler.csv, profiles.csv, report.json and plots/."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Dict, List

import numpy as np

from .. import frames
from ..case import load_case
from ..output import json_text
from ..disk import replace_text
from ..output.table import write_rows
from .fields import FieldSeries
from ..measured import read_columns
from ..applicability import case_warnings, froude_number, tumbler_motion
from .tumbler import (active_depth, active_layer, axis_line_measures, chord_profile, inertial_regime, interface_spread, main_surface,
                      mixing_potential, to_lab)

REPORT_FIELDS = ("u_lab", "phi")       # what the tumbler measures are computed from

# a free surface whose 0.1 < phi < 0.9 band is this many times that of one sharp surface is flagged
SPREAD_WARNING = 2.0


def tumbler_report(run_dir: Path) -> Dict[str, object]:
    run_dir = Path(run_dir)
    case = load_case(run_dir / "case.yaml")
    if not case.is_tumbler:
        raise ValueError(f"{run_dir}: the tumbler report needs a tumbler run (family {case.scene.family})")
    missing = [f for f in REPORT_FIELDS if case.output.fields is not None and f not in case.output.fields]
    if missing:
        raise ValueError(f"{run_dir}: no tumbler report: it needs the fields {', '.join(REPORT_FIELDS)} and "
                         f"output.fields = {case.output.fields} leaves out {', '.join(missing)}")
    omega, d = case.operation.rotation_speed, case.material.diameter
    turning = frames.solved_rotation_speed(case)           # 0: solved in the lab frame
    measured = None
    if case.output.data is not None:
        measured, source = read_columns(Path(case.output.data), ("fraction", "depth", "u_parallel"))
    fractions = sorted(set(case.output.profile_fractions) | set(measured["fraction"] if measured else []))
    series = FieldSeries(run_dir)
    eps = case.physics.interface_params.thickness
    rows: List[Dict[str, float]] = []
    profiles: List[Dict[str, float]] = []
    axis_profiles: List[Dict[str, float]] = []      # along the line through the axis normal to the surface
    area0 = None
    for i, t in enumerate(series.times):
        values = series.at(i)
        xl, vec = to_lab(series.x, {"u_lab": values["u_lab"]}, t, turning)
        lab = dict(values, u_lab=vec["u_lab"])
        surface = main_surface(xl, series.cells, values["phi"])
        layer = active_layer(xl, series.cells, lab, surface, omega)
        if area0 is None:
            area0 = layer["granular_area"]
        row = {"t": t, "chord_length": surface.length, "angle_deg": surface.angle_deg,
               "active_area": layer["active_area"], "active_fraction": layer["active_area"] / area0,
               "mean_theta": layer.get("mean_theta", math.nan), "mean_speed": layer["mean_speed"],
               "mean_inertial_number": layer.get("mean_inertial_number", math.nan),
               "passive_departure": layer.get("passive_departure", math.nan),
               "interface_spread": interface_spread(xl, series.cells, values["phi"], surface.length, eps)}
        axis_line = axis_line_measures(xl, series.cells, lab["u_lab"], values["phi"])
        row.update({k: axis_line[k] for k in ("dynamic_angle", "flowing_layer_depth", "surface_speed")})
        axis_profiles += [{"t": t, "depth": a, "u_parallel": b}
                          for a, b in zip(axis_line["depth"], axis_line["u_parallel"])]
        row["mixing_potential"] = mixing_potential(row["active_fraction"], row["mean_theta"], row["mean_speed"])
        for f in fractions:
            s, ux, depth = chord_profile(surface, xl, series.cells, lab["u_lab"], values["phi"], f)
            h = active_depth(s, ux)
            row[f"h_{f:g}L"] = h if h is not None else math.nan
            row[f"h_over_d_{f:g}L"] = h / d if h is not None else math.nan
            profiles += [{"t": t, "fraction": f, "depth": a, "u_parallel": b} for a, b in zip(s, ux)]
        rows.append(row)
    write_rows(run_dir / "tumbler.csv", rows)
    write_rows(run_dir / "profiles.csv", profiles)
    write_rows(run_dir / "axis_profiles.csv", axis_profiles)
    period = 2 * math.pi / abs(omega) if omega else math.inf
    froude = froude_number(case)
    t_end = series.times[-1]
    window = [r for r in rows if r["t"] >= t_end - 2 * period] or rows
    averages = {k: _mean_of_defined([r[k] for r in window]) for k in rows[0] if k != "t"}
    summary = {"case": case.name, "times": [series.times[0], t_end], "average_window": [window[0]["t"], t_end],
               "revolutions_simulated": t_end / period, "averages": averages,
               "inertial_regime": inertial_regime(averages["mean_inertial_number"])
               if not math.isnan(averages["mean_inertial_number"]) else None,
               "froude_number": froude, "motion": tumbler_motion(froude)}
    spread = averages["interface_spread"]
    summary["warnings"] = ([f"the free surface is spread over {spread:.1f} times the band of one sharp surface "
                            f"(air entrained into the bed, a broken-up interface): the measures are unreliable"]
                           if spread > SPREAD_WARNING else []) + case_warnings(case)
    run = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
    summary["run_status"] = run.get("status")
    if run.get("status") not in (None, "completed"):
        summary["warnings"].append(f"the run {run['status']} at t = {run.get('time', t_end):.4g} s "
                                   f"({run.get('message', '')}): the measures cover 0-{t_end:g} s only")
    _plots(run_dir, rows, profiles, series, turning, fractions)
    if measured is not None:
        summary["data_comparison"] = _compare_profiles(run_dir, profiles, measured, source)
    replace_text(run_dir / "report.json", json_text.dumps(summary))
    return summary


def _compare_profiles(run_dir: Path, profiles, measured, source: str) -> List[Dict[str, object]]:
    """At the last output time, each measured profile against the simulated one at its chord fraction:
    NRMSE of u_parallel at the measured depths (RMS error over the mean |measured|), and a plot."""
    from .plots import pyplot, save

    last = max(p["t"] for p in profiles)
    out = []
    fig, ax = pyplot().subplots(figsize=(5, 5))
    for f in sorted(set(measured["fraction"])):
        sel = sorted((p for p in profiles if p["t"] == last and p["fraction"] == f), key=lambda p: p["depth"])
        pts = [(z, u) for ff, z, u in zip(measured["fraction"], measured["depth"], measured["u_parallel"]) if ff == f]
        z_m, u_m = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
        u_s = np.interp(z_m, [p["depth"] for p in sel], [p["u_parallel"] for p in sel]) if sel else np.nan * z_m
        err = float(np.sqrt(np.mean((u_s - u_m) ** 2)) / np.mean(np.abs(u_m)))
        out.append({"fraction": f, "points": len(pts), "nrmse": err, "time": last, "source": source})
        ax.plot([p["u_parallel"] for p in sel], [-p["depth"] for p in sel], label=f"granflow {f:g} L")
        ax.plot(u_m, -z_m, "s", label=f"measured {f:g} L")
    _label_profile_axes(ax)
    ax.set_title(source[:60], fontsize=8)
    ax.legend(fontsize=7)
    save(fig, run_dir, "profile_data.png")
    return out


def _label_profile_axes(ax) -> None:
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("u_x' [m/s] (down-slope > 0)")
    ax.set_ylabel("-depth below the surface [m]")


def _plots(run_dir: Path, rows, profiles, series, turning, fractions) -> None:
    import matplotlib.tri as mtri

    from .plots import pyplot, save

    plt = pyplot()
    t = [r["t"] for r in rows]
    fig, ax = plt.subplots(2, 2, figsize=(10, 7))
    for a, key, label in zip(ax.flat, ("active_fraction", "mean_theta", "mixing_potential", "angle_deg"),
                             ("A_a / A_0", "mean theta in A_a [m^2/s^2]", "M_p", "surface angle [deg]")):
        a.plot(t, [r[key] for r in rows], "o-", ms=3)
        a.set_xlabel("t [s]")
        a.set_ylabel(label)
    save(fig, run_dir, "tumbler.png")
    last = rows[-1]["t"]
    fig, ax = plt.subplots(figsize=(5, 5))
    for f in fractions:
        sel = [p for p in profiles if p["t"] == last and p["fraction"] == f]
        ax.plot([p["u_parallel"] for p in sel], [-p["depth"] for p in sel], label=f"{f:g} L")
    _label_profile_axes(ax)
    ax.legend()
    ax.set_title(f"t = {last:.2f} s (thesis fig. 3.6)")
    save(fig, run_dir, f"profiles_{last:.2f}.png")
    values = series.at(len(series.times) - 1)
    xl, vec = to_lab(series.x, {"u_lab": values["u_lab"]}, last, turning)
    tri = mtri.Triangulation(xl[:, 0], xl[:, 1], series.cells)
    speed = np.linalg.norm(vec["u_lab"], axis=1) * (values["phi"] > 0.5)
    fig, ax = plt.subplots(figsize=(6, 5))
    c = ax.tricontourf(tri, speed, 30)
    plt.colorbar(c, ax=ax, label="|u_lab| [m/s] (granular)")
    ax.tricontour(tri, values["phi"], [0.5], colors="w")
    keep = np.where(values["phi"] > 0.5)[0][::5]
    ax.quiver(xl[keep, 0], xl[keep, 1], vec["u_lab"][keep, 0], vec["u_lab"][keep, 1], color="w")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (lab frame, the axis at 0)")
    ax.set_ylabel("y [m] (gravity along -y)")
    ax.set_title(f"lab-frame velocity, t = {last:.2f} s (thesis fig. 3.4)")
    save(fig, run_dir, f"velocity_{last:.2f}.png")


def _mean_of_defined(values) -> float:
    """Mean of the finite values; NaN (without numpy's empty-slice warning) when a measure is undefined
    at every time of the window (no flowing layer yet, say)."""
    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.mean()) if a.size else math.nan
