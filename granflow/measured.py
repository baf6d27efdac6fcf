"""Measured data files: '#' header lines (the first names the data's source), then CSV columns."""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Dict, List, Sequence, Tuple


def read_columns(path: Path, columns: Sequence[str]) -> Tuple[Dict[str, List[float]], str]:
    """The named numeric columns of a data CSV and its source; ValueError/KeyError name what is missing or
    wrong (a row of another length, an entry that is not a finite number), with its row."""
    with open(path, encoding="utf-8-sig") as f:          # a spreadsheet's byte-order mark is not text
        lines = list(f)
    comments = [line[1:].strip() for line in lines if line.startswith("#")]
    source = comments[0] if comments else ""
    if not source:
        raise ValueError(f"{path}: the first header line must name the data's source")
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    missing = [c for c in columns if not rows or c not in rows[0]]
    if missing:
        raise KeyError(f"{path}: needs the columns {', '.join(columns)} (missing {', '.join(missing)})")
    out: Dict[str, List[float]] = {c: [] for c in columns}
    width = len(rows[0])
    for n, row in enumerate(rows, start=1):
        if None in row or any(v is None for v in row.values()):
            raise ValueError(f"{path}: data row {n} does not have the header's {width} columns")
        for c in columns:
            try:
                value = float(row[c])
            except ValueError:
                raise ValueError(f"{path}: data row {n}, column {c}: {row[c]!r} is not a number") from None
            if not math.isfinite(value):
                raise ValueError(f"{path}: data row {n}, column {c}: {row[c]!r} is not a finite number")
            out[c].append(value)
    return out, source
