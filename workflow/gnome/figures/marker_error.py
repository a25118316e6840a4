"""Marker reconstruction error: against the number of components per model (Figure 7 of the
paper), and per marker on the face (the error map)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib import patheffects
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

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
    face_mesh,
    mesh_edges,
)
from .panels import (
    LABEL_SIZE,
    PLANAR_MIN_WIDTH,
    box_overlap,
    label_box,
    near_side_markers,
    padded_range,
    planar_panel_height,
    view_segments,
)
from .style import line_per_model, model_figure
from .tables import metrics_table

__all__ = ["plot_marker_error", "plot_marker_error_map"]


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
    table = metrics_table(metrics, ["mean_marker_error_mm"], function)
    figure, axes = model_figure()
    line_per_model(axes, table, "mean_marker_error_mm", 1.0)
    if noise_floor_mm is not None:
        axes.axhline(noise_floor_mm, color="#444444", linestyle="--", linewidth=1.0, zorder=3,
                     label=f"noise floor ({noise_floor_mm:.2f} mm)")
        axes.legend(title="model", fontsize=8, title_fontsize=8)  # again, to list the line
    axes.set_ylabel("mean marker error (mm)")
    axes.set_ylim(bottom=0.0)
    axes.set_title("Mean marker reconstruction error")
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
                box = label_box(centres[index], text, fontsize, ((offset[0], offset[1]), horizontal, vertical))
                area = (box[2] - box[0]) * (box[3] - box[1])
                cost = sum(box_overlap(box, circle) for number, circle in enumerate(circles) if number != index)
                cost += 2.0 * sum(box_overlap(box, other) for other in placed)
                cost += 4.0 * (area - box_overlap(box, (x0, y0, x1, y1)))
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
    neighbouring markers (:func:`gnome.mesh.face_mesh` over the frontal view) for orientation.

    3-D positions get a frontal and a profile panel, as :func:`gnome.figures.layout.plot_marker_layout`:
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
    positions = as_points(positions, "positions", function, n_markers=len(markers), dims=(2, 3))
    errors = _as_errors(errors, len(markers), function)

    planar = positions.shape[1] == 2
    edges = np.empty((0, 2), dtype=int)
    if len(markers) >= 3:
        try:
            edges = mesh_edges(face_mesh(positions[:, list(MIDSAGITTAL if planar else FRONTAL)]))
        except ValueError:
            pass  # collinear or repeated markers: draw them without a mesh
    if planar:
        near_side = np.ones(len(markers), dtype=bool)
        vertical_limits = padded_range(positions[:, 1], pad=0.15)
        panels = [(MIDSAGITTAL, MIDSAGITTAL_TITLE, padded_range(positions[:, 0], pad=0.15), near_side)]
        axis_labels = AXIS_LABELS_2D
    else:
        near_side = near_side_markers(positions)
        vertical_limits = padded_range(positions[:, 2], pad=0.15)
        panels = [
            (FRONTAL, f"{FRONTAL_TITLE}, facing the speaker", padded_range(positions[:, 0], pad=0.15),
             np.ones(len(markers), dtype=bool)),
            (PROFILE, f"{PROFILE_TITLE}, from the speaker's left", padded_range(positions[:, 1], pad=0.3), near_side),
        ]
        axis_labels = AXIS_LABELS_3D

    largest = float(errors.max())
    smallest_area, largest_area = _ERROR_AREA_RANGE
    areas = smallest_area + (largest_area - smallest_area) * (errors / largest if largest > 0 else 0.0 * errors)
    radii = np.sqrt(areas / np.pi)  # points
    norm = Normalize(vmin=0.0, vmax=largest if largest > 0 else 1.0)

    spans = [np.diff(horizontal_limits)[0] for _, _, horizontal_limits, _ in panels]
    vertical_span = np.diff(vertical_limits)[0]
    panel_height = planar_panel_height(4.6, spans[0], vertical_span, planar)
    widths = [panel_height * span / vertical_span for span in spans]
    figure_width = max(sum(widths) + 2.4, PLANAR_MIN_WIDTH + 0.8)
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
            LineCollection(view_segments(positions, view_edges, view), colors="#DDDDDD", linewidths=0.6, zorder=1,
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
            centres, radii, labelled, [markers[i] for i in labelled], LABEL_SIZE - 1,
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
                fontsize=LABEL_SIZE - 1,
                color="#111111",
                zorder=4,
                # A white halo keeps the name readable where it crosses a mesh line or a rim.
                path_effects=[patheffects.withStroke(linewidth=2.0, foreground="white")],
            )
    return figure
