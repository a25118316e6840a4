"""MVIEW MATLAB files: EMA sensors (and audio with word and phone labels) as one struct array.

MVIEW (Mark Tiede, Haskins Laboratories) keeps a recording as one MATLAB variable,
usually named like the file: a struct array with one entry per signal and at
least the fields ``NAME``, ``SRATE`` (samples per second) and ``SIGNAL``. In the
Haskins IEEE rate comparison database (checked on F01_B01_S01_R01_N.mat and
M01_B01_S01_R01_N.mat):

- entry 1 is ``AUDIO``: SRATE 44100, SIGNAL a column of samples, SENTENCE the
  prompt, and ``WORDS`` and ``PHONES``, struct arrays of ``LABEL`` (text) and
  ``OFFS`` = [start, end] in **seconds** from the start of the recording. The
  seconds are established by the data: the last word ends at 2.60499 s where
  the audio (114881 samples at 44100 Hz) ends at 2.60501 s and the sensors
  (262 frames at 100 Hz) at 2.62 s; in milliseconds every word would lie within
  the first 3 ms. The same intervals appear again in ``LABELS`` (MVIEW's own
  label list: OFFSET and duration VALUE in milliseconds), which is not read.
  Pauses are labelled ``sp``.
- entries 2... are sensors (TR, TB, TT, UL, LL, ML, JAW, JAWL): SRATE 100, SIGNAL
  (n_frames, 6) = x, y, z in mm and three angles in degrees; the sensors'
  WORDS/PHONES fields are empty.

A sensor is an entry other than ``AUDIO`` whose SIGNAL has two or more columns:
x, y, z are the first three (x, y when there are only two, for 2-D data).
Entries with one-column signals (audio, other channels) are not sensors.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..recording import Recording, RecordingError, Segment
from ._common import file_label, read_whole
from .matfile import MatFileError, MatStructArray, load_mat

KIND = "MVIEW"

#: Segment fields of the AUDIO entry, and the tier each becomes.
SEGMENT_TIERS = {"WORDS": "word", "PHONES": "phone"}

#: Segments may end this many seconds after the longest signal (rounding of label times).
SEGMENT_TOLERANCE_S = 0.05


def _text(value) -> str:
    """A char array as one line of text: its rows joined by spaces."""
    if isinstance(value, str):
        return value.strip()
    if isinstance(value, np.ndarray) and value.dtype.kind == "U" and value.ndim == 1:
        return " ".join(str(item).strip() for item in value)
    return ""


def _scalar(value) -> float:
    array = np.asarray(value) if not isinstance(value, (str, list, MatStructArray)) else np.zeros(0)
    if array.size != 1 or not np.issubdtype(array.dtype, np.number):
        return math.nan
    return float(array.ravel()[0].real)


def _numeric(value) -> np.ndarray | None:
    if isinstance(value, np.ndarray) and np.issubdtype(value.dtype, np.number) and not np.iscomplexobj(value):
        return value
    return None


def _pick_variable(variables: dict, path: Path, label: str) -> MatStructArray:
    structs = {name: value for name, value in variables.items() if isinstance(value, MatStructArray)}
    if path.stem in structs:
        return structs[path.stem]
    if len(structs) == 1:
        return next(iter(structs.values()))
    if not structs:
        raise RecordingError(
            f"{label}: holds no struct array (variables: {', '.join(variables) or 'none'}), so it is not an MVIEW file"
        )
    raise RecordingError(f"{label}: holds several struct arrays ({', '.join(structs)}) and none is named {path.stem!r}")


def _segments(entry: dict, label: str, where: str) -> list[Segment]:
    segments = []
    for field, tier in SEGMENT_TIERS.items():
        items = entry.get(field)
        if not isinstance(items, MatStructArray):
            continue
        if "LABEL" not in items.fields or "OFFS" not in items.fields:
            raise RecordingError(f"{label}: {where}.{field} lacks the fields LABEL and OFFS")
        for number, item in enumerate(items.records, start=1):
            offsets = _numeric(item["OFFS"])
            if offsets is None or offsets.size != 2 or not np.isfinite(offsets).all():
                raise RecordingError(f"{label}: {where}.{field}({number}).OFFS is not two finite numbers [start, end]")
            start_s, end_s = (float(value) for value in offsets.ravel())
            if end_s < start_s:
                raise RecordingError(
                    f"{label}: {where}.{field}({number}) {_text(item['LABEL'])!r} ends at {end_s} s "
                    f"before it starts at {start_s} s"
                )
            segments.append(Segment(label=_text(item["LABEL"]), start_s=start_s, end_s=end_s, tier=tier))
    return segments


def read_mview(path: str | os.PathLike) -> Recording:
    """Read the sensors of an MVIEW .mat file, with the audio entry's words and phones.

    Parameters
    ----------
    path : str or path-like
        The MAT-file (level 5, as MATLAB's ``save -v7`` writes; layout in the
        module notes). Parsed by :mod:`gnome.formats.matfile`, not scipy.

    Returns
    -------
    Recording
        ``coords`` (n_frames, n_sensors, 3) in mm (2 columns for 2-D sensors),
        NaN where a sample is NaN; ``markers`` the sensor NAMEs in file order;
        ``rate_hz`` the sensors' SRATE; ``source`` the path; ``segments`` the
        WORDS (tier ``"word"``) then PHONES (tier ``"phone"``) of the entry that
        has them, labels as written (pauses are ``"sp"``), times in seconds.

    Raises
    ------
    RecordingError
        If the file is not a readable MAT-file (corrupt, cut short, or decoding
        to more than :func:`gnome.formats._common.decoded_limit` allows: 32
        bytes per byte of file, 1 GiB in all), holds no struct array with NAME,
        SRATE and SIGNAL, has no sensor, sensors disagree in rate, frame count or
        dimension, a sensor name repeats, or segment times are not [start, end]
        within the recording (OFFS are read as seconds); the message names the
        file.
    """
    path = Path(path)
    label = file_label(KIND, path)
    data = read_whole(path, KIND)
    try:
        variables = load_mat(data)
    except MatFileError as problem:
        raise RecordingError(f"{label}: cannot be read as a MAT-file ({problem})") from None
    del data  # the arrays keep what they view of it
    signals = _pick_variable(variables, path, label)
    absent = [field for field in ("NAME", "SRATE", "SIGNAL") if field not in signals.fields]
    if absent:
        raise RecordingError(
            f"{label}: the struct array lacks the field(s) {', '.join(absent)}, so it is not MVIEW data"
        )

    names, columns, rates, segments = [], [], [], []
    durations = []
    for number, entry in enumerate(signals.records, start=1):
        name = _text(entry["NAME"])
        where = f"entry {number} ({name or 'unnamed'})"
        rate = _scalar(entry["SRATE"])
        signal = _numeric(entry["SIGNAL"])
        segments.extend(_segments(entry, label, where))
        if signal is None or signal.ndim != 2:
            continue
        if not math.isfinite(rate) or rate <= 0:
            raise RecordingError(f"{label}: {where}: SRATE {entry['SRATE']!r} is not a positive number")
        durations.append(signal.shape[0] / rate)
        if name.upper() == "AUDIO" or signal.shape[1] < 2:
            continue
        if not name:
            raise RecordingError(f"{label}: {where}: a sensor has no NAME")
        names.append(name)
        columns.append(signal[:, :3] if signal.shape[1] >= 3 else signal)
        rates.append(rate)
    if not names:
        raise RecordingError(f"{label}: has no sensor (no entry other than AUDIO with a SIGNAL of 2 or more columns)")
    for what, values in (
        ("SRATE", rates),
        ("frame count", [block.shape[0] for block in columns]),
        ("dimension", [block.shape[1] for block in columns]),
    ):
        if len(set(values)) > 1:
            listing = ", ".join(f"{name} {value:g}" for name, value in zip(names, values))
            raise RecordingError(f"{label}: sensors differ in {what} ({listing})")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise RecordingError(f"{label}: sensor names are repeated: {', '.join(repeated)}")
    longest = max(durations)
    late = [segment for segment in segments if segment.end_s > longest + SEGMENT_TOLERANCE_S or segment.start_s < 0]
    if late:
        first = late[0]
        raise RecordingError(
            f"{label}: {first.tier} {first.label!r} at {first.start_s:g}-{first.end_s:g} s lies outside the "
            f"{longest:g} s of the recording (OFFS are read as [start, end] in seconds)"
        )
    with np.errstate(invalid="ignore"):  # one allocation: the sensors' columns are views of the file
        coords = np.stack(columns, axis=1, dtype=np.float64)
    return Recording(coords=coords, markers=names, rate_hz=rates[0], source=str(path), segments=segments)
