"""The recording types every reader, writer and stage shares.

A :class:`Recording` holds the marker trajectories of one take: coordinates in
millimetres, ``NaN`` where a marker was not seen, 3-D (motion capture, 3-D EMA) or
2-D (midsagittal EMA such as MOCHA-TIMIT, X-ray microbeam), and optionally labelled
time intervals (:class:`Segment`: words, phones) that came with the file. Readers
and writers of the file formats live in :mod:`gnome.formats` and are dispatched by
:mod:`gnome.io`; this module imports nothing else of the package, so both can
import it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["UNIT_TO_MM", "Recording", "RecordingError", "Segment", "as_3d"]

#: Length conversion from the unit names files use to millimetres.
UNIT_TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}


class RecordingError(ValueError):
    """A recording file or a Recording that cannot be used; the message names the file."""


@dataclass(frozen=True)
class Segment:
    """A labelled time interval of a recording: a word, a phone, a sentence.

    Attributes
    ----------
    label : str
        What the interval is, as the file spells it (``"BIRCH"``, ``"ER1"``, ``"sp"``).
    start_s, end_s : float
        Start and end in seconds from the recording's first frame (frame ``i`` is at
        ``i / rate_hz``), finite, ``start_s <= end_s``.
    tier : str
        The level the interval belongs to, for example ``"word"`` or ``"phone"``.

    Raises
    ------
    RecordingError
        If a time is not a finite number or the interval ends before it starts.
    """

    label: str
    start_s: float
    end_s: float
    tier: str

    def __post_init__(self) -> None:
        try:
            start_s, end_s = float(self.start_s), float(self.end_s)
        except (TypeError, ValueError):
            raise RecordingError(
                f"segment {self.label!r}: start_s and end_s must be numbers, got {self.start_s!r}, {self.end_s!r}"
            ) from None
        if not (math.isfinite(start_s) and math.isfinite(end_s)):
            raise RecordingError(f"segment {self.label!r}: times must be finite, got {start_s}, {end_s}")
        if end_s < start_s:
            raise RecordingError(f"segment {self.label!r}: ends at {end_s} s before it starts at {start_s} s")
        object.__setattr__(self, "label", str(self.label))
        object.__setattr__(self, "tier", str(self.tier))
        object.__setattr__(self, "start_s", start_s)
        object.__setattr__(self, "end_s", end_s)


@dataclass(eq=False)
class Recording:
    """Marker trajectories of one take.

    Attributes
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), float64
        Marker positions in millimetres, ``NaN`` where a marker is missing (a sample
        is missing as a whole: all its coordinates or none). ``n_dims`` is 3, or 2
        for midsagittal data (x, y in the midsagittal plane).
    markers : list of str
        Marker labels, unique, non-empty, in the order of ``coords`` axis 1.
    rate_hz : float
        Frame rate in frames per second, > 0.
    source : str or None
        Where the recording came from (the file path for the readers).
    segments : list of Segment
        Labelled time intervals (words, phones) that came with the recording, in
        the file's order; empty by default.

    Raises
    ------
    RecordingError
        If the shapes disagree, a label is empty or repeated, a coordinate is
        infinite, the rate is not a positive finite number, or a segment is not a
        :class:`Segment`.
    """

    coords: np.ndarray
    markers: list[str]
    rate_hz: float
    source: str | None = None
    segments: list[Segment] = field(default_factory=list)

    def __post_init__(self) -> None:
        where = f"recording {self.source!r}: " if self.source is not None else "recording: "
        coords = np.asarray(self.coords, dtype=np.float64)
        if coords.ndim != 3 or coords.shape[2] not in (2, 3):
            raise RecordingError(
                f"{where}coords must have shape (n_frames, n_markers, 2) (midsagittal data) or "
                f"shape (n_frames, n_markers, 3), got {coords.shape}"
            )
        if np.isinf(coords).any():
            raise RecordingError(f"{where}coords contain infinite values")
        markers = [str(label) for label in self.markers]
        if len(markers) != coords.shape[1]:
            raise RecordingError(f"{where}{len(markers)} marker labels for {coords.shape[1]} markers in coords")
        if any(label == "" for label in markers):
            raise RecordingError(f"{where}marker labels must not be empty (labels are: {markers})")
        repeated = sorted({label for label in markers if markers.count(label) > 1})
        if repeated:
            raise RecordingError(f"{where}marker labels are repeated: {', '.join(repeated)}")
        try:
            rate_hz = float(self.rate_hz)
        except (TypeError, ValueError):
            raise RecordingError(f"{where}rate_hz must be a number, got {self.rate_hz!r}") from None
        if not np.isfinite(rate_hz) or rate_hz <= 0:
            raise RecordingError(f"{where}rate_hz must be a positive number, got {self.rate_hz!r}")
        segments = list(self.segments or [])
        strangers = [segment for segment in segments if not isinstance(segment, Segment)]
        if strangers:
            raise RecordingError(f"{where}segments must be gnome.recording.Segment objects, got {type(strangers[0]).__name__}")
        # A sample is missing as a whole: one NaN coordinate makes the point missing.
        # Copied only when that changes something, so a reader's array is not doubled.
        nan = np.isnan(coords)
        missing = nan.any(axis=2)
        if (missing & ~nan.all(axis=2)).any():
            coords = coords.copy()
            coords[missing] = np.nan
        self.coords = coords
        self.markers = markers
        self.rate_hz = rate_hz
        self.segments = segments

    @property
    def n_frames(self) -> int:
        """Number of frames, ``coords.shape[0]``."""
        return int(self.coords.shape[0])

    @property
    def n_markers(self) -> int:
        """Number of markers, ``coords.shape[1]``."""
        return int(self.coords.shape[1])

    @property
    def n_dims(self) -> int:
        """Number of coordinates per sample, ``coords.shape[2]``: 3, or 2 for midsagittal data."""
        return int(self.coords.shape[2])

    @property
    def missing(self) -> np.ndarray:
        """Missing samples, bool ndarray of shape (n_frames, n_markers)."""
        return np.isnan(self.coords).any(axis=2)


def as_3d(recording: Recording) -> np.ndarray:
    """The coordinates in three dimensions, for writers of 3-D files.

    Returns
    -------
    ndarray, shape (n_frames, n_markers, 3)
        ``recording.coords`` itself when it is 3-D; for a 2-D recording a new
        array with z = 0 where a sample is present and NaN where it is missing.
    """
    if recording.n_dims == 3:
        return recording.coords
    zeros = np.where(recording.missing, np.nan, 0.0)[:, :, None]
    return np.concatenate([recording.coords, zeros], axis=2)
