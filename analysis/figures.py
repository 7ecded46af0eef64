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


def new_figure(size_in: tuple[float, float], layout: str | None = "constrained") -> Figure:
    """A figure of ``size_in`` (width, height) [in] at :data:`DPI`, constrained-layout unless
    ``layout`` is None (the caller places its axes: much faster to draw with many panels)."""
    figure = Figure(figsize=size_in, dpi=DPI, layout=layout)
    FigureCanvasAgg(figure)
    return figure


def save_figure(figure: Figure, path: Path | str) -> Path:
    """Write ``figure`` as PNG to ``path`` atomically (:func:`sortie.io.atomic_write`; not fsynced:
    a figure is drawn again from its data).

    The figure is not cleared afterwards: it belongs to no pyplot registry, so it is freed with
    its last reference, and ``Figure.clear`` rebuilt every axis's ticks (0.1-0.3 s for the run plot).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, durable=False) as file:
        figure.savefig(file, format="png", dpi=DPI)
    return path
