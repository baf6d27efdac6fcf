"""granflow against the LIGGGHTS simulations of shared/reference/dem (validation; not a test).

Runs (or, with --collect, reads) cases/dem_drum.yaml and cases/dem_silo_flat.yaml for each rheology law
asked for, and compares with the DEM's own measures:
- drum: dynamic angle, flowing-layer depth delta, surface speed and passive departure, averaged over the
  DEM's window (t >= 4.4 s: 0.4 s settling + 4 s transient), and the velocity profile along the line
  through the axis normal to the surface over the DEM's profile.csv (plot);
- silo (free orifice): discharge rate (linear fit 20-80 % of the discharged mass) and Beverloo C (2D form,
  k = 1.5, d = 2 mm as the DEM states it), fraction discharged, the speed of the corners (|x| > 30 mm,
  z = 10-30 mm) at 30 % discharged and the regime it implies (funnel if < 1 mm/s), and, with segregation,
  the normalised fines in 18 equal-mass samples of all that was discharged against the DEM's (NRMSE).
Wall time beside LIGGGHTS's (919 s drum, 1611 s silo). Writes results/dem_validation.{csv,json,png}.

    .venv/bin/python benchmarks/dem_validation.py [--laws mu_I artoni_theta] [--scenes drum silo]
        [--set KEY=VALUE ...] [--label "what the sets change"] [--collect]
(the rows of a call replace those of the same scene, law and label in the results; the others are kept)
"""
import argparse
import json
import math
from pathlib import Path

import numpy as np
import yaml

from _results import OUT, ROOT, plot_series, read_csv, run_granflow, write_table
from granflow.case import load_case

DEM = ROOT.parent / "shared" / "reference" / "dem"
CASES = {"drum": ROOT / "cases" / "dem_drum.yaml", "silo": ROOT / "cases" / "dem_silo_flat.yaml"}
LIGGGHTS_WALL = {"drum": 919.0, "silo": 1611.0}
DRUM_WINDOW = 4.4          # s: the DEM averages after 0.4 s settling and a 4 s transient
CORNER = {"x": 0.03, "z": (0.01, 0.03), "speed": 1e-3, "at": 0.30}
FAN_C_D = 0.042            # Fan et al. (2014)'s shear-driven diffusion D = 0.042 |gamma_dot| d^2
# the one constant of each percolation law that a fit sets (benchmarks/dem_silo_segregation.py)
PERCOLATION_CONSTANT = {"thesis_linear": "K", "schlick_2015": "C_S", "trewhela_2021": "B"}


def run(scene, law, extra, collect, label="as shipped"):
    folder = OUT / "dem" / (f"{scene}_{law}" if label == "as shipped" else f"{scene}_{law}_{label.replace(' ', '_')}")
    if not collect:
        run_granflow(CASES[scene], folder, [f"physics.rheology.law={law}"] + list(extra), quiet=False)
    return folder


def drum_means(folder, start):
    """The DEM's drum measures (report's tumbler.csv) averaged over the outputs from `start` on: dynamic
    angle [deg], delta [mm], surface speed, passive departure, and how many outputs."""
    rows = [r for r in read_csv(folder / "tumbler.csv") if r["t"] >= start]
    mean = {k: float(np.nanmean([r[k] for r in rows])) if rows else math.nan
            for k in ("dynamic_angle", "flowing_layer_depth", "surface_speed", "passive_departure")}
    return {"dynamic_angle_deg": mean["dynamic_angle"], "delta_mm": 1e3 * mean["flowing_layer_depth"],
            "surface_speed": mean["surface_speed"], "passive_departure": mean["passive_departure"],
            "averaged_outputs": len(rows)}


def drum_row(folder):
    summary = json.loads((folder / "summary.json").read_text())
    dem = json.loads((DEM / "drum_w0.5" / "summary.json").read_text())
    out = {**drum_means(folder, DRUM_WINDOW), "dem_dynamic_angle_deg": dem["angle_deg_from_com"],
           "dem_delta_mm": dem["flowing_layer_depth_mm"], "dem_surface_speed": dem["u_parallel_at_surface_m_s"]}
    return out, summary


def drum_profile(folder):
    """The axis-line profile averaged over the window, on the DEM's depths."""
    dem = read_csv(DEM / "drum_w0.5" / "profile.csv")
    depths = np.array([r["depth_below_surface_mm"] for r in dem]) * 1e-3
    prof = read_csv(folder / "axis_profiles.csv")
    curves = []
    for t in sorted({p["t"] for p in prof if p["t"] >= DRUM_WINDOW}):
        sel = [p for p in prof if p["t"] == t]
        curves.append(np.interp(depths, [p["depth"] for p in sel], [p["u_parallel"] for p in sel],
                                left=np.nan, right=np.nan))      # the DEM's points above the surface: none here
    return depths, np.nanmean(curves, axis=0) if curves else depths * np.nan, dem


def equal_mass_samples(outlet, omega0, n=18):
    """Normalised fines (over the fill's omega0, as the DEM normalises by its fill's 0.20003) in n equal-mass
    samples of everything discharged, cut by granflow's own sampler from outlet.csv's rates (so that runs
    made before output.samples_mode existed are cut the same way)."""
    from granflow.output import samples

    dt = np.array([r["dt"] for r in outlet])
    m = np.concatenate([[0], np.cumsum(np.array([r["granular_mass_rate"] for r in outlet]) * dt)])
    f = np.concatenate([[0], np.cumsum(np.array([r["fines_mass_rate"] for r in outlet]) * dt)])
    rows = samples.cut(m, f, "equal_mass", n, 1.0, m[-1], 1.0, omega0)
    return (np.array([r["fraction_discharged"] for r in rows]),
            np.array([r["normalized_fines_fraction"] for r in rows]))


def diffusion_ratios(folder: Path, at_fraction: float = 0.3, reference_C_D=None):
    """Medians, over the flowing core (phi > 1/2, |u| > 1 cm/s) at the output nearest `at_fraction`
    discharged, of the inconsistent numerical diffusions over the physical C_D |gamma_dot| d^2: the
    streamline-upwind c_up h |u| (none with stabilisation supg, whose term is consistent), the crosswind
    c_cw h |u| (h: the local element size sqrt(2 area), averaged at the vertices) and the level set's
    gamma_r eps_phi, which interface_transport volume adds to omega's diffusion in the bed (fraction does
    not: the row's interface_transport says which). Against C_D = `reference_C_D` when given (a run
    without a physical diffusion: what the numerical ones are against the closure's), else the case's
    shear_diffusion; (nan, nan, nan) without either, or when the run did not reach `at_fraction`."""
    from granflow.geometry import scene_outline
    from granflow.physics.model import scene_scales
    from granflow.postprocess.fields import FieldSeries, cell_areas

    case = load_case(folder / "case.yaml")
    seg = case.physics.segregation_params
    C_D = seg.shear_diffusion if reference_C_D is None else reference_C_D
    if C_D == 0:
        return math.nan, math.nan, math.nan
    outlet = read_csv(folder / "outlet.csv")
    if outlet[-1]["fraction_discharged"] < at_fraction:
        return math.nan, math.nan, math.nan
    t_at = float(np.interp(at_fraction, [r["fraction_discharged"] for r in outlet], [r["t"] for r in outlet]))
    series = FieldSeries(folder)
    i = int(np.argmin(np.abs(np.array(series.times) - t_at)))
    v = series.at(i)
    h_cell = np.sqrt(2 * cell_areas(series.x, series.cells))
    h = np.zeros(len(series.x))
    count = np.zeros(len(series.x))
    for k in range(3):
        np.add.at(h, series.cells[:, k], h_cell)
        np.add.at(count, series.cells[:, k], 1)
    h /= np.maximum(count, 1)
    speed = np.linalg.norm(v["u"], axis=1)
    d = v["mean_diameter"] if "mean_diameter" in v else case.material.diameter
    core = (v["phi"] > 0.5) & (speed > 0.01)
    if not core.any():
        return math.nan, math.nan, math.nan
    physical = C_D * v["shear_rate"] * np.asarray(d) ** 2
    streamline = seg.upwind_factor if seg.stabilisation == "streamline_diffusion" else 0.0
    gamma_r = case.physics.interface_params.reinit_speed or scene_scales(case, scene_outline(case)).flow_velocity
    reinit = gamma_r * case.physics.interface_params.thickness
    return tuple(float(np.median((c * h * speed / physical)[core])) for c in (streamline, seg.crosswind_factor)) \
        + (float(np.median((reinit / physical)[core])),)


def silo_row(folder):
    from granflow.postprocess.fields import FieldSeries

    summary = json.loads((folder / "summary.json").read_text())
    dem = json.loads((DEM / "silo_flat_bottom" / "summary.json").read_text())
    outlet = read_csv(folder / "outlet.csv")
    mass = np.array([r["cumulative_mass"] for r in outlet])
    t = np.array([r["t"] for r in outlet])
    total = mass[-1]
    sel = (mass >= 0.2 * total) & (mass <= 0.8 * total)
    rate = float(np.polyfit(t[sel], mass[sel], 1)[0]) if sel.sum() > 2 else math.nan
    c = load_case(folder / "case.yaml")
    depth, D = c.operation.planar_depth, c.scene.geometry.outlet_width
    beverloo = rate / (dem["bulk_density"] * math.sqrt(9.81) * depth * (D - 1.5 * 2e-3) ** 1.5)
    fill = outlet[0]["granular_mass_inside"] + outlet[0]["cumulative_mass"]
    out = {"rate_g_s": 1e3 * rate, "dem_rate_g_s": 1e3 * dem["Q_kg_s_20_80pct"], "beverloo_C": beverloo,
           "dem_beverloo_C": dem["Beverloo_C_k1p5"]["d_coarse_2mm"],
           "fraction_discharged": float(total / fill), "dem_fraction_discharged": dem["discharged_fraction_of_fill"]}
    # corner speed at 30 % discharged: the output nearest that fraction
    series = FieldSeries(folder)
    frac = np.array([r["fraction_discharged"] for r in outlet])
    t30 = float(np.interp(CORNER["at"], frac, t)) if frac[-1] >= CORNER["at"] else math.nan
    out["corner_speed_mm_s"] = math.nan
    if math.isfinite(t30):
        i = int(np.argmin(np.abs(np.array(series.times) - t30)))
        v = series.at(i)
        x = series.x
        corner = (np.abs(x[:, 0]) > CORNER["x"]) & (x[:, 1] > CORNER["z"][0]) & (x[:, 1] < CORNER["z"][1])
        out["corner_speed_mm_s"] = 1e3 * float(np.max(np.linalg.norm(v["u"][corner], axis=1)))
        out["corner_time"] = series.times[i]
    out["regime"] = "funnel" if out["corner_speed_mm_s"] < 1e3 * CORNER["speed"] else "mass"
    out["dem_regime"] = "funnel"
    out["level_set_over_fan_diffusion"] = diffusion_ratios(folder, CORNER["at"], FAN_C_D)[2]
    if c.physics.segregation:
        perc = c.physics.segregation_params.percolation
        out["closure"] = f"{perc.law} {PERCOLATION_CONSTANT.get(perc.law, '')}".strip()
        if perc.law in PERCOLATION_CONSTANT:
            out["closure"] += f" = {getattr(perc, PERCOLATION_CONSTANT[perc.law]):g}"
        x, norm = equal_mass_samples(outlet, c.physics.segregation_params.omega0)
        dem_s = read_csv(DEM / "silo_flat_bottom" / "samples.csv")
        ref = np.array([r["normalized_fines"] for r in dem_s])
        out["samples_nrmse"] = float(np.sqrt(np.mean((norm - ref) ** 2)) / np.mean(ref))
        out["samples"] = (x.tolist(), norm.tolist())
    return out, summary


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--laws", nargs="+", default=["mu_I"])
    ap.add_argument("--scenes", nargs="+", default=["drum", "silo"])
    ap.add_argument("--set", action="append", default=[], dest="extra")
    ap.add_argument("--label", default="as shipped", help="the rows' setting (with --set: what it changes)")
    ap.add_argument("--collect", action="store_true")
    a = ap.parse_args()
    rows, plots, sample_curves = [], [], []
    for scene in a.scenes:
        for law in a.laws:
            folder = run(scene, law, a.extra, a.collect, a.label)
            if not (folder / "summary.json").is_file():
                print(f"{folder}: no summary.json, skipped")
                continue
            measures, summary = drum_row(folder) if scene == "drum" else silo_row(folder)
            row = {"scene": scene, "law": law, "setting": a.label, "status": summary["status"], "time": summary["time"],
                   "cells": summary["cells"], "steps": summary["steps"], "rejected_steps": summary["rejected_steps"],
                   "newton_mean": summary["newton_iterations_per_step"]["mean"], "wall_time": summary["wall_time"],
                   "liggghts_wall_time": LIGGGHTS_WALL[scene],
                   "speed_up": LIGGGHTS_WALL[scene] / summary["wall_time"]}
            case = yaml.safe_load((folder / "case.yaml").read_text())
            row["mesh_size"] = case["scene"]["mesh"]["size"]
            row["segregation"] = case["physics"]["segregation"]
            row["end_time"] = case["time"]["end_time"]
            row.update({k: v for k, v in measures.items() if k != "samples"})
            rows.append(row)
            if scene == "drum":
                plots.append((law, *drum_profile(folder)))
            elif "samples" in measures:
                sample_curves.append((law, *measures["samples"]))
            print(json.dumps(row, indent=1))
    if not rows:
        return
    write_table("dem_validation", rows, merge_on=lambda r: (r["scene"], r["law"], r.get("setting") or "as shipped"))
    if plots:
        _, depths, _, dem = plots[0]
        plot_series("dem_validation",
                    [("LIGGGHTS", [r["u_parallel_downslope_m_s"] for r in dem], -depths * 1e3, "ks")]
                    + [(f"granflow {law}", u, -d * 1e3, "-") for law, d, u, _ in plots],
                    "surface-parallel velocity [m/s] on the axis line (down-slope > 0)",
                    "-depth below the free surface [mm]")
    if sample_curves:
        dem = read_csv(DEM / "silo_flat_bottom" / "samples.csv")
        plot_series("dem_validation_silo",
                    [("LIGGGHTS (18 equal-mass samples)", [r["fraction_discharged_mid"] for r in dem],
                      [r["normalized_fines"] for r in dem], "ks-")]
                    + [(f"granflow {law}", x, norm, "o-") for law, x, norm in sample_curves],
                    "fraction of the total discharged", "normalised fines fraction")

if __name__ == "__main__":
    main()
