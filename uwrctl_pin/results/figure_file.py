"""The one way a figure reaches a file: format from the suffix, one resolution, atomically.

Figures are ``matplotlib.figure.Figure`` objects drawn on an Agg canvas of their own, never
through pyplot's global state, so writing one changes nothing in the caller's process
(no backend switch, no open window).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any

from ..exceptions import ParameterError
from ..files import atomic_path
from ..interrupts import deferred_signals

__all__ = ["DPI", "save_figure", "image_format", "drawing"]

#: Resolution of every figure the library writes [dots per inch].
DPI = 100


def drawing() -> contextlib.AbstractContextManager[None]:
    """Hold SIGINT and SIGTERM while matplotlib draws; deliver the first one after.

    Matplotlib's C code (font loading, the Agg renderer) may turn an interrupt raised in
    one of its callbacks into an error of its own: ``uwrctl`` then printed a matplotlib
    traceback and exited 1 instead of ``uwrctl: interrupted (SIGTERM)`` and 143. Held
    back, the interrupt arrives once the figure is whole, and the caller's cleanup (the
    temporary file, the staging folder) runs as for any other interrupt.
    """
    return deferred_signals()


def image_format(path: str | os.PathLike[str]) -> str:
    """The image format named by the suffix of ``path``; refuse unknown ones."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fmt = Path(path).suffix.lstrip(".").lower()
    if fmt not in FigureCanvasAgg.get_supported_filetypes():
        raise ParameterError(
            f"cannot tell the image format of {str(path)!r} from its suffix; use e.g. .png"
        )
    return fmt


def save_figure(fig: Any, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``path`` (format from its suffix) through a temporary file."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fmt = image_format(path)
    path = Path(path)
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    with atomic_path(path) as tmp, drawing(), open(tmp, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=DPI)
    return path
