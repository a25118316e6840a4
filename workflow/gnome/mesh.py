"""The face mesh: marker positions, the views they are drawn in, and the triangles over them.

Figure 3, the component animations, the explorer page and the guide designer all draw a model's
markers linked by one triangle mesh, and the other marker figures link neighbouring markers the
same way. This module holds that geometry and nothing that draws, so the HTML pages use it
without loading matplotlib.

Coordinates are in mm in the anatomical frame of :mod:`gnome.axes`: for 3-D data column 0 is
lateral (+ towards the speaker's left), 1 anterior, 2 vertical; 2-D data (midsagittal EMA) have
column 0 anterior and 1 vertical. A *view* is a pair of columns drawn horizontally and
vertically: :data:`FRONTAL` (lateral, vertical, as seen facing the speaker), :data:`PROFILE`
(anterior, vertical, as seen from the speaker's left) and, for 2-D data, :data:`MIDSAGITTAL`.

The triangles of a model's mesh (:func:`model_triangles`) come from ``figures.mesh_triangles``
in the config (triangles by marker names, or a triangle file) when it gives them, and are
otherwise :func:`face_mesh` of the neutral face (every score zero) in the frontal view, or in
the plane of 2-D data. A profile is triangulated in its own plane (:func:`profile_mesh`): the
frontal triangles seen from the side fold over each other, since markers of both sides of the
face fall onto one another there. Triangles are ``int`` arrays of shape (n_triangles, 3)
indexing the model's markers.

The figures of marker positions are drawn in head-centred coordinates: :func:`head_origin`
gives the origin, the centroid of the head reference markers.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
from scipy.spatial import Delaunay, QhullError

from .files import read_triangles

__all__ = [
    "AXIS_LABELS_2D",
    "AXIS_LABELS_3D",
    "FRONTAL",
    "FRONTAL_TITLE",
    "MIDSAGITTAL",
    "MIDSAGITTAL_TITLE",
    "PROFILE",
    "PROFILE_TITLE",
    "as_points",
    "as_triangles",
    "MIDLINE_TOLERANCE_MM",
    "PROFILE_DUPLICATE_MM",
    "face_mesh",
    "head_origin",
    "mesh_edges",
    "mesh_triangles",
    "model_triangles",
    "near_side_markers",
    "neutral_face",
    "profile_mesh",
]

#: The views, as (horizontal column, vertical column): 3-D frontal and profile, 2-D midsagittal.
FRONTAL = (0, 2)
PROFILE = (1, 2)
MIDSAGITTAL = (0, 1)
#: Panel titles of the views.
FRONTAL_TITLE = "frontal"
PROFILE_TITLE = "profile"
MIDSAGITTAL_TITLE = "midsagittal"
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


#: Markers this close to the midline (mm), or 5 % of the lateral extent where that is more, count
#: as on the midline: EMA sensors on the tongue sit a few mm off it.
MIDLINE_TOLERANCE_MM = 5.0
#: Near-side markers closer than this (mm) in the profile plane are one point of the profile mesh.
PROFILE_DUPLICATE_MM = 0.5


def as_points(value, name: str, function: str, *, n_markers: int | None = None, dims: int | tuple[int, ...] = 3):
    """``value`` as a finite float array of shape (n_markers, dims); ``dims`` may list the allowed widths.

    ``name`` and ``function`` say in the error message what was passed where.
    """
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


def as_triangles(triangles, function: str, n_markers: int | None = None) -> np.ndarray:
    """``triangles`` as an int array of shape (n_triangles, 3), its indices checked against ``n_markers``.

    An empty sequence gives shape (0, 3); float arrays of whole numbers are accepted.
    """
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
    triangles = as_triangles(triangles, "mesh_edges")
    if triangles.shape[0] == 0:
        return np.empty((0, 2), dtype=int)
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [0, 2]]])
    edges = np.sort(edges, axis=1)
    return np.unique(edges, axis=0)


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
    points = as_points(points_2d, "points_2d", function, dims=2)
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


def mesh_triangles(markers: Sequence[str], neutral, triangles=None, *, setting: str = "figures.mesh_triangles") -> np.ndarray:
    """The mesh over the markers: a triangle list by marker names, or one made from the neutral face.

    Parameters
    ----------
    markers : sequence of str
        The model's marker names, in column order.
    neutral : array_like, shape (n_markers, 3) or (n_markers, 2)
        Neutral marker positions (mm); without ``triangles`` the mesh is :func:`face_mesh` of
        their frontal (lateral-vertical) view, or of the plane of 2-D data.
    triangles : sequence of [str, str, str], or str or path, optional
        Triangles by marker names, e.g. from config, or a triangle file
        (:func:`gnome.files.read_triangles`); each name must be one of ``markers``.
    setting : str
        What the triangle list is called in error messages.

    Returns
    -------
    triangles : ndarray of int, shape (n_triangles, 3)
        Marker indices into ``markers``.
    """
    markers = [str(name) for name in markers]
    neutral = np.asarray(neutral, dtype=float)
    if neutral.ndim != 2 or neutral.shape != (len(markers), neutral.shape[1]) or neutral.shape[1] not in (2, 3):
        raise ValueError(
            f"mesh_triangles: neutral must have shape ({len(markers)}, 3) or ({len(markers)}, 2), got {neutral.shape}"
        )
    if triangles is None:
        frontal = neutral[:, list(FRONTAL)] if neutral.shape[1] == 3 else neutral
        return face_mesh(frontal)
    if isinstance(triangles, (str, os.PathLike)):
        triangles = read_triangles(triangles, markers=markers)
    if isinstance(triangles, bytes):
        raise ValueError(f"{setting}: must be a list of [marker, marker, marker], got {triangles!r}")
    index = {name: position for position, name in enumerate(markers)}
    result = []
    for number, triangle in enumerate(triangles):
        if isinstance(triangle, (str, bytes)) or len(triangle) != 3:
            raise ValueError(f"{setting}[{number}]: a triangle names 3 markers, got {triangle!r}")
        for name in triangle:
            if str(name) not in index:
                raise ValueError(
                    f"{setting}[{number}]: marker {str(name)!r} is not one of the model's markers "
                    f"(markers are: {', '.join(markers)})"
                )
        if len({str(name) for name in triangle}) != 3:
            raise ValueError(f"{setting}[{number}]: a triangle names 3 different markers, got {list(triangle)}")
        result.append([index[str(name)] for name in triangle])
    return np.array(result, dtype=int).reshape(-1, 3)


def neutral_face(model) -> np.ndarray:
    """The model's neutral face: marker positions with every score zero, shape (n_markers, n_dims).

    ``model`` is a fitted :class:`gnome.Model` (``n_dims_`` from its model file, else 3).
    """
    n_dims = int(getattr(model, "n_dims_", 3))
    if n_dims not in (2, 3) or model.n_vars_ % n_dims:
        raise ValueError(f"neutral_face: the model has {model.n_vars_} columns, not markers of {n_dims} coordinates")
    zeros = np.zeros((1, len(model.directions_)))
    return model.inverse_transform(zeros)[0].reshape(model.n_vars_ // n_dims, n_dims)


def model_triangles(model, triangles=None, *, markers: Sequence[str] | None = None,
                    setting: str = "figures.mesh_triangles") -> np.ndarray:
    """The mesh of a model, the one Figure 3, the animations and the explorer page all draw.

    :func:`mesh_triangles` over the model's markers and :func:`neutral_face`: ``triangles``
    (from config: by marker names, or a triangle file) when given, else :func:`face_mesh` of the
    neutral face's frontal view (the plane of 2-D data).

    Parameters
    ----------
    model : gnome.Model
        Fitted, or loaded from a model file.
    triangles : sequence of [str, str, str], or str or path, optional
        As :func:`mesh_triangles` takes them.
    markers : sequence of str, optional
        Marker names in column order; default the model file's (``model.markers_``).
    setting : str
        What the triangle list is called in error messages.

    Returns
    -------
    triangles : ndarray of int, shape (n_triangles, 3)
    """
    if markers is None:
        markers = getattr(model, "markers_", None)
        if not markers:
            raise ValueError("model_triangles: the model names no markers; pass markers=")
    return mesh_triangles(markers, neutral_face(model), triangles, setting=setting)


def near_side_markers(positions) -> np.ndarray:
    """Markers on the speaker's left or on the midline, those a profile seen from the left shows in front.

    The midline is taken at the median lateral position: symmetric face marker sets have it at the
    middle of their range, while EMA sensors, mostly on the midline with a few on the left, would
    put the middle of the range well to the left of it.

    Parameters
    ----------
    positions : array_like, shape (n_markers, 3)
        Marker positions in mm, column 0 lateral.

    Returns
    -------
    near : ndarray of bool, shape (n_markers,)
    """
    lateral = np.asarray(positions, dtype=float)[:, 0]
    tolerance = max(0.05 * float(np.ptp(lateral)), MIDLINE_TOLERANCE_MM)
    return lateral >= float(np.median(lateral)) - tolerance


def profile_mesh(neutral, **face_mesh_options) -> np.ndarray:
    """Triangles of the profile view: the near side of the face triangulated in the anterior-vertical plane.

    Seen from the speaker's left, the markers of the right side fall onto (or close to) their
    left partners, so triangles made in the frontal view overlap and cross each other there. The
    profile mesh is instead :func:`face_mesh` of the markers a profile shows in front
    (:func:`near_side_markers`: the left side and the midline) in the profile plane, columns
    (anterior, vertical). It is a valid triangulation of that plane at the neutral face: no two
    edges cross and every triangle has positive area. Far-side markers are in no triangle; so is a
    near-side marker within :data:`PROFILE_DUPLICATE_MM` of an earlier one (in marker order) in
    that plane, which would only make slivers.

    Parameters
    ----------
    neutral : array_like, shape (n_markers, 3)
        Neutral marker positions in mm, anatomical columns (lateral, anterior, vertical).
    **face_mesh_options
        ``max_edge_ratio``, ``min_hull_angle_deg`` of :func:`face_mesh`.

    Returns
    -------
    triangles : ndarray of int, shape (n_triangles, 3)
        Indices into the markers of ``neutral``, counter-clockwise in the (anterior, vertical)
        plane; empty when fewer than 3 distinct near-side points remain or they lie on one line.
    """
    neutral = as_points(neutral, "neutral", "profile_mesh", dims=3)
    candidates = np.flatnonzero(near_side_markers(neutral))
    plane = neutral[:, list(PROFILE)]
    kept: list[int] = []
    for index in candidates:
        if all(np.linalg.norm(plane[index] - plane[other]) >= PROFILE_DUPLICATE_MM for other in kept):
            kept.append(int(index))
    if len(kept) < 3:
        return np.empty((0, 3), dtype=int)
    points = plane[kept]
    try:
        Delaunay(points)
    except QhullError:
        return np.empty((0, 3), dtype=int)  # all on one line in the profile plane: markers only
    return np.asarray(kept, dtype=int)[face_mesh(points, **face_mesh_options)]


def head_origin(neutral, markers: Sequence[str] | None = None, reference_markers: Sequence[str] | None = (), *,
                alignment_method: str | None = None,
                setting: str = "alignment.reference_markers") -> tuple[np.ndarray, str]:
    """The origin of head-centred coordinates, and what it is, for the figures of a face.

    The origin is the centroid of the head reference markers in ``neutral``: those markers move
    with the skull, so after head alignment the origin is a fixed point of the head and the axes
    (already anatomical, :mod:`gnome.axes`) read as millimetres from it. Without reference
    markers, or with ``alignment_method`` ``"none"`` (head-corrected data, e.g. EMA), the origin
    is the centroid of every marker of ``neutral``.

    Parameters
    ----------
    neutral : array_like, shape (n_markers, 3) or (n_markers, 2)
        Neutral marker positions in mm.
    markers : sequence of str, optional
        Marker names in the row order of ``neutral``; needed with reference markers.
    reference_markers : sequence of str, or None
        The head reference markers (``alignment.reference_markers``); None or empty: none.
    alignment_method : str, optional
        ``alignment.method``; ``"none"`` ignores the reference markers.
    setting : str
        What the reference markers are called in error messages.

    Returns
    -------
    origin : ndarray, shape (n_dims,)
    description : str
        For a caption or legend, e.g. "centroid of the head reference markers RTMP, LTMP, FHC, NSR".
    """
    function = "head_origin"
    neutral = as_points(neutral, "neutral", function, dims=(2, 3))
    if reference_markers is None:
        reference_markers = ()
    if isinstance(reference_markers, (str, bytes)):
        raise ValueError(f"{function}: {setting} must be a list of marker names, got {reference_markers!r}")
    references = [str(name) for name in reference_markers]
    if alignment_method == "none" or not references:
        reason = "alignment.method none: head-corrected data" if references else "no head reference markers"
        return neutral.mean(axis=0), f"centroid of all markers of the neutral face ({reason})"
    if markers is None:
        raise ValueError(f"{function}: {setting} name markers, so the marker names are needed (pass markers=)")
    markers = [str(name) for name in markers]
    if len(markers) != len(neutral):
        raise ValueError(f"{function}: {len(markers)} marker names for {len(neutral)} rows of neutral")
    missing = [name for name in references if name not in markers]
    if missing:
        raise ValueError(
            f"{function}: {setting}: marker {missing[0]!r} is not one of the model's markers "
            f"(markers are: {', '.join(markers)})"
        )
    rows = [markers.index(name) for name in dict.fromkeys(references)]
    return neutral[rows].mean(axis=0), f"centroid of the head reference markers {', '.join(dict.fromkeys(references))}"
