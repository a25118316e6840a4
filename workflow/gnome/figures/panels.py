"""Panels of marker positions, shared by the marker layout, Figure 3 and the marker error map.

Padded axis ranges, the line segments of a mesh in a view, panel sizes, which markers a profile
seen from the speaker's left shows in front, and where marker labels go so they do not cover
each other. Plain numpy: nothing here draws.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "LABEL_CANDIDATES",
    "LABEL_SIZE",
    "MIDLINE_TOLERANCE_MM",
    "MIN_TITLED_PANEL_WIDTH",
    "PLANAR_MAX_PANEL_WIDTH",
    "PLANAR_MIN_WIDTH",
    "box_overlap",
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


#: Markers this close to the midline (mm), or 5 % of the lateral extent where that is more, count
#: as on the midline: EMA sensors on the tongue sit a few mm off it.
MIDLINE_TOLERANCE_MM = 5.0


def near_side_markers(positions: np.ndarray) -> np.ndarray:
    """Markers on the speaker's left or on the midline, those a profile seen from the left shows in front.

    The midline is taken at the median lateral position: symmetric face marker sets have it at the
    middle of their range, while EMA sensors, mostly on the midline with a few on the left, would
    put the middle of the range well to the left of it.
    """
    lateral = positions[:, 0]
    tolerance = max(0.05 * float(np.ptp(lateral)), MIDLINE_TOLERANCE_MM)
    return lateral >= float(np.median(lateral)) - tolerance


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
