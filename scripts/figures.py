"""Matplotlib for the scripts: the off-screen backend, and saving a figure where it was asked for."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed: headless machines, CI)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """Lay ``fig`` out, write it to ``path`` (its folder made if missing; under a temporary name, renamed
    when complete), close it; the path."""
    import matplotlib.pyplot as plt

    from tailsitter.envs.viewers.output_files import write_atomically

    path = Path(path)
    fig.tight_layout()
    try:  # under a temporary name, renamed when complete (a killed run leaves no half PNG)
        write_atomically(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png"))
    finally:
        plt.close(fig)
    return path
