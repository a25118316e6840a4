"""TRC files: the tab-separated marker text format of Vicon, Motion Analysis, OpenSim and Mokka.

Layout (tabs between cells; line ends ``\\n`` or ``\\r\\n``)::

    PathFileType  4  (X/Y/Z)  take.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
    100.00    100.00      300        2           mm     100.00        1                   300
    Frame#  Time  TT          UL
                  X1  Y1  Z1  X2  Y2  Z2
    (an optional blank line)
    1  0.000  12.1  -3.4  50.0  ...
    2  0.010  ...

Line 3 holds the values of the keys on line 2, matched by name. Line 4 names each
marker in the first of its three columns (after Frame# and Time); line 5 labels the
axes. Each data line holds the frame number, the time and x, y, z per marker; an
empty cell (or ``NaN``, in any case) is a gap, and trailing empty cells may be left
out. Coordinates are decimal numbers (``-12.5``, ``1.5e-3``); anything else,
``inf``, hex and Python's ``1_0`` included, is refused with its line and column.
Units are ``mm``, ``cm`` or ``m``.

NumFrames x NumMarkers is checked against the file's size
(:func:`gnome.formats._common.decoded_limit`) before the coordinates are
allocated, and lines are read one at a time, so a read takes the text and the
returned coordinates (twice, while the Recording is built), nothing per line.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..files import atomic_path
from ..recording import Recording, RecordingError, as_3d
from ._common import (
    DecodeBudget,
    decode_text,
    file_label,
    iter_lines,
    length_factor,
    not_a_number,
    parse_cell,
    positive_number,
    quick_cells,
    read_whole,
    whole_number,
)

KIND = "TRC"

#: Keys of line 2 that the reader needs.
REQUIRED_KEYS = ("DataRate", "NumFrames", "NumMarkers", "Units")

#: Keys of line 2 that :func:`write_trc` writes, in this order.
WRITTEN_KEYS = (
    "DataRate",
    "CameraRate",
    "NumFrames",
    "NumMarkers",
    "Units",
    "OrigDataRate",
    "OrigDataStartFrame",
    "OrigNumFrames",
)


def read_trc(path: str | os.PathLike) -> Recording:
    """Read a TRC file.

    Parameters
    ----------
    path : str or path-like
        The TRC file (layout in the module notes).

    Returns
    -------
    Recording
        ``coords`` (NumFrames, NumMarkers, 3) in mm (Units converted), NaN for empty
        cells; ``markers`` from line 4; ``rate_hz`` DataRate; ``source`` the path.

    Raises
    ------
    RecordingError
        If the first line does not start with ``PathFileType``, a needed key is
        missing or not a number, the units are unknown, the marker names do not
        match NumMarkers or repeat, a cell is not a decimal number (line and
        column named), the number of data lines is not NumFrames (a truncated
        file), or NumFrames x NumMarkers is more than the file could hold; the
        message names the file.
    """
    path = Path(path)
    label = file_label(KIND, path)
    data = read_whole(path, KIND)
    budget = DecodeBudget(label, len(data))
    text = decode_text(data, path, KIND)
    del data
    lines = iter_lines(text)
    header_lines = [line for _, (_, line) in zip(range(5), lines)]
    if not header_lines or not header_lines[0].startswith("PathFileType"):
        first = header_lines[0][:40] if header_lines else ""
        raise RecordingError(f"{label}: wrong magic line, the first line is {first!r}, not 'PathFileType ...'")
    if len(header_lines) < 5:
        raise RecordingError(f"{label}: truncated, {len(header_lines)} lines, fewer than the 5 header lines")
    keys = [cell.strip() for cell in header_lines[1].split("\t")]
    values = [cell.strip() for cell in header_lines[2].split("\t")]
    header = dict(zip(keys, values))
    absent = [key for key in REQUIRED_KEYS if not header.get(key)]
    if absent:
        raise RecordingError(f"{label}: header lines 2-3 lack {', '.join(absent)}")
    rate_hz = positive_number(header["DataRate"], path, KIND, "DataRate")
    counts = {}
    for key in ("NumFrames", "NumMarkers"):
        counts[key] = whole_number(header[key])
        if counts[key] is None:
            raise RecordingError(f"{label}: {key} {header[key][:20]!r} is not a whole number")
    n_frames, n_markers = counts["NumFrames"], counts["NumMarkers"]
    factor = length_factor(header["Units"], path, KIND, "Units")
    if n_markers == 0:
        raise RecordingError(f"{label}: NumMarkers is 0")

    name_cells = [cell.strip() for cell in header_lines[3].split("\t")]
    if name_cells[:2] != ["Frame#", "Time"]:
        raise RecordingError(f"{label}: line 4 should start with Frame# and Time, got {header_lines[3][:40]!r}")
    named = (len(name_cells) - 2 + 2) // 3  # marker columns line 4 reaches
    markers = [name_cells[2 + 3 * index] for index in range(min(n_markers, named))]
    nameless = [index + 1 for index, name in enumerate(markers) if name == ""]
    if nameless or n_markers > named:
        nameless += list(range(named + 1, min(n_markers, named + 5) + 1))
        more = " ..." if n_markers > named + 5 else ""
        raise RecordingError(
            f"{label}: NumMarkers is {n_markers} but line 4 names no marker in column(s) "
            f"{', '.join(str(3 + 3 * (number - 1)) for number in nameless)}{more} (for marker(s) {nameless}{more})"
        )
    extra = [cell for index, cell in enumerate(name_cells[2:]) if cell and (index % 3 or index // 3 >= n_markers)]
    if extra:
        raise RecordingError(f"{label}: line 4 has names outside the marker columns: {extra[:5]}")
    repeated = sorted({name for name in markers if markers.count(name) > 1})
    if repeated:
        raise RecordingError(f"{label}: marker names are repeated: {', '.join(repeated)}")
    axis_cells = [cell.strip().upper() for cell in header_lines[4].split("\t")]
    if len(axis_cells) < 5 or not (
        axis_cells[2].startswith("X") and axis_cells[3].startswith("Y") and axis_cells[4].startswith("Z")
    ):
        raise RecordingError(f"{label}: line 5 should label the axes X1 Y1 Z1 ..., got {header_lines[4][:40]!r}")

    width = 2 + 3 * n_markers
    budget.charge(2 * n_frames * (width - 2) * 8, f"NumFrames {n_frames} x NumMarkers {n_markers} coordinates")
    coords = np.empty((n_frames, width - 2))
    row, short_last = 0, None
    for number, line in lines:
        if not line.strip():
            continue
        if row == n_frames:  # more data lines than announced: count them for the message
            row += 1 + sum(1 for _, rest in lines if rest.strip())
            break
        cells = line.split("\t")
        if len(cells) > width:
            if any(cell.strip() for cell in cells[width:]):
                raise RecordingError(
                    f"{label}: line {number} has {len(cells)} cells, more than the {width} of {n_markers} markers"
                )
            cells = cells[:width]
        short_last = (number, len(cells)) if len(cells) < width else None
        values = quick_cells(line, cells[2:])
        if values is None:
            try:
                values = [parse_cell(cell) for cell in cells[2:]]
            except ValueError:
                column = next(index for index, cell in enumerate(cells) if index >= 2 and not _is_number(cell))
                raise not_a_number(label, number, column + 1, cells[column]) from None
        coords[row, : len(values)] = values
        coords[row, len(values) :] = np.nan
        row += 1
    if row != n_frames:
        problem = "truncated, " if row < n_frames else ""
        raise RecordingError(f"{label}: {problem}NumFrames is {n_frames} but the file has {row} data lines")
    if short_last is not None and not text.endswith(("\n", "\r")):
        number, n_cells = short_last
        raise RecordingError(f"{label}: truncated, the last line ({number}) stops after {n_cells} of {width} cells")
    coords = coords.reshape(n_frames, n_markers, 3)
    coords *= factor
    return Recording(coords=coords, markers=markers, rate_hz=rate_hz, source=str(path))


def _is_number(cell: str) -> bool:
    try:
        parse_cell(cell)
    except ValueError:
        return False
    return True


def _number(value: float) -> str:
    return format(float(value), ".10g")


def write_trc(path: str | os.PathLike, recording: Recording) -> None:
    """Write a Recording as a TRC file (tab-separated text, units mm).

    Layout as in the module notes, with a blank line before the data, frames
    numbered from 1, times ``(frame - 1) / rate_hz`` with 6 decimals, coordinates
    with 6 decimals (1e-6 mm), empty cells for missing samples, ``\\n`` line ends.
    Line 1 names the file (its name, not the directory). A 2-D recording is
    written with z = 0 and reads back as 3-D; segments are not written. The
    output is byte-for-byte determined by the recording and the file name, and is
    written atomically (temporary name, then rename).

    Raises
    ------
    RecordingError
        If the recording is empty or a label contains a tab or a line break.
    FileNotFoundError
        If the directory of ``path`` does not exist.
    """
    path = Path(path)
    if not isinstance(recording, Recording):
        raise TypeError(f"write_trc {str(path)!r}: recording must be a Recording, got {type(recording).__name__}")
    label = file_label(KIND, path)
    if recording.n_frames == 0 or recording.n_markers == 0:
        raise RecordingError(
            f"{label}: cannot write a recording with {recording.n_frames} frames and {recording.n_markers} markers"
        )
    unfit = [name for name in recording.markers if any(character in name for character in "\t\r\n")]
    if unfit:
        raise RecordingError(f"{label}: marker labels with a tab or line break cannot be written: {unfit}")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{label}: directory {str(path.parent)!r} does not exist")

    n_frames, n_markers = recording.n_frames, recording.n_markers
    rate = _number(recording.rate_hz)
    values = dict(zip(WRITTEN_KEYS, (rate, rate, str(n_frames), str(n_markers), "mm", rate, "1", str(n_frames))))
    names = ["Frame#", "Time"] + [cell for name in recording.markers for cell in (name, "", "")]
    axes = ["", ""] + [f"{axis}{index}" for index in range(1, n_markers + 1) for axis in "XYZ"]
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "\t".join(WRITTEN_KEYS),
        "\t".join(values[key] for key in WRITTEN_KEYS),
        "\t".join(names),
        "\t".join(axes),
        "",
    ]
    coords = as_3d(recording)
    missing = recording.missing
    for frame in range(n_frames):
        cells = [str(frame + 1), f"{frame / recording.rate_hz:.6f}"]
        for marker in range(n_markers):
            if missing[frame, marker]:
                cells.extend(("", "", ""))
            else:
                cells.extend(f"{value:.6f}" for value in coords[frame, marker])
        lines.append("\t".join(cells))
    text = "\n".join(lines) + "\n"
    with atomic_path(path) as temporary, open(temporary, "w", encoding="utf-8", newline="") as stream:
        stream.write(text)
