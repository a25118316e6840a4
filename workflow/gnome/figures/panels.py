"""Panels of marker positions, shared by the marker layout, Figure 3 and the marker error map.

Padded axis ranges, the line segments of a mesh in a view, panel sizes, which markers a profile
seen from the speaker's left shows in front, and where marker labels go so they do not cover
each other. Plain numpy: nothing here draws.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# Which markers a profile shows in front is geometry the profile mesh needs too: it lives there.
from ..mesh import (
    AXIS_LABELS_2D,
    AXIS_LABELS_3D,
    FRONTAL,
    FRONTAL_TITLE,
    MIDLINE_TOLERANCE_MM,
    MIDSAGITTAL,
    MIDSAGITTAL_TITLE,
    PROFILE,
    PROFILE_TITLE,
    as_triangles,
    mesh_edges,
    near_side_markers,
    profile_mesh,
)

__all__ = [
    "LABEL_CANDIDATES",
    "LABEL_SIZE",
    "MIDLINE_TOLERANCE_MM",
    "MIN_TITLED_PANEL_WIDTH",
    "PLANAR_MAX_PANEL_WIDTH",
    "PLANAR_MIN_WIDTH",
    "box_overlap",
    "face_views",
    "label_box",
    "label_placements",
    "near_side_markers",
    "padded_range",
    "planar_panel_height",
    "view_segments",
]


def padded_range(values: np.ndarray, pad: float = 0.08) -> tuple[float, float]:
    """Axis limits around ``values``: their range widened by ``pad`` of it (at least 1 mm) on both sides."""
    low, high = float(np.min(values)), float(np.max(values))
    span = max(high - low, 1.0)
    return low - pad * span, high + pad * span


def face_views(neutral: np.ndarray, triangles: np.ndarray, *, function: str, profile_triangles=None):
    """The views a face is drawn in, and their axis labels.

    Returns ``(views, axis_labels)``, each view ``(columns, title, edges, shown)``: for 2-D data
    the midsagittal plane with every marker; for 3-D data the frontal view with ``triangles``
    and the profile from the speaker's left with ``profile_triangles`` (by default
    :func:`gnome.mesh.profile_mesh` of ``neutral``: frontal triangles fold over each other when
    seen from the side) and the markers of that side and the midline.
    """
    n_markers, dims = neutral.shape
    everyone = np.ones(n_markers, dtype=bool)
    if dims == 2:
        return [(MIDSAGITTAL, MIDSAGITTAL_TITLE, mesh_edges(triangles), everyone)], AXIS_LABELS_2D
    if profile_triangles is None:
        profile_triangles = profile_mesh(neutral)
    profile_triangles = as_triangles(profile_triangles, function, n_markers)
    views = [
        (FRONTAL, FRONTAL_TITLE, mesh_edges(triangles), everyone),
        (PROFILE, f"{PROFILE_TITLE}, speaker's left", mesh_edges(profile_triangles), near_side_markers(neutral)),
    ]
    return views, AXIS_LABELS_3D


def view_segments(points: np.ndarray, edges: np.ndarray, columns: tuple[int, int]) -> np.ndarray:
    """Line segments, shape (n_edges, 2, 2), of ``edges`` in the view given by two coordinate columns."""
    return points[edges][:, :, list(columns)]


#: Smallest width (inches) given to a panel of a marker figure, so its title ("profile, from the
#: speaker's left") stays on the canvas however narrow the face is in that view.
MIN_TITLED_PANEL_WIDTH = 2.4
#: Smallest figure width (inches) of a one-panel 2-D figure, so the legend below it fits.
PLANAR_MIN_WIDTH = 4.2
#: Widest 2-D panel (inches): a midsagittal plane is much wider than tall, so with equal aspect
#: the panel is made lower rather than wider than a page.
PLANAR_MAX_PANEL_WIDTH = 7.0


def planar_panel_height(height: float, horizontal_span: float, vertical_span: float, planar: bool) -> float:
    """``height``, lowered for a 2-D panel that would otherwise be wider than PLANAR_MAX_PANEL_WIDTH."""
    if not planar:
        return height
    return min(height, PLANAR_MAX_PANEL_WIDTH * vertical_span / horizontal_span)


LABEL_SIZE = 7
#: Where a marker label may sit: offset (points) from the marker and text alignment, in order of
#: preference.
LABEL_CANDIDATES = (
    ((3, 3), "left", "bottom"),
    ((-3, 3), "right", "bottom"),
    ((3, -3), "left", "top"),
    ((-3, -3), "right", "top"),
    ((0, 5), "center", "bottom"),
    ((0, -5), "center", "top"),
    ((5, 0), "left", "center"),
    ((-5, 0), "right", "center"),
)


def label_box(anchor, text: str, fontsize: float, candidate) -> tuple[float, float, float, float]:
    """Approximate box (x0, y0, x1, y1), in points, of a label placed by ``candidate``."""
    (dx, dy), horizontal, vertical = candidate
    width, height = 0.62 * fontsize * len(text), 0.8 * fontsize
    x = anchor[0] + dx - {"left": 0.0, "center": width / 2, "right": width}[horizontal]
    y = anchor[1] + dy - {"bottom": 0.0, "center": height / 2, "top": height}[vertical]
    return x, y, x + width, y + height


def box_overlap(first, second) -> float:
    width = min(first[2], second[2]) - max(first[0], second[0])
    height = min(first[3], second[3]) - max(first[1], second[1])
    return max(width, 0.0) * max(height, 0.0)


def label_placements(anchors: np.ndarray, texts: Sequence[str], fontsize: float, others: np.ndarray):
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
            sum(box_overlap(label_box(anchor, text, fontsize, candidate), box) for box in obstacles)
            for candidate in LABEL_CANDIDATES
        ]
        best = LABEL_CANDIDATES[int(np.argmin(costs))]
        obstacles.append(label_box(anchor, text, fontsize, best))
        placements.append(best)
    return placements
