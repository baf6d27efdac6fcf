"""Figures of the post-processing: a headless matplotlib and one way to save into a folder's plots/."""
from __future__ import annotations

from pathlib import Path


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, folder: Path, name: str, dpi: int = 90) -> Path:
    """folder/plots/name, the figure closed."""
    out = Path(folder) / "plots"
    out.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / name, dpi=dpi)
    pyplot().close(fig)
    return out / name
