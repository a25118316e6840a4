"""The marker layout (like Figure 1 of the paper): mean marker positions, each marker named."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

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
    face_mesh,
    mesh_edges,
)
from .panels import (
    LABEL_SIZE,
    MIN_TITLED_PANEL_WIDTH,
    PLANAR_MIN_WIDTH,
    label_placements,
    near_side_markers,
    padded_range,
    planar_panel_height,
    view_segments,
)

__all__ = ["plot_marker_layout"]

_REFERENCE_COLOR = "#C0392B"


def plot_marker_layout(positions, markers: Sequence[str], reference_markers: Iterable[str]) -> Figure:
    """Frontal (lateral-vertical) and profile (anterior-vertical) views of the mean marker positions, each marker named.

    Like Figure 1 of the paper. Head reference markers are drawn as red squares (legend
    "head reference", left out when there are none), face markers as dark dots; light lines link
    neighbouring face markers (:func:`gnome.mesh.face_mesh` over the frontal view of the face markers). The
    profile view is seen from the speaker's left: markers on that side and on the midline are
    labelled and filled, markers on the far (right) side are hollow and unlabelled, since they
    would cover the near ones.

    2-D positions (n_markers, 2), e.g. midsagittal EMA, are drawn in one "midsagittal" panel
    with axes "anterior (mm)" and "vertical (mm)"; every marker is labelled and
    the mesh is :func:`gnome.mesh.face_mesh` over the face markers' positions as given.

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
    positions = as_points(positions, "positions", function, n_markers=len(markers), dims=(2, 3))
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
            mesh_view = MIDSAGITTAL if planar else FRONTAL
            face_edges = mesh_edges(face_mesh(positions[face_index][:, list(mesh_view)]))
            edges = face_index[face_edges]
        except ValueError:
            pass  # collinear or repeated face markers: draw them without a mesh

    if planar:
        near_side = np.ones(len(markers), dtype=bool)  # one plane: nothing hides behind anything
        vertical_limits = padded_range(positions[:, 1], pad=0.12)
        # (view, title, horizontal limits, markers shown filled and labelled)
        panels = [(MIDSAGITTAL, MIDSAGITTAL_TITLE, padded_range(positions[:, 0], pad=0.12), near_side)]
        axis_labels = AXIS_LABELS_2D
    else:
        near_side = near_side_markers(positions)
        vertical_limits = padded_range(positions[:, 2], pad=0.12)
        panels = [
            (FRONTAL, f"{FRONTAL_TITLE}, facing the speaker", padded_range(positions[:, 0], pad=0.12),
             np.ones(len(markers), dtype=bool)),
            (PROFILE, f"{PROFILE_TITLE}, from the speaker's left", padded_range(positions[:, 1], pad=0.25), near_side),
        ]
        axis_labels = AXIS_LABELS_3D

    spans = [np.diff(horizontal_limits)[0] for _, _, horizontal_limits, _ in panels]
    vertical_span = np.diff(vertical_limits)[0]
    panel_height = planar_panel_height(4.6, spans[0], vertical_span, planar)
    # A narrow profile still gets room for its title: the equal-aspect panel centres in its cell.
    widths = [max(panel_height * span / vertical_span, MIN_TITLED_PANEL_WIDTH) for span in spans]
    points_per_mm = 0.85 * panel_height * 72.0 / vertical_span  # roughly, before the layout settles
    figure_width = sum(widths) + 1.6
    if planar:
        figure_width = max(figure_width, PLANAR_MIN_WIDTH)
    figure = Figure(figsize=(figure_width, panel_height + 1.3), layout="constrained")
    grid = figure.add_gridspec(1, len(panels), width_ratios=widths)
    for column, (view, title, horizontal_limits, shown) in enumerate(panels):
        axes = figure.add_subplot(grid[0, column])
        horizontal, vertical = view
        # In profile, only edges between near-side markers: the far side would double every line.
        view_edges = edges[np.all(shown[edges], axis=1)] if edges.size else edges
        axes.add_collection(
            LineCollection(view_segments(positions, view_edges, view), colors="#C8C8C8", linewidths=0.7, zorder=1,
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
        placements = label_placements(
            positions[labelled][:, list(view)] * points_per_mm,
            [markers[i] for i in labelled],
            LABEL_SIZE,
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
                fontsize=LABEL_SIZE,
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
