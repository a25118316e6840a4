"""What every figure shares: the models' order, labels, colours and line markers, saving, and
the layout of the model comparison figures.

Models are always drawn in the order of :data:`MODEL_ORDER` with the colours of
:data:`MODEL_COLORS` and the line markers of :data:`MODEL_MARKERS`; model ids not listed there
follow in sorted order with further colours and markers. :func:`save_figure` writes a figure as
PNG and SVG, atomically and byte-reproducibly.
"""

from __future__ import annotations

import io
import itertools
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..files import atomic_path

__all__ = [
    "MODEL_COLORS",
    "MODEL_LABELS",
    "MODEL_MARKERS",
    "MODEL_ORDER",
    "PNG_DPI",
    "SVG_HASH_SALT",
    "line_per_model",
    "model_colors",
    "model_figure",
    "model_label",
    "model_markers",
    "ordered_models",
    "save_figure",
]

#: Model ids in the order they are drawn and listed in legends.
MODEL_ORDER: tuple[str, ...] = ("plain-linear", "guided-linear", "plain-cubic", "guided-cubic")

#: Display label of each model id.
MODEL_LABELS: dict[str, str] = {
    "plain-linear": "PCA",
    "guided-linear": "guided PCA",
    "plain-cubic": "plain cubic",
    "guided-cubic": "gnoME",
}

#: Fixed colour of each model id (Okabe-Ito palette: linear models blue, cubic models orange/red).
MODEL_COLORS: dict[str, str] = {
    "plain-linear": "#56B4E9",
    "guided-linear": "#0072B2",
    "plain-cubic": "#E69F00",
    "guided-cubic": "#D55E00",
}

#: Fixed line marker of each model id, so the models stay apart in greyscale too.
MODEL_MARKERS: dict[str, str] = {
    "plain-linear": "o",
    "guided-linear": "s",
    "plain-cubic": "^",
    "guided-cubic": "D",
}

#: Colours and markers handed out, in turn, to model ids not in MODEL_ORDER.
_EXTRA_COLORS = ("#009E73", "#CC79A7", "#000000", "#F0E442", "#8C564B", "#7F7F7F")
_EXTRA_MARKERS = ("v", "P", "X", "*", "h", "<")

#: Fixed salt for the ids matplotlib writes into SVG files (clip paths, glyphs), so the same
#: figure gives the same SVG bytes in every run.
SVG_HASH_SALT = "gnome"

#: Resolution of every PNG figure.
PNG_DPI = 150


def ordered_models(models: Iterable[str]) -> list[str]:
    """The distinct model ids of ``models`` in drawing order.

    Ids of :data:`MODEL_ORDER` come first, in that order, then any other ids sorted.
    """
    present = {str(model) for model in models}
    known = [model for model in MODEL_ORDER if model in present]
    extra = sorted(present.difference(MODEL_ORDER))
    return known + extra


def model_colors(models: Iterable[str]) -> dict[str, str]:
    """Colour of each model id: :data:`MODEL_COLORS`, then further colours for other ids in sorted order."""
    colors = {}
    extra_colors = itertools.cycle(_EXTRA_COLORS)
    for model in ordered_models(models):
        colors[model] = MODEL_COLORS[model] if model in MODEL_COLORS else next(extra_colors)
    return colors


def model_markers(models: Sequence[str]) -> dict[str, str]:
    """Line marker of each model id, in the order given: :data:`MODEL_MARKERS`, then further markers."""
    markers = {}
    extra_markers = itertools.cycle(_EXTRA_MARKERS)
    for model in models:
        markers[model] = MODEL_MARKERS[model] if model in MODEL_MARKERS else next(extra_markers)
    return markers


def model_label(model: str) -> str:
    """Display label of a model id: :data:`MODEL_LABELS`, else the id itself."""
    return MODEL_LABELS.get(model, model)


#: A clip path's id as matplotlib's SVG backend writes it: ``p`` and ten hex digits of a hash.
_SVG_CLIP_ID = re.compile(rb'(?<=id=")p[0-9a-f]{10}(?=")|(?<=url\(#)p[0-9a-f]{10}(?=\))')


def _numbered_clip_ids(svg: bytes) -> bytes:
    """``svg`` with each clip path's id replaced by its number in order of first use.

    matplotlib hashes a clip rectangle's corners at full precision, and the constrained layout
    can place an axes differently in the last bit from one process to the next (it walks sets
    of artists, whose order follows memory addresses); the rectangle written is the same to
    every printed digit, so the id, not the drawing, is what differed.
    """
    numbers: dict[bytes, bytes] = {}
    return _SVG_CLIP_ID.sub(lambda match: numbers.setdefault(match.group(0), b"clip%d" % (len(numbers) + 1)), svg)


def _write_atomically(figure: Figure, path: Path, **savefig_kwargs) -> None:
    """Render ``figure`` to a temporary file next to ``path``, then rename it onto ``path``
    (:func:`gnome.files.atomic_path`, whose leftovers after a kill are removed on the rerun)."""
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as stream:
            buffer = io.BytesIO()
            figure.savefig(buffer, **savefig_kwargs)
            data = buffer.getvalue()
            stream.write(_numbered_clip_ids(data) if savefig_kwargs.get("format") == "svg" else data)
            stream.flush()
            os.fsync(stream.fileno())


def save_figure(figure: Figure, png_path: str | os.PathLike, svg_path: str | os.PathLike) -> None:
    """Write ``figure`` as a PNG (150 dpi) and an SVG, each atomically and reproducibly.

    Each file is rendered to a temporary name in its destination folder and renamed into place
    (:func:`os.replace`), so a crash never leaves a half-written file under the final name.
    Missing parent folders are created.

    Neither file carries a date or the matplotlib version (PNG metadata ``Software`` and SVG
    metadata ``Creator`` and ``Date`` are left out), and SVG ids are derived from the fixed salt
    :data:`SVG_HASH_SALT` (rcParam ``svg.hashsalt``) with no ``svg.id``, and clip paths are numbered
    in order of use, so the same figure gives byte-identical SVG files in every run and process.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    png_path, svg_path : path-like
        Destinations; the suffixes are not inspected, the formats are fixed.
    """
    if not isinstance(figure, Figure):
        raise TypeError(
            f"save_figure: figure must be a matplotlib.figure.Figure, got {type(figure).__name__}"
        )
    png_path, svg_path = Path(png_path), Path(svg_path)
    if png_path.resolve() == svg_path.resolve():
        raise ValueError(f"save_figure: png_path and svg_path are the same file: {png_path}")
    _write_atomically(figure, png_path, format="png", dpi=PNG_DPI, metadata={"Software": None})
    with matplotlib.rc_context({"svg.hashsalt": SVG_HASH_SALT, "svg.id": None, "svg.fonttype": "path"}):
        _write_atomically(
            figure, svg_path, format="svg", metadata={"Creator": None, "Date": None}
        )


def model_figure(width: float = 6.4, height: float = 4.0) -> tuple[Figure, object]:
    """A figure of one axes with faint horizontal grid lines behind the data, for the model comparisons."""
    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.add_subplot()
    axes.grid(True, axis="y", color="#E5E5E5", linewidth=0.6, zorder=0)
    axes.set_axisbelow(True)
    return figure, axes


def line_per_model(axes, table: pd.DataFrame, column: str, scale: float) -> None:
    """One line per model of ``scale`` x ``table[column]`` against ``components``, labelled with the
    model's display label, in model order; x ticks at the components, and a legend."""
    models = ordered_models(table["model"])
    colors, markers = model_colors(models), model_markers(models)
    for model in models:
        rows = table[table["model"] == model]
        axes.plot(
            rows["components"].to_numpy(),
            scale * rows[column].to_numpy(),
            color=colors[model],
            marker=markers[model],
            markersize=5,
            linewidth=1.6,
            label=model_label(model),
        )
    components = np.unique(table["components"])
    axes.set_xticks(components)
    axes.set_xlabel("number of components")
    axes.legend(title="model", fontsize=8, title_fontsize=8)
