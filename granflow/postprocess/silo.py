"""Silo measures of a run's files (thesis ch. 4-5): the NRMSE of the normalized fines fraction against
measured points and the outlet plot. The samples' variance and mixing index are in output/samples.py."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import outlet_modes
from ..case import load_case
from ..measured import read_columns
from ..output.table import read_rows


def read_measured(path: Path) -> Tuple[List[float], List[float], str]:
    """A silo data CSV: columns fraction_discharged and normalized_fines_fraction (measured.py)."""
    data, source = read_columns(path, ("fraction_discharged", "normalized_fines_fraction"))
    return data["fraction_discharged"], data["normalized_fines_fraction"], source


X_TOLERANCE = 1e-9     # of a fraction discharged: points written with 16 digits at the model's own ends


def overlap(model_x: Sequence[float], data_x: Sequence[float]) -> np.ndarray:
    """Which measured points lie within the model's x range (where it can be interpolated, not extended)."""
    x = np.asarray(data_x, dtype=float)
    if not len(model_x):
        return np.zeros(x.shape, bool)
    return (x >= np.min(model_x) - X_TOLERANCE) & (x <= np.max(model_x) + X_TOLERANCE)


def nrmse(model_x: Sequence[float], model_y: Sequence[float], data_x: Sequence[float],
          data_y: Sequence[float]) -> float:
    """Root mean square error of the model, interpolated at the measured points where they overlap, over
    the mean of those measured values (thesis section 5.5.1); NaN where nothing overlaps."""
    inside = overlap(model_x, data_x)
    if not inside.any():
        return float("nan")
    x, y = np.asarray(data_x, dtype=float)[inside], np.asarray(data_y, dtype=float)[inside]
    pred = np.interp(x, np.asarray(model_x), np.asarray(model_y))
    return float(np.sqrt(np.mean((pred - y) ** 2)) / np.mean(y))


def samples_nrmse(samples: Sequence[Dict[str, object]], reference: Sequence[Dict[str, object]]) -> float:
    """NRMSE of one run's samples' curve (normalised fines fraction against fraction discharged) against
    another run's samples, taken as the measured points."""
    return nrmse([s["fraction_discharged"] for s in samples], [s["normalized_fines_fraction"] for s in samples],
                 [s["fraction_discharged"] for s in reference], [s["normalized_fines_fraction"] for s in reference])


def score(samples: Sequence[Dict[str, object]], data_x: Sequence[float], data_y: Sequence[float]):
    """A run's samples against measured points: (x, y of the samples, points used, NRMSE over them)."""
    x = [s["fraction_discharged"] for s in samples]
    y = [s["normalized_fines_fraction"] for s in samples]
    used = int(overlap(x, data_x).sum())
    return x, y, used, nrmse(x, y, data_x, data_y) if used else float("nan")


def samples_of(run_dir: Path) -> List[Dict[str, object]]:
    """The rows of a run's samples.csv (numbers as floats; samples_mode as written)."""
    path = Path(run_dir) / "samples.csv"
    if not path.is_file():
        return []
    return [{k: v if k == "samples_mode" else float(v) for k, v in row.items()} for row in read_rows(path)]


# the outlet plot's stream: its fines fraction over this many bins of the mass discharged
STREAM_BINS = 100
# the outlet draws air once the granular outflow falls below this fraction of the imposed rate
BREAKTHROUGH_RATE_FRACTION = 0.9


def outlet_air_breakthrough(run_dir: Path) -> Dict[str, object]:
    """When an imposed-rate silo's outlet draws air for good, and what the run spent after it, from the run
    folder's steps.csv: the last step after the outlet's ramp whose granular outflow (the granular volume's
    fall over the step) was at least BREAKTHROUGH_RATE_FRACTION of the imposed rate (an air pocket that
    passes earlier dips the outflow for a step or two only); the fraction of the granular volume discharged
    then; the steps, rejected attempts and wall time after it. Empty for a free orifice, whose rate the flow
    sets; breakthrough_s None when the outflow never fell for good."""
    run_dir = Path(run_dir)
    case = load_case(run_dir / "case.yaml")
    op = case.operation
    if not outlet_modes.of(case).rate_given:
        return {}
    steps = [{k: float(row[k]) for k in ("t", "dt", "granular_volume", "rejected_before", "wall_time")}
             for row in read_rows(run_dir / "steps.csv")]
    volume0 = json.loads((run_dir / "summary.json").read_text())["granular_volume"]["initial"]
    full = [i for i in range(1, len(steps)) if steps[i]["t"] > op.outlet_ramp and
            steps[i - 1]["granular_volume"] - steps[i]["granular_volume"]
            >= BREAKTHROUGH_RATE_FRACTION * op.outlet_rate * steps[i]["dt"]]
    if not full or full[-1] == len(steps) - 1:
        return {"breakthrough_s": None}
    b = full[-1]
    after = steps[b + 1:]
    wall = steps[-1]["wall_time"] - steps[b]["wall_time"]
    return {"breakthrough_s": steps[b]["t"], "fraction_at_breakthrough": 1 - steps[b]["granular_volume"] / volume0,
            "steps_after_breakthrough": len(after),
            "rejected_after_breakthrough": int(sum(r["rejected_before"] for r in after)),
            "wall_after_breakthrough": wall, "wall_share_after_breakthrough": wall / steps[-1]["wall_time"]}


def outlet_plot(run_dir: Path, data: Optional[Path] = None) -> Path:
    """plots/outlet.png: normalized fines fraction of the samples (and of the stream) against fraction
    discharged, with measured points when a data CSV is given."""
    from .plots import pyplot, save

    run_dir = Path(run_dir)
    log = read_rows(run_dir / "outlet.csv")
    samples = samples_of(run_dir)
    fig, ax = pyplot().subplots(figsize=(6, 4))
    omega0 = None
    if samples:
        first = samples[0]
        omega0 = first["fines_fraction"] / first["normalized_fines_fraction"]
        ax.plot([s["fraction_discharged"] for s in samples], [s["normalized_fines_fraction"] for s in samples],
                "o-", label="samples")
    if omega0:
        # the stream's fines fraction over bins of 1/STREAM_BINS of the mass discharged: the ratio of the bin's
        # fines to its grains (step by step, the ratio of the two outflows is noise where the grains trickle)
        # (omega0 comes from a sample, so something was discharged)
        x = np.array([float(r["fraction_discharged"]) for r in log])
        grains = np.array([float(r["granular_mass_rate"]) * float(r["dt"]) for r in log])
        fines = np.array([float(r["fines_mass_rate"]) * float(r["dt"]) for r in log])
        edges = np.linspace(0.0, x.max(), STREAM_BINS + 1)
        bins = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, STREAM_BINS - 1)
        g, c = np.bincount(bins, grains, STREAM_BINS), np.bincount(bins, fines, STREAM_BINS)
        keep = g > 0
        ax.plot(0.5 * (edges[:-1] + edges[1:])[keep], c[keep] / g[keep] / omega0, "-", lw=0.8, alpha=0.6,
                label="outlet stream")
    if data is not None:
        dx, dy, source = read_measured(Path(data))
        ax.plot(dx, dy, "s", label=f"measured ({source[:40]})")
    if (run_dir / "steps.csv").is_file() and (run_dir / "summary.json").is_file():
        # from the air's arrival on, the imposed outlet draws air too: the samples after it come from another regime
        b = outlet_air_breakthrough(run_dir)
        if b.get("breakthrough_s") is not None:
            x_b = b["fraction_at_breakthrough"]
            if samples and samples[0].get("samples_mode") == "equal_mass":   # x: the fraction of all discharged
                x_b /= json.loads((run_dir / "summary.json").read_text())["fraction_discharged"]
            ax.axvline(x_b, color="0.5", ls="--", lw=0.8,
                       label=f"the outlet draws air from t = {b['breakthrough_s']:.1f} s")
    ax.axhline(1.0, color="k", lw=0.5)
    ax.set_xlabel("fraction discharged")
    ax.set_ylabel("normalized fines fraction")
    if ax.get_legend_handles_labels()[0]:          # a run without fines has no curve to label
        ax.legend(fontsize=8)
    return save(fig, run_dir, "outlet.png")
