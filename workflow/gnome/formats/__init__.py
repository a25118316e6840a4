"""Readers (and the TRC writer) of the recording formats behind :func:`gnome.io.read_recording`.

One module per format: :mod:`.c3d`, :mod:`.trc`, :mod:`.vicon_csv`, :mod:`.carstens`
(AG500 / AG501 .pos), :mod:`.mview` (with the MAT-file parser :mod:`.matfile`) and
:mod:`.table` (delimited text with a column mapping). Each reader takes a path and
keyword-only options and returns a :class:`gnome.recording.Recording` or raises
:class:`gnome.recording.RecordingError`; :func:`gnome.io.read_recording` picks the reader
and adds the checks every format shares (markers without data, implausible units).
Every reader is bounded by the file it reads: the limits (decoded bytes per byte of
file, an absolute cap, strict decimal numbers in text) are in :mod:`._common` and
docs/formats.md.
"""
