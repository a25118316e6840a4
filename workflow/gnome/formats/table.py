"""Delimited text tables (CSV, TSV, whitespace-separated) read through a column mapping.

For exports that have no format of their own: MOCHA-TIMIT's ASCII EMA (time, a
flag, then x and y per coil in 1/100 mm), spreadsheets, other labs' scripts. The
mapping is plain data, so it can sit in the workflow's YAML config::

    delimiter: whitespace
    skip_rows: 0
    time_column: 0
    rate_hz: null
    scale_to_mm: 0.01
    valid_column: 1
    markers: {TT: [2, 3], TB: [4, 5], UL: [6, 7]}

and is passed as ``read_recording(path, format="table", **mapping)``. The keys are
the keyword options of :func:`read_table`, documented there.

Cells are decimal numbers (``-12.5``, ``.5``, ``1.5e-3``); the ``missing_values``
spellings mean a gap; anything else, ``inf``, ``nan`` when it is not a missing
value, hex and Python's ``1_0`` included, is refused with its line and column.
Lines are read one at a time and the mapped cells gathered in a compact float64
buffer, so a read takes the text and about twice the returned coordinates.
"""

from __future__ import annotations

import math
import os
from array import array
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..recording import Recording, RecordingError
from ._common import (
    DecodeBudget,
    decimal,
    decode_text,
    file_label,
    iter_lines,
    not_a_number,
    quick_cells,
    read_whole,
)

KIND = "table"

#: Delimiters by extension when ``delimiter`` is not given.
DEFAULT_DELIMITERS = {".csv": ",", ".tsv": "\t", ".tab": "\t"}

#: Cells read as missing unless ``missing_values`` says otherwise (compared in lower case).
DEFAULT_MISSING_VALUES = ("", "nan", "na", "n/a", "null")

#: Successive times may differ from the mean spacing by this fraction of it.
TIME_SPACING_TOLERANCE = 0.25


def _split(line: str, delimiter: str | None) -> list[str]:
    return line.split() if delimiter is None else [cell.strip() for cell in line.split(delimiter)]


def _column_index(reference, names: list[str] | None, label: str, option: str) -> int:
    """A 0-based column index from an int or, with a header row, a column name."""
    if isinstance(reference, bool):
        raise RecordingError(f"{label}: {option}: {reference!r} is not a column")
    if isinstance(reference, int):
        if reference < 0:
            raise RecordingError(f"{label}: {option}: column {reference} is negative (columns count from 0)")
        return reference
    if isinstance(reference, str):
        if names is None:
            raise RecordingError(
                f"{label}: {option}: column {reference!r} is named, but header is false (no row of column names)"
            )
        if reference not in names:
            raise RecordingError(f"{label}: {option}: no column is named {reference!r} (columns are: {names})")
        return names.index(reference)
    raise RecordingError(f"{label}: {option}: {reference!r} is not a column index or name")


def _number(value, label: str, option: str, *, positive: bool = True) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not math.isfinite(number) or (positive and number <= 0):
        raise RecordingError(f"{label}: {option} must be a positive number, got {value!r}")
    return number


def read_table(
    path: str | os.PathLike,
    *,
    markers: Mapping[str, Sequence[int | str]] | None = None,
    delimiter: str | None = None,
    skip_rows: int = 0,
    header: bool = False,
    comment: str | None = "#",
    time_column: int | str | None = None,
    time_scale_to_s: float = 1.0,
    rate_hz: float | None = None,
    scale_to_mm: float = 1.0,
    valid_column: int | str | None = None,
    missing_values: Sequence[str] = DEFAULT_MISSING_VALUES,
) -> Recording:
    """Read a delimited text table of marker coordinates through a column mapping.

    Columns are counted from 0 (after splitting each line by the delimiter) or,
    with ``header``, may be given by name. Every data line is one frame.

    Every parameter but ``path`` is a key of the mapping.

    Parameters
    ----------
    path : str or path-like
        The text file (UTF-8).
    markers : mapping of str to list of 2 or 3 columns
        Required. For each marker its x, y (and z) columns: ``{"TT": [2, 3], "UL":
        [4, 5]}``. All markers have the same number of columns: 2 gives a 2-D
        recording, 3 a 3-D one. The markers keep the mapping's order.
    delimiter : str, optional
        ``","``, ``"\\t"``, ``";"``, any other single character, or
        ``"whitespace"`` (runs of spaces and tabs). By default ``","`` for .csv,
        tab for .tsv and .tab, whitespace otherwise.
    skip_rows : int, default 0
        Lines skipped at the top of the file, before the header row or the data.
    header : bool, default False
        The first line after ``skip_rows`` names the columns (then columns may be
        given by name).
    comment : str or None, default "#"
        Lines starting with this text (after leading spaces) are skipped, as are
        blank lines. None turns this off.
    time_column : int or str, optional
        A column of times, used for the rate when ``rate_hz`` is not given: the
        rate is (n_frames - 1) / (last time - first time), and times must
        increase with every step within 25 % of the mean step (a dropped frame
        is an error).
    time_scale_to_s : float, default 1.0
        Seconds per unit of the time column (0.001 for milliseconds).
    rate_hz : float, optional
        The frame rate; if given it is used and the time column is not read.
        One of ``rate_hz`` and ``time_column`` is required.
    scale_to_mm : float, default 1.0
        Millimetres per unit of the coordinates (0.01 for MOCHA-TIMIT's 1/100 mm,
        1000 for metres).
    valid_column : int or str, optional
        A column that is 0 in frames where no coordinate is valid (MOCHA-TIMIT's
        second column); those frames become missing for every marker.
    missing_values : list of str, default ("", "nan", "na", "n/a", "null")
        Cells (compared in lower case) that mean a missing coordinate.

    Returns
    -------
    Recording
        ``coords`` (n_frames, n_markers, n_dims) in mm, NaN for missing cells;
        ``markers`` the mapping's names; ``rate_hz``; ``source`` the path.

    Raises
    ------
    RecordingError
        If the mapping is missing or malformed (names a column twice, mixes 2 and
        3 columns, names a column the header lacks), neither rate nor time column
        is given, a line lacks a mapped column or holds something that is not a
        number there, the times are not evenly increasing, or no data line
        remains; the message names the file and the line.
    """
    path = Path(path)
    label = file_label(KIND, path)
    if markers is None:
        raise RecordingError(
            f"{label}: a table needs a column mapping, markers={{name: [x_column, y_column(, z_column)]}} "
            "(config corpus.options, gnome --option markers=...; or pass format= if the file is not a table: "
            "config corpus.format, gnome --format)"
        )
    if not isinstance(markers, Mapping) or not markers:
        raise RecordingError(f"{label}: markers must be a non-empty mapping of name to columns, got {markers!r}")
    if rate_hz is None and time_column is None:
        raise RecordingError(f"{label}: give rate_hz or time_column, so the frame rate is known")
    if rate_hz is not None:
        rate_hz = _number(rate_hz, label, "rate_hz")
    scale_to_mm = _number(scale_to_mm, label, "scale_to_mm")
    time_scale_to_s = _number(time_scale_to_s, label, "time_scale_to_s")
    if isinstance(skip_rows, bool) or not isinstance(skip_rows, int) or skip_rows < 0:
        raise RecordingError(f"{label}: skip_rows must be a whole number >= 0, got {skip_rows!r}")
    if delimiter is None:
        delimiter = DEFAULT_DELIMITERS.get(path.suffix.lower(), "whitespace")
    if not isinstance(delimiter, str) or (delimiter != "whitespace" and len(delimiter) != 1):
        raise RecordingError(f"{label}: delimiter must be one character or 'whitespace', got {delimiter!r}")
    split_by = None if delimiter == "whitespace" else delimiter
    missing = {str(value).strip().lower() for value in missing_values}

    data = read_whole(path, KIND)
    budget = DecodeBudget(label, len(data))
    text = decode_text(data, path, KIND)
    del data
    lines = iter_lines(text)
    for _ in zip(range(skip_rows), lines):
        pass
    names = None
    if header:
        header_line = next(lines, None)
        if header_line is None:
            raise RecordingError(f"{label}: no header line after skipping {skip_rows} lines")
        names = _split(header_line[1], split_by)

    marker_columns = []
    for name, columns in markers.items():
        if isinstance(columns, (str, bytes)) or not isinstance(columns, Sequence) or len(columns) not in (2, 3):
            raise RecordingError(f"{label}: markers: {name!r} must list 2 or 3 columns (x, y[, z]), got {columns!r}")
        marker_columns.append([_column_index(column, names, label, f"markers: {name!r}") for column in columns])
    n_dims = {len(columns) for columns in marker_columns}
    if len(n_dims) > 1:
        raise RecordingError(f"{label}: markers: every marker needs the same number of columns (2 or 3), got a mix")
    flat = [column for columns in marker_columns for column in columns]
    time_index = (
        _column_index(time_column, names, label, "time_column") if time_column is not None and rate_hz is None else None
    )
    valid_index = _column_index(valid_column, names, label, "valid_column") if valid_column is not None else None
    used = flat + [index for index in (time_index, valid_index) if index is not None]
    twice = sorted({column for column in used if used.count(column) > 1})
    if twice:
        raise RecordingError(f"{label}: column(s) {twice} are mapped more than once")
    needed = max(used) + 1

    values = array("d")
    line_numbers = array("q")
    for number, line in lines:
        if not line.strip() or (comment and line.lstrip().startswith(comment)):
            continue
        cells = _split(line, split_by)
        if len(cells) < needed:
            raise RecordingError(
                f"{label}: line {number} has {len(cells)} columns, the mapping needs {needed} (a truncated file?)"
            )
        # Twice the values: the buffer, then the Recording's coordinates.
        budget.charge(2 * 8 * len(used) + 8, f"line {number} of {len(used)} mapped columns")
        line_numbers.append(number)
        quick = quick_cells(line, [cells[column] for column in used], missing)
        if quick is not None:
            values.extend(quick)
            continue
        for column in used:
            cell = cells[column]
            if cell.lower() in missing:
                values.append(math.nan)
                continue
            try:
                values.append(decimal(cell))
            except ValueError:
                raise not_a_number(label, number, column, cell) from None
    if not line_numbers:
        raise RecordingError(f"{label}: has no data lines")
    values = np.frombuffer(values, dtype=np.float64).reshape(len(line_numbers), len(used))
    rows = line_numbers

    n_frames, n_markers = len(rows), len(marker_columns)
    coords = values[:, : len(flat)].reshape(n_frames, n_markers, len(marker_columns[0])) * scale_to_mm
    extra = len(flat)
    if time_index is not None:
        times = values[:, extra] * time_scale_to_s
        extra += 1
        rate_hz = _rate_from_times(times, label, rows)
    if valid_index is not None:
        flags = values[:, extra]
        coords[~(np.nan_to_num(flags, nan=0.0) != 0)] = np.nan
    return Recording(coords=coords, markers=[str(name) for name in markers], rate_hz=rate_hz, source=str(path))


def _rate_from_times(times: np.ndarray, label: str, line_numbers: list[int]) -> float:
    if times.size < 2:
        raise RecordingError(f"{label}: one frame gives no rate from the time column; give rate_hz")
    if not np.isfinite(times).all():
        bad = line_numbers[int(np.flatnonzero(~np.isfinite(times))[0])]
        raise RecordingError(f"{label}: line {bad}: the time is missing or not finite")
    steps = np.diff(times)
    mean_step = (times[-1] - times[0]) / (times.size - 1)
    if mean_step <= 0:
        raise RecordingError(f"{label}: the time column does not increase")
    uneven = np.flatnonzero(np.abs(steps - mean_step) > TIME_SPACING_TOLERANCE * mean_step)
    if uneven.size:
        index = int(uneven[0])
        raise RecordingError(
            f"{label}: lines {line_numbers[index]}-{line_numbers[index + 1]}: the time steps by {steps[index]:g} s, "
            f"not about {mean_step:g} s (frames dropped or times out of order?); give rate_hz to ignore the times"
        )
    # Times printed with few decimals give a rate a rounding error away from the
    # nominal one; 9 significant digits keep takes of one session comparable.
    return float(f"{1.0 / mean_step:.9g}")
