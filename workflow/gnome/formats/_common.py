"""Helpers the format readers share: reading a file whole, decoding text, units, cells, limits.

Limits. A reader never builds more than :func:`decoded_limit` bytes from one file:
:data:`MAX_COMPRESSION_RATIO` bytes per byte of the file, and at most
:data:`MAX_DECODED_BYTES` in all. Every size a file declares (a compressed
variable's length, a frame count times a marker count) is charged to a
:class:`DecodeBudget` before anything of that size is allocated, so a file that
claims more than it could hold is refused before the memory is taken. Files larger
than :data:`MAX_FILE_BYTES` are refused before they are read.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from ..recording import UNIT_TO_MM, RecordingError

#: A reader builds at most this many bytes of values per byte of the file it reads.
#: Uncompressed formats stay far below it (float64 from 16-bit integers is 4x, and
#: the text readers charge twice their values); only compressed data (MAT-files)
#: could come near, and real ones do not: the Haskins MVIEW files inflate 1.7x.
#: Deflate itself reaches 1032x, which is where decompression bombs live.
MAX_COMPRESSION_RATIO = 32

#: ... and at most this many bytes from one file, whatever its size.
MAX_DECODED_BYTES = 1 << 30

#: Recording files larger than this are refused before they are read.
MAX_FILE_BYTES = 1 << 30

#: What the parsers charge for each Python object they make (a cell, a struct
#: element, a string), beyond the bytes of its values.
OBJECT_BYTES = 128

#: The characters a decimal number is written with.
DECIMAL_CHARACTERS = "0123456789+-.eE"

#: A character that is neither in a decimal number nor a usual delimiter.
_NOT_IN_NUMBERS = re.compile(r"[^0-9+\-.eE\t ,;]")

#: The text readers split this many characters into lines at a time.
LINE_CHUNK_CHARACTERS = 1 << 16


def file_label(kind: str, path) -> str:
    """How messages name a file: ``TRC file '/data/take.trc'``."""
    return f"{kind} file {str(path)!r}"


def decoded_limit(file_bytes: int) -> int:
    """Bytes of values a reader may build from a file of ``file_bytes`` bytes."""
    return min(MAX_COMPRESSION_RATIO * max(int(file_bytes), 0), MAX_DECODED_BYTES)


def describe_limit(file_bytes: int) -> str:
    """The limit of :func:`decoded_limit` in words, for messages."""
    return (
        f"{decoded_limit(file_bytes)} bytes for a file of {file_bytes} bytes "
        f"({MAX_COMPRESSION_RATIO} bytes per byte of file, at most {MAX_DECODED_BYTES} in all)"
    )


class DecodeBudget:
    """The bytes a reader may still build from one file; see :func:`decoded_limit`.

    ``charge(n_bytes, what)`` is called before each allocation whose size comes from
    the file; past the limit it raises a RecordingError naming the file and ``what``.
    """

    def __init__(self, label: str, file_bytes: int):
        self.label, self.file_bytes = label, int(file_bytes)
        self.limit, self.used = decoded_limit(file_bytes), 0

    def charge(self, n_bytes: int, what: str) -> None:
        n_bytes = int(n_bytes)
        if n_bytes < 0 or self.used + n_bytes > self.limit:
            raise RecordingError(
                f"{self.label}: {what} would take {n_bytes} bytes, more than a reader builds from this file: "
                f"{describe_limit(self.file_bytes)}; corrupt, or a take to cut into shorter files"
            )
        self.used += n_bytes


def read_whole(path, kind: str) -> bytes:
    """The bytes of ``path``; a missing, unreadable, empty or too large file is a RecordingError."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{file_label(kind, path)}: no such file")
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise RecordingError(
                f"{file_label(kind, path)}: is {size} bytes, more than the {MAX_FILE_BYTES} bytes a recording "
                "file may have; cut the take into shorter files"
            )
        data = path.read_bytes()
    except OSError as error:
        raise RecordingError(f"{file_label(kind, path)}: cannot be read ({error})") from error
    if not data:
        raise RecordingError(f"{file_label(kind, path)}: is empty")
    if len(data) > MAX_FILE_BYTES:  # grew while it was read
        raise RecordingError(f"{file_label(kind, path)}: is more than {MAX_FILE_BYTES} bytes")
    return data


def decode_text(data: bytes, path, kind: str) -> str:
    """``data`` as UTF-8 text (a byte-order mark is dropped); anything else is an error."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise RecordingError(
            f"{file_label(kind, path)}: is not UTF-8 text (byte {error.start} is 0x{data[error.start]:02x})"
        ) from None
    if "\x00" in text:
        raise RecordingError(
            f"{file_label(kind, path)}: contains a NUL byte at character {text.index(chr(0))}, so it is not text"
        )
    return text


def iter_lines(text: str, start: int = 0, number: int = 1):
    """(line number, line) of ``text`` from character ``start``, as ``str.splitlines`` splits them.

    Lazy: the text is split :data:`LINE_CHUNK_CHARACTERS` characters (to the next LF)
    at a time, so a file of many short lines costs a chunk's lines at once, not a
    Python string per line of the whole file.
    """
    end = len(text)
    position = start
    while position < end:
        stop = text.find("\n", position + LINE_CHUNK_CHARACTERS)
        stop = end if stop < 0 else stop + 1
        for line in text[position:stop].splitlines():
            yield number, line
            number += 1
        position = stop


def length_factor(units: str, path, kind: str, where: str) -> float:
    """Millimetres per unit for the unit name ``units`` ("mm", "cm", "m", any case)."""
    key = units.strip().lower()
    if key not in UNIT_TO_MM:
        raise RecordingError(
            f"{file_label(kind, path)}: {where} {units.strip()!r} is not a length unit (known: {', '.join(UNIT_TO_MM)})"
        )
    return UNIT_TO_MM[key]


def decimal(text: str) -> float:
    """The value of a decimal number as the text formats write it.

    An optional sign, digits with an optional decimal point, an optional exponent
    (``-12.5``, ``.5``, ``3.``, ``1.5e-3``), ASCII only and nothing around it.
    Python's ``float`` also takes underscores (``1_0`` is 10), ``inf``, ``nan``,
    spaces and non-ASCII digits; all of those raise ValueError here, as does hex
    (``0x10``), as does a number too large for a float (``1e999``). ``float``
    restricted to these characters parses exactly this grammar.
    """
    if not text or text.strip(DECIMAL_CHARACTERS):
        raise ValueError(f"{text[:20]!r} is not a decimal number")
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text[:20]!r} is too large for a float")
    return value


def whole_number(text: str, max_digits: int = 18) -> int | None:
    """``text`` as an int if it is 1 to ``max_digits`` ASCII digits, else None."""
    if 0 < len(text) <= max_digits and text.isascii() and text.isdigit():
        return int(text)
    return None


def parse_cell(cell: str, missing_values=("", "nan")) -> float:
    """A number from a text cell; ``missing_values`` (compared in lower case) give NaN.

    The cell is stripped of surrounding spaces; anything else must be a decimal
    number (:func:`decimal`), else ValueError.
    """
    text = cell.strip()
    if text.lower() in missing_values:
        return math.nan
    return decimal(text)


def quick_cells(line: str, cells, missing_values=("", "nan")) -> list[float] | None:
    """``[parse_cell(cell, missing_values) for cell in cells]``, faster, or None to say "use that".

    The quick way applies when ``line`` (whose cells ``cells`` are) holds nothing but
    the characters of decimal numbers and delimiters: then each cell is ``float`` of
    it, or NaN when empty. None when that does not settle it: another character, a
    cell ``float`` refuses or makes infinite, an empty cell that is not missing, or a
    missing value spelled with decimal characters only (such as ``-999``).
    """
    if _NOT_IN_NUMBERS.search(line) is not None:
        return None
    blank_is_missing = "" in missing_values
    if any(value and not _NOT_IN_NUMBERS.search(value) for value in missing_values):
        return None
    try:
        values = [float(cell) if cell.strip() else math.nan if blank_is_missing else None for cell in cells]
    except ValueError:
        return None
    if None in values or math.inf in values or -math.inf in values:
        return None
    return values


def not_a_number(label: str, line: int, column: int, cell: str) -> RecordingError:
    """The error for a cell that is not a decimal number, at ``line`` and ``column`` as the format counts them."""
    return RecordingError(
        f"{label}: line {line}, column {column}: {cell.strip()[:20]!r} is not a number "
        "(a decimal number such as -12.5 or 1.5e-3 is expected: no underscores, hex, inf or other spellings)"
    )


def positive_number(text: str, path, kind: str, where: str) -> float:
    """A finite decimal number > 0 from ``text``; the message names ``where`` otherwise."""
    try:
        value = decimal(text.strip())
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise RecordingError(f"{file_label(kind, path)}: {where} {text.strip()[:20]!r} is not a positive number")
    return value
