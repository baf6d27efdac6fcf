"""summary.json and steps.csv of a run (rank 0 writes)."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Dict, Optional

from ..disk import WriteError, replace_text
from .json_text import dumps
from .table import RowLog


class StepLog(RowLog):
    """steps.csv: one row per accepted step (resume_step: continue a resumed run's file from that step)."""

    COLUMNS = ["step", "t", "dt", "newton_iterations", "rejected_before", "stage", "max_speed", "theta_min",
               "theta_max", "granular_volume", "local_error", "error_field", "wall_time", "eta"]

    def __init__(self, path: Path, rank: int, resume_step: Optional[int] = None):
        super().__init__(path, self.COLUMNS, rank, None if resume_step is None else ("step", resume_step))


def _system_field(path: str, key: str, separator: str) -> Optional[str]:
    """The value of the first line `key<separator>value` of a system file, or None where it is not readable."""
    try:
        with open(path) as f:
            for line in f:
                if line.startswith(key):
                    return line.split(separator, 1)[1].strip().strip('"')
    except OSError:
        pass
    return None


def cpu_model() -> Optional[str]:
    """The processor's model name (Linux's /proc/cpuinfo), or None where it is not readable: timings from
    different machines are not comparable, so the summary says which one ran."""
    return _system_field("/proc/cpuinfo", "model name", ":")


def os_name() -> Optional[str]:
    """The operating system's name (/etc/os-release's PRETTY_NAME), or None where it is not readable."""
    return _system_field("/etc/os-release", "PRETTY_NAME=", "=")


def machine(load_start: float) -> Dict[str, object]:
    """summary.json's machine: its CPU model, cores, the load average at the run's start and end, and the
    operating system and the software stack (dolfinx, PETSc, gmsh, granflow: timings and answers depend on it)."""
    from ..fenicsx import stack
    return {"cpu": cpu_model(), "cpus": os.cpu_count(), "load_average_start": load_start,
            "load_average_end": os.getloadavg()[0], "os": os_name(), "platform": stack()}


def write_summary(path: Path, rank: int, summary: Dict[str, object]) -> None:
    if rank == 0:
        replace_text(path, dumps(summary))


def mark_failed(path: Path, message: str) -> None:
    """A summary that says completed when what came after the solve (the views, plots, reports) could not be
    written: rewritten as failed (stop_reason write_error); removed where even that cannot be written, so
    that no summary says a failed run completed."""
    try:
        summary = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return
    if summary.get("status") != "completed":
        return
    summary.update(status="failed", stop_reason="write_error", message=message)
    try:
        replace_text(path, dumps(summary))
    except WriteError:
        Path(path).unlink(missing_ok=True)
