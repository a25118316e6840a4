"""Cutting a long take into utterances: intervals from a table, a tier of segments or a TextGrid.

:func:`segment_recording` cuts a :class:`gnome.recording.Recording` at intervals given as a
table (utterance, start_s, end_s); :func:`intervals_from_segments` and
:func:`segment_intervals` make that table from the labelled segments of one tier (a
recording's own, or a TextGrid's).
"""

from __future__ import annotations

from collections import Counter
from itertools import pairwise

import numpy as np
import pandas as pd

from .recording import Recording

#: Tolerance, in frames, when interval times are turned into frame indices.
_FRAME_TOLERANCE = 1e-6


def intervals_from_segments(recording, tier, labels=None):
    """The intervals of one tier of a recording's segments, as a table for :func:`segment_recording`.

    Parameters
    ----------
    recording : gnome.recording.Recording, with ``segments`` (a list of objects with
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
        gnome.recording.Segment, from a recording or a TextGrid); where : how messages name
        their source.
    """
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
    recording : gnome.recording.Recording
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
