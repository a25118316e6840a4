"""Reading a session: the recordings of one speaker as utterances, in the anatomical frame.

The first stage of the workflow as one call: each recording read by its format's
reader (:func:`gnome.io.read_recording`), turned into lateral, anterior, vertical
axes (:mod:`gnome.axes`), and cut into utterances by its own segments, a Praat
TextGrid or a table of intervals (:mod:`gnome.segments`, :mod:`gnome.textgrid`).
"""

from __future__ import annotations

from pathlib import Path

from .axes import orient, session_axes
from .files import read_table
from .io import read_recording
from .segments import intervals_from_segments, segment_intervals, segment_recording
from .textgrid import textgrid_path, textgrid_segments


def read_configured_session(paths, reading, *, intervals=None, axes=None):
    """:func:`read_session` with the workflow's reading options.

    reading : dict with ``format``, ``options`` and ``segments`` (config's corpus section)
    intervals : the intervals CSV as the rule has it as an input, in place of the config's
        path (None when the session is not cut by intervals)
    """
    segments = reading["segments"]
    if intervals is not None:
        segments = {**segments, "intervals": intervals}
    return read_session(paths, format=reading["format"], options=reading["options"], segments=segments, axes=axes)


def read_session(paths, *, format=None, options=None, segments=None, axes=None):
    """Read the recordings of one session as utterances, in the anatomical frame.

    paths : recording files; each is one utterance named by its file stem, unless
        ``segments`` cuts it.
    format, options : passed to :func:`gnome.io.read_recording` (``options`` are
        the reader's keyword options, such as a channel mapping or a table layout).
    segments : None, or a dict cutting every recording into utterances: either
        ``{"tier": "word", "labels": [...] or None}`` (the file's own segments),
        ``{"textgrid": "textgrids/{stem}.TextGrid", "tier": "word", "labels": ...}``
        (the labelled intervals of a tier of a Praat TextGrid per recording, see
        :mod:`gnome.textgrid`) or ``{"intervals": "table.csv"}`` (columns
        recording, utterance, start_s, end_s; recording is the file stem).  Cut
        utterances are named ``{stem}-{segment}``.
    axes : None, or the axes mapping of the recordings (config ``corpus.axes``, see
        :mod:`gnome.axes`): which recording axis, with its sign, points to the
        speaker's left, forward and up.  None takes the default of the files'
        format (:func:`gnome.axes.session_axes`).  Every recording is turned by
        :func:`gnome.axes.orient`, so its coordinates are lateral, anterior,
        vertical (2-D: anterior, vertical).

    Returns a dict of utterance name -> Recording, in file order.
    """
    options = dict(options or {})
    table = None
    if segments and segments.get("intervals"):
        try:
            # Recording stems and utterance names as written: "0021" is not 21.
            table = read_table(segments["intervals"], names=("recording", "utterance"))
        except FileNotFoundError:
            raise ValueError(f"config corpus.segments.intervals: no such file {segments['intervals']!r}") from None
        missing = {"recording", "utterance", "start_s", "end_s"} - set(table.columns)
        if missing:
            raise ValueError(f"{segments['intervals']}: lacks the columns {sorted(missing)}")
    recordings, mappings = {}, {}
    for path in paths:
        stem = Path(path).stem
        recording = read_recording(path, format=format, **options)
        # One mapping for the whole session (refused when the files' defaults differ).
        if recording.n_dims not in mappings:
            mappings[recording.n_dims] = (
                axes if axes is not None else session_axes(paths, format=format, n_dims=recording.n_dims).axes
            )
        recording = orient(recording, mappings[recording.n_dims])
        if not segments:
            parts = {stem: recording}
        else:
            if table is not None:
                intervals = table[table["recording"] == stem][["utterance", "start_s", "end_s"]]
            elif segments.get("textgrid"):
                textgrid = textgrid_path(segments["textgrid"], path)
                found = textgrid_segments(
                    textgrid,
                    segments["tier"],
                    duration_s=recording.coords.shape[0] / recording.rate_hz,
                    recording=path,
                )
                intervals = segment_intervals(found, segments["tier"], segments.get("labels"), where=textgrid)
            else:
                intervals = intervals_from_segments(recording, segments["tier"], segments.get("labels"))
            if len(intervals) == 0:
                raise ValueError(f"{path}: no interval to cut it by (config corpus.segments)")
            parts = {f"{stem}-{name}": part for name, part in segment_recording(recording, intervals).items()}
        for name, part in parts.items():
            if name in recordings:
                raise ValueError(f"{path}: utterance {name!r} is already taken by another recording")
            recordings[name] = part
    return recordings
