"""CSV tables, written one way: whole tables (`write_rows`) and logs written a row at a time (`RowLog`).

Every header names its column's unit, `t [s]`, from UNITS (the one list of what a run's tables hold; a
column without a unit, text such as `stage`, is named alone; a case key, a sweep's varied value, takes its
unit from the schema). `read_rows` gives the rows by the bare names (`t`), so readers never depend on the
unit's spelling; it reads tables written before the units were added the same way.

A RowLog flushes every row, so a killed run keeps what it logged. Continuing a resumed run, it first
drops the rows logged after the checkpoint it resumes from (a killed run logs past its last checkpoint,
and those steps are computed again), so the file stays one record of the whole run.
"""
from __future__ import annotations

import csv
import io
import re
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from ..disk import replace_text, writing

# The unit of every column a run, its reports and a sweep write ("-": a number without dimension; None:
# text). Volumes and areas of a planar scene are per metre of its depth (1 m for a tumbler).
UNITS: Dict[str, Optional[str]] = {
    # steps.csv
    "step": "-", "t": "s", "dt": "s", "newton_iterations": "-", "rejected_before": "-", "stage": None,
    "max_speed": "m/s", "theta_min": "m^2/s^2", "theta_max": "m^2/s^2", "granular_volume": "m^3",
    "local_error": "-", "error_field": None, "wall_time": "s", "eta": "s",
    # outlet.csv, fill.csv
    "granular_volume_rate": "m^3/s", "granular_mass_rate": "kg/s", "fines_mass_rate": "kg/s",
    "cumulative_mass": "kg", "fraction_discharged": "-", "outlet_fines_fraction": "-",
    "granular_mass_inside": "kg", "fines_mass_inside": "kg", "fed_mass": "kg", "fed_fines_mass": "kg",
    # samples.csv
    "sample": "-", "samples_mode": None, "fraction_of_fill": "-", "mass": "kg", "fines_fraction": "-",
    "normalized_fines_fraction": "-",
    # tumbler.csv, profiles.csv, axis_profiles.csv
    "chord_length": "m", "angle_deg": "deg", "active_area": "m^2", "active_fraction": "-", "mean_theta": "m^2/s^2",
    "mean_speed": "m/s", "mean_inertial_number": "-", "passive_departure": "-", "interface_spread": "-",
    "dynamic_angle": "deg", "flowing_layer_depth": "m", "surface_speed": "m/s", "mixing_potential": "-",
    "fraction": "-", "depth": "m", "u_parallel": "m/s",
    "h_0.2L": "m", "h_0.5L": "m", "h_0.8L": "m", "h_over_d_0.2L": "-", "h_over_d_0.5L": "-", "h_over_d_0.8L": "-",
    # sweep.csv
    "run": None, "case": None, "status": None, "time": "s", "cells": "-", "steps": "-", "rejected_steps": "-",
    "newton_mean": "-", "flow_regime": None, "sample_variance": "-", "mixing_index": "-",
    "granular_balance_error": "-", "fines_balance_error": "-", "angle_deg_mean": "deg",
}
_PREFIX_UNITS = (("stagnant_at_", "-"),)
# The columns that time the machine rather than state the answer (a comparison of answers leaves them out).
TIMINGS = ("wall_time", "eta")
_HEADER = re.compile(r"^(.*?) \[[^\]]*\]$")


def unit(name: str) -> Optional[str]:
    """The unit of a column (None: text, or a name nobody gave a unit: `known` tells them apart)."""
    if name in UNITS:
        return UNITS[name]
    for prefix, u in _PREFIX_UNITS:
        if name.startswith(prefix):
            return u
    if "." in name:                           # a case key (a sweep's varied value): the schema's unit
        from ..schema import param_at
        p = param_at(name)
        return p.unit if p is not None and p.kind in ("float", "int") else None
    return None


def known(name: str) -> bool:
    """Whether the column's unit (or that it is text) is stated."""
    return (name in UNITS or any(name.startswith(p) for p, _ in _PREFIX_UNITS)
            or "." in name and unit(name) is not None)


def header(name: str) -> str:
    """`name [unit]`, or the name alone for text."""
    u = unit(name)
    return f"{name} [{u}]" if u else name


def bare(heading: str) -> str:
    """The column's name without its unit: `t [s]` -> `t`."""
    m = _HEADER.match(heading.strip())
    return m.group(1) if m else heading.strip()


def _writer(f, columns: Sequence[str]) -> csv.writer:
    w = csv.writer(f)
    w.writerow([header(c) for c in columns])
    return w


def write_rows(path: Path, rows: Sequence[Dict[str, object]], columns: Optional[Sequence[str]] = None) -> None:
    """path <- rows (columns: their union in order of appearance unless given), written atomically."""
    if columns is None:
        columns = []
        for r in rows:
            columns += [k for k in r if k not in columns]
    text = io.StringIO(newline="")
    w = _writer(text, columns)
    w.writerows([[r.get(c, "") for c in columns] for r in rows])
    replace_text(path, text.getvalue())


def read_rows(path: Path) -> List[Dict[str, str]]:
    """The table's rows, each a dict by the bare column names."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        names = [bare(h) for h in next(reader, [])]
        return [dict(zip(names, row)) for row in reader]


class RowLog:
    """A CSV log of `columns`, one row per add(), on rank 0. resume_after = (column, value): continue the
    file, keeping only its rows with column <= value (`kept`: those rows, as read)."""

    def __init__(self, path: Path, columns: Sequence[str], rank: int,
                 resume_after: Optional[Tuple[str, float]] = None):
        self.path, self.columns, self.file = Path(path), list(columns), None
        self.kept: List[Dict[str, str]] = []
        if rank != 0:
            return
        if resume_after is not None and self.path.is_file():
            key, last = resume_after
            self.kept = [r for r in read_rows(self.path) if r.get(key) not in (None, "")
                         and float(r[key]) <= last * (1 + 1e-12) + 1e-300]
            write_rows(self.path, self.kept, self.columns)
        with writing(self.path):
            self.file = open(self.path, "a" if resume_after is not None else "w", newline="")
            if resume_after is None or self.file.tell() == 0:
                _writer(self.file, self.columns)
                self.file.flush()
            self.writer = csv.writer(self.file)

    def add(self, row: Dict[str, object]) -> None:
        if self.file is not None:
            with writing(self.path):
                self.writer.writerow([row.get(c, "") for c in self.columns])
                self.file.flush()

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None
