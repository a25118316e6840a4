"""Figures of the gnoME study: marker layout, component extremes, model comparison, data quality.

Every ``plot_*`` function takes plain numpy arrays or pandas DataFrames, checks them before
drawing, and returns a :class:`matplotlib.figure.Figure` without saving it; :func:`save_figure`
writes a figure as PNG and SVG, atomically and byte-reproducibly. Figures are created with
:class:`matplotlib.figure.Figure` directly, never through ``pyplot``, so no global figure
registry grows across calls and a figure is freed as soon as it is no longer referenced.

Coordinates are in mm in the anatomical frame of :mod:`gnome.axes` (every reader's output is
turned into it): column 0 lateral (+ towards the speaker's left), 1 anterior (+ forward), 2
vertical (+ up). The frontal view plots lateral against vertical, as seen by someone facing the
speaker (the speaker's left on the right); the profile view plots anterior against vertical, as
seen from the speaker's left (the face looks right). Axes are labelled by these directions
(:data:`AXIS_LABELS_3D`).

:func:`plot_marker_layout`, :func:`plot_extremes` and :func:`plot_marker_error_map` also take
2-D data, positions of shape (n_markers, 2) in the midsagittal plane (midsagittal
electromagnetic articulography such as MOCHA-TIMIT): column 0 anterior, column 1 vertical. These
are drawn in one "midsagittal" panel, anterior to the right and up up, instead of the frontal and
profile views (:data:`AXIS_LABELS_2D`).

Model metrics (``variance_explained``, ``component_variance``, ``relative_variance``) are
fractions 0..1 in the input and are drawn as percent. Models are always drawn in the order of
:data:`MODEL_ORDER` with the colours of :data:`MODEL_COLORS`; model ids not listed there follow
in sorted order with further colours.

Figures are tested through the numbers behind them, so the artists carry labels that locate
them: model lines and bar containers are labelled with the model's display label, the mesh
collections of :func:`plot_extremes` with "minimum score" / "maximum score" / "neutral".
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib import patheffects
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from scipy.spatial import Delaunay, QhullError

from .files import atomic_path

__all__ = [
    "AXIS_LABELS_2D",
    "AXIS_LABELS_3D",
    "FRONTAL_TITLE",
    "MIDSAGITTAL_TITLE",
    "PROFILE_TITLE",
    "PAPER_LABEL",
    "PAPER_RELATIVE_VARIANCE",
    "MODEL_COLORS",
    "MODEL_LABELS",
    "MODEL_MARKERS",
    "MODEL_ORDER",
    "SVG_HASH_SALT",
    "face_mesh",
    "mesh_edges",
    "model_colors",
    "ordered_models",
    "plot_alignment_residual",
    "plot_availability",
    "plot_component_variance",
    "plot_cumulative_variance",
    "plot_extremes",
    "plot_marker_error",
    "plot_marker_error_map",
    "plot_marker_layout",
    "plot_relative_variance",
    "save_figure",
    "significant",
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

_PNG_DPI = 150
_MIN_SCORE_COLOR = "#0072B2"
_MAX_SCORE_COLOR = "#D55E00"
_NEUTRAL_COLOR = "#B0B0B0"
#: The maximum-score mesh is dashed so the minimum-score mesh shows through where they coincide.
_MAX_SCORE_DASHES = (0, (4, 2))
_REFERENCE_COLOR = "#C0392B"
_DROPPED_COLOR = "#C0392B"
#: Tolerance above 1 accepted for a fraction before it is taken for a percent value.
_FRACTION_TOLERANCE = 1e-6


# --------------------------------------------------------------------------------------------
# Models: order, labels, colours
# --------------------------------------------------------------------------------------------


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


def _model_markers(models: Sequence[str]) -> dict[str, str]:
    markers = {}
    extra_markers = itertools.cycle(_EXTRA_MARKERS)
    for model in models:
        markers[model] = MODEL_MARKERS[model] if model in MODEL_MARKERS else next(extra_markers)
    return markers


def _model_label(model: str) -> str:
    return MODEL_LABELS.get(model, model)


# --------------------------------------------------------------------------------------------
# Saving
# --------------------------------------------------------------------------------------------


def _write_atomically(figure: Figure, path: Path, **savefig_kwargs) -> None:
    """Render ``figure`` to a temporary file next to ``path``, then rename it onto ``path``
    (:func:`gnome.files.atomic_path`, whose leftovers after a kill are removed on the rerun)."""
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as stream:
            figure.savefig(stream, **savefig_kwargs)
            stream.flush()
            os.fsync(stream.fileno())


def save_figure(figure: Figure, png_path: str | os.PathLike, svg_path: str | os.PathLike) -> None:
    """Write ``figure`` as a PNG (150 dpi) and an SVG, each atomically and reproducibly.

    Each file is rendered to a temporary name in its destination folder and renamed into place
    (:func:`os.replace`), so a crash never leaves a half-written file under the final name.
    Missing parent folders are created.

    Neither file carries a date or the matplotlib version (PNG metadata ``Software`` and SVG
    metadata ``Creator`` and ``Date`` are left out), and SVG ids are derived from the fixed salt
    :data:`SVG_HASH_SALT` (rcParam ``svg.hashsalt``) with no ``svg.id``, so the same figure gives
    byte-identical SVG files in every run and process.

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
    _write_atomically(figure, png_path, format="png", dpi=_PNG_DPI, metadata={"Software": None})
    with matplotlib.rc_context({"svg.hashsalt": SVG_HASH_SALT, "svg.id": None, "svg.fonttype": "path"}):
        _write_atomically(
            figure, svg_path, format="svg", metadata={"Creator": None, "Date": None}
        )


# --------------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------------


def _as_points(
    value, name: str, function: str, *, n_markers: int | None = None, dims: int | tuple[int, ...] = 3
):
    """``value`` as a finite float array of shape (n_markers, dims); ``dims`` may list the allowed widths."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{function}: {name} must be a numeric array ({error})") from None
    allowed = (dims,) if isinstance(dims, int) else tuple(dims)
    rows = n_markers if n_markers is not None else "n_markers"
    expected = " or ".join(f"({rows}, {width})" for width in allowed)
    if array.ndim != 2 or array.shape[1] not in allowed or (n_markers is not None and array.shape[0] != n_markers):
        raise ValueError(f"{function}: {name} must have shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = np.flatnonzero(~np.all(np.isfinite(array), axis=1))
        raise ValueError(
            f"{function}: {name} must be finite; rows {bad.tolist()[:10]} hold NaN or infinity"
        )
    return array


def _check_frame(frame, name: str, columns: Sequence[str], function: str) -> None:
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"{function}: {name} must be a pandas DataFrame, got {type(frame).__name__}")
    missing = [column for column in columns if column not in frame.columns]
    if missing:
        raise ValueError(
            f"{function}: {name} is missing column(s) {', '.join(repr(c) for c in missing)} "
            f"(columns are: {', '.join(map(str, frame.columns))})"
        )
    if frame.empty:
        raise ValueError(f"{function}: {name} has no rows")


def _check_fraction(values: np.ndarray, column: str, function: str) -> None:
    finite = values[np.isfinite(values)]
    if finite.size and finite.max() > 1 + _FRACTION_TOLERANCE:
        raise ValueError(
            f"{function}: column '{column}' must hold fractions 0..1 (drawn as percent), "
            f"but its maximum is {finite.max():.4g}; is it in percent already?"
        )


def _metrics_table(metrics, columns: Sequence[str], function: str) -> pd.DataFrame:
    """Check a metrics table and return it sorted by model order, then component."""
    _check_frame(metrics, "metrics", ["model", "components", *columns], function)
    table = metrics.loc[:, ["model", "components", *columns]].copy()
    table["model"] = table["model"].astype(str)
    components = pd.to_numeric(table["components"], errors="coerce").to_numpy(dtype=float)
    if not np.all(np.isfinite(components)) or np.any(components != np.round(components)) or np.any(components < 1):
        raise ValueError(
            f"{function}: column 'components' must hold whole numbers >= 1, "
            f"got {pd.unique(table['components'])[:10].tolist()}"
        )
    table["components"] = components.astype(int)
    duplicated = table.duplicated(["model", "components"])
    if duplicated.any():
        first = table.loc[duplicated].iloc[0]
        raise ValueError(
            f"{function}: metrics has more than one row for model '{first['model']}', "
            f"components {first['components']}"
        )
    for column in columns:
        values = pd.to_numeric(table[column], errors="coerce")
        if (values.isna() & table[column].notna()).any():
            raise ValueError(f"{function}: column '{column}' must be numeric")
        table[column] = values.astype(float)
    rank = {model: position for position, model in enumerate(ordered_models(table["model"]))}
    table["_rank"] = table["model"].map(rank)
    return table.sort_values(["_rank", "components"], kind="stable").drop(columns="_rank")


# --------------------------------------------------------------------------------------------
# Mesh
# --------------------------------------------------------------------------------------------


def mesh_edges(triangles) -> np.ndarray:
    """Unique edges of a triangle mesh.

    Parameters
    ----------
    triangles : array_like of int, shape (n_triangles, 3)

    Returns
    -------
    edges : ndarray of int, shape (n_edges, 2)
        Each edge once, as (smaller index, larger index), rows sorted lexicographically.
    """
    triangles = _as_triangles(triangles, "mesh_edges")
    if triangles.shape[0] == 0:
        return np.empty((0, 2), dtype=int)
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [0, 2]]])
    edges = np.sort(edges, axis=1)
    return np.unique(edges, axis=0)


def _as_triangles(triangles, function: str, n_markers: int | None = None) -> np.ndarray:
    array = np.asarray(triangles)
    if array.size == 0:
        array = array.reshape(0, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"{function}: triangles must have shape (n_triangles, 3), got {array.shape}")
    if not np.issubdtype(array.dtype, np.integer):
        if not np.issubdtype(array.dtype, np.floating) or np.any(array != np.round(array)):
            raise ValueError(f"{function}: triangles must hold integer marker indices")
    array = array.astype(int)
    if n_markers is not None and array.size and (array.min() < 0 or array.max() >= n_markers):
        raise ValueError(
            f"{function}: triangles must index markers 0..{n_markers - 1}, "
            f"got indices {array.min()}..{array.max()}"
        )
    return array


def _triangle_angles(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Interior angles in degrees, shape (n_triangles, 3); angle k sits at vertex k."""
    angles = np.empty(triangles.shape, dtype=float)
    for k in range(3):
        apex = points[triangles[:, k]]
        first = points[triangles[:, (k + 1) % 3]] - apex
        second = points[triangles[:, (k + 2) % 3]] - apex
        cosine = np.einsum("ij,ij->i", first, second) / (
            np.linalg.norm(first, axis=1) * np.linalg.norm(second, axis=1)
        )
        angles[:, k] = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
    return angles


def face_mesh(points_2d, *, max_edge_ratio: float = 2.5, min_hull_angle_deg: float = 12.0) -> np.ndarray:
    """Triangles linking neighbouring markers, from a Delaunay triangulation of a 2-D view.

    The Delaunay triangulation (:class:`scipy.spatial.Delaunay`) of the frontal (lateral-vertical) view of
    the neutral face covers the convex hull, so it also bridges concave parts of the outline
    (under the nose, beside the chin) with long, thin triangles. Two rules take those out:

    1. a triangle with an edge longer than ``max_edge_ratio`` times the median Delaunay edge
       length is dropped;
    2. triangles on the boundary of what remains, whose boundary edge is their longest edge and
       whose smallest angle is below ``min_hull_angle_deg``, are peeled off, repeatedly, since
       removing one can expose another.

    Triangles are dropped worst first (longest edge, then thinnest), and a triangle is kept if
    dropping it would leave one of its markers in no triangle, so every marker stays on the mesh.

    Parameters
    ----------
    points_2d : array_like, shape (n_markers, 2)
        Marker positions in a plane, e.g. ``neutral[:, [0, 2]]`` (lateral, vertical) in mm.
    max_edge_ratio : float
        Longest allowed edge, relative to the median edge length of the Delaunay triangulation.
    min_hull_angle_deg : float
        Smallest angle a boundary triangle may keep, in degrees.

    Returns
    -------
    triangles : ndarray of int, shape (n_triangles, 3)
        Marker indices, counter-clockwise, in Delaunay order.
    """
    function = "face_mesh"
    points = _as_points(points_2d, "points_2d", function, dims=2)
    if points.shape[0] < 3:
        raise ValueError(f"{function}: points_2d needs at least 3 points, got {points.shape[0]}")
    if not max_edge_ratio > 1:
        raise ValueError(f"{function}: max_edge_ratio must be > 1, got {max_edge_ratio}")
    if not 0 <= min_hull_angle_deg < 60:
        raise ValueError(f"{function}: min_hull_angle_deg must be in [0, 60), got {min_hull_angle_deg}")
    if len(np.unique(points, axis=0)) != len(points):
        raise ValueError(f"{function}: points_2d holds duplicate points")
    try:
        triangulation = Delaunay(points)
    except QhullError as error:
        raise ValueError(f"{function}: points_2d cannot be triangulated (all on one line?): {error}") from None
    triangles = np.asarray(triangulation.simplices, dtype=int)
    # Orient counter-clockwise so the output does not depend on qhull's orientation.
    a, b, c = (points[triangles[:, k]] for k in range(3))
    first, second = b - a, c - a
    clockwise = first[:, 0] * second[:, 1] - first[:, 1] * second[:, 0] < 0
    triangles[clockwise] = triangles[clockwise][:, [0, 2, 1]]

    edge_lengths = np.stack(
        [np.linalg.norm(points[triangles[:, k]] - points[triangles[:, (k + 1) % 3]], axis=1) for k in range(3)],
        axis=1,
    )  # edge k runs from vertex k to vertex k+1
    unique_lengths = np.linalg.norm(np.diff(points[mesh_edges(triangles)], axis=1)[:, 0], axis=1)
    limit = max_edge_ratio * np.median(unique_lengths)
    min_angles = _triangle_angles(points, triangles).min(axis=1)
    longest = edge_lengths.max(axis=1)

    keep = np.ones(len(triangles), dtype=bool)
    uses = np.bincount(triangles.ravel(), minlength=len(points))

    def drop(index: int) -> bool:
        if np.any(uses[triangles[index]] <= 1):
            return False
        keep[index] = False
        np.subtract.at(uses, triangles[index], 1)
        return True

    # Rule 1: long edges, worst first.
    for index in sorted(np.flatnonzero(longest > limit), key=lambda i: (-longest[i], min_angles[i], i)):
        drop(index)

    # Rule 2: peel thin boundary triangles whose longest edge lies on the boundary.
    def edge_key(i: int, k: int) -> tuple[int, int]:
        first, second = triangles[i, k], triangles[i, (k + 1) % 3]
        return (min(first, second), max(first, second))

    while True:
        counts: dict[tuple[int, int], int] = {}
        for i in np.flatnonzero(keep):
            for k in range(3):
                key = edge_key(i, k)
                counts[key] = counts.get(key, 0) + 1
        candidates = [
            i
            for i in np.flatnonzero(keep)
            if min_angles[i] < min_hull_angle_deg
            and counts[edge_key(i, int(np.argmax(edge_lengths[i])))] == 1
        ]
        dropped = False
        for index in sorted(candidates, key=lambda i: (min_angles[i], -longest[i], i)):
            if drop(index):
                dropped = True
                break  # the boundary changed; look again
        if not dropped:
            break
    return triangles[keep]


# --------------------------------------------------------------------------------------------
# Geometry figures
# --------------------------------------------------------------------------------------------


def _limits(values: np.ndarray, pad: float = 0.08) -> tuple[float, float]:
    low, high = float(np.min(values)), float(np.max(values))
    span = max(high - low, 1.0)
    return low - pad * span, high + pad * span


def _segments(points: np.ndarray, edges: np.ndarray, columns: tuple[int, int]) -> np.ndarray:
    """Line segments, shape (n_edges, 2, 2), of ``edges`` in the view given by two coordinate columns."""
    return points[edges][:, :, list(columns)]


_FRONTAL = (0, 2)
_PROFILE = (1, 2)
#: Axis labels of 3-D data by column: the anatomical directions (gnome.axes).
AXIS_LABELS_3D = {
    0: "lateral (mm, + speaker's left)",
    1: "anterior (mm)",
    2: "vertical (mm)",
}
#: Axis labels of 2-D (midsagittal) data by column.
AXIS_LABELS_2D = {
    0: "anterior (mm)",
    1: "vertical (mm)",
}
#: Panel titles: the views of 3-D data and the one view of 2-D data.
FRONTAL_TITLE = "frontal"
PROFILE_TITLE = "profile"
MIDSAGITTAL_TITLE = "midsagittal"
_AXIS_LABELS = AXIS_LABELS_3D
#: The one view of 2-D data (n_markers, 2): anterior horizontal, vertical up.
_MIDSAGITTAL = (0, 1)
_MIDSAGITTAL_TITLE = MIDSAGITTAL_TITLE
_PLANAR_AXIS_LABELS = AXIS_LABELS_2D
#: Smallest width (inches) given to a panel of a marker figure, so its title ("profile, from the
#: speaker's left") stays on the canvas however narrow the face is in that view.
_MIN_TITLED_PANEL_WIDTH = 2.4
#: Smallest figure width (inches) of a one-panel 2-D figure, so the legend below it fits.
_PLANAR_MIN_WIDTH = 4.2
#: Widest 2-D panel (inches): a midsagittal plane is much wider than tall, so with equal aspect
#: the panel is made lower rather than wider than a page.
_PLANAR_MAX_PANEL_WIDTH = 7.0


def _panel_height(height: float, horizontal_span: float, vertical_span: float, planar: bool) -> float:
    """``height``, lowered for a 2-D panel that would otherwise be wider than _PLANAR_MAX_PANEL_WIDTH."""
    if not planar:
        return height
    return min(height, _PLANAR_MAX_PANEL_WIDTH * vertical_span / horizontal_span)


#: Markers this close to the midline (mm), or 5 % of the lateral extent where that is more, count
#: as on the midline: EMA sensors on the tongue sit a few mm off it.
_MIDLINE_TOLERANCE_MM = 5.0


def _near_side(positions: np.ndarray) -> np.ndarray:
    """Markers on the speaker's left or on the midline, those a profile seen from the left shows in front.

    The midline is taken at the median lateral position: symmetric face marker sets have it at the
    middle of their range, while EMA sensors, mostly on the midline with a few on the left, would
    put the middle of the range well to the left of it.
    """
    lateral = positions[:, 0]
    tolerance = max(0.05 * float(np.ptp(lateral)), _MIDLINE_TOLERANCE_MM)
    return lateral >= float(np.median(lateral)) - tolerance


_LABEL_SIZE = 7
#: Where a marker label may sit: offset (points) from the marker and text alignment, in order of
#: preference.
_LABEL_CANDIDATES = (
    ((3, 3), "left", "bottom"),
    ((-3, 3), "right", "bottom"),
    ((3, -3), "left", "top"),
    ((-3, -3), "right", "top"),
    ((0, 5), "center", "bottom"),
    ((0, -5), "center", "top"),
    ((5, 0), "left", "center"),
    ((-5, 0), "right", "center"),
)


def _label_box(anchor, text: str, fontsize: float, candidate) -> tuple[float, float, float, float]:
    """Approximate box (x0, y0, x1, y1), in points, of a label placed by ``candidate``."""
    (dx, dy), horizontal, vertical = candidate
    width, height = 0.62 * fontsize * len(text), 0.8 * fontsize
    x = anchor[0] + dx - {"left": 0.0, "center": width / 2, "right": width}[horizontal]
    y = anchor[1] + dy - {"bottom": 0.0, "center": height / 2, "top": height}[vertical]
    return x, y, x + width, y + height


def _overlap(first, second) -> float:
    width = min(first[2], second[2]) - max(first[0], second[0])
    height = min(first[3], second[3]) - max(first[1], second[1])
    return max(width, 0.0) * max(height, 0.0)


def _label_placements(anchors: np.ndarray, texts: Sequence[str], fontsize: float, others: np.ndarray):
    """Greedy, deterministic label placement: for each label in turn, the first candidate position
    whose box overlaps the markers and the labels already placed the least.

    anchors : ndarray, shape (n_labels, 2), labelled marker positions in points.
    others : ndarray, shape (n_others, 2), unlabelled marker positions in points (obstacles only).
    """
    marker_half = 3.0
    obstacles = [
        (x - marker_half, y - marker_half, x + marker_half, y + marker_half)
        for x, y in np.concatenate([anchors, others])
    ]
    placements = []
    for anchor, text in zip(anchors, texts):
        costs = [
            sum(_overlap(_label_box(anchor, text, fontsize, candidate), box) for box in obstacles)
            for candidate in _LABEL_CANDIDATES
        ]
        best = _LABEL_CANDIDATES[int(np.argmin(costs))]
        obstacles.append(_label_box(anchor, text, fontsize, best))
        placements.append(best)
    return placements


def plot_marker_layout(positions, markers: Sequence[str], reference_markers: Iterable[str]) -> Figure:
    """Frontal (lateral-vertical) and profile (anterior-vertical) views of the mean marker positions, each marker named.

    Like Figure 1 of the paper. Head reference markers are drawn as red squares (legend
    "head reference", left out when there are none), face markers as dark dots; light lines link
    neighbouring face markers (:func:`face_mesh` over the frontal view of the face markers). The
    profile view is seen from the speaker's left: markers on that side and on the midline are
    labelled and filled, markers on the far (right) side are hollow and unlabelled, since they
    would cover the near ones.

    2-D positions (n_markers, 2), e.g. midsagittal EMA, are drawn in one "midsagittal" panel
    with axes "anterior (mm)" and "vertical (mm)"; every marker is labelled and
    the mesh is :func:`face_mesh` over the face markers' positions as given.

    Parameters
    ----------
    positions : array_like, shape (n_markers, 3) or (n_markers, 2)
        Mean marker positions in mm.
    markers : sequence of str, length n_markers
        Marker names, in the row order of ``positions``.
    reference_markers : iterable of str
        Names of the head reference markers; each must be in ``markers``. May be empty, e.g. for
        head-corrected EMA data.

    Returns
    -------
    Figure
        3-D: ``figure.axes[0]`` is the frontal view, ``figure.axes[1]`` the profile view.
        2-D: ``figure.axes[0]`` is the only panel, x = ``positions[:, 0]``, y = ``positions[:, 1]``.
    """
    function = "plot_marker_layout"
    markers = [str(name) for name in markers]
    positions = _as_points(positions, "positions", function, n_markers=len(markers), dims=(2, 3))
    if len(markers) == 0:
        raise ValueError(f"{function}: markers is empty")
    if len(set(markers)) != len(markers):
        repeated = sorted({name for name in markers if markers.count(name) > 1})
        raise ValueError(f"{function}: markers must be unique, repeated: {', '.join(repeated)}")
    reference_markers = [str(name) for name in reference_markers]
    unknown = [name for name in reference_markers if name not in markers]
    if unknown:
        raise ValueError(
            f"{function}: reference marker(s) {', '.join(unknown)} not in markers "
            f"(markers are: {', '.join(markers)})"
        )
    planar = positions.shape[1] == 2
    is_reference = np.array([name in set(reference_markers) for name in markers])
    face_index = np.flatnonzero(~is_reference)
    edges = np.empty((0, 2), dtype=int)
    if face_index.size >= 3:
        try:
            mesh_view = _MIDSAGITTAL if planar else _FRONTAL
            face_edges = mesh_edges(face_mesh(positions[face_index][:, list(mesh_view)]))
            edges = face_index[face_edges]
        except ValueError:
            pass  # collinear or repeated face markers: draw them without a mesh

    if planar:
        near_side = np.ones(len(markers), dtype=bool)  # one plane: nothing hides behind anything
        vertical_limits = _limits(positions[:, 1], pad=0.12)
        # (view, title, horizontal limits, markers shown filled and labelled)
        panels = [(_MIDSAGITTAL, _MIDSAGITTAL_TITLE, _limits(positions[:, 0], pad=0.12), near_side)]
        axis_labels = _PLANAR_AXIS_LABELS
    else:
        near_side = _near_side(positions)
        vertical_limits = _limits(positions[:, 2], pad=0.12)
        panels = [
            (_FRONTAL, f"{FRONTAL_TITLE}, facing the speaker", _limits(positions[:, 0], pad=0.12),
             np.ones(len(markers), dtype=bool)),
            (_PROFILE, f"{PROFILE_TITLE}, from the speaker's left", _limits(positions[:, 1], pad=0.25), near_side),
        ]
        axis_labels = _AXIS_LABELS

    spans = [np.diff(horizontal_limits)[0] for _, _, horizontal_limits, _ in panels]
    vertical_span = np.diff(vertical_limits)[0]
    panel_height = _panel_height(4.6, spans[0], vertical_span, planar)
    # A narrow profile still gets room for its title: the equal-aspect panel centres in its cell.
    widths = [max(panel_height * span / vertical_span, _MIN_TITLED_PANEL_WIDTH) for span in spans]
    points_per_mm = 0.85 * panel_height * 72.0 / vertical_span  # roughly, before the layout settles
    figure_width = sum(widths) + 1.6
    if planar:
        figure_width = max(figure_width, _PLANAR_MIN_WIDTH)
    figure = Figure(figsize=(figure_width, panel_height + 1.3), layout="constrained")
    grid = figure.add_gridspec(1, len(panels), width_ratios=widths)
    for column, (view, title, horizontal_limits, shown) in enumerate(panels):
        axes = figure.add_subplot(grid[0, column])
        horizontal, vertical = view
        # In profile, only edges between near-side markers: the far side would double every line.
        view_edges = edges[np.all(shown[edges], axis=1)] if edges.size else edges
        axes.add_collection(
            LineCollection(_segments(positions, view_edges, view), colors="#C8C8C8", linewidths=0.7, zorder=1,
                           label="_mesh")
        )
        for reference, style in [
            (False, dict(marker="o", color="#333333", markersize=4.5, label="face marker")),
            (True, dict(marker="s", color=_REFERENCE_COLOR, markersize=6, label="head reference")),
        ]:
            selected = (is_reference == reference) & shown
            axes.plot(positions[selected, horizontal], positions[selected, vertical], linestyle="none",
                      zorder=3, **style)
            hidden = (is_reference == reference) & ~shown
            if hidden.any():
                axes.plot(positions[hidden, horizontal], positions[hidden, vertical], linestyle="none",
                          markerfacecolor="none", alpha=0.6, zorder=2,
                          **{**style, "label": f"_{style['label']} (far side)"})
        labelled = np.flatnonzero(shown)
        placements = _label_placements(
            positions[labelled][:, list(view)] * points_per_mm,
            [markers[i] for i in labelled],
            _LABEL_SIZE,
            positions[~shown][:, list(view)] * points_per_mm,
        )
        for index, (offset, horizontal_alignment, vertical_alignment) in zip(labelled, placements):
            axes.annotate(
                markers[index],
                (positions[index, horizontal], positions[index, vertical]),
                xytext=offset,
                textcoords="offset points",
                ha=horizontal_alignment,
                va=vertical_alignment,
                fontsize=_LABEL_SIZE,
                color=_REFERENCE_COLOR if is_reference[index] else "#111111",
                zorder=4,
            )
        axes.set_xlim(*horizontal_limits)
        axes.set_ylim(*vertical_limits)
        axes.set_aspect("equal", adjustable="box")
        axes.set_xlabel(axis_labels[horizontal])
        axes.set_ylabel(axis_labels[vertical])
        axes.set_title(title, fontsize=9)
        axes.grid(True, color="#EEEEEE", linewidth=0.5, zorder=0)
    handles = [
        Line2D([], [], marker="o", color="#333333", linestyle="none", markersize=4.5, label="face marker"),
    ]
    if is_reference.any():
        handles.append(Line2D([], [], marker="s", color=_REFERENCE_COLOR, linestyle="none", markersize=6,
                              label="head reference"))
    if (~near_side).any():
        handles.append(Line2D([], [], marker="o", color="#333333", markerfacecolor="none", alpha=0.6,
                              linestyle="none", markersize=4.5, label="right side (profile, unlabelled)"))
    figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8, frameon=False)
    figure.suptitle(f"Marker layout: {len(markers)} markers, mean positions", fontsize=11)
    return figure


def plot_extremes(neutral, extremes, triangles, *, title: str) -> Figure:
    """Face meshes at the extreme scores of each component, like Figure 3 of the paper.

    One row per component, a frontal (lateral-vertical) and a profile (anterior-vertical) panel per row. Each panel draws
    the mesh at the component's minimum score (blue) and maximum score (red) over the neutral
    face (faint grey). All panels of a column share their axis limits and all use equal aspect,
    so movements compare across rows.

    2-D data (n_markers, 2), e.g. midsagittal EMA, get one "midsagittal" panel per row
    instead, with axes "anterior (mm)" and "vertical (mm)".

    Parameters
    ----------
    neutral : array_like, shape (n_markers, 3) or (n_markers, 2)
        Neutral (mean) marker positions in mm.
    extremes : sequence of (str, array_like (n_markers, d), array_like (n_markers, d))
        ``(component_name, low, high)``: marker positions at the minimum and at the maximum score
        of the component, the other components at zero; ``d`` as in ``neutral``.
    triangles : array_like of int, shape (n_triangles, 3)
        Mesh over the markers, e.g. ``face_mesh(neutral[:, [0, 2]])`` for 3-D data or
        ``face_mesh(neutral)`` for 2-D data; may be empty (markers only).
    title : str
        Figure title, e.g. the model's name.

    Returns
    -------
    Figure
        Axes in row-major order: ``figure.axes[2 * i]`` is the frontal and
        ``figure.axes[2 * i + 1]`` the profile panel of component ``i``; for 2-D data
        ``figure.axes[i]`` is the one panel of component ``i``. In each panel the
        :class:`~matplotlib.collections.LineCollection` labelled "minimum score" / "maximum
        score" / "neutral" holds the mesh segments, and the Line2D labelled "_minimum score
        markers" / "_maximum score markers" the marker positions.
    """
    function = "plot_extremes"
    neutral = _as_points(neutral, "neutral", function, dims=(2, 3))
    n_markers, dims = neutral.shape
    triangles = _as_triangles(triangles, function, n_markers)
    if isinstance(extremes, (str, bytes)) or not isinstance(extremes, Iterable):
        raise ValueError(f"{function}: extremes must be a list of (component_name, low, high) tuples")
    extremes = list(extremes)
    if not extremes:
        raise ValueError(f"{function}: extremes is empty; give at least one component")
    rows = []
    for position, entry in enumerate(extremes):
        if not isinstance(entry, (tuple, list)) or len(entry) != 3:
            raise ValueError(
                f"{function}: extremes[{position}] must be a tuple (component_name, low, high), got {entry!r:.80}"
            )
        name, low, high = entry
        low = _as_points(low, f"extremes[{position}] ('{name}') low", function, n_markers=n_markers, dims=dims)
        high = _as_points(high, f"extremes[{position}] ('{name}') high", function, n_markers=n_markers, dims=dims)
        rows.append((str(name), low, high))
    edges = mesh_edges(triangles)

    planar = dims == 2
    if planar:
        views = [(_MIDSAGITTAL, _MIDSAGITTAL_TITLE)]
        x_labels, y_label = _PLANAR_AXIS_LABELS, _PLANAR_AXIS_LABELS[1]
    else:
        views = [(_FRONTAL, FRONTAL_TITLE), (_PROFILE, PROFILE_TITLE)]
        x_labels, y_label = _AXIS_LABELS, _AXIS_LABELS[2]
    up = dims - 1  # the vertical coordinate, shared by every view

    everything = np.concatenate([neutral] + [points for _, low, high in rows for points in (low, high)])
    limits = {axis: _limits(everything[:, axis]) for axis in range(dims)}
    vertical_span = np.diff(limits[up])[0]
    panel_height = _panel_height(2.3, np.diff(limits[0])[0], vertical_span, planar)
    widths = [panel_height * np.diff(limits[view[0]])[0] / vertical_span for view, _ in views]
    figure_width = sum(widths) + 1.9
    if planar:
        figure_width = max(figure_width, _PLANAR_MIN_WIDTH)
    figure = Figure(
        figsize=(figure_width, panel_height * len(rows) + 1.2), layout="constrained"
    )
    grid = figure.add_gridspec(len(rows), len(views), width_ratios=widths)
    styles = [
        ("neutral", neutral, dict(colors=_NEUTRAL_COLOR, linewidths=0.8, alpha=0.7, zorder=1)),
    ]
    for row, (name, low, high) in enumerate(rows):
        for column, (view, view_title) in enumerate(views):
            axes = figure.add_subplot(grid[row, column])
            horizontal, vertical = view
            panel = styles + [
                ("minimum score", low, dict(colors=_MIN_SCORE_COLOR, linewidths=1.0, zorder=2)),
                ("maximum score", high, dict(colors=_MAX_SCORE_COLOR, linewidths=1.0, zorder=3,
                                             linestyles=_MAX_SCORE_DASHES)),
            ]
            for label, points, style in panel:
                axes.add_collection(LineCollection(_segments(points, edges, view), label=label, **style))
                if label != "neutral":
                    axes.plot(points[:, horizontal], points[:, vertical], linestyle="none", marker="o",
                              markersize=2.2, color=style["colors"], zorder=style["zorder"],
                              label=f"_{label} markers")
            axes.set_xlim(*limits[horizontal])
            axes.set_ylim(*limits[vertical])
            axes.set_aspect("equal", adjustable="box")
            axes.tick_params(labelsize=7)
            axes.grid(True, color="#EEEEEE", linewidth=0.5, zorder=0)
            if row == 0:
                axes.set_title(view_title, fontsize=9)
            if row == len(rows) - 1:
                axes.set_xlabel(x_labels[horizontal], fontsize=8)
            axes.set_ylabel(y_label, fontsize=8)
            if column == 0:
                axes.annotate(name, xy=(0.0, 0.5), xycoords=axes.yaxis.label, xytext=(-4, 0),
                              textcoords="offset points", rotation=90, ha="right", va="center",
                              fontsize=10, fontweight="bold")
    handles = [
        Line2D([], [], color=_NEUTRAL_COLOR, label="neutral"),
        Line2D([], [], color=_MIN_SCORE_COLOR, marker="o", markersize=3, label="minimum score"),
        Line2D([], [], color=_MAX_SCORE_COLOR, marker="o", markersize=3, linestyle=_MAX_SCORE_DASHES,
               label="maximum score"),
    ]
    figure.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=8, frameon=False)
    figure.suptitle(str(title), fontsize=11)
    return figure


#: Colormap of the error map: light for small errors, dark for large ones, so the worst markers
#: stand out on white; each circle has a dark rim so the lightest stay visible.
_ERROR_COLORMAP = "magma_r"
#: Circle areas (points^2) of the error map: the smallest error gets the first, the largest the second.
_ERROR_AREA_RANGE = (25.0, 220.0)


def _as_errors(value, n_markers: int, function: str) -> np.ndarray:
    """``value`` as a finite, non-negative float array of shape (n_markers,)."""
    try:
        errors = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{function}: errors must be a numeric array ({error})") from None
    if errors.shape != (n_markers,):
        raise ValueError(f"{function}: errors must have shape ({n_markers},), one per marker, got {errors.shape}")
    bad = np.flatnonzero(~np.isfinite(errors))
    if bad.size:
        raise ValueError(f"{function}: errors must be finite; entries {bad.tolist()[:10]} hold NaN or infinity")
    negative = np.flatnonzero(errors < 0)
    if negative.size:
        raise ValueError(
            f"{function}: errors must be >= 0 (mm); entries {negative.tolist()[:10]} are negative, "
            f"e.g. {errors[negative[0]]:.4g}"
        )
    return errors


#: Directions (unit vectors) a label may take from its circle in the error map, with the text
#: alignment that puts the label outside the circle, in order of preference.
_CIRCLE_LABEL_DIRECTIONS = tuple(
    (np.array(direction, dtype=float) / np.hypot(*direction), horizontal, vertical)
    for direction, horizontal, vertical in (
        ((1, 1), "left", "bottom"),
        ((-1, 1), "right", "bottom"),
        ((1, -1), "left", "top"),
        ((-1, -1), "right", "top"),
        ((0, 1), "center", "bottom"),
        ((0, -1), "center", "top"),
        ((1, 0), "left", "center"),
        ((-1, 0), "right", "center"),
    )
)
#: Gaps (points) between a circle's rim and its label: next to it first, a little further out where
#: neighbours crowd every direction.
_CIRCLE_LABEL_GAPS = (1.5, 6.0, 11.0)


def _circle_label_placements(centres: np.ndarray, radii: np.ndarray, labelled: np.ndarray,
                             texts: Sequence[str], fontsize: float, bounds) -> list:
    """Greedy, deterministic placement of labels beside circles of different sizes.

    centres : ndarray (n_markers, 2), every circle's centre in points; radii : ndarray (n_markers,)
    in points; labelled : indices of the circles to label, with ``texts``; bounds : (x0, y0, x1, y1)
    of the panel in points. Each label takes the candidate (direction, gap) whose box overlaps
    the other circles, the labels already placed and the outside of the panel the least, the
    first such in order of preference. Returns, per label, (offset in points, ha, va).
    """
    circles = [(x - r, y - r, x + r, y + r) for (x, y), r in zip(centres, radii)]
    x0, y0, x1, y1 = bounds
    placed = []
    placements = []
    for index, text in zip(labelled, texts):
        best, best_cost = None, np.inf
        for gap in _CIRCLE_LABEL_GAPS:
            for direction, horizontal, vertical in _CIRCLE_LABEL_DIRECTIONS:
                offset = direction * (radii[index] + gap)
                box = _label_box(centres[index], text, fontsize, ((offset[0], offset[1]), horizontal, vertical))
                area = (box[2] - box[0]) * (box[3] - box[1])
                cost = sum(_overlap(box, circle) for number, circle in enumerate(circles) if number != index)
                cost += 2.0 * sum(_overlap(box, other) for other in placed)
                cost += 4.0 * (area - _overlap(box, (x0, y0, x1, y1)))
                if cost < best_cost - 1e-9:
                    best, best_cost = (box, (float(offset[0]), float(offset[1])), horizontal, vertical), cost
            if best_cost <= 0:
                break
        placed.append(best[0])
        placements.append(best[1:])
    return placements


def plot_marker_error_map(positions, errors, markers: Sequence[str], *, title: str) -> Figure:
    """Map of the reconstruction error of each marker, drawn at its mean position.

    Each marker is a filled circle coloured by its error (colormap ``magma_r`` from 0 mm, light
    to dark, colour bar in mm) whose area also grows with the error, so the markers a model
    reconstructs worst stand out. Marker names are labelled small; a faint mesh links
    neighbouring markers (:func:`face_mesh` over the frontal view) for orientation.

    3-D positions get a frontal and a profile panel, as :func:`plot_marker_layout`:
    the profile is seen from the speaker's left, and only markers on that side and on the
    midline are labelled there (the right side sits behind them). 2-D positions, e.g.
    midsagittal EMA, get one "midsagittal" panel with axes "anterior (mm)" and
    "vertical (mm)". Both use equal aspect.

    Parameters
    ----------
    positions : array_like, shape (n_markers, 3) or (n_markers, 2)
        Mean marker positions in mm.
    errors : array_like, shape (n_markers,)
        Mean error (mm) of each marker for one model, e.g. the mean Euclidean distance between
        recorded and reconstructed positions at the model's full number of components; finite
        and >= 0.
    markers : sequence of str, length n_markers
        Marker names, in the row order of ``positions`` and ``errors``; unique.
    title : str
        Figure title, e.g. the model's name and number of components.

    Returns
    -------
    Figure
        3-D: ``figure.axes[0]`` the frontal, ``figure.axes[1]`` the profile panel; 2-D:
        ``figure.axes[0]`` the only panel; the last axes is the colour bar. Each panel holds one
        :class:`~matplotlib.collections.PathCollection` labelled "marker error" whose offsets are
        the positions in that view (all markers, in the order given) and whose array is
        ``errors``; its sizes (points^2) grow linearly with the error. The profile panel also
        holds a collection labelled "_near side on top": the left-side and midline markers drawn
        again over the right side.
    """
    function = "plot_marker_error_map"
    markers = [str(name) for name in markers]
    if len(markers) == 0:
        raise ValueError(f"{function}: markers is empty")
    if len(set(markers)) != len(markers):
        repeated = sorted({name for name in markers if markers.count(name) > 1})
        raise ValueError(f"{function}: markers must be unique, repeated: {', '.join(repeated)}")
    positions = _as_points(positions, "positions", function, n_markers=len(markers), dims=(2, 3))
    errors = _as_errors(errors, len(markers), function)

    planar = positions.shape[1] == 2
    edges = np.empty((0, 2), dtype=int)
    if len(markers) >= 3:
        try:
            edges = mesh_edges(face_mesh(positions[:, list(_MIDSAGITTAL if planar else _FRONTAL)]))
        except ValueError:
            pass  # collinear or repeated markers: draw them without a mesh
    if planar:
        near_side = np.ones(len(markers), dtype=bool)
        vertical_limits = _limits(positions[:, 1], pad=0.15)
        panels = [(_MIDSAGITTAL, _MIDSAGITTAL_TITLE, _limits(positions[:, 0], pad=0.15), near_side)]
        axis_labels = _PLANAR_AXIS_LABELS
    else:
        near_side = _near_side(positions)
        vertical_limits = _limits(positions[:, 2], pad=0.15)
        panels = [
            (_FRONTAL, f"{FRONTAL_TITLE}, facing the speaker", _limits(positions[:, 0], pad=0.15),
             np.ones(len(markers), dtype=bool)),
            (_PROFILE, f"{PROFILE_TITLE}, from the speaker's left", _limits(positions[:, 1], pad=0.3), near_side),
        ]
        axis_labels = _AXIS_LABELS

    largest = float(errors.max())
    smallest_area, largest_area = _ERROR_AREA_RANGE
    areas = smallest_area + (largest_area - smallest_area) * (errors / largest if largest > 0 else 0.0 * errors)
    radii = np.sqrt(areas / np.pi)  # points
    norm = Normalize(vmin=0.0, vmax=largest if largest > 0 else 1.0)

    spans = [np.diff(horizontal_limits)[0] for _, _, horizontal_limits, _ in panels]
    vertical_span = np.diff(vertical_limits)[0]
    panel_height = _panel_height(4.6, spans[0], vertical_span, planar)
    widths = [panel_height * span / vertical_span for span in spans]
    figure_width = max(sum(widths) + 2.4, _PLANAR_MIN_WIDTH + 0.8)
    # "compressed": the constrained layout for equal-aspect panels; the plain one let the x-axis
    # labels run off the bottom of the canvas at 150 dpi.
    figure = Figure(figsize=(figure_width, panel_height + 1.0), layout="compressed")
    grid = figure.add_gridspec(1, len(panels), width_ratios=widths)
    panel_axes = []
    scatter = None
    for column, (view, view_title, horizontal_limits, shown) in enumerate(panels):
        axes = figure.add_subplot(grid[0, column])
        panel_axes.append(axes)
        horizontal, vertical = view
        view_edges = edges[np.all(shown[edges], axis=1)] if edges.size else edges
        axes.add_collection(
            LineCollection(_segments(positions, view_edges, view), colors="#DDDDDD", linewidths=0.6, zorder=1,
                           label="_mesh")
        )
        scatter = axes.scatter(positions[:, horizontal], positions[:, vertical], s=areas, c=errors,
                               cmap=_ERROR_COLORMAP, norm=norm, edgecolors="#333333", linewidths=0.5,
                               zorder=3, label="marker error")
        if not shown.all():
            # Profile: the right side sits behind the left; draw the near side again on top, so the
            # circle seen is the labelled marker's.
            axes.scatter(positions[shown, horizontal], positions[shown, vertical], s=areas[shown],
                         c=errors[shown], cmap=_ERROR_COLORMAP, norm=norm, edgecolors="#333333",
                         linewidths=0.5, zorder=3.5, label="_near side on top")
        axes.set_xlim(*horizontal_limits)
        axes.set_ylim(*vertical_limits)
        axes.set_aspect("equal", adjustable="box")
        axes.set_xlabel(axis_labels[horizontal], fontsize=8)
        axes.set_ylabel(axis_labels[vertical], fontsize=8)
        axes.tick_params(labelsize=7)
        axes.set_title(view_title, fontsize=9)
        axes.grid(True, color="#EEEEEE", linewidth=0.5, zorder=0)
    colorbar = figure.colorbar(scatter, ax=panel_axes, shrink=0.85, pad=0.02, aspect=25)
    colorbar.set_label("mean marker error (mm)", fontsize=8)
    colorbar.ax.tick_params(labelsize=7)
    worst = int(np.argmax(errors))
    figure.suptitle(
        f"{title}\nmean error per marker: {errors.mean():.2f} mm on average, "
        f"largest {errors[worst]:.2f} mm at {markers[worst]}",
        fontsize=10,
    )
    # Labels are placed once the layout has settled, against the circles as they are drawn (in
    # points), so that no circle covers a marker's name.
    figure.draw_without_rendering()
    points_per_pixel = 72.0 / figure.dpi
    for axes, (view, _, _, shown) in zip(panel_axes, panels):
        centres = axes.transData.transform(positions[:, list(view)]) * points_per_pixel
        labelled = np.flatnonzero(shown)
        placements = _circle_label_placements(
            centres, radii, labelled, [markers[i] for i in labelled], _LABEL_SIZE - 1,
            np.array(axes.bbox.extents) * points_per_pixel,
        )
        for index, (offset, horizontal_alignment, vertical_alignment) in zip(labelled, placements):
            axes.annotate(
                markers[index],
                (positions[index, view[0]], positions[index, view[1]]),
                xytext=offset,
                textcoords="offset points",
                ha=horizontal_alignment,
                va=vertical_alignment,
                fontsize=_LABEL_SIZE - 1,
                color="#111111",
                zorder=4,
                # A white halo keeps the name readable where it crosses a mesh line or a rim.
                path_effects=[patheffects.withStroke(linewidth=2.0, foreground="white")],
            )
    return figure


# --------------------------------------------------------------------------------------------
# Model comparison figures
# --------------------------------------------------------------------------------------------


def _model_figure(width: float = 6.4, height: float = 4.0) -> tuple[Figure, object]:
    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.add_subplot()
    axes.grid(True, axis="y", color="#E5E5E5", linewidth=0.6, zorder=0)
    axes.set_axisbelow(True)
    return figure, axes


def _line_per_model(axes, table: pd.DataFrame, column: str, scale: float) -> None:
    models = ordered_models(table["model"])
    colors, markers = model_colors(models), _model_markers(models)
    for model in models:
        rows = table[table["model"] == model]
        axes.plot(
            rows["components"].to_numpy(),
            scale * rows[column].to_numpy(),
            color=colors[model],
            marker=markers[model],
            markersize=5,
            linewidth=1.6,
            label=_model_label(model),
        )
    components = np.unique(table["components"])
    axes.set_xticks(components)
    axes.set_xlabel("number of components")
    axes.legend(title="model", fontsize=8, title_fontsize=8)


def plot_cumulative_variance(metrics: pd.DataFrame) -> Figure:
    """Cumulative variance explained against the number of components, one line per model (Fig. 4).

    The paper's claims about Figure 4 compare the models with plain PCA at each number of
    components, by differences of a few tenths of a percentage point that the cumulative curves
    cannot show. A second panel below therefore draws each model's difference from plain PCA
    (``plain-linear``) in percentage points, with plain PCA itself as the zero line.

    Parameters
    ----------
    metrics : DataFrame
        Columns ``model``, ``components`` (1..K) and ``variance_explained``: the fraction (0..1)
        of the original marker variance explained by the first ``components`` components.

    Returns
    -------
    Figure
        ``figure.axes[0]``: one Line2D per model, labelled with its display label, y = 100 x
        variance_explained in component order. ``figure.axes[1]`` (only when ``plain-linear`` is
        in ``metrics``): one Line2D per other model, labelled with its display label, at the
        components it shares with plain PCA, y = 100 x (variance_explained of the model - that of
        plain PCA), in percentage points; and a dashed zero line labelled "_plain PCA".
    """
    function = "plot_cumulative_variance"
    table = _metrics_table(metrics, ["variance_explained"], function)
    _check_fraction(table["variance_explained"].to_numpy(), "variance_explained", function)
    baseline_model = "plain-linear"
    others = [model for model in ordered_models(table["model"]) if model != baseline_model]
    with_difference = baseline_model in set(table["model"]) and bool(others)
    figure = Figure(figsize=(6.4, 6.2 if with_difference else 4.0), layout="constrained")
    if with_difference:
        axes, difference = figure.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    else:
        axes, difference = figure.add_subplot(), None
    for panel in (axes, difference):
        if panel is not None:
            panel.grid(True, axis="y", color="#E5E5E5", linewidth=0.6, zorder=0)
            panel.set_axisbelow(True)
    _line_per_model(axes, table, "variance_explained", 100.0)
    axes.set_ylabel("cumulative variance explained (%)")
    low = np.nanmin(100.0 * table["variance_explained"].to_numpy())
    axes.set_ylim(max(0.0, np.floor(low / 10.0) * 10.0 - 5.0), 101.0)
    axes.axhline(100.0, color="#999999", linewidth=0.6, linestyle=":", zorder=1)
    axes.set_title("Cumulative variance explained")
    if difference is not None:
        axes.tick_params(labelbottom=True)  # each panel readable on its own
        baseline = table[table["model"] == baseline_model].set_index("components")["variance_explained"]
        colors, markers = model_colors(table["model"]), _model_markers(ordered_models(table["model"]))
        difference.axhline(0.0, color=colors[baseline_model], linestyle="--", linewidth=1.2, zorder=1,
                           label=f"_{_model_label(baseline_model)}")
        for model in others:
            rows = table[table["model"] == model].set_index("components")["variance_explained"]
            shared = [component for component in rows.index if component in baseline.index]
            difference.plot(
                shared,
                100.0 * (rows[shared].to_numpy() - baseline[shared].to_numpy()),
                color=colors[model],
                marker=markers[model],
                markersize=5,
                linewidth=1.6,
                label=_model_label(model),
            )
        difference.set_xticks(np.unique(table["components"]))
        difference.set_xlabel("number of components")
        difference.set_ylabel(f"difference from {_model_label(baseline_model)}\n(percentage points)")
        difference.set_title(f"Difference from {_model_label(baseline_model)} (dashed line)", fontsize=10)
    return figure


def plot_marker_error(metrics: pd.DataFrame, *, noise_floor_mm: float | None = None) -> Figure:
    """Mean marker reconstruction error against the number of components, one line per model (Fig. 7).

    Parameters
    ----------
    metrics : DataFrame
        Columns ``model``, ``components`` and ``mean_marker_error_mm``: the mean Euclidean
        distance (mm) between recorded and reconstructed markers.
    noise_floor_mm : float, optional
        Measurement noise of the markers in mm, drawn as a dashed horizontal line labelled
        "noise floor (x.xx mm)" (also in the legend). A reconstruction error below it means the
        components fit noise rather than movement. Without it the figure is unchanged.

    Returns
    -------
    Figure
        One Line2D per model, labelled with its display label, y = mean_marker_error_mm; with
        ``noise_floor_mm`` also a dashed Line2D labelled "noise floor (x.xx mm)" at that value.
    """
    function = "plot_marker_error"
    if noise_floor_mm is not None:
        try:
            noise_floor_mm = float(noise_floor_mm)
        except (TypeError, ValueError):
            raise ValueError(
                f"{function}: noise_floor_mm must be a finite number >= 0 (mm) or None, got {noise_floor_mm!r}"
            ) from None
        if not (np.isfinite(noise_floor_mm) and noise_floor_mm >= 0):
            raise ValueError(
                f"{function}: noise_floor_mm must be a finite number >= 0 (mm) or None, got {noise_floor_mm}"
            )
    table = _metrics_table(metrics, ["mean_marker_error_mm"], function)
    figure, axes = _model_figure()
    _line_per_model(axes, table, "mean_marker_error_mm", 1.0)
    if noise_floor_mm is not None:
        axes.axhline(noise_floor_mm, color="#444444", linestyle="--", linewidth=1.0, zorder=3,
                     label=f"noise floor ({noise_floor_mm:.2f} mm)")
        axes.legend(title="model", fontsize=8, title_fontsize=8)  # again, to list the line
    axes.set_ylabel("mean marker error (mm)")
    axes.set_ylim(bottom=0.0)
    axes.set_title("Mean marker reconstruction error")
    return figure


def significant(value: float, digits: int = 3) -> str:
    """``value`` written with ``digits`` significant digits, trailing zeros kept, never in
    scientific notation: 0.7342 -> "0.734", 1.0 -> "1.00", 12.345 -> "12.3", 0 -> "0.00"."""
    value = float(value)
    if not np.isfinite(value):
        return ""
    if value == 0:
        return f"{0.0:.{digits - 1}f}"
    decimals = max(digits - 1 - int(np.floor(np.log10(abs(value)))), 0)
    # Rounding may carry into a new leading digit (9.996 -> 10.0): count the digits again.
    rounded = round(value, decimals)
    if rounded != 0:
        decimals = max(digits - 1 - int(np.floor(np.log10(abs(rounded)))), 0)
    return f"{value:.{decimals}f}"


def _grouped_bars(axes, table: pd.DataFrame, column: str, groups: Sequence[int], scale: float,
                  *, value_labels: bool) -> None:
    models = ordered_models(table["model"])
    colors = model_colors(models)
    width = 0.8 / len(models)
    positions = np.arange(len(groups), dtype=float)
    for number, model in enumerate(models):
        rows = table[table["model"] == model].set_index("components")[column]
        heights = np.array([scale * rows[group] if group in rows.index else np.nan for group in groups])
        container = axes.bar(
            positions + (number - (len(models) - 1) / 2) * width,
            heights,
            width=width,
            color=colors[model],
            edgecolor="white",
            linewidth=0.5,
            label=_model_label(model),
            zorder=2,
        )
        if value_labels:
            # Three significant digits: the paper's Figure 5 compares components of a few tenths
            # of a percent, which one decimal would round together.
            axes.bar_label(container, labels=[significant(height) for height in heights], fontsize=7,
                           padding=2, rotation=90)
    axes.set_xticks(positions, [str(group) for group in groups])
    axes.set_xlim(-0.6, len(groups) - 0.4)


def plot_component_variance(metrics: pd.DataFrame, components: Sequence[int] = (5, 6)) -> Figure:
    """Variance carried by chosen components, grouped bars per component and model (Fig. 5).

    Parameters
    ----------
    metrics : DataFrame
        Columns ``model``, ``components`` and ``component_variance``: the fraction (0..1) of the
        original marker variance carried by that component alone.
    components : sequence of int
        Component numbers (1-based) to show; each must be in ``metrics`` for some model. A model
        lacking one gets no bar there (height NaN).

    Returns
    -------
    Figure
        One BarContainer per model in ``figure.axes[0].containers``, labelled with its display
        label, heights = 100 x component_variance in the order of ``components``; above each bar
        its height as text with three significant digits (:func:`significant`), e.g. "0.734".
    """
    function = "plot_component_variance"
    table = _metrics_table(metrics, ["component_variance"], function)
    _check_fraction(table["component_variance"].to_numpy(), "component_variance", function)
    try:
        components = [int(component) for component in components]
    except (TypeError, ValueError):
        raise ValueError(f"{function}: components must be whole numbers, got {components!r}") from None
    if not components:
        raise ValueError(f"{function}: components is empty")
    missing = [component for component in components if component not in set(table["components"])]
    if missing:
        raise ValueError(
            f"{function}: components {missing} are not in metrics "
            f"(it has components {sorted(set(table['components']))})"
        )
    figure, axes = _model_figure(width=max(5.5, 2.6 + 1.5 * len(components)), height=4.0)
    _grouped_bars(axes, table, "component_variance", components, 100.0, value_labels=True)
    axes.set_xlabel("component")
    axes.set_ylabel("variance of the component\n(% of original variance)")
    # Room above the tallest bar for its upright value label.
    axes.set_ylim(0.0, axes.get_ylim()[1] * 1.22)
    axes.legend(title="model", fontsize=8, title_fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    names = [str(component) for component in components]
    joined = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"
    axes.set_title(f"Variance of component{'s' if len(names) > 1 else ''} {joined}")
    return figure


#: The paper's Figure 6, read off approximately (Section 5: "nearly 60 %" for each of the first two
#: components, "about 34 %" for the third, "about 25 %" for the others): relative variance of
#: plain PCA per component, as fractions.
PAPER_RELATIVE_VARIANCE: dict[int, float] = {1: 0.60, 2: 0.60, 3: 0.34, 4: 0.25, 5: 0.25, 6: 0.25}
#: Legend label of the paper's values in Figure 6.
PAPER_LABEL = "paper, PCA (approx.)"


def plot_relative_variance(metrics: pd.DataFrame, *,
                           paper: dict[int, float] | None = PAPER_RELATIVE_VARIANCE) -> Figure:
    """Share of the remaining variance each component explains, grouped bars (Fig. 6).

    Parameters
    ----------
    metrics : DataFrame
        Columns ``model``, ``components`` and ``relative_variance``: the fraction (0..1) of the
        variance left by the previous components that this component explains.
    paper : dict of int to float, optional
        Values to mark for comparison, component number to fraction (0..1); by default the
        paper's approximate values for plain PCA (:data:`PAPER_RELATIVE_VARIANCE`). Components
        not in ``metrics`` are left out; None marks nothing.

    Returns
    -------
    Figure
        One BarContainer per model, labelled with its display label, heights = 100 x
        relative_variance for components 1..K (NaN where a model lacks a component), a dashed
        horizontal line at 50 %, and one Line2D labelled :data:`PAPER_LABEL` (markers only) with
        x = the bar group positions (component - 1) and y = 100 x ``paper`` at those components.
    """
    function = "plot_relative_variance"
    table = _metrics_table(metrics, ["relative_variance"], function)
    _check_fraction(table["relative_variance"].to_numpy(), "relative_variance", function)
    groups = sorted(set(table["components"]))
    n_bars = len(groups) * len(set(table["model"]))
    figure, axes = _model_figure(width=float(np.clip(3.0 + 0.18 * n_bars, 7.4, 13.0)))
    _grouped_bars(axes, table, "relative_variance", groups, 100.0, value_labels=False)
    axes.axhline(50.0, color="#444444", linestyle="--", linewidth=1.0, zorder=3, label="half of the remaining")
    if paper is not None:
        try:
            marks = {int(component): float(value) for component, value in dict(paper).items()}
        except (TypeError, ValueError):
            raise ValueError(f"{function}: paper must map component numbers to fractions 0..1, got {paper!r}") from None
        values = np.array(list(marks.values()))
        if not np.all(np.isfinite(values)) or np.any(values < 0) or np.any(values > 1 + _FRACTION_TOLERANCE):
            raise ValueError(f"{function}: paper must map component numbers to fractions 0..1, got {paper!r}")
        shown = [component for component in groups if component in marks]
        # A black bar across the whole group, so it reads against every model's bar.
        axes.plot([groups.index(component) for component in shown], [100.0 * marks[c] for c in shown],
                  linestyle="none", marker="_", markersize=40, markeredgewidth=2.2, color="#111111",
                  zorder=4, label=PAPER_LABEL)
    handles, labels = axes.get_legend_handles_labels()
    # The paper's wide bar marker would overflow the legend: list it as a short black line.
    handles = [Line2D([], [], color="#111111", linewidth=2.2) if label == PAPER_LABEL else handle
               for handle, label in zip(handles, labels)]
    axes.legend(handles, labels, title="model", fontsize=8, title_fontsize=8, loc="upper left",
                bbox_to_anchor=(1.01, 1.0))
    axes.set_xlabel("component")
    axes.set_ylabel("share of the remaining variance (%)")
    axes.set_ylim(0.0, 100.0)
    axes.set_title("Variance each component explains, as a share of the variance\nleft by the previous components")
    return figure


# --------------------------------------------------------------------------------------------
# Data quality figures
# --------------------------------------------------------------------------------------------


def plot_availability(availability: pd.DataFrame, kept_markers: Iterable[str],
                      kept_utterances: Iterable[str]) -> Figure:
    """Heatmap of marker availability per utterance, with dropped markers and utterances marked.

    Parameters
    ----------
    availability : DataFrame, shape (n_utterances, n_markers)
        Indexed by utterance, one column per marker; values are the fraction (0..1) of frames in
        which the marker is present after gap filling (NaN is drawn grey).
    kept_markers : iterable of str
        Markers kept for modelling; each must be a column of ``availability``.
    kept_utterances : iterable of str
        Utterances kept for modelling; each must be in the index of ``availability``.

    Returns
    -------
    Figure
        ``figure.axes[0]`` holds the heatmap (markers on x, utterances on y, in the order of
        ``availability``), ``figure.axes[1]`` its colour bar. Dropped markers and utterances
        are hatched and have red tick labels; the title counts what is kept.
    """
    function = "plot_availability"
    if not isinstance(availability, pd.DataFrame):
        raise TypeError(f"{function}: availability must be a pandas DataFrame, got {type(availability).__name__}")
    if availability.shape[0] == 0 or availability.shape[1] == 0:
        raise ValueError(f"{function}: availability must have at least one utterance and one marker, "
                         f"got shape {availability.shape}")
    markers = [str(column) for column in availability.columns]
    utterances = [str(index) for index in availability.index]
    for name, labels in (("markers (columns)", markers), ("utterances (index)", utterances)):
        if len(set(labels)) != len(labels):
            raise ValueError(f"{function}: availability has repeated {name}")
    try:
        values = availability.to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{function}: availability must hold numbers (fractions 0..1)") from None
    finite = values[np.isfinite(values)]
    if finite.size and (finite.min() < -_FRACTION_TOLERANCE or finite.max() > 1 + _FRACTION_TOLERANCE):
        raise ValueError(f"{function}: availability must hold fractions 0..1, got values "
                         f"{finite.min():.4g}..{finite.max():.4g}")
    kept_markers = {str(name) for name in kept_markers}
    kept_utterances = {str(name) for name in kept_utterances}
    for argument, kept, known, where in (
        ("kept_markers", kept_markers, markers, "columns"),
        ("kept_utterances", kept_utterances, utterances, "index"),
    ):
        unknown = sorted(kept.difference(known))
        if unknown:
            raise ValueError(f"{function}: {argument} {', '.join(unknown[:10])} not in the {where} of availability")
    dropped_markers = [index for index, name in enumerate(markers) if name not in kept_markers]
    dropped_utterances = [index for index, name in enumerate(utterances) if name not in kept_utterances]

    n_utterances, n_markers = values.shape
    row_inches = 0.13 if n_utterances <= 60 else 0.11
    column_inches = 0.24
    label_size = 7 if n_utterances <= 60 else 6
    longest_label = max(len(name) for name in utterances)
    width = min(16.0, max(5.5, n_markers * column_inches + 0.06 * longest_label + 2.2))
    height = min(18.0, max(3.5, n_utterances * row_inches + 2.0))
    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.add_subplot()
    colormap = matplotlib.colormaps["viridis"].with_extremes(bad="#BBBBBB")
    image = axes.imshow(np.ma.masked_invalid(values), aspect="auto", interpolation="nearest", cmap=colormap,
                        vmin=0.0, vmax=1.0)
    hatch_style = dict(fill=False, hatch="////", edgecolor=_DROPPED_COLOR, linewidth=0.0, alpha=0.8)
    for column in dropped_markers:
        axes.add_patch(Rectangle((column - 0.5, -0.5), 1.0, n_utterances, label="_dropped marker", **hatch_style))
    for row in dropped_utterances:
        axes.add_patch(Rectangle((-0.5, row - 0.5), n_markers, 1.0, label="_dropped utterance", **hatch_style))
    axes.set_xticks(np.arange(n_markers), markers, rotation=90, fontsize=label_size)
    axes.set_yticks(np.arange(n_utterances), utterances, fontsize=label_size)
    for index in dropped_markers:
        axes.get_xticklabels()[index].set_color(_DROPPED_COLOR)
    for index in dropped_utterances:
        axes.get_yticklabels()[index].set_color(_DROPPED_COLOR)
    axes.tick_params(length=2, pad=1)
    axes.set_xlabel("marker")
    axes.set_ylabel("utterance")
    colorbar = figure.colorbar(image, ax=axes, shrink=min(1.0, 6.0 / height), pad=0.01)
    colorbar.set_label("fraction of frames present")
    axes.set_title(
        f"Marker availability after gap filling: kept {len(markers) - len(dropped_markers)} markers "
        f"x {len(utterances) - len(dropped_utterances)} utterances\n"
        f"(of {len(markers)} x {len(utterances)}; dropped ones hatched, labels in red)",
        fontsize=9,
    )
    return figure


def plot_alignment_residual(residual: pd.DataFrame, *, threshold_mm: float | None = None) -> Figure:
    """Rigid-alignment residual of the head reference markers over all frames, with its histogram.

    Parameters
    ----------
    residual : DataFrame
        Columns ``utterance``, ``frame`` and ``rms_mm``: per frame, the RMS distance (mm) of the
        head reference markers to the reference configuration after the rigid fit. NaN (no fit)
        leaves a gap. Utterances are drawn in order of first appearance, frames sorted within each.
    threshold_mm : float, optional
        Drawn as a dashed horizontal line in both panels; the title then gives the share of frames
        above it.

    Returns
    -------
    Figure
        ``figure.axes[0]`` the residual over the concatenated frames (one Line2D labelled
        "residual"; utterance boundaries as faint vertical lines), ``figure.axes[1]`` the
        histogram; further axes may hold utterance names on top.
    """
    function = "plot_alignment_residual"
    _check_frame(residual, "residual", ["utterance", "frame", "rms_mm"], function)
    if threshold_mm is not None and not (np.isfinite(threshold_mm) and threshold_mm >= 0):
        raise ValueError(f"{function}: threshold_mm must be a finite number >= 0 or None, got {threshold_mm}")
    table = residual.loc[:, ["utterance", "frame", "rms_mm"]].copy()
    table["utterance"] = table["utterance"].astype(str)
    rms = pd.to_numeric(table["rms_mm"], errors="coerce")
    if (rms.isna() & table["rms_mm"].notna()).any():
        raise ValueError(f"{function}: column 'rms_mm' must be numeric")
    table["rms_mm"] = rms.astype(float)
    if table.duplicated(["utterance", "frame"]).any():
        first = table.loc[table.duplicated(["utterance", "frame"])].iloc[0]
        raise ValueError(f"{function}: residual has more than one row for utterance '{first['utterance']}', "
                         f"frame {first['frame']}")
    order = {name: position for position, name in enumerate(pd.unique(table["utterance"]))}
    table["_order"] = table["utterance"].map(order)
    table = table.sort_values(["_order", "frame"], kind="stable").reset_index(drop=True)
    values = table["rms_mm"].to_numpy()
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        raise ValueError(f"{function}: column 'rms_mm' has no finite value")
    if finite.min() < 0:
        raise ValueError(f"{function}: column 'rms_mm' must be >= 0, got {finite.min():.4g}")
    frames = np.arange(len(table))
    starts = np.flatnonzero(np.r_[True, table["_order"].to_numpy()[1:] != table["_order"].to_numpy()[:-1]])

    figure = Figure(figsize=(10.0, 3.8), layout="constrained")
    grid = figure.add_gridspec(1, 2, width_ratios=[4.5, 1.0])
    series = figure.add_subplot(grid[0, 0])
    histogram = figure.add_subplot(grid[0, 1], sharey=series)
    for start in starts[1:]:
        series.axvline(start - 0.5, color="#CCCCCC", linewidth=0.5, zorder=1)
    series.plot(frames, values, color="#0072B2", linewidth=0.6, label="residual", zorder=2)
    series.set_xlim(-0.5, len(frames) - 0.5)
    series.set_xlabel(f"frame (concatenated over {len(starts)} utterances)")
    series.set_ylabel("reference RMS residual (mm)")
    if len(starts) <= 40:
        ends = np.r_[starts[1:], len(frames)]
        top = series.secondary_xaxis("top")
        top.set_ticks((starts + ends - 1) / 2.0, list(order), rotation=90, fontsize=6)
        top.tick_params(length=0)
    histogram_edges = np.histogram_bin_edges(finite, bins=int(np.clip(np.sqrt(finite.size), 10, 60)))
    histogram.hist(finite, bins=histogram_edges, orientation="horizontal", color="#0072B2", alpha=0.8)
    histogram.set_xlabel("number of frames")
    histogram.tick_params(labelleft=False)
    median, percentile_95 = np.median(finite), np.percentile(finite, 95)
    title = f"Head alignment residual: median {median:.2f} mm, 95th percentile {percentile_95:.2f} mm"
    if threshold_mm is not None:
        for axes in (series, histogram):
            axes.axhline(threshold_mm, color=_DROPPED_COLOR, linestyle="--", linewidth=1.0, zorder=3,
                         label=f"threshold {threshold_mm:g} mm" if axes is series else "_threshold")
        above = np.mean(finite > threshold_mm)
        title += f", {100.0 * above:.1f} % of frames above {threshold_mm:g} mm"
        series.legend(fontsize=8, loc="upper right")
    n_missing = int(np.sum(~np.isfinite(values)))
    if n_missing:
        title += f" ({n_missing} frame{'s' if n_missing > 1 else ''} without fit)"
    series.set_ylim(bottom=0.0)
    figure.suptitle(title, fontsize=10)
    return figure


SWEEP_DIMENSIONS = {"guide_set": "guide set", "degree": "degree", "alignment": "alignment"}


def plot_sweep(summary: pd.DataFrame, *, by: str, fixed: dict) -> Figure:
    """Variance explained and marker error against components, one line per value of ``by``.

    Parameters
    ----------
    summary : DataFrame
        The sweep summary: columns ``alignment``, ``guide_set``, ``degree``, ``components``,
        ``variance_explained`` and ``mean_marker_error_mm`` (in sample), and optionally
        ``heldout_variance_explained`` and ``heldout_mean_marker_error_mm``.
    by : the varied dimension, ``"guide_set"``, ``"degree"`` or ``"alignment"``.
    fixed : the values of the other two dimensions, e.g. ``{"alignment": "kabsch", "degree": 3}``.

    Returns
    -------
    Figure
        Two axes (variance explained in percent, mean marker error in mm); per value of
        ``by`` a solid in-sample line labelled with the value, and a dashed held-out line
        labelled ``"_held out <value>"`` where held-out columns exist.
    """
    function = "plot_sweep"
    if by not in SWEEP_DIMENSIONS:
        raise ValueError(f"{function}: by must be one of {list(SWEEP_DIMENSIONS)}, got {by!r}")
    needed = [*SWEEP_DIMENSIONS, "components", "variance_explained", "mean_marker_error_mm"]
    missing = [c for c in needed if c not in summary.columns]
    if missing:
        raise ValueError(f"{function}: summary is missing column(s) {missing}")
    expected = set(SWEEP_DIMENSIONS) - {by}
    if set(fixed) != expected:
        raise ValueError(f"{function}: fixed must give {sorted(expected)}, got {sorted(fixed)}")
    table = summary
    for key, value in fixed.items():
        table = table[table[key].astype(str) == str(value)]
    if table.empty:
        raise ValueError(f"{function}: no rows of the summary have {fixed}")
    values = list(dict.fromkeys(table[by].tolist()))
    figure = Figure(figsize=(10.0, 4.2), layout="constrained")
    axes_ve, axes_error = figure.subplots(1, 2)
    colors = matplotlib.colormaps["tab10"].colors
    heldout = "heldout_variance_explained" in table.columns
    for number, value in enumerate(values):
        rows = table[table[by] == value].sort_values("components")
        color = colors[number % len(colors)]
        for axes, column, scale in (
            (axes_ve, "variance_explained", 100.0),
            (axes_error, "mean_marker_error_mm", 1.0),
        ):
            axes.plot(rows["components"], scale * rows[column], "-o", color=color, markersize=3.5,
                      linewidth=1.4, label=str(value))
            if heldout and f"heldout_{column}" in rows.columns:
                axes.plot(rows["components"], scale * rows[f"heldout_{column}"], "--", color=color,
                          linewidth=1.0, label=f"_held out {value}")
    for axes in (axes_ve, axes_error):
        axes.set_xlabel("number of components")
        axes.grid(True, alpha=0.3)
        axes.xaxis.get_major_locator().set_params(integer=True)
    axes_ve.set_ylabel("variance explained (%)")
    axes_error.set_ylabel("mean marker error (mm)")
    axes_error.set_ylim(bottom=0.0)
    axes_ve.legend(title=SWEEP_DIMENSIONS[by], fontsize="small", ncol=1 + len(values) // 6)
    held = "; dashed: held out" if heldout else ""
    setting = ", ".join(f"{SWEEP_DIMENSIONS[k]} {v}" for k, v in fixed.items())
    figure.suptitle(f"Sweep over {SWEEP_DIMENSIONS[by]}s ({setting}); solid: in sample{held}")
    return figure
