"""The one way sortie makes and saves a figure: a matplotlib ``Figure`` on an Agg canvas, never
registered with pyplot (no global state, nothing to leak), written as PNG atomically.

Light on purpose (matplotlib and the IO toolkit only): the run plot and the CLI use it without
loading the linear toolkit's numerics.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sortie.io import atomic_write

DPI = 100


def new_figure(size_in: tuple[float, float]) -> Figure:
    """A constrained-layout figure of ``size_in`` (width, height) [in] at :data:`DPI`."""
    figure = Figure(figsize=size_in, dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def save_figure(figure: Figure, path: Path | str) -> Path:
    """Write ``figure`` as PNG to ``path`` atomically (:func:`sortie.io.atomic_write`), then clear it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_write(path) as file:
            figure.savefig(file, format="png", dpi=DPI)
    finally:
        figure.clear()
    return path
