"""Figure 3 of the paper: the face mesh at the extreme scores of each component."""

from __future__ import annotations

import re
import textwrap
from collections.abc import Iterable, Sequence

import numpy as np
from matplotlib import patheffects
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..mesh import as_points, as_triangles, head_origin
from .panels import PLANAR_MIN_WIDTH, face_views, label_placements, padded_range, planar_panel_height, view_segments

__all__ = ["frame_face_axes", "plot_extremes", "row_title"]

# The extremes are wide and light, the neutral face thin and dark on top of them, so all three
# stay visible where a component moves a marker only a little.
_MIN_SCORE_COLOR = "#56B4E9"
_MAX_SCORE_COLOR = "#E69F00"
_NEUTRAL_COLOR = "#1A1A1A"
_EXTREME_WIDTH = 2.4
_NEUTRAL_WIDTH = 0.7
_Z_MINIMUM, _Z_MAXIMUM, _Z_NEUTRAL, _Z_LABELS = 2, 3, 4, 5
_LABEL_SIZE = 6
#: A white outline keeps a name readable where it lies over the mesh.
_LABEL_HALO = [patheffects.withStroke(linewidth=1.2, foreground="white")]
#: Height (inches) of one panel, and the smallest width a 3-D panel gets, so its axis label fits.
_PANEL_HEIGHT = 2.3
_MIN_PANEL_WIDTH = 1.7
#: Inches of a row beside its panel: row title, view title, tick labels and axis label.
_ROW_DECORATION = 1.0


def frame_face_axes(axes, view, limits, title, axis_labels) -> None:
    """Limits, equal aspect, faint grid, title and axis labels of a panel that draws a face in
    ``view`` (the two coordinate indices it shows); shared by Figure 3 and the inspection sheets."""
    horizontal, vertical = view
    axes.set_xlim(*limits[horizontal])
    axes.set_ylim(*limits[vertical])
    axes.set_aspect("equal", adjustable="box")
    axes.tick_params(labelsize=7)
    axes.grid(True, color="#EEEEEE", linewidth=0.5, zorder=0)
    axes.set_title(title, fontsize=8, color="#444444")
    axes.set_xlabel(axis_labels[horizontal], fontsize=8)
    axes.set_ylabel(axis_labels[vertical], fontsize=8)


def row_title(number: int, name: str) -> str:
    """The title of a component's row: "component 1: jaw open/close", or "component 3" for a plain name.

    A plain model names its components ``c1``, ``c2``, ... (or the name is already "component
    k"): then the number alone is the title.
    """
    name = str(name)
    if re.fullmatch(rf"(c|component ?){number}", name.strip()):
        return f"component {number}"
    return f"component {number}: {name}"


def plot_extremes(neutral, extremes, triangles, *, title: str, markers: Sequence[str] | None = None,
                  reference_markers: Sequence[str] | None = (), alignment_method: str | None = None,
                  labels: bool = False, profile_triangles=None) -> Figure:
    """Face meshes at the extreme scores of each component, like Figure 3 of the paper.

    One row per component, titled with its number and name (:func:`row_title`); in each row a
    frontal (lateral-vertical) and a profile (anterior-vertical) panel side by side. Each panel
    draws the mesh at the component's minimum score (wide, light blue) and at its maximum score
    (wide, light orange), and on top of both the neutral face (thin, dark), so the movement reads
    as the coloured lines leaving the dark one. All panels of a column share their axis limits
    and all use equal aspect, so movements compare across rows.

    Coordinates are head-centred: millimetres from the origin of :func:`gnome.mesh.head_origin`,
    the centroid of the head reference markers in the neutral face (without reference markers,
    or with ``alignment_method`` ``"none"``, the centroid of all its markers), on the anatomical
    axes; the legend's title says which origin it is. The frontal view draws ``triangles``; the
    profile draws ``profile_triangles``, by default :func:`gnome.mesh.profile_mesh` of the
    neutral face, a triangulation made in the profile plane, and the markers a profile from the
    speaker's left shows in front (that side and the midline).

    2-D data (n_markers, 2), e.g. midsagittal EMA, get one "midsagittal" panel per row
    instead, with axes "anterior (mm)" and "vertical (mm)", drawing ``triangles``.

    Parameters
    ----------
    neutral : array_like, shape (n_markers, 3) or (n_markers, 2)
        Neutral marker positions in mm (the model with every score zero).
    extremes : sequence of (str, array_like (n_markers, d), array_like (n_markers, d))
        ``(component_name, low, high)`` in component order: marker positions at the minimum and
        at the maximum score of the component, the other components at zero; ``d`` as in
        ``neutral``.
    triangles : array_like of int, shape (n_triangles, 3)
        Mesh over the markers, e.g. :func:`gnome.mesh.model_triangles` of the model, the mesh
        its animations and explorer page draw; may be empty (markers only).
    title : str
        Figure title, e.g. the model's name.
    markers : sequence of str, optional
        Marker names in row order; needed for ``reference_markers`` and ``labels``.
    reference_markers : sequence of str, or None
        Head reference markers (``alignment.reference_markers``), the origin's markers.
    alignment_method : str, optional
        ``alignment.method``; ``"none"`` puts the origin at the centroid of all markers.
    labels : bool
        Name every marker of the neutral face (``figures.extreme_labels``).
    profile_triangles : array_like of int, shape (n_triangles, 3), optional
        Mesh of the profile panels; default :func:`gnome.mesh.profile_mesh` of ``neutral``.

    Returns
    -------
    Figure
        Axes in row-major order: ``figure.axes[2 * i]`` is the frontal and
        ``figure.axes[2 * i + 1]`` the profile panel of component ``i``; for 2-D data
        ``figure.axes[i]`` is the one panel of component ``i``. Each row is a subfigure
        (``figure.subfigs[i]``) whose suptitle is the row title. In each panel the
        :class:`~matplotlib.collections.LineCollection` labelled "minimum score" / "maximum
        score" / "neutral" holds the mesh segments, and the Line2D labelled "_minimum score
        markers" / "_maximum score markers" / "_neutral markers" the marker positions, all in
        head-centred mm; with ``labels`` the axes' texts are the marker names.
    """
    function = "plot_extremes"
    neutral = as_points(neutral, "neutral", function, dims=(2, 3))
    n_markers, dims = neutral.shape
    triangles = as_triangles(triangles, function, n_markers)
    if isinstance(extremes, (str, bytes)) or not isinstance(extremes, Iterable):
        raise ValueError(f"{function}: extremes must be a list of (component_name, low, high) tuples")
    extremes = list(extremes)
    if not extremes:
        raise ValueError(f"{function}: extremes is empty; give at least one component")
    if markers is not None:
        markers = [str(name) for name in markers]
        if len(markers) != n_markers:
            raise ValueError(f"{function}: markers must name the {n_markers} markers of neutral, got {len(markers)} names")
    elif labels:
        raise ValueError(f"{function}: labels=True needs the marker names (pass markers=)")
    origin, origin_description = head_origin(neutral, markers, reference_markers, alignment_method=alignment_method)
    rows = []
    for position, entry in enumerate(extremes):
        if not isinstance(entry, (tuple, list)) or len(entry) != 3:
            raise ValueError(
                f"{function}: extremes[{position}] must be a tuple (component_name, low, high), got {entry!r:.80}"
            )
        name, low, high = entry
        low = as_points(low, f"extremes[{position}] ('{name}') low", function, n_markers=n_markers, dims=dims)
        high = as_points(high, f"extremes[{position}] ('{name}') high", function, n_markers=n_markers, dims=dims)
        rows.append((row_title(position + 1, name), low - origin, high - origin))
    centred = neutral - origin

    planar = dims == 2
    views, axis_labels = face_views(neutral, triangles, function=function, profile_triangles=profile_triangles)
    up = dims - 1  # the vertical coordinate, shared by every view

    everything = np.concatenate([centred] + [points for _, low, high in rows for points in (low, high)])
    # Names beside markers at the edge need a wider margin to stay inside the panel.
    limits = {axis: padded_range(everything[:, axis], pad=0.12 if labels else 0.08) for axis in range(dims)}
    vertical_span = np.diff(limits[up])[0]
    panel_height = planar_panel_height(_PANEL_HEIGHT, np.diff(limits[0])[0], vertical_span, planar)
    widths = [panel_height * np.diff(limits[view[0]])[0] / vertical_span for view, *_ in views]
    if not planar:
        widths = [max(width, _MIN_PANEL_WIDTH) for width in widths]
    figure_width = sum(widths) + 0.8 + 0.5 * len(views)
    if planar:
        figure_width = max(figure_width, PLANAR_MIN_WIDTH)
    figure = Figure(
        figsize=(figure_width, (panel_height + _ROW_DECORATION) * len(rows) + 1.3), layout="constrained"
    )
    points_per_mm = 0.85 * panel_height * 72.0 / vertical_span  # roughly, before the layout settles
    for subfigure, (name, low, high) in zip(np.atleast_1d(figure.subfigures(len(rows), 1)), rows):
        grid = subfigure.add_gridspec(1, len(views), width_ratios=widths)
        for column, (view, view_title, edges, shown) in enumerate(views):
            axes = subfigure.add_subplot(grid[0, column])
            _draw_panel(axes, view, edges, shown, centred, low, high, markers if labels else None, points_per_mm)
            frame_face_axes(axes, view, limits, view_title, axis_labels)
        subfigure.suptitle(name, fontsize=10, fontweight="bold")
    handles = [
        Line2D([], [], color=_MIN_SCORE_COLOR, linewidth=_EXTREME_WIDTH, marker="o", markersize=3.5,
               label="minimum score"),
        Line2D([], [], color=_MAX_SCORE_COLOR, linewidth=_EXTREME_WIDTH, marker="o", markersize=3.5,
               label="maximum score"),
        Line2D([], [], color=_NEUTRAL_COLOR, linewidth=_NEUTRAL_WIDTH, marker="o", markersize=1.8,
               label="neutral (every score zero)"),
    ]
    # The origin in the legend's title, wrapped to the figure's width so it stays on the canvas.
    characters = max(int(figure_width * 72 / (0.55 * 8)) - 4, 30)
    origin_text = textwrap.fill(f"mm from the origin: {origin_description}", width=characters)
    figure.legend(handles=handles, loc="outside lower center", ncols=3 if figure_width > 4.5 else 1, fontsize=8,
                  frameon=False, title=origin_text, title_fontsize=8)
    figure.suptitle(str(title), fontsize=11)
    return figure


def _draw_panel(axes, view, edges, shown, neutral, low, high, markers, points_per_mm) -> None:
    """The two extremes and the neutral face on top, in one view; marker names when ``markers`` is given."""
    horizontal, vertical = view
    layers = [
        ("minimum score", low, _MIN_SCORE_COLOR, _EXTREME_WIDTH, 3.5, _Z_MINIMUM),
        ("maximum score", high, _MAX_SCORE_COLOR, _EXTREME_WIDTH, 3.5, _Z_MAXIMUM),
        ("neutral", neutral, _NEUTRAL_COLOR, _NEUTRAL_WIDTH, 1.8, _Z_NEUTRAL),
    ]
    for label, points, color, width, size, zorder in layers:
        axes.add_collection(LineCollection(view_segments(points, edges, view), colors=color, linewidths=width,
                                           capstyle="round", zorder=zorder, label=label))
        axes.plot(points[shown, horizontal], points[shown, vertical], linestyle="none", marker="o",
                  markersize=size, markeredgewidth=0, color=color, zorder=zorder, label=f"_{label} markers")
    if markers is None:
        return
    labelled = np.flatnonzero(shown)
    texts = [markers[index] for index in labelled]
    plane = neutral[labelled][:, list(view)] * points_per_mm
    placements = label_placements(plane, texts, _LABEL_SIZE, np.empty((0, 2)))
    for index, text, (offset, horizontal_alignment, vertical_alignment) in zip(labelled, texts, placements):
        axes.annotate(text, (neutral[index, horizontal], neutral[index, vertical]), xytext=offset,
                      textcoords="offset points", ha=horizontal_alignment, va=vertical_alignment,
                      fontsize=_LABEL_SIZE, color="#111111", zorder=_Z_LABELS,
                      path_effects=_LABEL_HALO)
