"""Reading C3D files without ezc3d: the header, the parameter section, the 3-D point data.

The layout follows the C3D file format reference (C3D.org, "The C3D File Format: A
Technical User Guide"): 512-byte blocks; block 1 is the header, the parameter
section starts at the block named by header byte 1 (byte 2 is 0x50), the 3-D data
at the block named by header word 9. Each frame holds, for each point, x, y, z and
a fourth word (residual and camera mask) followed by the frame's analog samples,
as 16-bit integers scaled by POINT:SCALE when the scale is positive or as 32-bit
floats when it is negative. Integers and floats are Intel (little-endian IEEE),
DEC (little-endian words, VAX F-floating) or MIPS (big-endian IEEE), as the
parameter section's fourth byte says (84, 85, 86).

Why not ezc3d: ezc3d (1.7) crashes the interpreter or never returns on a few percent
of files with one corrupted byte. This parser reads nothing the file does not hold:
every length, count and offset is checked against the file size before use, and the
parameter walk only moves forward, so a corrupt file is a RecordingError, never a
crash or a hang. ezc3d is still used for writing (:func:`gnome.io.write_c3d`).

Memory. The walk records where each parameter's data lie and decodes only the
parameters the reader uses (POINT and TRIAL counts, scale, rate, units, labels and
the lists of non-marker points), numbers no further than their first values, so a
parameter section that declares millions of empty strings or values costs nothing.
The point data are read as a view of the file's bytes; only the x, y, z of the
points are converted (float64), never the analog samples between them. A read
takes the file's bytes plus about twice the returned coordinates.
"""

from __future__ import annotations

import math
import os
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..recording import UNIT_TO_MM, Recording, RecordingError
from ._common import file_label, read_whole

KIND = "C3D"
BLOCK = 512
PROCESSORS = {84: "Intel", 85: "DEC", 86: "MIPS"}

#: At most this many groups and parameters are read before the section counts as corrupt.
MAX_PARAMETER_ENTRIES = 20_000

#: At most this many strings in one character parameter (empty strings take no bytes).
MAX_STRINGS = 65_535

#: Numeric parameters are decoded no further than this many values (the reader uses
#: the first one or two).
MAX_NUMBERS = 16

#: POINT parameters that list the labels of points that are not markers (model
#: outputs that Vicon Nexus stores as points next to the markers).
NON_MARKER_POINT_PARAMETERS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS")

#: DEC floats are converted this many frames at a time, so the conversion's
#: temporary arrays stay small.
DEC_FRAMES_PER_STEP = 4096


class _Corrupt(Exception):
    """Internal: the file's structure is broken; the message says how."""


def _dec_to_float(words: np.ndarray) -> np.ndarray:
    """VAX F-floating values from their two little-endian 16-bit words, as float64.

    ``words`` has shape (..., 2): the first word holds the sign (bit 15), the
    exponent (bits 7-14, bias 128) and the top 7 fraction bits, the second word the
    low 16 fraction bits; the value is (0.5 + fraction / 2**24) * 2**(exponent - 128),
    and 0 when the exponent is 0.
    """
    high = words[..., 0].astype(np.int64)
    low = words[..., 1].astype(np.int64)
    sign = np.where(high & 0x8000, -1.0, 1.0)
    exponent = (high >> 7) & 0xFF
    fraction = ((high & 0x7F) << 16) | low
    value = sign * np.ldexp(0.5 + fraction / float(1 << 24), exponent - 128)
    return np.where(exponent == 0, 0.0, value)


class _Decoder:
    """Numbers of one processor format, read at checked offsets of ``data``."""

    def __init__(self, data: bytes, processor: int):
        self.data = data
        self.processor = processor
        self.order = ">" if processor == 86 else "<"

    def _need(self, offset: int, size: int, what: str) -> None:
        if offset < 0 or offset + size > len(self.data):
            raise _Corrupt(f"{what} at byte {offset} lies past the end of the file ({len(self.data)} bytes)")

    def int8(self, offset: int, what: str) -> int:
        self._need(offset, 1, what)
        return struct.unpack_from("b", self.data, offset)[0]

    def uint8(self, offset: int, what: str) -> int:
        self._need(offset, 1, what)
        return self.data[offset]

    def int16(self, offset: int, what: str) -> int:
        self._need(offset, 2, what)
        return struct.unpack_from(self.order + "h", self.data, offset)[0]

    def uint16(self, offset: int, what: str) -> int:
        self._need(offset, 2, what)
        return struct.unpack_from(self.order + "H", self.data, offset)[0]

    def floats(self, offset: int, count: int, what: str) -> np.ndarray:
        """``count`` 32-bit floats as float64."""
        self._need(offset, 4 * count, what)
        if self.processor == 85:
            words = np.frombuffer(self.data, "<u2", 2 * count, offset).reshape(count, 2)
            return _dec_to_float(words)
        with np.errstate(invalid="ignore"):  # signalling NaNs in float32 warn when widened
            return np.frombuffer(self.data, self.order + "f4", count, offset).astype(np.float64)

    def int16s(self, offset: int, count: int, what: str) -> np.ndarray:
        self._need(offset, 2 * count, what)
        return np.frombuffer(self.data, self.order + "i2", count, offset).astype(np.int64)


@dataclass(frozen=True)
class _Parameter:
    """Where a parameter's data lie: type (-1 char, 1 byte, 2 int16, 4 float), dimensions, first byte."""

    data_type: int
    dims: tuple[int, ...]
    start: int

    def numbers(self, decoder: _Decoder) -> np.ndarray:
        """The first values (at most :data:`MAX_NUMBERS`), flat; empty for characters."""
        if self.data_type == -1:
            return np.zeros(0)
        count = min(math.prod(self.dims) if self.dims else 1, MAX_NUMBERS)
        if self.data_type == 1:
            return np.frombuffer(decoder.data, np.int8, count, self.start).astype(np.int64)
        if self.data_type == 2:
            return decoder.int16s(self.start, count, "parameter data")
        return decoder.floats(self.start, count, "parameter data")

    def strings(self, decoder: _Decoder) -> list[str]:
        """The strings of a character parameter; empty for numbers."""
        if self.data_type != -1:
            return []
        raw = decoder.data[self.start : self.start + (math.prod(self.dims) if self.dims else 1)]
        if len(self.dims) <= 1:
            return [raw.decode("latin-1")]
        # dims[0] is the length of each string, the other dimensions count them.
        length, n_strings = self.dims[0], math.prod(self.dims[1:])
        return [raw[index * length : (index + 1) * length].decode("latin-1") for index in range(n_strings)]


def _parameter_value(decoder: _Decoder, offset: int, limit: int, where: str) -> tuple[_Parameter, int]:
    """Check a parameter's type, dimensions and data starting at ``offset``, decoding nothing.

    Returns where its data lie and the offset just past them. Nothing past
    ``limit`` is read.
    """
    data_type = decoder.int8(offset, f"{where}: data type")
    n_dims = decoder.uint8(offset + 1, f"{where}: number of dimensions")
    if data_type not in (-1, 1, 2, 4):
        raise _Corrupt(f"{where}: data type {data_type} is not one of -1, 1, 2, 4")
    if n_dims > 7:
        raise _Corrupt(f"{where}: {n_dims} dimensions, C3D allows at most 7")
    dims = tuple(decoder.uint8(offset + 2 + index, f"{where}: dimensions") for index in range(n_dims))
    start = offset + 2 + n_dims
    count = math.prod(dims) if dims else 1
    size = count * abs(data_type)
    if start + size > limit:
        raise _Corrupt(f"{where}: its {size} bytes of data run past the parameter's end")
    if data_type == -1 and n_dims > 1 and math.prod(dims[1:]) > MAX_STRINGS:
        raise _Corrupt(f"{where}: {math.prod(dims[1:])} strings, more than {MAX_STRINGS}")
    return _Parameter(data_type, dims, start), start + size


def _parameters(decoder: _Decoder, start: int, limit: int) -> dict[str, dict[str, _Parameter]]:
    """The parameter section as {GROUP: {PARAMETER: where its data lie}}, from ``start`` up to ``limit``.

    Each entry is: name length (int8, negative if locked, 0 ends the section),
    group id (int8, negative for a group, the group's number for a parameter), the
    name, the int16 offset from that offset field to the next entry (0 for the last
    entry), then for a parameter its type, dimensions and data. Entries are
    followed by the offsets, which must move forward, so the walk ends.
    """
    group_names: dict[int, str] = {}
    entries: list[tuple[int, str, _Parameter]] = []
    position = start
    for _ in range(MAX_PARAMETER_ENTRIES):
        if position + 2 > limit:
            raise _Corrupt(f"the parameter section runs past its end at byte {position} without a last entry")
        name_length = abs(decoder.int8(position, "parameter name length"))
        if name_length == 0:
            break
        group_id = decoder.int8(position + 1, "parameter group id")
        if group_id == 0:
            raise _Corrupt(f"the parameter entry at byte {position} has group id 0")
        name_end = position + 2 + name_length
        if name_end + 2 > limit:
            raise _Corrupt(f"the parameter entry at byte {position} runs past the parameter section")
        name = decoder.data[position + 2 : name_end].decode("latin-1").strip().upper()
        offset = decoder.int16(name_end, "parameter offset")
        next_position = name_end + offset if offset else limit
        if offset < 0 or (offset and next_position > limit):
            raise _Corrupt(f"parameter {name!r} at byte {position} points to byte {next_position}, outside the section")
        if group_id < 0:
            group_names[-group_id] = name
            content_end = name_end + 2
        else:
            value, content_end = _parameter_value(decoder, name_end + 2, next_position, f"parameter {name!r}")
            entries.append((group_id, name, value))
        if offset and next_position < content_end:
            raise _Corrupt(f"parameter {name!r} at byte {position} points back into itself (offset {offset})")
        if not offset:
            break
        position = next_position
    else:
        raise _Corrupt(f"more than {MAX_PARAMETER_ENTRIES} parameter entries")
    parameters: dict[str, dict[str, _Parameter]] = {name: {} for name in group_names.values()}
    for group_id, name, value in entries:
        if group_id in group_names:
            parameters[group_names[group_id]][name] = value
    return parameters


def _get(parameters, group: str, name: str) -> _Parameter | None:
    return parameters.get(group, {}).get(name)


def _numbers(decoder: _Decoder, parameters, group: str, name: str) -> np.ndarray:
    """The first values of a numeric parameter, flat; empty if absent or characters."""
    parameter = _get(parameters, group, name)
    return np.zeros(0) if parameter is None else parameter.numbers(decoder)


def _strings(decoder: _Decoder, parameters, group: str, name: str) -> list[str]:
    """The strings of a character parameter; empty if absent or numbers."""
    parameter = _get(parameters, group, name)
    return [] if parameter is None else parameter.strings(decoder)


def _count(values: np.ndarray, what: str) -> int | None:
    """A count or block number stored as an int16 (read unsigned) or float parameter."""
    if values.size == 0:
        return None
    number = float(values[0])
    if not math.isfinite(number):
        raise _Corrupt(f"{what} is {number}")
    number = int(number)
    return number + 65536 if number < 0 else number


def _point_labels(decoder: _Decoder, parameters, n_points: int) -> list[str]:
    """POINT:LABELS followed by POINT:LABELS2, LABELS3, ... (used past 255 points), up to ``n_points``."""
    labels = _strings(decoder, parameters, "POINT", "LABELS")
    index = 2
    while len(labels) < n_points and (more := _get(parameters, "POINT", f"LABELS{index}")) is not None:
        labels.extend(more.strings(decoder))
        index += 1
    return [label.strip() for label in labels[:n_points]]


def _frame_count(decoder: _Decoder, parameters, first: int, last: int) -> int:
    """Frames announced: header first..last, or, where the header's 16-bit last frame
    overflowed (65535), POINT:FRAMES or TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD."""
    count = max(last - first + 1, 0)
    if last != 0xFFFF:
        return count
    candidates = [count]
    frames = _count(_numbers(decoder, parameters, "POINT", "FRAMES"), "POINT:FRAMES")
    if frames is not None:
        candidates.append(frames)
    start_field = _numbers(decoder, parameters, "TRIAL", "ACTUAL_START_FIELD")
    end_field = _numbers(decoder, parameters, "TRIAL", "ACTUAL_END_FIELD")
    if start_field.size >= 2 and end_field.size >= 2:
        start_words = start_field.astype(np.int64) & 0xFFFF
        end_words = end_field.astype(np.int64) & 0xFFFF
        trial_first = int(start_words[0] + (start_words[1] << 16))
        trial_last = int(end_words[0] + (end_words[1] << 16))
        candidates.append(max(trial_last - trial_first + 1, 0))
    return max(candidates)


def _point_coords(
    decoder: _Decoder, offset: int, n_frames: int, frame_values: int, n_points: int, scale: float
) -> tuple[np.ndarray, np.ndarray]:
    """(coords (n_frames, n_points, 3) float64 as stored times the scale of integer data,
    invalid (n_frames, n_points) bool: a negative fourth word) of the 3-D data section.

    The frames are a view of the file; only the points' words are converted.
    """
    is_float = scale < 0
    count = n_frames * frame_values
    decoder._need(offset, count * (4 if is_float else 2), "point data")
    if is_float and decoder.processor == 85:
        words = np.frombuffer(decoder.data, "<u2", 2 * count, offset).reshape(n_frames, frame_values, 2)
        points = words[:, : 4 * n_points].reshape(n_frames, n_points, 4, 2)
        coords = np.empty((n_frames, n_points, 3))
        invalid = np.empty((n_frames, n_points), dtype=bool)
        for first in range(0, n_frames, DEC_FRAMES_PER_STEP):
            step = slice(first, first + DEC_FRAMES_PER_STEP)
            values = _dec_to_float(points[step])
            coords[step] = values[:, :, :3]
            invalid[step] = values[:, :, 3] < 0
        return coords, invalid
    storage = decoder.order + ("f4" if is_float else "i2")
    frames = np.frombuffer(decoder.data, storage, count, offset).reshape(n_frames, frame_values)
    points = frames[:, : 4 * n_points].reshape(n_frames, n_points, 4)
    # The fourth word (a float whose integer part holds the camera mask and the
    # residual, or an int16) is negative when the point is invalid.
    invalid = points[:, :, 3] < 0
    with np.errstate(invalid="ignore"):  # signalling NaNs in float32 warn when widened
        coords = points[:, :, :3].astype(np.float64)
    if not is_float:
        coords *= scale
    return coords, invalid


def read_c3d(path: str | os.PathLike, *, include_non_markers: bool = False) -> Recording:
    """Read the marker trajectories of a C3D file.

    The file is parsed by :mod:`gnome.formats.c3d` (integer and float storage;
    Intel, DEC and MIPS processor formats; POINT:LABELS2... for more than 255
    points; POINT:FRAMES or TRIAL:ACTUAL_END_FIELD for more than 65535 frames).
    Unlike :func:`read_recording`, this does not refuse markers without data or
    implausible units.

    Parameters
    ----------
    path : str or path-like
        The C3D file.
    include_non_markers : bool, default False
        Also return the points whose labels are listed in POINT:ANGLES,
        POINT:FORCES, POINT:MOMENTS, POINT:POWERS or POINT:SCALARS (model outputs
        that Vicon Nexus stores as points). Their values are returned as stored,
        without the length-unit conversion, since they are angles, forces, ...

    Returns
    -------
    Recording
        ``coords`` of shape (n_frames, n_markers, 3) in mm (POINT:UNITS "m", "cm"
        and "mm" are converted; a file without units is taken as mm), ``markers``
        from POINT:LABELS with surrounding whitespace removed, ``rate_hz`` from
        POINT:RATE (or the header) and ``source`` the path. A sample is missing
        (NaN) when its residual is negative, a coordinate is NaN, or it is exactly
        (0, 0, 0).

    Raises
    ------
    RecordingError
        If the file does not exist, cannot be parsed, is cut short, has no frames or
        no markers, has repeated or missing labels, or has unknown units; the
        message names the path.
    """
    path = Path(path)
    label = file_label(KIND, path)
    data = read_whole(path, KIND)
    try:
        return _read(data, path, include_non_markers=include_non_markers)
    except RecordingError:
        raise
    except _Corrupt as problem:
        raise RecordingError(f"{label}: cannot be read ({problem})") from None
    except (ValueError, IndexError, OverflowError, struct.error) as error:  # a check this parser lacks
        raise RecordingError(f"{label}: cannot be read ({type(error).__name__}: {error})") from error


def _read(data: bytes, path: Path, *, include_non_markers: bool) -> Recording:
    label = file_label(KIND, path)
    if len(data) < BLOCK:
        raise _Corrupt(f"the file has {len(data)} bytes, fewer than the 512-byte header")
    parameter_block, key = data[0], data[1]
    if key != 0x50:
        raise _Corrupt(f"header byte 2 is 0x{key:02x}, not the C3D key 0x50")
    if parameter_block < 2:
        raise _Corrupt(f"header byte 1 puts the parameter section at block {parameter_block}, inside the header")
    base = (parameter_block - 1) * BLOCK
    if base + 4 > len(data):
        raise _Corrupt(f"the parameter section (block {parameter_block}) lies past the end of the file")
    processor = data[base + 3]
    if processor not in PROCESSORS:
        raise _Corrupt(f"processor type {processor} is not 84 (Intel), 85 (DEC) or 86 (MIPS)")
    decoder = _Decoder(data, processor)

    n_points = decoder.uint16(2, "header: number of points")
    n_analog = decoder.uint16(4, "header: analog values per frame")
    first = decoder.uint16(6, "header: first frame")
    last = decoder.uint16(8, "header: last frame")
    scale = float(decoder.floats(12, 1, "header: scale")[0])
    data_start = decoder.uint16(16, "header: data start")
    header_rate = float(decoder.floats(20, 1, "header: frame rate")[0])
    if data_start <= parameter_block:
        raise _Corrupt(
            f"the data section (block {data_start}) does not follow the parameter section (block {parameter_block})"
        )
    parameter_end = min((data_start - 1) * BLOCK, len(data))
    parameters = _parameters(decoder, base + 4, parameter_end)

    used = _count(_numbers(decoder, parameters, "POINT", "USED"), "POINT:USED")
    if used is not None and used != n_points:
        raise _Corrupt(f"POINT:USED is {used} but the header says {n_points} points")
    start_parameter = _count(_numbers(decoder, parameters, "POINT", "DATA_START"), "POINT:DATA_START")
    if start_parameter is not None and start_parameter != data_start:
        raise _Corrupt(f"POINT:DATA_START is block {start_parameter} but the header says block {data_start}")
    if not math.isfinite(scale) or scale == 0:
        raise _Corrupt(f"the header's point scale is {scale}")
    point_scale = _numbers(decoder, parameters, "POINT", "SCALE")
    if point_scale.size and (float(point_scale[0]) < 0) != (scale < 0):
        raise _Corrupt(f"POINT:SCALE {float(point_scale[0])} and the header's scale {scale} disagree on the storage")
    if n_points == 0:
        raise RecordingError(f"{label}: has no points")

    n_frames = _frame_count(decoder, parameters, first, last)
    if n_frames == 0:
        raise RecordingError(f"{label}: has no frames")
    value_size = 4 if scale < 0 else 2
    frame_values = 4 * n_points + n_analog
    frame_bytes = frame_values * value_size
    offset = (data_start - 1) * BLOCK
    available = max(len(data) - offset, 0) // frame_bytes
    if available < n_frames:
        raise RecordingError(
            f"{label}: truncated, the header announces {n_frames} frames but only {available} could be read"
        )
    coords, invalid = _point_coords(decoder, offset, n_frames, frame_values, n_points, scale)

    labels = _point_labels(decoder, parameters, n_points)
    if len(labels) < n_points:
        raise RecordingError(f"{label}: POINT:LABELS has {len(labels)} labels for {n_points} points")
    repeated = sorted({name for name in labels if labels.count(name) > 1})
    if repeated:
        raise RecordingError(f"{label}: point labels are repeated: {', '.join(repeated)}")

    units_value = _strings(decoder, parameters, "POINT", "UNITS")
    units = units_value[0].strip().lower() if units_value else ""
    if units == "":
        units = "mm"
    if units not in UNIT_TO_MM:
        raise RecordingError(
            f"{label}: POINT:UNITS {units[:20]!r} is not a length unit (known: {', '.join(UNIT_TO_MM)})"
        )

    rate_value = _numbers(decoder, parameters, "POINT", "RATE")
    rate_hz = float(rate_value[0]) if rate_value.size else 0.0
    if not math.isfinite(rate_hz) or rate_hz <= 0:
        rate_hz = header_rate
    if not math.isfinite(rate_hz) or rate_hz <= 0:
        raise RecordingError(f"{label}: POINT:RATE is {rate_hz}, not a positive rate")

    not_markers: set[str] = set()
    for name in NON_MARKER_POINT_PARAMETERS:
        not_markers.update(item.strip() for item in _strings(decoder, parameters, "POINT", name))
    is_marker = np.array([name not in not_markers for name in labels])
    keep = np.arange(n_points) if include_non_markers else np.flatnonzero(is_marker)
    if keep.size == 0:
        raise RecordingError(f"{label}: has no marker points (all are model outputs)")
    if any(labels[index] == "" for index in keep):
        raise RecordingError(f"{label}: a marker point has an empty label")

    factor = np.where(is_marker, UNIT_TO_MM[units], 1.0)[keep]
    if keep.size < n_points:
        coords, invalid = coords[:, keep, :], invalid[:, keep]
    coords *= factor[None, :, None]
    missing = invalid
    missing |= np.isnan(coords).any(axis=2)
    missing |= np.all(coords == 0.0, axis=2)
    coords[missing] = np.nan
    return Recording(
        coords=np.ascontiguousarray(coords),
        markers=[labels[index] for index in keep],
        rate_hz=rate_hz,
        source=str(path),
    )
