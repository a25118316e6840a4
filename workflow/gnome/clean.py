"""Cleaning of marker trajectories: spikes, gaps, segmentation and the choice of markers and utterances.

The models need every kept marker in every kept frame.  Cleaning a session runs
in this order (:func:`clean_session`):

1. spikes -- samples that jump away from a marker's path and back -- are found
   by :func:`find_spikes` and removed, so they become gaps;
2. short gaps are filled by interpolation (:func:`fill_gaps`);
   optionally, each run of present samples is then low-pass filtered
   (:mod:`gnome.lowpass`), never across a gap left missing;
3. what cannot be filled decides which markers and utterances are kept, by the
   rule in :func:`select_complete`.

A long take can first be cut into utterances with :func:`segment_recording`
(intervals from a table, or from the take's own segments through
:func:`intervals_from_segments`).

Everything here works on 3-D and on 2-D (for instance midsagittal EMA) data:
coordinates of shape (n_frames, n_markers, n_dims) with n_dims 2 or 3.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from .lowpass import DEFAULT_ORDER as DEFAULT_LOWPASS_ORDER
from .lowpass import check_cutoffs, lowpass_filter, lowpass_table, marker_cutoffs

#: Interpolation methods of :func:`fill_gaps`.
FILL_METHODS = ("cubic", "pchip")

#: Methods of :func:`select_complete`.
SELECTION_METHODS = ("auto", "exact", "greedy")

#: Default spike thresholds: this many median absolute deviations above the median.
DEFAULT_MAD_FACTOR = 10.0

#: Floors of the default thresholds: smooth (filtered or noise-free) data
#: have a tiny robust spread, and their real movements would exceed it.
DEFAULT_MIN_SPEED = 100.0  # mm/s
DEFAULT_MIN_ACCELERATION = 10_000.0  # mm/s^2, about 1 g

#: Default longest run of consecutive samples that can form one spike.
DEFAULT_MAX_SPIKE_FRAMES = 3

#: Default node budget of the exact selection (``method="auto"``).
DEFAULT_NODE_BUDGET = 200_000

#: Default fewest frames an utterance must have to be kept: a not-a-knot cubic spline (gap
#: filling) needs 4 samples, and a shorter utterance holds too little movement to model.
DEFAULT_MIN_UTTERANCE_FRAMES = 4

#: A spike's bridge must lower the acceleration at least this many times.
_BRIDGE_CONTRAST = 2.0

#: Tolerance, in frames, when interval times are turned into frame indices.
_FRAME_TOLERANCE = 1e-6


def _check_coords(coords, name="coords"):
    """``coords`` as float64 of shape (n_frames, n_markers, n_dims), n_dims 2 or 3."""
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim != 3 or coords.shape[2] not in (2, 3):
        raise ValueError(f"{name} must have shape (n_frames, n_markers, n_dims) with n_dims 2 or 3, got {coords.shape}")
    return coords


def _check_rate(rate_hz):
    try:
        rate_hz = float(rate_hz)
    except (TypeError, ValueError):
        raise ValueError(f"rate_hz must be a positive number of frames per second, got {rate_hz!r}") from None
    if not np.isfinite(rate_hz) or rate_hz <= 0:
        raise ValueError(f"rate_hz must be a positive number of frames per second, got {rate_hz!r}")
    return rate_hz


def gap_runs(missing):
    """Runs of True in a 1-D boolean array as (start, stop) pairs, stop exclusive."""
    missing = np.asarray(missing, dtype=bool)
    padded = np.concatenate([[False], missing, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist()))


# ----------------------------------------------------------------------------- gaps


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
    coords = _check_coords(coords)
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


# --------------------------------------------------------------------------- spikes


def _steps(coords, rate_hz):
    """Speeds (between adjacent present frames) and accelerations (where both neighbours are present)."""
    speed = np.linalg.norm(np.diff(coords, axis=0), axis=2) * rate_hz
    acceleration = np.linalg.norm(coords[2:] - 2 * coords[1:-1] + coords[:-2], axis=2) * rate_hz**2
    return speed, acceleration


def spike_thresholds(
    coords,
    rate_hz,
    *,
    mad_factor=DEFAULT_MAD_FACTOR,
    min_speed=DEFAULT_MIN_SPEED,
    min_acceleration=DEFAULT_MIN_ACCELERATION,
):
    """Per-marker speed and acceleration thresholds from the data's robust spread.

    For each marker, the speed of every step between adjacent present frames,
    ``|x[i+1] - x[i]| * rate_hz`` (mm/s), and the acceleration at every sample
    whose two neighbours are present, ``|x[i+1] - 2 x[i] + x[i-1]| * rate_hz**2``
    (mm/s^2), are pooled over ``coords``; each threshold is

        max(median + mad_factor * MAD, floor),   MAD = median(|value - median|)

    (the raw MAD, not scaled to a standard deviation), with floors ``min_speed``
    and ``min_acceleration``.  Median and MAD ignore the few spikes themselves,
    and they scale with the marker noise and the frame rate, so the default
    ``mad_factor = 10`` sits far above what noise and smooth articulator
    movements produce: on the simulated speaker at 100 Hz with 0.15 mm noise,
    about 140 mm/s and 23 000 mm/s^2, while a one-frame jump of 20 mm gives
    2000 mm/s and 400 000 mm/s^2.  The floors (100 mm/s, 10 000 mm/s^2, about
    1 g) matter for smooth data only (noise-free or low-pass filtered), whose
    spread is so small that real movements would exceed it.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), or a sequence of such
        arrays with the same markers (pooled, e.g. the utterances of a session)
    rate_hz : float, frames per second
    mad_factor : float > 0
    min_speed : float >= 0, mm/s
    min_acceleration : float >= 0, mm/s^2

    Returns
    -------
    max_speed : ndarray, shape (n_markers,), mm/s (NaN for a marker without two adjacent samples)
    max_acceleration : ndarray, shape (n_markers,), mm/s^2 (NaN without three)
    """
    rate_hz = _check_rate(rate_hz)
    if not (np.isfinite(mad_factor) and mad_factor > 0):
        raise ValueError(f"mad_factor must be a positive number, got {mad_factor!r}")
    for name, value in (("min_speed", min_speed), ("min_acceleration", min_acceleration)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a non-negative number, got {value!r}")
    arrays = [coords] if isinstance(coords, np.ndarray) else list(coords)
    if not arrays:
        raise ValueError("spike_thresholds needs at least one coords array")
    arrays = [_check_coords(array) for array in arrays]
    n_markers = arrays[0].shape[1]
    if any(array.shape[1:] != arrays[0].shape[1:] for array in arrays):
        raise ValueError(
            "every coords array must have the same markers and dimensions, got shapes "
            + ", ".join(str(array.shape) for array in arrays)
        )
    speeds = [[] for _ in range(n_markers)]
    accelerations = [[] for _ in range(n_markers)]
    for array in arrays:
        speed, acceleration = _steps(array, rate_hz)
        for m in range(n_markers):
            speeds[m].append(speed[:, m][np.isfinite(speed[:, m])])
            accelerations[m].append(acceleration[:, m][np.isfinite(acceleration[:, m])])

    def threshold(values, floor):
        values = np.concatenate(values)
        if values.size == 0:
            return np.nan
        median = np.median(values)
        return max(float(median + mad_factor * np.median(np.abs(values - median))), floor)

    return (
        np.array([threshold(values, float(min_speed)) for values in speeds]),
        np.array([threshold(values, float(min_acceleration)) for values in accelerations]),
    )


def _per_marker(name, value, n_markers):
    """A threshold as one non-negative float per marker (None stays None)."""
    if value is None:
        return None
    value = np.asarray(value, dtype=np.float64)
    if value.ndim == 0:
        value = np.full(n_markers, float(value))
    if value.shape != (n_markers,) or np.any(np.isnan(value)) or np.any(value < 0):
        raise ValueError(f"{name} must be a non-negative number or {n_markers} of them (one per marker), got {value}")
    return value


def _run_spikes(points, rate_hz, max_speed, max_acceleration, max_run):
    """Spikes in one run of consecutive present samples, points of shape (n, n_dims).

    See :func:`find_spikes` for the rule.  The scan keeps the last three
    samples kept (``earlier``, ``before``, ``a``) and judges the step from
    ``a`` to the next sample ``j``.
    """
    n = len(points)
    spike = np.zeros(n, dtype=bool)
    if n < 3:
        return spike
    dt = 1.0 / rate_hz
    # A spike needs a step faster than max_speed into or out of it: skip ahead to
    # the steps that can enter a run of up to max_run samples left by a fast step.
    fast = np.flatnonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) * rate_hz > max_speed)
    if fast.size == 0:
        return spike
    fast = np.unique(np.clip(fast[:, None] - np.arange(max_run + 1)[None, :], 0, None))

    def speed(p, q):
        step = points[q] - points[p]
        return np.sqrt(step @ step) / ((q - p) * dt)

    def acceleration(p, q, r):
        # At sample q, from the velocities p -> q and q -> r (unequal spacing allowed).
        change = (points[r] - points[q]) / ((r - q) * dt) - (points[q] - points[p]) / ((q - p) * dt)
        return np.sqrt(change @ change) / ((r - p) * dt / 2)

    earlier, before, a = None, None, 0
    flagged_any = False
    j = 1
    while j < n:
        if a == j - 1:
            following = fast[np.searchsorted(fast, a) :]
            if following.size == 0:
                break
            k = int(following[0])
            if k > a:
                # Steps a .. k - 1 are slow, so plausible: keep their samples.
                earlier = k - 2 if k - 2 >= a else before
                before, a = k - 1, k
                j = k + 1
                continue
        # The step a -> j may leave the kept path when the velocity changes
        # sharply at a (at j for the first sample of the run).
        entry_fast = speed(a, j) > max_speed
        if before is not None:
            entry = acceleration(before, a, j)
        else:
            # Measured at j, past the step: only a fast step counts as leaving.
            entry = acceleration(a, j, j + 1) if entry_fast and j + 1 < n else 0.0
        if not entry > max_acceleration:
            earlier, before, a = before, a, j
            j += 1
            continue
        # Find the shortest run j..e left by an implausible step (sharp change of
        # velocity at e + 1, where the path resumes) whose removal leaves a
        # plausible bridge a -> e + 1, with an acceleration at least
        # _BRIDGE_CONTRAST times smaller than those of the jumps (a smooth path
        # shows no such contrast, whatever its speed).
        end = None
        for e in range(j, min(j + max_run, n - 1)):
            if e + 2 < n:
                leave = acceleration(e, e + 1, e + 2)
                leaves = leave > max_acceleration and (entry_fast or speed(e, e + 1) > max_speed)
                bridge = acceleration(a, e + 1, e + 2)
                if before is not None:
                    bridge = max(bridge, acceleration(before, a, e + 1))
                jump = min(entry, leave)
            else:
                # The step lands on the run's last sample, whose far side is
                # unknown: it must be fast itself.
                leaves = speed(e, e + 1) > max_speed
                bridge = acceleration(before, a, e + 1) if before is not None else 0.0
                jump = entry
            if not leaves:
                continue
            plausible = speed(a, e + 1) <= max_speed or bridge <= max_acceleration
            if plausible and bridge * _BRIDGE_CONTRAST <= jump:
                end = e
                break
        if end is not None:
            spike[j : end + 1] = True
            flagged_any = True
            earlier, before, a = before, a, end + 1
            j = end + 2
            continue
        # A short piece at either end of the run, cut off from the longer rest by
        # an implausible step, with the rest smooth next to the cut.
        if entry_fast and not flagged_any and a + 1 <= max_run and n - j > a + 1 and j + 2 < n:
            cut, rest = acceleration(a, j, j + 1), acceleration(j, j + 1, j + 2)
            if cut > max_acceleration and rest <= max_acceleration and rest * _BRIDGE_CONTRAST <= cut:
                spike[:j] = True
                flagged_any = True
                earlier, before, a = None, None, j
                j += 1
                continue
        if entry_fast and n - j <= max_run and n - j < j and earlier is not None:
            cut, rest = entry, acceleration(earlier, before, a)
            if rest <= max_acceleration and rest * _BRIDGE_CONTRAST <= cut:
                spike[j:] = True
                break
        earlier, before, a = before, a, j
        j += 1
    return spike


def find_spikes(
    coords,
    rate_hz,
    *,
    max_speed=None,
    max_acceleration=None,
    mad_factor=DEFAULT_MAD_FACTOR,
    max_spike_frames=DEFAULT_MAX_SPIKE_FRAMES,
):
    """Samples that jump away from a marker's path and back: spikes.

    Speeds are ``|x[q] - x[p]| / (t[q] - t[p])``; the acceleration at a sample
    q between samples p and r is the change of velocity from p -> q to q -> r
    divided by ``(t[r] - t[p]) / 2`` (second differences with the actual
    spacing).  Each run of consecutive present samples of a marker is scanned
    from its start; a run of at most ``max_spike_frames`` samples j..e, with a
    the sample kept before it, is a spike when

    1. the path breaks at both ends: the accelerations at a (path -> step a -> j)
       and at e + 1 (step e -> e + 1 -> path) both exceed ``max_acceleration``;
    2. the step in or the step out is faster than ``max_speed``;
    3. the bridge a -> e + 1 is plausible (not faster than ``max_speed``, or
       with accelerations at its ends within ``max_acceleration``), and its
       accelerations are at most half of the smaller break.

    Speed alone cannot tell a fast movement from a jump, and acceleration alone
    cannot tell a burst of noise from one: a break in the path on both sides,
    with a smooth bridge once the samples between are taken out, is what a
    spike looks like, and the contrast of condition 3 keeps smooth movements,
    however fast and however noise-free.  A jaw opening at 200 mm/s (its
    accelerations stay at the noise level) is kept; a one-frame jump of 20 mm
    at 100 Hz is removed.  On the simulated speaker (100 Hz, 0.15 mm noise,
    default thresholds) every injected spike of 1 to 3 frames and 5 to 20 mm
    is found, with no false positives.

    At the ends of a run (next to a gap or the recording's edge), where one
    side of the path is missing: a step back onto the run's last sample must
    be faster than ``max_speed`` itself; and a piece of at most
    ``max_spike_frames`` samples at the start or end, cut off from the longer
    rest by a fast step with a break above ``max_acceleration`` while the rest
    next to the cut stays within it (and at most half the break), is a spike.
    A jump that does not come back (a marker swap) is not a spike and is left
    alone.  Samples after a removed spike are judged against the samples kept.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), n_dims 2 or 3, NaN where missing
    rate_hz : float, frames per second
    max_speed : float (mm/s), ndarray of shape (n_markers,), or None
        None: per marker, the larger of median + ``mad_factor`` x MAD of its
        speeds and 100 mm/s (:func:`spike_thresholds`); ``np.inf`` finds nothing.
    max_acceleration : float (mm/s^2), ndarray of shape (n_markers,), or None
        None: per marker, the larger of median + ``mad_factor`` x MAD of its
        accelerations and 10 000 mm/s^2.
    mad_factor : float > 0, used only for thresholds left at None
    max_spike_frames : int >= 1, the longest run of samples that can be one spike

    Returns
    -------
    spikes : ndarray of bool, shape (n_frames, n_markers)
    """
    coords = _check_coords(coords)
    rate_hz = _check_rate(rate_hz)
    n_frames, n_markers, _ = coords.shape
    if int(max_spike_frames) != max_spike_frames or max_spike_frames < 1:
        raise ValueError(f"max_spike_frames must be a whole number of frames, 1 or more, got {max_spike_frames!r}")
    thresholds = {
        "max_speed": _per_marker("max_speed", max_speed, n_markers),
        "max_acceleration": _per_marker("max_acceleration", max_acceleration, n_markers),
    }
    if max_speed is None or max_acceleration is None:
        default_speed, default_acceleration = spike_thresholds(coords, rate_hz, mad_factor=mad_factor)
        if max_speed is None:
            thresholds["max_speed"] = default_speed
        if max_acceleration is None:
            thresholds["max_acceleration"] = default_acceleration
    spikes = np.zeros((n_frames, n_markers), dtype=bool)
    missing = np.any(np.isnan(coords), axis=2)
    for m in range(n_markers):
        speed_limit = thresholds["max_speed"][m]
        acceleration_limit = thresholds["max_acceleration"][m]
        if not (np.isfinite(speed_limit) and np.isfinite(acceleration_limit)):
            continue
        for start, stop in gap_runs(~missing[:, m]):
            spikes[start:stop, m] = _run_spikes(
                coords[start:stop, m, :], rate_hz, speed_limit, acceleration_limit, int(max_spike_frames)
            )
    return spikes


# ------------------------------------------------------------------------ selection


@dataclass
class Selection:
    """The markers and utterances kept, the reasons for what was dropped, and how they were chosen.

    markers, utterances : kept, in the order given
    dropped_markers, dropped_utterances : name -> reason
    data_kept : kept markers x frames of the kept utterances
    method : ``"branch-and-bound"`` (exact search, completed), ``"branch-and-bound
        (node budget reached)"`` (stopped early: the best set found, at least as
        good as the greedy's) or ``"greedy"``
    optimal : whether ``data_kept`` is proven to be the most data any allowed choice keeps
    upper_bound : a proven upper bound of the data any allowed choice keeps
        (equal to ``data_kept`` when optimal)
    nodes : nodes of the exact search visited (0 for the greedy)
    """

    markers: list[str]
    utterances: list[str]
    dropped_markers: dict[str, str] = field(default_factory=dict)
    dropped_utterances: dict[str, str] = field(default_factory=dict)
    data_kept: int = 0
    method: str = "greedy"
    optimal: bool = False
    upper_bound: int = 0
    nodes: int = 0

    def table(self, markers, utterances):
        """One row per marker and utterance: kind, name, kept, reason (empty when kept)."""
        import pandas as pd

        rows = [
            {"kind": "marker", "name": m, "kept": m in self.markers, "reason": self.dropped_markers.get(m, "")}
            for m in markers
        ]
        rows += [
            {"kind": "utterance", "name": u, "kept": u in self.utterances, "reason": self.dropped_utterances.get(u, "")}
            for u in utterances
        ]
        return pd.DataFrame(rows, columns=["kind", "name", "kept", "reason"])


def _data_for(complete, frames, mask):
    rows = complete[:, mask].all(axis=1)
    return int(mask.sum()) * int(frames[rows].sum())


def _greedy(complete, frames, allowed, forced):
    """Greedy backward elimination from ``allowed``; returns (mask, data, [(data, dropped index)] steps)."""
    active = allowed.copy()
    steps = [(active.copy(), _data_for(complete, frames, active), None)]
    while True:
        candidates = np.flatnonzero(active & ~forced)
        if candidates.size == 0 or active.sum() <= 1:
            break
        best = None
        for m in candidates:
            trial = active.copy()
            trial[m] = False
            key = (_data_for(complete, frames, trial), -int(complete[:, m].sum()), m)
            if best is None or key > best[0]:
                best = (key, m)
        active[best[1]] = False
        steps.append((active.copy(), best[0][0], int(best[1])))
    best_index = max(range(len(steps)), key=lambda i: (steps[i][1], int(steps[i][0].sum())))
    mask, data, _ = steps[best_index]
    return mask, data, [(step_data, dropped) for _, step_data, dropped in steps[1 : best_index + 1]]


def _bound(n_in, rows_frames, sub, f):
    """Upper bound of the data of any completion, with at least one more marker, of a search node.

    ``n_in`` markers are in; ``sub`` (available rows x undecided markers) says
    which undecided markers are complete in each row, and ``f`` the frames each
    undecided marker keeps.  Marker side: adding s markers keeps at most the
    s-th largest f frames.  Row side: a row can be kept with c markers only if
    n_in plus its complete undecided markers reach c.
    """
    if f.size == 0:
        return 0
    sizes = n_in + np.arange(1, f.size + 1)
    marker_bound = int(np.max(sizes * np.sort(f)[::-1]))
    extra = sub.sum(axis=1)
    exactly = np.bincount(extra, weights=rows_frames, minlength=f.size + 1)
    at_least = np.cumsum(exactly[::-1])[::-1]
    row_bound = int(np.max(sizes * at_least[1:]))
    return min(marker_bound, row_bound)


def _root_bound(complete, frames, allowed, forced):
    """Upper bound of the data of every allowed marker set (the bound of the search's root)."""
    rows = complete[:, forced].all(axis=1)
    undecided = np.flatnonzero(allowed & ~forced)
    sub = complete[rows][:, undecided]
    forced_data = int(forced.sum()) * int(frames[rows].sum())
    return max(forced_data, _bound(int(forced.sum()), frames[rows], sub, frames[rows] @ sub))


class _BudgetReached(Exception):
    pass


def _branch_and_bound(complete, frames, allowed, forced, incumbent_mask, incumbent_data, node_budget):
    """Exact search over marker subsets from an incumbent; returns (mask, data, completed, nodes)."""
    best = {"mask": incumbent_mask.copy(), "data": incumbent_data}
    nodes = 0

    def visit(included, rows, undecided):
        nonlocal nodes
        nodes += 1
        if node_budget is not None and nodes > node_budget:
            raise _BudgetReached
        rows_frames = frames[rows]
        available = int(rows_frames.sum())
        if available == 0:
            return
        sub = complete[rows][:, undecided]
        f = rows_frames @ sub
        # A marker complete in every available row costs nothing: always take it.
        free = f == available
        if free.any():
            included = included.copy()
            included[undecided[free]] = True
            undecided, sub, f = undecided[~free], sub[:, ~free], f[~free]
        n_in = int(included.sum())
        data = n_in * available
        if data > best["data"]:
            best["mask"], best["data"] = included.copy(), data
        if undecided.size == 0 or _bound(n_in, rows_frames, sub, f) <= best["data"]:
            return
        # Branch on the undecided marker that keeps the most frames: in first, then out.
        pick = int(np.argmax(f))
        marker = undecided[pick]
        rest = np.delete(undecided, pick)
        with_marker = included.copy()
        with_marker[marker] = True
        visit(with_marker, rows & complete[:, marker], rest)
        visit(included, rows, rest)

    try:
        visit(forced.copy(), complete[:, forced].all(axis=1), np.flatnonzero(allowed & ~forced))
        completed = True
    except _BudgetReached:
        completed = False
        nodes = node_budget
    return best["mask"], best["data"], completed, nodes


def _check_names(argument, names, known, kind):
    names = list(dict.fromkeys(names))
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"{argument}: {kind} {unknown} are not in the recordings ({kind}s are: {', '.join(known)})")
    return names


def select_complete(
    complete,
    frames,
    markers,
    utterances,
    *,
    keep_markers=(),
    drop_markers=(),
    keep_utterances=(),
    drop_utterances=(),
    min_utterance_frames=1,
    method="auto",
    node_budget=DEFAULT_NODE_BUDGET,
):
    """Choose markers and utterances so that every kept marker is complete in every kept utterance.

    The data kept is (number of kept markers) x (frames of the kept
    utterances).  Given the markers, the kept utterances are all those in which
    every kept marker is complete, so the choice is one of markers, and the
    best choice is the marker set (holding ``keep_markers``, none of
    ``drop_markers``) that keeps the most data.  Utterances in
    ``keep_utterances`` are always kept: markers incomplete in one of them are
    not candidates.  Utterances in ``drop_utterances``, and those with fewer than
    ``min_utterance_frames`` frames, are left out first.

    Methods:

    ``"greedy"``
        Backward elimination: start from all candidate markers; drop the one
        whose removal keeps the most data (ties: the marker complete in the
        fewest utterances, then the later marker in ``markers``); repeat until
        only forced markers (or one marker) remain; return the best set seen
        (ties: the one with more markers).  Not guaranteed optimal (the problem
        is a maximum edge biclique, NP-hard); it is reported optimal only when
        it reaches the upper bound below.
    ``"exact"``
        Depth-first branch and bound over the candidate markers, started from
        the greedy's result and replacing it only by a set keeping strictly
        more data.  At each node (markers in, markers out, markers undecided)
        the rows are the utterances complete in all markers in; undecided
        markers complete in all of them are taken at once (they cost nothing),
        and the node is pruned when an upper bound of every completion does
        not exceed the best data found: the smaller of (markers in + s) x (s-th
        largest frames an undecided marker keeps), maximised over s, and
        (size c) x (frames of the rows that can hold c markers), maximised over
        c.  A completed search proves the result optimal.
    ``"auto"`` (default)
        ``"exact"`` within ``node_budget`` nodes; when the budget is reached,
        the best set found (never worse than the greedy's) is returned with
        ``optimal=False``.  On the simulated speaker (30 markers, 4 forced,
        100 utterances) the search completes in about 18 000 nodes and proves
        the greedy's choice optimal; the default budget of 200 000 nodes takes
        a few seconds.

    Guarantee: every kept marker is complete in every kept utterance (by
    construction), the kept utterances are all allowed utterances in which the
    kept markers are complete, and when ``Selection.optimal`` is True no marker
    set allowed by the configuration keeps more data.

    Parameters
    ----------
    complete : ndarray of bool, shape (n_utterances, n_markers)
        Whether each marker is present in every frame of each utterance.
    frames : ndarray of int, shape (n_utterances,), frames per utterance
    markers, utterances : sequences of names for the columns and rows
    keep_markers : markers that must be kept (the head reference markers)
    drop_markers : markers that must not be kept
    keep_utterances : utterances that must be kept
    drop_utterances : utterances that must not be kept
    min_utterance_frames : int, fewest frames an utterance must have to be kept
    method : ``"auto"``, ``"exact"`` or ``"greedy"``
    node_budget : int, nodes the ``"auto"`` search may visit

    Returns
    -------
    Selection
    """
    complete = np.asarray(complete, dtype=bool)
    frames = np.asarray(frames, dtype=np.int64)
    markers = list(markers)
    utterances = list(utterances)
    if complete.shape != (len(utterances), len(markers)):
        raise ValueError(
            f"complete must have shape (n_utterances, n_markers) = ({len(utterances)}, {len(markers)}), "
            f"got {complete.shape}"
        )
    if frames.shape != (len(utterances),):
        raise ValueError(f"frames must have shape ({len(utterances)},), one count per utterance, got {frames.shape}")
    if method not in SELECTION_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, SELECTION_METHODS))}, got {method!r}")
    if (
        isinstance(min_utterance_frames, bool)
        or not isinstance(min_utterance_frames, (int, np.integer))
        or min_utterance_frames < 1
    ):
        raise ValueError(f"min_utterance_frames must be a whole number of frames, 1 or more, got {min_utterance_frames!r}")
    if method == "auto" and (int(node_budget) != node_budget or node_budget < 1):
        raise ValueError(f"node_budget must be a whole number of nodes, 1 or more, got {node_budget!r}")
    unknown = [m for m in keep_markers if m not in markers]
    if unknown:
        raise ValueError(f"markers to keep {unknown} are not in the recordings (markers are: {', '.join(markers)})")
    drop_markers = _check_names("drop_markers", drop_markers, markers, "marker")
    keep_utterances = _check_names("keep_utterances", keep_utterances, utterances, "utterance")
    drop_utterances = _check_names("drop_utterances", drop_utterances, utterances, "utterance")
    both = [m for m in drop_markers if m in keep_markers]
    if both:
        raise ValueError(f"markers {both} are both to keep (keep_markers) and to drop (drop_markers)")
    both = [u for u in drop_utterances if u in keep_utterances]
    if both:
        raise ValueError(f"utterances {both} are both to keep (keep_utterances) and to drop (drop_utterances)")
    short = frames < min_utterance_frames
    too_short = [
        f"{u} ({n} frame{'s' if n != 1 else ''})" for u, n, s in zip(utterances, frames, short) if s and u in keep_utterances
    ]
    if too_short:
        raise ValueError(
            f"utterances {', '.join(too_short)} must be kept (keep_utterances) but are shorter than the "
            f"minimum of {min_utterance_frames} frames (min_utterance_frames)"
        )

    forced = np.array([m in keep_markers for m in markers], dtype=bool)
    allowed = np.array([m not in drop_markers for m in markers], dtype=bool)
    row_allowed = np.array([u not in drop_utterances for u in utterances], dtype=bool) & ~short
    dropped_markers = {m: "dropped by configuration (drop_markers)" for m in drop_markers}
    for index, name in enumerate(markers):
        blocked = [u for u, row in zip(utterances, complete) if u in keep_utterances and not row[index]]
        if not blocked:
            continue
        if forced[index]:
            raise ValueError(
                f"marker {name!r} must be kept (keep_markers) but is incomplete in utterance(s) "
                f"{', '.join(blocked)}, which must be kept too (keep_utterances)"
            )
        if allowed[index]:
            allowed[index] = False
            dropped_markers[name] = f"incomplete in {', '.join(blocked)}, which must be kept (keep_utterances)"
    # Dropped utterances are rows no marker is complete in.
    search = complete & row_allowed[:, None]

    greedy_mask, greedy_data, greedy_steps = _greedy(search, frames, allowed, forced)
    bound = _root_bound(search, frames, allowed, forced)
    if method == "greedy":
        mask, data, nodes = greedy_mask, greedy_data, 0
        optimal = data >= bound
        label = "greedy"
    else:
        budget = None if method == "exact" else int(node_budget)
        mask, data, completed, nodes = _branch_and_bound(
            search, frames, allowed, forced, greedy_mask, greedy_data, budget
        )
        optimal = completed or data >= bound
        if completed:
            bound = data
        label = "branch-and-bound" if completed else "branch-and-bound (node budget reached)"

    rows = search[:, mask].all(axis=1) & row_allowed
    if not mask.any():
        rows = row_allowed.copy()
    kept_markers = [m for m, keep in zip(markers, mask) if keep]
    kept_utterances = [u for u, keep in zip(utterances, rows) if keep]
    n_candidate_rows = int(row_allowed.sum())
    if method == "greedy":
        for step, (step_data, dropped) in enumerate(greedy_steps, start=1):
            n_incomplete = int((~search[row_allowed, dropped]).sum())
            dropped_markers.setdefault(
                markers[dropped],
                f"incomplete in {n_incomplete} of {n_candidate_rows} utterances; dropped at step {step}, "
                f"after which {step_data} marker-frames are complete",
            )
    for index in np.flatnonzero(allowed & ~mask):
        trial = mask.copy()
        trial[index] = True
        n_incomplete = int((~search[row_allowed, index]).sum())
        dropped_markers.setdefault(
            markers[index],
            f"incomplete in {n_incomplete} of {n_candidate_rows} utterances; keeping it would leave "
            f"{_data_for(search, frames, trial)} marker-frames complete instead of {data}",
        )
    dropped_utterances = {}
    for u, keep, row, permitted, n_frames in zip(utterances, rows, complete, row_allowed, frames):
        if u in drop_utterances:
            dropped_utterances[u] = "dropped by configuration (drop_utterances)"
        elif not permitted:
            dropped_utterances[u] = (
                f"{n_frames} frame{'s' if n_frames != 1 else ''}, shorter than the minimum of "
                f"{min_utterance_frames} frames (min_utterance_frames)"
            )
        elif not keep:
            gaps = [m for m, ok, kept in zip(markers, row, mask) if kept and not ok]
            dropped_utterances[u] = "unfilled gaps in " + ", ".join(gaps)
    return Selection(
        kept_markers,
        kept_utterances,
        {m: dropped_markers[m] for m in markers if m in dropped_markers},
        dropped_utterances,
        data,
        method=label,
        optimal=bool(optimal),
        upper_bound=int(max(bound, data)),
        nodes=int(nodes),
    )


# ---------------------------------------------------------------------- segmentation


def intervals_from_segments(recording, tier, labels=None):
    """The intervals of one tier of a recording's segments, as a table for :func:`segment_recording`.

    Parameters
    ----------
    recording : gnome.io.Recording, with ``segments`` (a list of objects with
        ``label``, ``start_s``, ``end_s`` and ``tier``; times in seconds from the
        first frame)
    tier : str, the tier whose segments become utterances
    labels : iterable of str, optional; keep only segments with these labels

    Returns
    -------
    DataFrame with columns utterance, start_s, end_s, in time order.  An
    utterance is named by its segment's label; a label that occurs more than
    once is numbered in time order (``aba_1``, ``aba_2``, ...).
    """
    segments = list(getattr(recording, "segments", None) or [])
    where = f"recording {recording.source!r}" if getattr(recording, "source", None) else "recording"
    return segment_intervals(segments, tier, labels, where=where)


def segment_intervals(segments, tier, labels=None, *, where="recording"):
    """The intervals of one tier of a list of segments (as :func:`intervals_from_segments`).

    segments : objects with ``label``, ``start_s``, ``end_s`` and ``tier`` (such as
        gnome.io.Segment, from a recording or a TextGrid); where : how messages name
        their source.
    """
    import pandas as pd

    tiers = sorted({str(segment.tier) for segment in segments})
    chosen = [segment for segment in segments if str(segment.tier) == tier]
    if not chosen:
        raise ValueError(f"{where}: no segments in tier {tier!r} (tiers are: {', '.join(tiers) or 'none'})")
    if labels is not None:
        labels = [str(label) for label in labels]
        chosen = [segment for segment in chosen if str(segment.label) in labels]
        if not chosen:
            raise ValueError(f"{where}: no segment of tier {tier!r} has one of the labels {labels}")
    chosen.sort(key=lambda segment: (float(segment.start_s), float(segment.end_s)))
    counts = Counter(str(segment.label) for segment in chosen)
    seen = Counter()
    names = []
    for segment in chosen:
        label = str(segment.label)
        seen[label] += 1
        names.append(f"{label}_{seen[label]}" if counts[label] > 1 else label)
    repeated = sorted(name for name, count in Counter(names).items() if count > 1)
    if repeated:
        raise ValueError(f"{where}: numbering repeated labels of tier {tier!r} gives names used twice: {repeated}")
    return pd.DataFrame(
        {
            "utterance": names,
            "start_s": [float(segment.start_s) for segment in chosen],
            "end_s": [float(segment.end_s) for segment in chosen],
        }
    )


def segment_recording(recording, intervals, *, allow_overlap=False):
    """Cut a long recording into utterances.

    Frame i of the recording is at time i / rate_hz seconds; an interval
    [start_s, end_s) holds the frames whose times t satisfy start_s <= t <
    end_s (to a tolerance of 1e-6 frames).  The recording lasts n_frames /
    rate_hz seconds.

    Parameters
    ----------
    recording : gnome.io.Recording
    intervals : DataFrame with columns utterance, start_s, end_s (as from
        :func:`intervals_from_segments`), or a sequence of (utterance, start_s, end_s)
    allow_overlap : bool, whether intervals may share frames (default: refused,
        since shared frames would count twice in the models)

    Returns
    -------
    dict of utterance name -> Recording (same markers and rate), in interval order

    Raises
    ------
    ValueError
        Naming the interval, when it is empty or reversed, reaches outside the
        recording, holds no frame, repeats a name, or overlaps another.
    """
    import pandas as pd

    from .io import Recording

    if isinstance(intervals, pd.DataFrame):
        missing = [c for c in ("utterance", "start_s", "end_s") if c not in intervals.columns]
        if missing:
            raise ValueError(
                f"intervals must have columns utterance, start_s, end_s; missing {missing} "
                f"(columns are: {', '.join(map(str, intervals.columns))})"
            )
        rows = list(zip(intervals["utterance"], intervals["start_s"], intervals["end_s"]))
    else:
        rows = [tuple(row) for row in intervals]
        if any(len(row) != 3 for row in rows):
            raise ValueError("intervals must be (utterance, start_s, end_s) triples")
    source = recording.source or "recording"
    rate_hz = float(recording.rate_hz)
    n_frames = recording.coords.shape[0]
    duration = n_frames / rate_hz
    spans = []
    for number, (name, start_s, end_s) in enumerate(rows):
        name = str(name)
        label = f"interval {number} ({name!r}, {float(start_s):g}-{float(end_s):g} s)"
        if name == "":
            raise ValueError(f"{source}: {label} has an empty utterance name")
        if not (np.isfinite(start_s) and np.isfinite(end_s)) or end_s <= start_s:
            raise ValueError(f"{source}: {label} must end after it starts")
        if start_s < -_FRAME_TOLERANCE / rate_hz or end_s > duration + _FRAME_TOLERANCE / rate_hz:
            raise ValueError(f"{source}: {label} reaches outside the recording (0-{duration:g} s)")
        first = max(0, int(np.ceil(start_s * rate_hz - _FRAME_TOLERANCE)))
        stop = min(n_frames, int(np.ceil(end_s * rate_hz - _FRAME_TOLERANCE)))
        if stop <= first:
            raise ValueError(f"{source}: {label} holds no frame at {rate_hz:g} Hz")
        spans.append((name, first, stop, label))
    first_of = {}
    for name, _, _, label in spans:
        if name in first_of:
            raise ValueError(f"{source}: {label} has the same name as {first_of[name]}")
        first_of[name] = label
    if not allow_overlap:
        ordered = sorted(spans, key=lambda span: (span[1], span[2]))
        for earlier, later in pairwise(ordered):
            if later[1] < earlier[2]:
                raise ValueError(f"{source}: {later[3]} overlaps {earlier[3]}")
    return {
        name: Recording(
            recording.coords[first:stop].copy(),
            list(recording.markers),
            rate_hz,
            source=f"{source} [{name}: frames {first}-{stop - 1}]",
        )
        for name, first, stop, _ in spans
    }


# --------------------------------------------------------------------------- session


@dataclass
class CleanSession:
    """Cleaned frames of the kept markers and utterances, with the tables behind the choice.

    coords : ndarray, shape (n_frames, n_markers, n_dims), every value finite
    markers : kept markers, in recording order
    utterance, frame : ndarray, shape (n_frames,), utterance name and 0-based frame index
    availability : DataFrame (utterance x marker), share of frames present after filling
    filled : DataFrame (utterance x marker), samples filled by interpolation
    selection : Selection
    rate_hz : float
    spikes : DataFrame (utterance x marker), samples removed as spikes (they
        became gaps: those filled are counted in ``filled`` too)
    spike_thresholds : DataFrame (marker x max_speed_mm_s, max_acceleration_mm_s2),
        the thresholds used (NaN where spikes were not searched for)
    lowpass : DataFrame (marker x cutoff_hz, order, segments_filtered,
        segments_unfiltered, samples_unfiltered), the low-pass filtering
        (:func:`gnome.lowpass.lowpass_table`; cutoff_hz NaN where not filtered)
    """

    coords: np.ndarray
    markers: list[str]
    utterance: np.ndarray
    frame: np.ndarray
    availability: object
    filled: object
    selection: Selection
    rate_hz: float
    spikes: object = None
    spike_thresholds: object = None
    lowpass: object = None


def clean_session(
    recordings,
    *,
    max_gap,
    reference_markers=(),
    keep_markers=(),
    drop_markers=(),
    keep_utterances=(),
    drop_utterances=(),
    min_utterance_frames=DEFAULT_MIN_UTTERANCE_FRAMES,
    fill_method="cubic",
    remove_spikes=True,
    max_speed=None,
    max_acceleration=None,
    mad_factor=DEFAULT_MAD_FACTOR,
    max_spike_frames=DEFAULT_MAX_SPIKE_FRAMES,
    selection_method="auto",
    node_budget=DEFAULT_NODE_BUDGET,
    lowpass_hz=None,
    lowpass_order=DEFAULT_LOWPASS_ORDER,
):
    """Remove spikes, fill short gaps in every utterance and keep the complete markers and utterances.

    Parameters
    ----------
    recordings : dict of utterance name -> gnome.io.Recording, one session
        (all with the same markers, dimensions and frame rate)
    max_gap : int, longest gap in frames filled by interpolation
    reference_markers : the head reference markers, always kept (forced in like ``keep_markers``)
    keep_markers, drop_markers : markers forced in or out
    keep_utterances, drop_utterances : utterances forced in or out
    min_utterance_frames : int, fewest frames an utterance must have to be kept (default
        :data:`DEFAULT_MIN_UTTERANCE_FRAMES`); shorter ones are dropped, with the reason in the
        selection
    fill_method : ``"cubic"`` (not-a-knot spline) or ``"pchip"``, see :func:`fill_gaps`
    remove_spikes : bool, whether to remove spikes (:func:`find_spikes`) before filling
    max_speed, max_acceleration : spike thresholds in mm/s and mm/s^2; None:
        per marker, median + ``mad_factor`` x MAD pooled over the session's
        utterances (:func:`spike_thresholds`)
    mad_factor, max_spike_frames : see :func:`find_spikes`
    selection_method, node_budget : see :func:`select_complete`
    lowpass_hz : None (no filtering), a cutoff in Hz, or a mapping of marker ->
        cutoff (``"default"`` for the rest; None leaves a marker unfiltered), as
        config ``cleaning.lowpass_hz``; after gap filling, each run of present
        samples is filtered by :func:`gnome.lowpass.lowpass_filter`
    lowpass_order : order of the Butterworth filter (applied forwards and backwards)
    """
    import pandas as pd

    if not recordings:
        raise ValueError("no recordings to clean")
    names = list(recordings)
    first = recordings[names[0]]
    markers = list(first.markers)
    n_dims = np.shape(first.coords)[2] if np.ndim(first.coords) == 3 else None
    for name in names[1:]:
        recording = recordings[name]
        if list(recording.markers) != markers:
            extra = sorted(set(recording.markers) - set(markers))
            absent = sorted(set(markers) - set(recording.markers))
            raise ValueError(
                f"{recording.source or name}: its markers differ from those of {first.source or names[0]} "
                f"(extra: {extra or 'none'}, absent: {absent or 'none'}, or a different order)"
            )
        if not np.isclose(recording.rate_hz, first.rate_hz, rtol=1e-6, atol=0):
            raise ValueError(
                f"{recording.source or name}: frame rate {recording.rate_hz} Hz differs from "
                f"{first.rate_hz} Hz in {first.source or names[0]}"
            )
        if np.shape(recording.coords)[2:] != (n_dims,):
            raise ValueError(
                f"{recording.source or name}: {np.shape(recording.coords)[2:]} coordinates per marker, "
                f"{first.source or names[0]} has {n_dims}"
            )
    reference_markers = list(dict.fromkeys(reference_markers))
    absent = [m for m in reference_markers if m not in markers]
    if absent:
        raise ValueError(
            f"head reference markers {absent} are not in the recordings (markers are: {', '.join(markers)})"
        )
    both = [m for m in reference_markers if m in drop_markers]
    if both:
        raise ValueError(f"head reference markers {both} are always kept, but are also to drop (drop_markers)")
    forced_markers = list(dict.fromkeys([*reference_markers, *keep_markers]))
    if fill_method not in FILL_METHODS:
        raise ValueError(f"fill_method must be one of {', '.join(map(repr, FILL_METHODS))}, got {fill_method!r}")
    if selection_method not in SELECTION_METHODS:
        raise ValueError(
            f"selection_method must be one of {', '.join(map(repr, SELECTION_METHODS))}, got {selection_method!r}"
        )
    cutoffs = marker_cutoffs(lowpass_hz, markers)
    nyquist_problems = check_cutoffs(cutoffs, markers, first.rate_hz, where=f" ({first.source or names[0]})")
    if nyquist_problems:
        raise ValueError("\n".join(nyquist_problems))
    raw = {name: _check_coords(recordings[name].coords, f"{recordings[name].source or name}: coords") for name in names}
    spike_counts = np.zeros((len(names), len(markers)), dtype=np.int64)
    speed_limits = np.full(len(markers), np.nan)
    acceleration_limits = np.full(len(markers), np.nan)
    if remove_spikes:
        speed_limits = _per_marker("max_speed", max_speed, len(markers))
        acceleration_limits = _per_marker("max_acceleration", max_acceleration, len(markers))
        if speed_limits is None or acceleration_limits is None:
            default_speed, default_acceleration = spike_thresholds(
                list(raw.values()), first.rate_hz, mad_factor=mad_factor
            )
            speed_limits = default_speed if speed_limits is None else speed_limits
            acceleration_limits = default_acceleration if acceleration_limits is None else acceleration_limits
        for row, name in enumerate(names):
            spikes = find_spikes(
                raw[name],
                first.rate_hz,
                max_speed=np.nan_to_num(speed_limits, nan=np.inf),
                max_acceleration=np.nan_to_num(acceleration_limits, nan=np.inf),
                max_spike_frames=max_spike_frames,
            )
            if spikes.any():
                raw[name] = raw[name].copy()
                raw[name][spikes] = np.nan
            spike_counts[row] = spikes.sum(axis=0)
    filled_coords = {}
    availability = np.zeros((len(names), len(markers)))
    filled_counts = np.zeros((len(names), len(markers)), dtype=np.int64)
    frames = np.zeros(len(names), dtype=np.int64)
    lowpass_results = []
    for row, name in enumerate(names):
        coords, counts = fill_gaps(raw[name], max_gap=max_gap, method=fill_method)
        present = ~np.any(np.isnan(coords), axis=2)
        if np.isfinite(cutoffs).any():
            filtering = lowpass_filter(coords, first.rate_hz, cutoffs=cutoffs, order=lowpass_order, markers=markers)
            coords = filtering.coords
            lowpass_results.append(filtering)
        availability[row] = present.mean(axis=0)
        filled_counts[row] = counts
        frames[row] = coords.shape[0]
        filled_coords[name] = coords
    complete = availability >= 1.0
    if isinstance(min_utterance_frames, (int, np.integer)) and (frames < min_utterance_frames).all():
        raise ValueError(
            f"every utterance is shorter than the minimum of {min_utterance_frames} frames "
            f"(min_utterance_frames); the longest has {frames.max()} frames"
        )
    selection = select_complete(
        complete,
        frames,
        markers,
        names,
        keep_markers=forced_markers,
        drop_markers=drop_markers,
        keep_utterances=keep_utterances,
        drop_utterances=drop_utterances,
        min_utterance_frames=min_utterance_frames,
        method=selection_method,
        node_budget=node_budget,
    )
    if not selection.utterances or not selection.markers:
        raise ValueError(
            "no utterance has all of the head reference markers and markers to keep complete after "
            f"filling gaps of up to {max_gap} frames (head reference markers: "
            f"{', '.join(reference_markers) or 'none'}; markers to keep: {', '.join(keep_markers) or 'none'})"
        )
    index = [markers.index(m) for m in selection.markers]
    coords = np.concatenate([filled_coords[u][:, index, :] for u in selection.utterances])
    utterance = np.concatenate([np.full(filled_coords[u].shape[0], u) for u in selection.utterances])
    frame = np.concatenate([np.arange(filled_coords[u].shape[0]) for u in selection.utterances])
    by_utterance = pd.Index(names, name="utterance")
    table = pd.DataFrame(availability, index=by_utterance, columns=markers)
    filled = pd.DataFrame(filled_counts, index=by_utterance, columns=markers)
    spikes = pd.DataFrame(spike_counts, index=by_utterance, columns=markers)
    thresholds = pd.DataFrame(
        {"max_speed_mm_s": speed_limits, "max_acceleration_mm_s2": acceleration_limits},
        index=pd.Index(markers, name="marker"),
    )
    return CleanSession(
        coords,
        selection.markers,
        utterance,
        frame,
        table,
        filled,
        selection,
        first.rate_hz,
        spikes,
        thresholds,
        lowpass_table(markers, cutoffs, lowpass_order, lowpass_results),
    )
