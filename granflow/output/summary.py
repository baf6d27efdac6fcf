"""summary.json and steps.csv of a run (rank 0 writes)."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Dict, List

from .json_text import dumps


class StepLog:
    """steps.csv: one row per accepted step, flushed as it goes so a killed run keeps it."""

    COLUMNS = ["step", "t", "dt", "newton_iterations", "rejected_before", "max_speed", "theta_min",
               "theta_max", "granular_volume", "wall_time"]

    def __init__(self, path: Path, rank: int, append: bool = False):
        self.rows: List[Dict[str, float]] = []
        self.rank = rank
        self.file = None
        if rank == 0:
            self.file = open(path, "a" if append else "w", newline="")
            self.writer = csv.DictWriter(self.file, fieldnames=self.COLUMNS)
            if not append:
                self.writer.writeheader()

    def add(self, row: Dict[str, float]) -> None:
        self.rows.append(row)
        if self.file is not None:
            self.writer.writerow(row)
            self.file.flush()

    def close(self) -> None:
        if self.file is not None:
            self.file.close()


def write_summary(path: Path, rank: int, summary: Dict[str, object]) -> None:
    if rank == 0:
        tmp = Path(path).with_suffix(".tmp")
        tmp.write_text(dumps(summary))
        tmp.replace(path)
