"""Silo outlet composition: outlet.csv (one row per accepted step, flushed, so a killed run keeps it)
and samples.csv (the discharged stream cut into equal-volume samples, as the thesis mimics the
experiments' 18 x 55 ml). Volumes are real volumes: axisymmetric runs integrate 2 pi r; planar runs
multiply by the planar depth."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Dict, List, Optional


class OutletLog:
    COLUMNS = ["t", "dt", "granular_volume_rate", "granular_mass_rate", "fines_mass_rate", "cumulative_mass",
               "fraction_discharged", "outlet_fines_fraction", "granular_mass_inside", "fines_mass_inside"]

    def __init__(self, run_dir: Path, rank: int, density: float, initial_volume: float,
                 sample_volume: float, samples: int, omega0: Optional[float], append: bool = False):
        self.rank, self.density, self.initial_volume = rank, density, initial_volume
        self.sample_volume, self.max_samples, self.omega0 = sample_volume, samples, omega0
        self.discharged_volume = 0.0
        self.discharged_fines = 0.0
        self._last_dv = self._last_df = 0.0
        self.sample_rows: List[Dict[str, float]] = []
        self._sample_fines = 0.0
        self._sample_volume = 0.0
        self.file = None
        if rank == 0:
            self.file = open(Path(run_dir) / "outlet.csv", "a" if append else "w", newline="")
            self.writer = csv.DictWriter(self.file, fieldnames=self.COLUMNS)
            if not append:
                self.writer.writeheader()
        self.samples_path = Path(run_dir) / "samples.csv"

    @property
    def fraction_discharged(self) -> float:
        return self.discharged_volume / self.initial_volume

    def add(self, t: float, dt: float, volume_rate: float, fines_rate: float, volume_inside: float,
            fines_inside: float, a0: float = 1.0, a2: float = 0.0) -> None:
        """Log an accepted step. a0, a2: the step's BDF coefficients. BDF2 conserves
        a0 dV_{n+1} - a2 dV_n = -dt R_{n+1}, so the discharged increment that closes the balance exactly is
        d_{n+1} = (dt R_{n+1} + a2 d_n) / a0 (dt R on a BDF1 step)."""
        dv = (volume_rate * dt + a2 * self._last_dv) / a0
        df = (fines_rate * dt + a2 * self._last_df) / a0 if fines_rate == fines_rate else float("nan")
        self._last_dv, self._last_df = dv, df
        self.discharged_volume += dv
        self.discharged_fines += df
        self._cut_samples(dv, df)
        row = {"t": t, "dt": dt, "granular_volume_rate": volume_rate,
               "granular_mass_rate": self.density * volume_rate, "fines_mass_rate": self.density * fines_rate,
               "cumulative_mass": self.density * self.discharged_volume,
               "fraction_discharged": self.fraction_discharged,
               "outlet_fines_fraction": fines_rate / volume_rate if volume_rate > 0 else float("nan"),
               "granular_mass_inside": self.density * volume_inside,
               "fines_mass_inside": self.density * fines_inside}
        if self.file is not None:
            self.writer.writerow(row)
            self.file.flush()

    def _cut_samples(self, dv: float, df: float) -> None:
        """Split this step's discharge (volume dv, fines df, uniform within the step) into samples."""
        while dv > 0 and len(self.sample_rows) < self.max_samples:
            room = self.sample_volume - self._sample_volume
            take = min(room, dv)
            share = take / dv
            self._sample_volume += take
            self._sample_fines += df * share
            dv -= take
            df -= df * share
            if self._sample_volume >= self.sample_volume * (1 - 1e-12):
                index = len(self.sample_rows) + 1
                omega = self._sample_fines / self._sample_volume
                middle = (index - 0.5) * self.sample_volume / self.initial_volume
                self.sample_rows.append({"sample": index, "fraction_discharged": middle, "fines_fraction": omega,
                                         "normalized_fines_fraction": omega / self.omega0 if self.omega0 else
                                         float("nan")})
                self._sample_volume = self._sample_fines = 0.0

    def state(self) -> Dict[str, object]:
        """What a checkpoint needs to continue the log."""
        return {"discharged_volume": self.discharged_volume, "discharged_fines": self.discharged_fines,
                "last_increments": [self._last_dv, self._last_df],
                "samples": self.sample_rows, "sample_volume_open": self._sample_volume,
                "sample_fines_open": self._sample_fines}

    def restore(self, state: Dict[str, object]) -> None:
        self.discharged_volume, self.discharged_fines = state["discharged_volume"], state["discharged_fines"]
        self._last_dv, self._last_df = state["last_increments"]
        self.sample_rows = list(state["samples"])
        self._sample_volume, self._sample_fines = state["sample_volume_open"], state["sample_fines_open"]

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            if self.sample_rows:
                with open(self.samples_path, "w", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=list(self.sample_rows[0]))
                    w.writeheader()
                    w.writerows(self.sample_rows)
