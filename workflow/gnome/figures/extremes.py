"""Figure 3 of the paper: the face mesh at the extreme scores of each component."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..mesh import (
    AXIS_LABELS_2D,
    AXIS_LABELS_3D,
    FRONTAL,
    FRONTAL_TITLE,
    MIDSAGITTAL,
    MIDSAGITTAL_TITLE,
    PROFILE,
    PROFILE_TITLE,
    as_points,
    as_triangles,
    mesh_edges,
)
from .panels import PLANAR_MIN_WIDTH, padded_range, planar_panel_height, view_segments

__all__ = ["plot_extremes"]

_MIN_SCORE_COLOR = "#0072B2"
_MAX_SCORE_COLOR = "#D55E00"
_NEUTRAL_COLOR = "#B0B0B0"
#: The maximum-score mesh is dashed so the minimum-score mesh shows through where they coincide.
_MAX_SCORE_DASHES = (0, (4, 2))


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
        Mesh over the markers, e.g. :func:`gnome.mesh.model_triangles` of the model, the mesh
        its animations and explorer page draw; may be empty (markers only).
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
    neutral = as_points(neutral, "neutral", function, dims=(2, 3))
    n_markers, dims = neutral.shape
    triangles = as_triangles(triangles, function, n_markers)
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
        low = as_points(low, f"extremes[{position}] ('{name}') low", function, n_markers=n_markers, dims=dims)
        high = as_points(high, f"extremes[{position}] ('{name}') high", function, n_markers=n_markers, dims=dims)
        rows.append((str(name), low, high))
    edges = mesh_edges(triangles)

    planar = dims == 2
    if planar:
        views = [(MIDSAGITTAL, MIDSAGITTAL_TITLE)]
        x_labels, y_label = AXIS_LABELS_2D, AXIS_LABELS_2D[1]
    else:
        views = [(FRONTAL, FRONTAL_TITLE), (PROFILE, PROFILE_TITLE)]
        x_labels, y_label = AXIS_LABELS_3D, AXIS_LABELS_3D[2]
    up = dims - 1  # the vertical coordinate, shared by every view

    everything = np.concatenate([neutral] + [points for _, low, high in rows for points in (low, high)])
    limits = {axis: padded_range(everything[:, axis]) for axis in range(dims)}
    vertical_span = np.diff(limits[up])[0]
    panel_height = planar_panel_height(2.3, np.diff(limits[0])[0], vertical_span, planar)
    widths = [panel_height * np.diff(limits[view[0]])[0] / vertical_span for view, _ in views]
    figure_width = sum(widths) + 1.9
    if planar:
        figure_width = max(figure_width, PLANAR_MIN_WIDTH)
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
                axes.add_collection(LineCollection(view_segments(points, edges, view), label=label, **style))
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


