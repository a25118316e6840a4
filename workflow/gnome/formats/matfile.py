"""A small, defensive reader of MATLAB level-5 MAT-files (the format of ``save -v7`` and older).

Written because ``scipy.io.loadmat`` (scipy 1.17) crashes the interpreter or never
returns on about one MAT-file in twenty with a single corrupted byte; here every
length is checked against the bytes that hold it before anything is allocated, and
nesting is bounded, so a corrupt file raises :class:`MatFileError`.

Layout (MathWorks, "MAT-File Format", level 5): a 128-byte header (text starting
``MATLAB 5.0 MAT-file``, 8 bytes of subsystem offset, version 0x0100, endian
indicator ``IM`` for little-endian or ``MI`` for big-endian), then data elements.
An element is a tag (type and byte count as two uint32, or, in the small format,
both packed in one uint32 with up to 4 bytes of data in the other) followed by its
data, padded to 8 bytes. Top-level elements are arrays (miMATRIX, 14) or zlib
streams holding one (miCOMPRESSED, 15). An array holds its flags (class in the low
byte), dimensions, name and then, by class: numbers (real part, optional imaginary
part, in any numeric storage type), characters, a cell's arrays, or a struct's field
names and one array per field and element.

Supported classes: double, single, the integer classes, logical, char, cell and
struct. Sparse arrays, objects and function handles are refused.

Values are returned as: numeric ndarray of the array's shape (Fortran order, as
MATLAB stores it; often a read-only view of the file's bytes); ``str`` for a char
array with one row, a numpy array of strings (dtype ``U``, one per row, as
``scipy.io.loadmat`` gives) for more rows; :class:`MatStructArray` for a struct; a
list (Fortran order) for a cell.

Limits. Everything the parser builds (inflated variables, values widened from a
smaller storage type, decoded characters, one Python object per array, cell and
struct element) is charged, before it is allocated, to a budget of ``max_bytes``
(by default :func:`gnome.formats._common.decoded_limit` of the file's size: 32
bytes per byte of file, at most 1 GiB). A compressed variable's length is read
from the tag at the start of its stream and charged before the stream is inflated,
and inflating stops at that length, so a decompression bomb is refused after a few
bytes of output. Characters are decoded by numpy, never one Python object each.
Memory while parsing is the file's bytes plus what is charged plus one 16 KiB input
chunk's output.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from ._common import OBJECT_BYTES, decoded_limit

#: Storage types of numbers (miINT8 ... miUINT64) as numpy type codes.
STORAGE_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8", 12: "i8", 13: "u8"}
MI_MATRIX = 14
MI_COMPRESSED = 15
MI_UTF8, MI_UTF16, MI_UTF32 = 16, 17, 18

#: Array classes (mxCELL_CLASS ...) to numpy types; cell 1, struct 2, char 4 are handled apart.
NUMERIC_CLASSES = {6: "f8", 7: "f4", 8: "i1", 9: "u1", 10: "i2", 11: "u2", 12: "i4", 13: "u4", 14: "i8", 15: "u8"}
CLASS_NAMES = {1: "cell", 2: "struct", 3: "object", 4: "char", 5: "sparse", 16: "function handle", 17: "opaque object"}

#: Arrays nested deeper than this are taken as corrupt.
MAX_DEPTH = 32

#: Compressed input is inflated this many bytes at a time (each step makes at most
#: about 1032 times as many bytes, deflate's largest ratio).
INFLATE_CHUNK = 1 << 14

#: Code points numpy and Python cannot hold as characters become U+FFFD.
REPLACEMENT_CHARACTER = 0xFFFD


class MatFileError(Exception):
    """The bytes are not a readable level-5 MAT-file; the message says why."""


@dataclass
class MatStructArray:
    """A MATLAB struct array: ``records[i]`` maps field names to values, Fortran order."""

    shape: tuple[int, ...]
    fields: list[str]
    records: list[dict[str, object]]

    def __len__(self) -> int:
        return len(self.records)

    def __getitem__(self, index: int) -> dict[str, object]:
        return self.records[index]


class _Budget:
    """Bytes the parser may still build; ``charge`` raises MatFileError past the limit."""

    def __init__(self, limit: int, file_bytes: int):
        self.limit, self.file_bytes, self.used = int(limit), int(file_bytes), 0

    def check(self, n_bytes: int, what: str) -> None:
        """Raise unless ``n_bytes`` more fit."""
        if self.used + int(n_bytes) > self.limit:
            raise MatFileError(
                f"{what} would take {int(n_bytes)} bytes, past the {self.limit} bytes the parser builds from a file "
                f"of {self.file_bytes} bytes ({self.used} taken so far): a decompression bomb, or data too large to read"
            )

    def charge(self, n_bytes: int, what: str) -> None:
        """Take ``n_bytes`` from the budget, or raise if they do not fit."""
        self.check(n_bytes, what)
        self.used += int(n_bytes)


class _Elements:
    """Data elements in ``data[start:end]`` with byte order ``order``; ``data`` is never copied."""

    def __init__(self, data, order: str, start: int, end: int, where: str):
        self.data, self.order, self.position, self.end, self.where = memoryview(data), order, start, end, where

    def more(self) -> bool:
        return self.position < self.end

    def next(self, what: str, *, padded: bool = True) -> tuple[int, memoryview]:
        """(type, data) of the next element; ``what`` names it in messages."""
        position = self.position
        if position + 8 > self.end:
            raise MatFileError(f"{self.where}: the tag of the {what} at byte {position} is cut short")
        first, second = np.frombuffer(self.data, self.order + "u4", 2, position).tolist()
        if first >> 16:  # small element: type and size in one word, data in the next 4 bytes
            data_type, size = first & 0xFFFF, first >> 16
            if size > 4:
                raise MatFileError(f"{self.where}: the small {what} at byte {position} claims {size} bytes")
            self.position = position + 8
            return data_type, self.data[position + 4 : position + 4 + size]
        data_type, size = first, second
        start = position + 8
        if start + size > self.end:
            raise MatFileError(
                f"{self.where}: the {what} at byte {position} claims {size} bytes, past the end of its container"
            )
        self.position = start + (size + 7) // 8 * 8 if padded else start + size
        self.position = min(self.position, self.end)
        return data_type, self.data[start : start + size]


def _numbers(data_type: int, payload: memoryview, order: str, count: int, where: str) -> np.ndarray:
    """A view of ``payload`` as ``count`` numbers of storage type ``data_type``."""
    if data_type not in STORAGE_TYPES:
        raise MatFileError(f"{where}: storage type {data_type} is not a numeric type")
    dtype = np.dtype(order + STORAGE_TYPES[data_type])
    if len(payload) != count * dtype.itemsize:
        raise MatFileError(f"{where}: {len(payload)} bytes of data for {count} values of {dtype.itemsize} bytes")
    return np.frombuffer(payload, dtype, count)


def _as_class(values: np.ndarray, dtype: np.dtype, budget: _Budget, where: str) -> np.ndarray:
    """``values`` in ``dtype``: the view itself when it already is, else a charged copy."""
    if values.dtype == dtype:
        return values
    budget.charge(values.size * dtype.itemsize, f"{where}: {values.size} values widened to {dtype}")
    return values.astype(dtype)


def _characters(
    char_type: int, char_data: memoryview, order: str, shape: tuple, budget: _Budget, where: str
) -> str | np.ndarray:
    """A char array: ``str`` for one row, an array of ``str`` (dtype U) for more rows."""
    count = math.prod(shape)
    if char_type == MI_UTF8:
        if count > len(char_data):
            raise MatFileError(f"{where}: {len(char_data)} bytes of UTF-8 cannot hold {count} characters")
        budget.charge(9 * count, f"{where}: {count} characters")  # the text, then its code points
        text = bytes(char_data).decode("utf-8", errors="replace")
        if len(text) != count:
            raise MatFileError(f"{where}: {len(text)} characters for a {shape} char array")
        if len(shape) == 2 and shape[0] == 1:
            return text
        codes = np.frombuffer(text.encode("utf-32-le"), "<u4")
        del text
    elif char_type in (1, 2):  # 8-bit characters (Latin-1)
        if len(char_data) != count:
            raise MatFileError(f"{where}: {len(char_data)} bytes for a {shape} char array")
        if len(shape) == 2 and shape[0] == 1:
            budget.charge(count, f"{where}: {count} characters")
            return bytes(char_data).decode("latin-1")
        codes = np.frombuffer(char_data, "u1")
    else:
        storage = {MI_UTF16: 4, MI_UTF32: 6}.get(char_type, char_type)
        codes = _numbers(storage, char_data, order, count, where)
        if codes.dtype.kind not in "ui":
            raise MatFileError(f"{where}: characters stored as {codes.dtype}, not as integers")
    if count == 0:
        return ""
    if len(shape) != 2:
        raise MatFileError(f"{where}: a char array of shape {shape}")
    rows, columns = shape
    budget.charge(10 * count, f"{where}: {count} characters")  # code points, a mask, the strings
    if codes.dtype.itemsize == 8 or codes.dtype.kind == "i":  # values a uint32 cannot hold as they are
        codes = np.where((codes < 0) | (codes >= 0x110000), REPLACEMENT_CHARACTER, codes)
    grid = np.empty((rows, columns), "=u4")
    grid.T[...] = codes.reshape((columns, rows))  # Fortran order: the characters go down the columns
    # Surrogates and values past U+10FFFF are no characters.
    unusable = grid >= 0x110000
    unusable |= (grid >= 0xD800) & (grid <= 0xDFFF)
    np.putmask(grid, unusable, REPLACEMENT_CHARACTER)
    del unusable
    if rows == 1:
        return grid.astype("<u4", copy=False).tobytes().decode("utf-32-le")
    return grid.view(f"=U{columns}")[:, 0]


def _array(payload: memoryview, order: str, depth: int, budget: _Budget, where: str):
    """(name, value) of an miMATRIX element's data."""
    if depth > MAX_DEPTH:
        raise MatFileError(f"{where}: arrays nested more than {MAX_DEPTH} deep")
    budget.charge(OBJECT_BYTES, f"{where}: an array")
    if len(payload) == 0:  # an empty placeholder, as MATLAB writes for empty fields
        return "", np.zeros((0, 0))
    elements = _Elements(payload, order, 0, len(payload), where)
    flags_type, flags = elements.next("array flags")
    if flags_type != 6 or len(flags) != 8:
        raise MatFileError(f"{where}: the array flags are not two uint32")
    flag_word = int(np.frombuffer(flags, order + "u4", 1)[0])
    array_class = flag_word & 0xFF
    is_complex, is_logical = bool(flag_word & 0x800), bool(flag_word & 0x200)
    dims_type, dims_data = elements.next("dimensions")
    if dims_type != 5 or len(dims_data) % 4 or len(dims_data) < 8:
        raise MatFileError(f"{where}: the dimensions are not two or more int32")
    shape = tuple(int(value) for value in np.frombuffer(dims_data, order + "i4"))
    if any(size < 0 for size in shape):
        raise MatFileError(f"{where}: negative dimension in {shape}")
    count = math.prod(shape)
    name_type, name_data = elements.next("array name")
    if name_type not in (1, 2):
        raise MatFileError(f"{where}: the array name is not text (type {name_type})")
    name = bytes(name_data).decode("latin-1")
    inner = f"{where} > {name}" if name else where

    if array_class in NUMERIC_CLASSES:
        real_type, real_data = elements.next("real part")
        real = _numbers(real_type, real_data, order, count, inner)
        if is_complex:
            imaginary_type, imaginary_data = elements.next("imaginary part")
            imaginary = _numbers(imaginary_type, imaginary_data, order, count, inner)
            budget.charge(16 * count, f"{inner}: {count} complex values")
            values = np.empty(count, np.complex128)
            values.real, values.imag = real, imaginary
        elif is_logical:
            budget.charge(count, f"{inner}: {count} logical values")
            values = real != 0
        else:
            values = _as_class(real, np.dtype(NUMERIC_CLASSES[array_class]), budget, inner)
        return name, values.reshape(shape, order="F")
    if array_class == 4:
        char_type, char_data = elements.next("characters")
        return name, _characters(char_type, char_data, order, shape, budget, inner)
    if array_class == 1:
        if count * 8 > len(payload):
            raise MatFileError(f"{inner}: {count} cells cannot fit in {len(payload)} bytes")
        budget.charge(count * OBJECT_BYTES, f"{inner}: {count} cells")
        cells = []
        for index in range(count):
            cell_type, cell_data = elements.next(f"cell {index + 1}")
            if cell_type != MI_MATRIX:
                raise MatFileError(f"{inner}: cell {index + 1} is not an array (type {cell_type})")
            cells.append(_array(cell_data, order, depth + 1, budget, inner)[1])
        return name, cells
    if array_class == 2:
        length_type, length_data = elements.next("field name length")
        if length_type != 5 or len(length_data) != 4:
            raise MatFileError(f"{inner}: the field name length is not one int32")
        length = int(np.frombuffer(length_data, order + "i4", 1)[0])
        names_type, names_data = elements.next("field names")
        if length <= 0 or names_type not in (1, 2) or len(names_data) % length:
            raise MatFileError(f"{inner}: field names of {len(names_data)} bytes do not split into names of {length}")
        n_fields = len(names_data) // length
        if count * n_fields * 8 > len(payload):
            raise MatFileError(f"{inner}: {count} x {n_fields} fields cannot fit in {len(payload)} bytes")
        budget.charge((n_fields + count * (n_fields + 1)) * OBJECT_BYTES, f"{inner}: {count} x {n_fields} fields")
        raw = bytes(names_data)
        fields = [
            raw[index : index + length].split(b"\x00", 1)[0].decode("latin-1") for index in range(0, len(raw), length)
        ]
        records = []
        for index in range(count):
            record = {}
            for field in fields:
                field_type, field_data = elements.next(f"field {field!r} of element {index + 1}")
                if field_type != MI_MATRIX:
                    raise MatFileError(f"{inner}: field {field!r} of element {index + 1} is not an array")
                record[field] = _array(field_data, order, depth + 1, budget, f"{inner}({index + 1}).{field}")[1]
            records.append(record)
        return name, MatStructArray(shape=shape, fields=fields, records=records)
    kind = CLASS_NAMES.get(array_class, f"class {array_class}")
    raise MatFileError(f"{inner}: {kind} arrays are not supported")


def _declared_size(payload: memoryview, order: str, where: str) -> int:
    """The bytes a compressed variable declares: its inner tag, read from the first inflated bytes."""
    peek = zlib.decompressobj()
    head = b""
    try:
        for start in range(0, len(payload), 256):
            head += peek.decompress(payload[start : start + 256], 8 - len(head))
            if len(head) == 8 or peek.eof:
                break
    except zlib.error as error:
        raise MatFileError(f"{where}: compressed data are corrupt ({error})") from None
    if len(head) < 8:
        raise MatFileError(f"{where}: compressed data end before the tag of the array they hold")
    data_type, size = np.frombuffer(head, order + "u4", 2).tolist()
    if data_type != MI_MATRIX:
        raise MatFileError(f"{where}: the compressed element has type {data_type}, not an array")
    return 8 + size


def _inflate(payload: memoryview, declared: int, budget: _Budget, where: str) -> bytearray:
    """The bytes of a compressed variable, no more than the ``declared`` bytes of its tag
    (and up to 7 bytes of padding)."""
    room = declared + 7
    budget.charge(room, f"{where}, declaring {declared} bytes,")
    inflated = bytearray(room)
    filled = 0
    decompressor = zlib.decompressobj()
    try:
        for start in range(0, len(payload), INFLATE_CHUNK):
            piece = decompressor.decompress(payload[start : start + INFLATE_CHUNK], room - filled + 1)
            if len(piece) > room - filled:
                raise MatFileError(f"{where}: compressed data expand past the {declared} bytes their tag declares")
            inflated[filled : filled + len(piece)] = piece
            filled += len(piece)
            if decompressor.eof:
                break
    except zlib.error as error:
        raise MatFileError(f"{where}: compressed data are corrupt ({error})") from None
    if not decompressor.eof:
        raise MatFileError(f"{where}: compressed data are cut short")
    if filled < declared:
        raise MatFileError(f"{where}: compressed data end after {filled} of the {declared} bytes their tag declares")
    del inflated[filled:]
    return inflated


def load_mat(data, *, max_bytes: int | None = None) -> dict[str, object]:
    """The variables of a level-5 MAT-file's bytes, by name.

    Parameters
    ----------
    data : bytes-like
        The whole file.
    max_bytes : int, optional
        What the parser may build (see the module notes); by default
        :func:`gnome.formats._common.decoded_limit` of ``len(data)``.

    Raises
    ------
    MatFileError
        If the header is not a level-5 one (HDF5-based v7.3 files included), an
        element is cut short or inconsistent, compressed data are corrupt or expand
        past their declared size, an array has an unsupported class, or the file
        would decode to more than ``max_bytes``.
    """
    if len(data) < 128:
        raise MatFileError(f"the file has {len(data)} bytes, fewer than the 128-byte header")
    data = memoryview(data)
    if data[:10] == b"MATLAB 7.3":
        raise MatFileError("MATLAB 7.3 (HDF5) MAT-files are not supported; save with -v7")
    if data[:19] != b"MATLAB 5.0 MAT-file":
        raise MatFileError(f"the header text starts {bytes(data[:20])!r}, not 'MATLAB 5.0 MAT-file'")
    indicator = bytes(data[126:128])
    if indicator not in (b"IM", b"MI"):
        raise MatFileError(f"the endian indicator is {indicator!r}, not 'IM' or 'MI'")
    order = "<" if indicator == b"IM" else ">"
    version = int(np.frombuffer(data, order + "u2", 1, 124)[0])
    if version != 0x0100:
        raise MatFileError(f"version 0x{version:04x} is not 0x0100")
    budget = _Budget(decoded_limit(len(data)) if max_bytes is None else max_bytes, len(data))
    # First the top-level elements and what the compressed ones declare, so a file
    # whose variables together declare too much is refused before any is inflated.
    elements = _Elements(data, order, 128, len(data), "top level")
    top_level = []
    while elements.more():
        if len(data) - elements.position < 8 and not any(data[elements.position :]):
            break  # zero padding after the last element
        # A compressed element is not padded: the next one starts right after it.
        data_type, payload = elements.next("variable", padded=False)
        if data_type != MI_COMPRESSED:
            elements.position = min((elements.position + 7) // 8 * 8, len(data))
            top_level.append((data_type, payload, 0))
        else:
            where = f"compressed variable {len(top_level) + 1}"
            top_level.append((data_type, payload, _declared_size(payload, order, where)))
    declared = sum(size for _, _, size in top_level)
    budget.check(declared, f"{sum(1 for *_, size in top_level if size)} compressed variable(s), inflated,")
    variables: dict[str, object] = {}
    for number, (data_type, payload, size) in enumerate(top_level, start=1):
        if data_type == MI_COMPRESSED:
            where = f"compressed variable {number}"
            inflated = _inflate(payload, size, budget, where)
            inner = _Elements(inflated, order, 0, len(inflated), where)
            data_type, payload = inner.next("variable")
        if data_type != MI_MATRIX:
            raise MatFileError(f"a top-level element has type {data_type}, not an array")
        name, value = _array(payload, order, 0, budget, "variable")
        variables[name] = value
    return variables
