"""Silo outlet composition: outlet.csv (one row per accepted step, flushed, so a killed run keeps it)
and samples.csv (the discharged stream cut into samples, output/samples.py). Volumes are real volumes:
axisymmetric runs integrate 2 pi r; planar runs multiply by the planar depth."""
from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional

from . import samples as outlet_samples
from .table import RowLog, write_rows


class BoundaryVolume:
    """The volume that crossed a boundary (the outlet, the inlet), accumulated so that it closes the BDF
    balance exactly: BDF2 conserves a0 dV_{n+1} - a2 dV_n = -dt R_{n+1}, so the increment is
    d_{n+1} = (dt R_{n+1} + a2 d_n) / a0 (dt R on a BDF1 step); a0, a2: the step's BDF coefficients."""

    def __init__(self):
        self.total, self.last = 0.0, 0.0

    def add(self, rate: float, dt: float, a0: float, a2: float) -> float:
        d = (rate * dt + a2 * self.last) / a0
        self.last = d
        self.total += d
        return d

    def state(self):
        return [self.total, self.last]

    def restore(self, state) -> None:
        self.total, self.last = state


class OutletLog:
    COLUMNS = ["t", "dt", "granular_volume_rate", "granular_mass_rate", "fines_mass_rate", "cumulative_mass",
               "fraction_discharged", "outlet_fines_fraction", "granular_mass_inside", "fines_mass_inside"]

    def __init__(self, run_dir: Path, rank: int, density: float, initial_volume: float,
                 samples_mode: str, sample_volume: float, samples: int, omega0: Optional[float],
                 resume_time: Optional[float] = None):
        """resume_time: continue a resumed run's outlet.csv from that time (later rows are dropped)."""
        self.rank, self.density, self.initial_volume = rank, density, initial_volume
        self.samples_mode, self.sample_volume, self.max_samples = samples_mode, sample_volume, samples
        self.omega0 = omega0
        self.volume, self.fines = BoundaryVolume(), BoundaryVolume()
        self.curve: List[List[float]] = [[0.0, 0.0]]      # cumulative (volume, fines) after each step
        self.most_discharged = 0.0                          # the curve's largest volume
        self.log = RowLog(Path(run_dir) / "outlet.csv", self.COLUMNS, rank,
                          None if resume_time is None else ("t", resume_time))
        self.samples_path = Path(run_dir) / "samples.csv"

    @property
    def discharged_volume(self) -> float:
        return self.volume.total

    @property
    def discharged_fines(self) -> float:
        return self.fines.total

    @property
    def fraction_discharged(self) -> float:
        return self.discharged_volume / self.initial_volume

    def add(self, t: float, dt: float, volume_rate: float, fines_rate: float, volume_inside: float,
            fines_inside: float, a0: float = 1.0, a2: float = 0.0) -> None:
        """Log an accepted step (a0, a2: its BDF coefficients, BoundaryVolume)."""
        self.volume.add(volume_rate, dt, a0, a2)
        self.fines.add(fines_rate, dt, a0, a2)
        self.curve.append([self.discharged_volume, self.discharged_fines])
        self.most_discharged = max(self.most_discharged, self.discharged_volume)   # cut's running maximum
        row = {"t": t, "dt": dt, "granular_volume_rate": volume_rate,
               "granular_mass_rate": self.density * volume_rate, "fines_mass_rate": self.density * fines_rate,
               "cumulative_mass": self.density * self.discharged_volume,
               "fraction_discharged": self.fraction_discharged,
               "outlet_fines_fraction": fines_rate / volume_rate if volume_rate > 0 else float("nan"),
               "granular_mass_inside": self.density * volume_inside,
               "fines_mass_inside": self.density * fines_inside}
        self.log.add(row)

    @property
    def samples_complete(self) -> bool:
        """All output.samples fixed_volume samples are cut (outlet_samples.cut counts them so too)."""
        if self.omega0 is None or self.samples_mode != "fixed_volume":
            return False
        return outlet_samples.complete_samples(self.most_discharged, self.sample_volume,
                                               self.max_samples) >= self.max_samples

    @property
    def sample_rows(self) -> List[Dict[str, object]]:
        """The samples of what has been discharged so far (none without fines)."""
        if self.omega0 is None:
            return []
        return outlet_samples.cut([v for v, _ in self.curve], [f for _, f in self.curve], self.samples_mode,
                                  self.max_samples, self.sample_volume, self.initial_volume, self.density,
                                  self.omega0)

    def state(self) -> Dict[str, object]:
        """What a checkpoint needs to continue the log."""
        return {"discharged_volume": self.discharged_volume, "discharged_fines": self.discharged_fines,
                "last_increments": [self.volume.last, self.fines.last], "curve": self.curve}

    def restore(self, state: Dict[str, object]) -> None:
        (dv, df), (v, f) = state["last_increments"], (state["discharged_volume"], state["discharged_fines"])
        self.volume.restore([v, dv])
        self.fines.restore([f, df])
        self.curve = [list(point) for point in state["curve"]]
        self.most_discharged = max(point[0] for point in self.curve)

    def close(self) -> List[Dict[str, object]]:
        """Close outlet.csv and write samples.csv (rank 0); returns the samples (every rank)."""
        rows = self.sample_rows
        if self.rank == 0:
            self.log.close()
            if rows:
                write_rows(self.samples_path, rows)
        return rows
