"""Gaps in marker trajectories: where they are, and filling the short ones by interpolation.

A marker is missing in a frame where any of its coordinates is NaN.  :func:`gap_runs` finds
the runs of missing (or of present) frames, and :func:`fill_gaps` fills the interior gaps
short enough to bridge, never those at either end of a take.  Coordinates have the shape
(n_frames, n_markers, n_dims) with n_dims 2 (midsagittal EMA) or 3; :func:`check_coords`
turns any such array into float64 and refuses other shapes, for every cleaning step.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

#: Interpolation methods of :func:`fill_gaps`.
FILL_METHODS = ("cubic", "pchip")


def check_coords(coords, name="coords"):
    """``coords`` as float64 of shape (n_frames, n_markers, n_dims), n_dims 2 or 3."""
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim != 3 or coords.shape[2] not in (2, 3):
        raise ValueError(f"{name} must have shape (n_frames, n_markers, n_dims) with n_dims 2 or 3, got {coords.shape}")
    return coords


def gap_runs(missing):
    """Runs of True in a 1-D boolean array as (start, stop) pairs, stop exclusive."""
    missing = np.asarray(missing, dtype=bool)
    padded = np.concatenate([[False], missing, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist()))


def fill_gaps(coords, *, max_gap, method="cubic"):
    """Fill interior gaps of at most ``max_gap`` frames by interpolation.

    Each marker's coordinates are interpolated through all its present samples
    and the interpolant is evaluated only in gaps short enough to fill.  Gaps
    touching the first or last frame are never filled (that would be
    extrapolation).

    Methods:

    ``"cubic"`` (default)
        Not-a-knot cubic spline (:class:`scipy.interpolate.CubicSpline`); exact
        for cubic polynomials, smooth (C2), may overshoot near sharp turns.
        Needs at least 4 present samples of the marker.
    ``"pchip"``
        Piecewise cubic Hermite interpolation that preserves monotonicity
        (Fritsch & Carlson 1980, SIAM J. Numer. Anal. 17:238); never overshoots
        the neighbouring samples, only C1.  Needs at least 2 present samples.

    Markers with fewer present samples than the method needs are left as they are.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), n_dims 2 or 3, NaN where missing
    max_gap : int, the longest gap (in frames) to fill; 0 fills nothing
    method : ``"cubic"`` or ``"pchip"``

    Returns
    -------
    filled : ndarray, shape (n_frames, n_markers, n_dims)
    filled_count : ndarray of int, shape (n_markers,), the samples filled per marker
    """
    coords = check_coords(coords)
    if max_gap < 0:
        raise ValueError(f"max_gap must be 0 or more frames, got {max_gap}")
    if method not in FILL_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, FILL_METHODS))}, got {method!r}")
    needed = 4 if method == "cubic" else 2
    filled = coords.copy()
    n_frames, n_markers, _ = coords.shape
    counts = np.zeros(n_markers, dtype=np.int64)
    frames = np.arange(n_frames)
    for m in range(n_markers):
        missing = np.any(np.isnan(coords[:, m, :]), axis=1)
        present = ~missing
        if not missing.any() or present.sum() < needed:
            continue
        fillable = [
            (start, stop)
            for start, stop in gap_runs(missing)
            if stop - start <= max_gap and start > 0 and stop < n_frames
        ]
        if not fillable:
            continue
        if method == "cubic":
            interpolant = CubicSpline(frames[present], coords[present, m, :], axis=0)
        else:
            interpolant = PchipInterpolator(frames[present], coords[present, m, :], axis=0)
        for start, stop in fillable:
            filled[start:stop, m, :] = interpolant(frames[start:stop])
            counts[m] += stop - start
    return filled, counts
