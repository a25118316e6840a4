"""Cleaning of a session: spikes removed, short gaps filled, the complete markers and utterances kept.

The models need every kept marker in every kept frame.  :func:`clean_session` cleans the
utterances of one session in this order, each step in its own module:

1. spikes -- samples that jump away from a marker's path and back -- are found
   by :func:`gnome.spikes.find_spikes` and removed, so they become gaps;
2. short gaps are filled by interpolation (:func:`gnome.gaps.fill_gaps`);
   optionally, each run of present samples is then low-pass filtered
   (:mod:`gnome.lowpass`), never across a gap left missing;
3. what cannot be filled decides which markers and utterances are kept, by the
   rule in :func:`gnome.selection.select_complete`.

Long takes are cut into utterances beforehand, as they are read (:mod:`gnome.segments`).
Everything works on 3-D and on 2-D (for instance midsagittal EMA) data: coordinates of
shape (n_frames, n_markers, n_dims) with n_dims 2 or 3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .gaps import FILL_METHODS, check_coords, fill_gaps
from .lowpass import DEFAULT_ORDER as DEFAULT_LOWPASS_ORDER
from .lowpass import check_cutoffs, lowpass_filter, lowpass_table, marker_cutoffs
from .selection import DEFAULT_NODE_BUDGET, SELECTION_METHODS, Selection, select_complete
from .spikes import DEFAULT_MAD_FACTOR, DEFAULT_MAX_SPIKE_FRAMES, find_spikes, per_marker_threshold, spike_thresholds

#: Default fewest frames an utterance must have to be kept: a not-a-knot cubic spline (gap
#: filling) needs 4 samples, and a shorter utterance holds too little movement to model.
DEFAULT_MIN_UTTERANCE_FRAMES = 4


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
    recordings : dict of utterance name -> gnome.recording.Recording, one session
        (all with the same markers, dimensions and frame rate)
    max_gap : int, longest gap in frames filled by interpolation
    reference_markers : the head reference markers, always kept (forced in like ``keep_markers``)
    keep_markers, drop_markers : markers forced in or out
    keep_utterances, drop_utterances : utterances forced in or out
    min_utterance_frames : int, fewest frames an utterance must have to be kept (default
        :data:`DEFAULT_MIN_UTTERANCE_FRAMES`); shorter ones are dropped, with the reason in the
        selection
    fill_method : ``"cubic"`` (not-a-knot spline) or ``"pchip"``, see :func:`gnome.gaps.fill_gaps`
    remove_spikes : bool, whether to remove spikes (:func:`gnome.spikes.find_spikes`) before filling
    max_speed, max_acceleration : spike thresholds in mm/s and mm/s^2; None:
        per marker, median + ``mad_factor`` x MAD pooled over the session's
        utterances (:func:`gnome.spikes.spike_thresholds`)
    mad_factor, max_spike_frames : see :func:`gnome.spikes.find_spikes`
    selection_method, node_budget : see :func:`gnome.selection.select_complete`
    lowpass_hz : None (no filtering), a cutoff in Hz, or a mapping of marker ->
        cutoff (``"default"`` for the rest; None leaves a marker unfiltered), as
        config ``cleaning.lowpass_hz``; after gap filling, each run of present
        samples is filtered by :func:`gnome.lowpass.lowpass_filter`
    lowpass_order : order of the Butterworth filter (applied forwards and backwards)
    """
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
    raw = {name: check_coords(recordings[name].coords, f"{recordings[name].source or name}: coords") for name in names}
    spike_counts = np.zeros((len(names), len(markers)), dtype=np.int64)
    speed_limits = np.full(len(markers), np.nan)
    acceleration_limits = np.full(len(markers), np.nan)
    if remove_spikes:
        speed_limits = per_marker_threshold("max_speed", max_speed, len(markers))
        acceleration_limits = per_marker_threshold("max_acceleration", max_acceleration, len(markers))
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
