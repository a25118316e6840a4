"""The CSV export of Vicon Nexus: its Trajectories section.

A Nexus CSV file holds one or more sections (Devices, Joints, Model Outputs,
Segments, Trajectories, ...), each laid out as::

    Trajectories
    100
    ,,Subject:TT,,,Subject:UL,,
    Frame,Sub Frame,X,Y,Z,X,Y,Z
    ,,mm,mm,mm,mm,mm,mm
    1,0,12.1,-3.4,50.0,8.2,77.1,20.5
    2,0,12.2,-3.3,50.1,,,
    (an empty line, then the next section)

that is the section title alone on its line, the frame rate, the marker names
(each in the first of its three columns, optionally prefixed ``Subject:``), the
column header, the units row and one line per frame with empty cells for gaps.
The section ends at an empty line, the next section's title or the end of the
file. Only the Trajectories section is read, and lines after it are not looked at.

Cells are decimal numbers (``-12.5``, ``1.5e-3``); an empty cell or ``NaN`` (any
case) is a gap; anything else, ``inf``, hex and Python's ``1_0`` included, is
refused with its line and column. The frame number is ASCII digits. Values are
gathered in a compact float64 buffer (no Python object per value), so a read takes
the text and about twice the returned coordinates.
"""

from __future__ import annotations

import os
from array import array
from pathlib import Path

import numpy as np

from ..recording import Recording, RecordingError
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

KIND = "Vicon CSV"


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in line.split(",")]


def _is_title(cells: list[str]) -> bool:
    """A section title: one cell of text alone on its line (a frame has its sub frame, a rate is a number)."""
    return bool(cells[0]) and not any(cells[1:]) and not _is_number(cells[0])


def _is_number(text: str) -> bool:
    # Loose on purpose: a line that Python reads as a number is not a title, so a
    # malformed cell such as '1_0' is refused as a number instead of ending the section.
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_vicon_csv(path: str | os.PathLike, *, strip_subject: bool = True) -> Recording:
    """Read the Trajectories section of a Vicon Nexus CSV export.

    Parameters
    ----------
    path : str or path-like
        The CSV file (layout in the module notes).
    strip_subject : bool, default True
        Drop the ``Subject:`` prefix of marker names (everything up to the last
        colon). With two subjects whose markers share names, pass False to keep
        the names apart.

    Returns
    -------
    Recording
        ``coords`` (n_frames, n_markers, 3) in mm (units row converted), NaN for
        empty cells; ``markers``; ``rate_hz`` from the rate line; ``source`` the path.

    Raises
    ------
    RecordingError
        If there is no Trajectories section, its header lines are malformed, a
        marker name repeats, a unit is unknown, a data line is cut short or holds
        something that is not a decimal number (line and column named), or there
        are no frames; the message names the file and the line.
    """
    path = Path(path)
    label = file_label(KIND, path)
    data = read_whole(path, KIND)
    budget = DecodeBudget(label, len(data))
    text = decode_text(data, path, KIND)
    del data
    lines = iter_lines(text, number=0)  # numbered from 0 here; messages add 1
    titles = []
    for number, line in lines:
        cells = _cells(line)
        if line.strip() and _is_title(cells):
            titles.append(cells[0])
            if cells[0] == "Trajectories":
                start = number
                break
    else:
        found = ", ".join(titles[:8]) or "none"
        raise RecordingError(f"{label}: has no Trajectories section (sections found: {found})")
    section = [line for _, (_, line) in zip(range(4), lines)]
    if len(section) < 4:
        raise RecordingError(f"{label}: truncated, the Trajectories section (line {start + 1}) ends inside its header")
    rate_line, name_line, header_line, unit_line = section
    rate_hz = positive_number(_cells(rate_line)[0], path, KIND, f"frame rate (line {start + 2})")

    name_cells = _cells(name_line)
    header_cells = _cells(header_line)
    unit_cells = _cells(unit_line)
    if [cell.lower() for cell in header_cells[:2]] != ["frame", "sub frame"]:
        raise RecordingError(f"{label}: line {start + 4} should start with Frame, Sub Frame, got {header_line[:40]!r}")
    named = [(index, cell) for index, cell in enumerate(name_cells) if cell]
    misplaced = [cell for index, cell in named if index < 2 or (index - 2) % 3]
    if misplaced or not named:
        raise RecordingError(
            f"{label}: line {start + 3} should name each marker in the first of its three columns, "
            f"got {name_line[:60]!r}"
        )
    n_markers = (max(index for index, _ in named) - 2) // 3 + 1
    columns = [2 + 3 * marker for marker in range(n_markers)]
    raw_names = [name_cells[column] if column < len(name_cells) else "" for column in columns]
    if "" in raw_names:
        column = columns[raw_names.index("")]
        raise RecordingError(f"{label}: line {start + 3}, column {column + 1}: a marker has no name")
    markers = [name.rsplit(":", 1)[-1].strip() if strip_subject else name for name in raw_names]
    if "" in markers:
        raise RecordingError(
            f"{label}: line {start + 3}: the marker name {raw_names[markers.index('')]!r} is only a prefix"
        )
    repeated = sorted({name for name in markers if markers.count(name) > 1})
    if repeated:
        hint = " (they may belong to different subjects: pass strip_subject=False)" if strip_subject else ""
        raise RecordingError(f"{label}: marker names are repeated: {', '.join(repeated)}{hint}")
    width = 2 + 3 * n_markers
    axes = [cell.upper() for cell in header_cells[2:width]]
    if axes != ["X", "Y", "Z"] * n_markers:
        raise RecordingError(f"{label}: line {start + 4} should label X, Y, Z for each of {n_markers} markers")
    factors = []
    for column, name in zip(columns, markers):
        units = {unit_cells[column + axis] if column + axis < len(unit_cells) else "" for axis in range(3)}
        if len(units) > 1:
            raise RecordingError(f"{label}: marker {name!r} has mixed units {sorted(units)}")
        unit = units.pop() or "mm"
        factors.append(length_factor(unit, path, KIND, f"unit of marker {name!r}"))

    values = array("d")
    n_frames = 0
    for number, line in lines:
        cells = _cells(line)
        if not line.strip() or _is_title(cells) or not any(cells):
            break
        if len(cells) < width:
            raise RecordingError(
                f"{label}: line {number + 1} has {len(cells)} cells, fewer than the {width} of {n_markers} markers "
                "(a truncated file?)"
            )
        if any(cells[width:]):
            raise RecordingError(
                f"{label}: line {number + 1} has values past the {width} columns of {n_markers} markers"
            )
        if whole_number(cells[0]) is None:
            raise RecordingError(
                f"{label}: line {number + 1}, column 1: the frame {cells[0][:20]!r} is not a whole number"
            )
        # Twice the values: the buffer, then the Recording's coordinates.
        budget.charge(2 * 8 * (width - 2), f"frame {n_frames + 1} of {n_markers} markers")
        quick = quick_cells(line, cells[2:width])
        if quick is not None:
            values.extend(quick)
            n_frames += 1
            continue
        for column in range(2, width):
            try:
                values.append(parse_cell(cells[column]))
            except ValueError:
                raise not_a_number(label, number + 1, column + 1, cells[column]) from None
        n_frames += 1
    if not n_frames:
        raise RecordingError(f"{label}: the Trajectories section has no frames")
    coords = np.frombuffer(values, dtype=np.float64).reshape(n_frames, n_markers, 3)  # a view of the buffer
    coords *= np.asarray(factors)[None, :, None]
    return Recording(coords=coords, markers=markers, rate_hz=rate_hz, source=str(path))
