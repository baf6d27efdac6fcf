"""CSV tables, written one way: whole tables (`write_rows`) and logs written a row at a time (`RowLog`).

A RowLog flushes every row, so a killed run keeps what it logged. Continuing a resumed run, it first
drops the rows logged after the checkpoint it resumes from (a killed run logs past its last checkpoint,
and those steps are computed again), so the file stays one record of the whole run.
"""
from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from .disk import replace_text, writing


def write_rows(path: Path, rows: Sequence[Dict[str, object]], columns: Optional[Sequence[str]] = None) -> None:
    """path <- rows (columns: their union in order of appearance unless given), written atomically."""
    if columns is None:
        columns = []
        for r in rows:
            columns += [k for k in r if k not in columns]
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=list(columns))
    w.writeheader()
    w.writerows(rows)
    replace_text(path, text.getvalue())


def read_rows(path: Path) -> List[Dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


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
            self.writer = csv.DictWriter(self.file, fieldnames=self.columns)
            if resume_after is None or self.file.tell() == 0:
                self.writer.writeheader()
                self.file.flush()

    def add(self, row: Dict[str, object]) -> None:
        if self.file is not None:
            with writing(self.path):
                self.writer.writerow(row)
                self.file.flush()

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None
