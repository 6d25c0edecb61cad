"""The drawing surface of every figure: an Agg canvas without pyplot (no global backend or
figure state), of the size the figure table gives (:mod:`floedem.workflow.figures`), and the one
way a figure is written: the PNG at :data:`DPI` (and the PDF beside it, for the paper's
figures), each through a temporary name renamed when complete, without the metadata that
would change from one matplotlib to the next."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..data.io import _atomic
from ..workflow.figures import FIGURES

DPI = 200
_METADATA = {"png": {"Software": None}, "pdf": {"CreationDate": None, "Creator": None}}


def pixel_size(name: str) -> tuple:
    """(width, height) in pixels of the PNG of figure ``name``."""
    w, h = FIGURES[name].size
    return int(round(w * DPI)), int(round(h * DPI))


def new_figure(name: str, size: Optional[tuple] = None, layout: Optional[str] = "constrained",
               dpi: Optional[float] = DPI) -> Figure:
    """A figure of the table's size for ``name`` (``size``, inches, where the figure sizes
    itself by its content)."""
    fig = Figure(figsize=FIGURES[name].size if size is None else size, dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path, pdf: bool = False) -> tuple:
    """Write ``path`` (PNG, :data:`DPI`), and with ``pdf`` the PDF beside it, each atomically;
    returns the paths written."""
    png = Path(path)
    if png.suffix.lower() != ".png":
        raise ValueError(f"figure path must end in .png, got {path}")
    targets = (png, png.with_suffix(".pdf")) if pdf else (png,)
    for target in targets:
        fmt = target.suffix[1:]
        with _atomic(target) as tmp:
            fig.savefig(tmp, format=fmt, dpi=DPI, metadata=_METADATA[fmt])
    return targets
