"""Figures of the post-processing: a headless matplotlib and one way to save into a folder's plots/."""
from __future__ import annotations

from pathlib import Path

from ..disk import writing


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, folder: Path, name: str, dpi: int = 90) -> Path:
    """folder/plots/name, the figure closed."""
    out = Path(folder) / "plots"
    fig.tight_layout()
    try:
        with writing(out / name):
            out.mkdir(parents=True, exist_ok=True)
            fig.savefig(out / name, dpi=dpi)
    finally:
        pyplot().close(fig)
    return out / name
