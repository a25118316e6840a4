"""The model file, format ``gnome-model`` version 1: reading it and checking all of it.

A model file is UTF-8 JSON.  :func:`read` reads one within a size limit,
:func:`parse` turns its bytes into Python values, and :func:`check` checks every
field and returns the arrays a :class:`gnome.Model` is rebuilt from.  Every
problem is one :class:`ModelFileError` naming the file and the field, for
example ``model.json: components[2].score_std: must be > 0, got 0``.

The rules come in two kinds.  Those of a single field (types, finiteness,
ranges, required and unknown keys) are published as a JSON Schema,
``workflow/schemas/model.schema.json``; those that relate fields (array lengths
against ``n_vars = n_markers * n_dims``, guide columns against guide markers and
axes, one degree for all components...) cannot be said in JSON Schema and are
checked here after it.  The format is described in ``docs/model-file.md``.

This module imports nothing else of the package, so any part of it can raise or
catch :class:`ModelFileError`.  It stays one module of some 700 lines because the
rules between fields are one list read top to bottom against docs/model-file.md;
split, a reviewer would have to piece the format together from several files.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
import sys

import numpy as np

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_CONTAINERS",
    "MAX_DEGREE",
    "MAX_FILE_BYTES",
    "ModelFileError",
    "check",
    "dumps",
    "parse",
    "read",
]

FORMAT_NAME = "gnome-model"
FORMAT_VERSION = 1
MAX_DEGREE = 5

# Python's JSON parser holds up to about 14 bytes of objects per byte of text (short strings and
# integers), so the limit bounds a read's memory at about 250 MB; a plain cubic model of 5000
# markers with 6 components is about 12 MB.
MAX_FILE_BYTES = 16 * 2**20
# Arrays and objects in one file (a model file has about ten per component): `[{},{},...]` would
# otherwise cost some 75 bytes of memory per 3 bytes of text.
MAX_CONTAINERS = 100_000
# Integers above 2**53 are not exact in a 64-bit float, the number type of most JSON readers.
MAX_INTEGER = 2**53
FLOAT_MAX = sys.float_info.max
# How far a component's direction may be from unit length (files written by other tools at
# single precision stay within it).
UNIT_TOLERANCE = 1e-6

ALIGNMENT_METHODS = ("kabsch", "weighted", "umeyama", "affine")
# Guide axes: each of x, y, z at most once, in the order the direction's columns follow.
GUIDE_AXES = (
    "x", "y", "z", "xy", "yx", "xz", "zx", "yz", "zy",
    "xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
)  # fmt: skip

TOP_REQUIRED = ("format", "version", "n_frames", "n_dims", "markers", "mean", "total_variance", "components")
TOP_OPTIONAL = ("model", "guide_set", "alignment", "max_gap_frames")
COMPONENT_KEYS = (
    "name",
    "guide_markers",
    "guide_axes",
    "guide_columns",
    "degree",
    "direction",
    "score_mean",
    "score_std",
    "score_min",
    "score_max",
    "coefficients",
    "variance_explained",
)
ALIGNMENT_REQUIRED = ("method", "reference_markers", "reference")
ALIGNMENT_OPTIONAL = ("weights",)

_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f]")


class ModelFileError(ValueError):
    """A model file that is not a valid ``gnome-model`` version 1 file.

    Attributes
    ----------
    source : str
        The file (or what the document came from).
    field : str or None
        The field, as ``components[2].score_std``; None for the file as a whole.
    problem : str
        What is wrong, and what came.
    kind : str
        ``"file"`` (missing, unreadable, too large), ``"json"`` (not UTF-8 JSON text, or
        text JSON leaves undefined: a key twice, NaN, an unpaired surrogate), ``"schema"``
        (a rule of ``model.schema.json``) or ``"consistency"`` (a rule relating fields,
        beyond what the schema can state).
    """

    def __init__(self, source, field, problem, kind="schema"):
        self.source = str(source)
        self.field = field
        self.problem = problem
        self.kind = kind
        super().__init__(f"{self.source}: {field}: {problem}" if field else f"{self.source}: {problem}")

    def __reduce__(self):
        return type(self), (self.source, self.field, self.problem, self.kind)


# ---------------------------------------------------------------------- reading


class _NotJSON(float):
    """NaN, Infinity or -Infinity written in a file: Python's json reads them, JSON has no such numbers."""

    literal = "NaN"


def _constant(literal):
    value = _NotJSON(literal.replace("Infinity", "inf"))
    value.literal = literal
    return value


def _integer(literal):
    # A longer literal is beyond any float (and beyond Python's int-from-text limit); as a float it
    # becomes inf, which the field's check reports.
    return int(literal) if len(literal.lstrip("-")) <= 308 else float(literal)


class _Duplicated(dict):
    """An object whose text gave some key more than once (the last value is kept)."""

    __slots__ = ("duplicates",)


def _object(pairs):
    document = dict(pairs)
    if len(document) == len(pairs):
        return document
    seen, duplicates = set(), []
    for key, _ in pairs:
        if key in seen and key not in duplicates:
            duplicates.append(key)
        seen.add(key)
    duplicated = _Duplicated(pairs)
    duplicated.duplicates = tuple(duplicates)
    return duplicated


def _size(n_bytes):
    return f"{n_bytes / 2**20:.1f} MiB ({n_bytes} bytes)" if n_bytes >= 2**20 else f"{n_bytes} bytes"


def read(path, *, max_bytes=MAX_FILE_BYTES):
    """The parsed JSON of the model file ``path``, at most ``max_bytes`` long.

    The size is checked before anything is read; a missing, unreadable or too large
    file, or one that is not UTF-8 JSON, raises :class:`ModelFileError`.
    """
    source = str(path)
    try:
        status = os.stat(path)
        if stat.S_ISDIR(status.st_mode):
            raise ModelFileError(source, None, "is a directory, not a model file", "file")
        if not stat.S_ISREG(status.st_mode):
            raise ModelFileError(source, None, "is not a regular file, so it is not read as a model file", "file")
        if status.st_size > max_bytes:
            raise ModelFileError(source, None, _too_large(status.st_size, max_bytes), "file")
        with open(path, "rb") as stream:
            data = stream.read(max_bytes + 1)
    except FileNotFoundError:
        raise ModelFileError(source, None, "no such model file", "file") from None
    except PermissionError:
        raise ModelFileError(source, None, "cannot be read (permission denied)", "file") from None
    except OSError as error:
        raise ModelFileError(source, None, f"cannot be read ({error.strerror or error})", "file") from None
    if len(data) > max_bytes:  # the file grew while it was read
        raise ModelFileError(source, None, _too_large(len(data), max_bytes), "file")
    return parse(data, source=source)


def _too_large(size, max_bytes):
    return (
        f"is {_size(size)}, larger than the limit of {_size(max_bytes)} for a model file "
        "(Model.load(path, max_bytes=...) reads larger files)"
    )


def parse(data, *, source="model"):
    """Python values of the JSON text ``data`` (bytes, UTF-8), or :class:`ModelFileError`.

    Numbers beyond the range of a 64-bit float become ``inf`` and ``NaN``/``Infinity``
    literals become marked floats, so that :func:`check` names the field that holds them;
    an object that gives a key twice is marked likewise.
    """
    if isinstance(data, str):
        data = data.encode("utf-8", "surrogatepass")
    containers = data.count(b"[") + data.count(b"{")
    if containers > MAX_CONTAINERS:
        raise ModelFileError(
            source,
            None,
            f"has {containers} opening brackets, more than the {MAX_CONTAINERS} arrays and objects "
            "a model file may hold",
            "json",
        )
    if not data.strip():
        raise ModelFileError(source, None, "is empty", "json")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ModelFileError(
            source,
            None,
            f"is not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start}: {error.reason})",
            "json",
        ) from None
    try:
        return json.loads(text, parse_int=_integer, parse_constant=_constant, object_pairs_hook=_object)
    except RecursionError:
        raise ModelFileError(source, None, "nests arrays or objects too deeply to be read", "json") from None
    except json.JSONDecodeError as error:
        raise ModelFileError(
            source, None, f"is not valid JSON ({error.msg} at line {error.lineno}, column {error.colno})", "json"
        ) from None


def dumps(document):
    """The text of a model file: JSON, one space of indent, no NaN, a final newline.

    Floats are written by ``repr``, so every float64 reads back to the same bits.
    """
    return json.dumps(document, indent=1, allow_nan=False) + "\n"


# ---------------------------------------------------------------------- checking


def _join(field, key):
    if isinstance(key, int):
        return f"{field}[{key}]"
    if not key.isidentifier():
        key = f"[{_shorten(repr(key))}]"
        return f"{field}{key}" if field else key
    return f"{field}.{key}" if field else key


def _shorten(text, limit=60):
    return text if len(text) <= limit else f"{text[: limit - 3]}..."


def _describe(value):
    """What a JSON value is, briefly (never the whole of an array or object)."""
    if value is None:
        return "null"
    if value is True or value is False:
        return "true" if value else "false"
    if isinstance(value, _NotJSON):
        return f"{value.literal} (not a JSON number)"
    if isinstance(value, float):
        if math.isnan(value):
            return "NaN (not a JSON number)"
        if math.isinf(value):
            return "a number beyond the range of a 64-bit float"
        return repr(float(value))
    if isinstance(value, int):
        text = repr(value)
        return text if len(text) <= 30 else f"an integer of {len(text.lstrip('-'))} digits"
    if isinstance(value, str):
        return f"the string {_shorten(repr(value))}"
    if isinstance(value, list):
        return f"an array of {_plural(len(value), 'item')}"
    if isinstance(value, dict):
        return "an object"
    return f"a {type(value).__name__}"


def _plural(n, word):
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class _Checker:
    """The checks of a document, each raising at the first problem it finds."""

    def __init__(self, source):
        self.source = source

    def fail(self, field, problem, kind="schema"):
        raise ModelFileError(self.source, field, problem, kind)

    # ---- single fields: the rules of model.schema.json
    def object(self, value, field, required, optional, what):
        if not isinstance(value, dict):
            self.fail(field, f"must be an object, got {_describe(value)}")
        if isinstance(value, _Duplicated):
            self.fail(field, f"gives the key {_shorten(repr(value.duplicates[0]))} more than once", "json")
        for key in required:
            if key not in value:
                self.fail(_join(field, key), "is missing")
        known = (*required, *optional)
        for key in value:
            if key not in known:
                self.fail(_join(field, key), f"is not a key of {what} (the keys are: {', '.join(known)})")
        return value

    def integer(self, value, field, minimum, maximum=MAX_INTEGER):
        if not _is_number(value) or (isinstance(value, float) and not value.is_integer()):
            self.fail(field, f"must be an integer, got {_describe(value)}")
        if value < minimum:
            self.fail(field, f"must be >= {minimum}, got {_describe(value)}")
        if value > maximum:
            self.fail(field, f"must be <= {maximum}, got {_describe(value)}")
        return int(value)

    def non_finite(self, field, value):
        kind = "json" if isinstance(value, _NotJSON) or math.isnan(value) else "schema"
        self.fail(field, f"must be a finite number, got {_describe(value)}", kind)

    def number(self, value, field, *, positive=False, minimum=None):
        if not _is_number(value):
            self.fail(field, f"must be a number, got {_describe(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            self.non_finite(field, value)
        if isinstance(value, int) and abs(value) > FLOAT_MAX:
            self.non_finite(field, math.inf)
        if positive and not value > 0:
            self.fail(field, f"must be > 0, got {_describe(value)}")
        if minimum is not None and value < minimum:
            self.fail(field, f"must be >= {minimum}, got {_describe(value)}")
        return float(value)

    def vector(self, value, field):
        """A non-empty array of finite numbers, as float64."""
        if not isinstance(value, list):
            self.fail(field, f"must be an array of numbers, got {_describe(value)}")
        if not value:
            self.fail(field, "must not be empty")
        if set(map(type, value)) <= {int, float}:
            try:
                array = np.array(value, dtype=np.float64)
            except OverflowError:  # an integer beyond any float, in a document built in Python
                pass
            else:
                finite = np.isfinite(array)
                if finite.all():
                    return array
                index = int(np.argmin(finite))
                self.non_finite(_join(field, index), value[index])
        return np.array([self.number(item, _join(field, index)) for index, item in enumerate(value)])

    def matrix(self, value, field, *, min_rows=1, max_rows=None, what="rows"):
        if not isinstance(value, list):
            self.fail(field, f"must be an array of {what} (arrays of numbers), got {_describe(value)}")
        if len(value) < min_rows or (max_rows is not None and len(value) > max_rows):
            bounds = f"at least {min_rows}" if max_rows is None else f"{min_rows} to {max_rows}"
            self.fail(field, f"must have {bounds} {what}, got {len(value)}")
        return [self.vector(row, _join(field, index)) for index, row in enumerate(value)]

    def name(self, value, field):
        if not isinstance(value, str):
            self.fail(field, f"must be a string, got {_describe(value)}")
        if not value:
            self.fail(field, "must not be empty")
        control = _CONTROL.search(value)
        if control:
            self.fail(
                field,
                f"contains the control character U+{ord(control.group()):04X} at position {control.start()} "
                f"(in {_shorten(repr(value))})",
            )
        try:
            value.encode("utf-8")
        except UnicodeEncodeError as error:
            self.fail(
                field,
                f"contains an unpaired surrogate U+{ord(value[error.start]):04X} at position {error.start}, "
                "which is not Unicode text",
                "json",
            )
        return value

    def optional_name(self, value, field):
        return None if value is None else self.name(value, field)

    def names(self, value, field):
        """A non-empty array of distinct names."""
        if not isinstance(value, list):
            self.fail(field, f"must be an array of strings, got {_describe(value)}")
        if not value:
            self.fail(field, "must not be empty")
        first = {}
        for index, item in enumerate(value):
            self.name(item, _join(field, index))
            if item in first:
                self.fail(_join(field, index), f"{_shorten(repr(item))} repeats {_join(field, first[item])}")
            first[item] = index
        return list(value)

    def top(self, document):
        if not isinstance(document, dict):
            self.fail(None, f"must be a JSON object (a {FORMAT_NAME} file), got {_describe(document)}")
        if isinstance(document, _Duplicated):
            self.fail(None, f"gives the key {document.duplicates[0]!r} more than once", "json")
        if "format" not in document:
            self.fail("format", f"is missing: not a {FORMAT_NAME} file")
        if document["format"] != FORMAT_NAME or not isinstance(document["format"], str):
            self.fail("format", f"not a {FORMAT_NAME} file (format is {_describe(document['format'])})")
        version = document.get("version")
        if not _is_number(version) or version != FORMAT_VERSION:
            self.fail(
                "version",
                f"format version {_describe(version)} is not supported (this reads version {FORMAT_VERSION})",
            )
        self.object(document, None, TOP_REQUIRED, TOP_OPTIONAL, f"a {FORMAT_NAME} file")
        content = {
            "n_frames": self.integer(document["n_frames"], "n_frames", 1),
            "n_dims": self.n_dims(document["n_dims"]),
            "markers": None if document["markers"] is None else self.names(document["markers"], "markers"),
            "mean": self.vector(document["mean"], "mean"),
            "total_variance": self.number(document["total_variance"], "total_variance", positive=True),
        }
        components = document["components"]
        if not isinstance(components, list):
            self.fail("components", f"must be an array of components, got {_describe(components)}")
        if not components:
            self.fail("components", "must not be empty")
        content["components"] = [self.component(c, _join("components", k)) for k, c in enumerate(components)]
        alignment = document.get("alignment")
        content["alignment"] = None if alignment is None else self.alignment(alignment, "alignment")
        gap = document.get("max_gap_frames")
        content["max_gap_frames"] = None if gap is None else self.integer(gap, "max_gap_frames", 0)
        content["model"] = self.optional_name(document.get("model"), "model")
        content["guide_set"] = self.optional_name(document.get("guide_set"), "guide_set")
        return content

    def n_dims(self, value):
        if not _is_number(value) or value not in (2, 3):
            self.fail("n_dims", f"must be 2 or 3, got {_describe(value)}")
        return int(value)

    def component(self, value, field):
        self.object(value, field, COMPONENT_KEYS, (), "a component")
        guide_markers = value["guide_markers"]
        guide_axes = value["guide_axes"]
        if guide_axes is not None and guide_axes not in GUIDE_AXES:
            self.fail(
                _join(field, "guide_axes"),
                f"must be null or letters x, y, z, each at most once (such as 'yz'), got {_describe(guide_axes)}",
            )
        columns = value["guide_columns"]
        if columns is not None:
            columns = self.columns(columns, _join(field, "guide_columns"))
        return {
            "name": self.name(value["name"], _join(field, "name")),
            "guide_markers": (
                None if guide_markers is None else self.names(guide_markers, _join(field, "guide_markers"))
            ),
            "guide_axes": guide_axes,
            "guide_columns": columns,
            "degree": self.integer(value["degree"], _join(field, "degree"), 1, MAX_DEGREE),
            "direction": self.vector(value["direction"], _join(field, "direction")),
            "score_mean": self.number(value["score_mean"], _join(field, "score_mean")),
            "score_std": self.number(value["score_std"], _join(field, "score_std"), positive=True),
            "score_min": self.number(value["score_min"], _join(field, "score_min")),
            "score_max": self.number(value["score_max"], _join(field, "score_max")),
            "coefficients": self.matrix(
                value["coefficients"], _join(field, "coefficients"), min_rows=2, max_rows=MAX_DEGREE + 1
            ),
            "variance_explained": self.number(value["variance_explained"], _join(field, "variance_explained")),
        }

    def columns(self, value, field):
        if not isinstance(value, list):
            self.fail(field, f"must be null or an array of column indices, got {_describe(value)}")
        if not value:
            self.fail(field, "must not be empty (null for a component of all columns)")
        columns = [self.integer(item, _join(field, index), 0) for index, item in enumerate(value)]
        first = {}
        for index, column in enumerate(columns):
            if column in first:
                self.fail(_join(field, index), f"{column} repeats {_join(field, first[column])}")
            first[column] = index
        return np.array(columns, dtype=np.intp)

    def alignment(self, value, field):
        self.object(value, field, ALIGNMENT_REQUIRED, ALIGNMENT_OPTIONAL, "the alignment")
        method = value["method"]
        if method not in ALIGNMENT_METHODS or not isinstance(method, str):
            self.fail(_join(field, "method"), f"must be one of {', '.join(ALIGNMENT_METHODS)}, got {_describe(method)}")
        reference_markers = self.names(value["reference_markers"], _join(field, "reference_markers"))
        weights = value.get("weights")
        if weights is not None:
            where = _join(field, "weights")
            if not isinstance(weights, dict):
                self.fail(where, f"must be null or an object of marker -> weight, got {_describe(weights)}")
            if isinstance(weights, _Duplicated):
                self.fail(where, f"gives the key {weights.duplicates[0]!r} more than once", "json")
            if not weights:
                self.fail(where, "must not be empty (null for equal weights)")
            weights = {
                self.name(marker, where): self.number(weight, _join(where, marker), minimum=0)
                for marker, weight in weights.items()
            }
        checked = {
            "method": method,
            "reference_markers": reference_markers,
            "reference": self.matrix(value["reference"], _join(field, "reference"), what="rows (one per marker)"),
        }
        if "weights" in value:
            checked["weights"] = weights
        return checked

    # ---- rules relating fields (not expressible in JSON Schema)
    def consistency(self, content, columns_of):
        def fail(field, problem):
            self.fail(field, problem, "consistency")

        n_dims, markers, mean = content["n_dims"], content["markers"], content["mean"]
        n_vars = mean.size
        if markers is not None:
            if len(markers) * n_dims != n_vars:
                fail(
                    "markers",
                    f"{_plural(len(markers), 'marker')} x {n_dims} dimensions make {len(markers) * n_dims} "
                    f"columns, but mean has {n_vars} values (one per column)",
                )
        elif n_vars % n_dims:
            fail("mean", f"has {n_vars} values, not a whole number of {n_dims}-D markers (n_dims is {n_dims})")
        columns_text = f"the model has {n_vars} columns"
        components = content["components"]
        degree = components[0]["degree"]
        guided = components[0]["guide_columns"] is not None
        names = {}
        for k, component in enumerate(components):
            field = _join("components", k)
            if component["degree"] != degree:
                fail(
                    _join(field, "degree"),
                    f"is {component['degree']}, but components[0].degree is {degree} (one degree for all components)",
                )
            if component["name"] in names:
                fail(_join(field, "name"), f"{component['name']!r} repeats {names[component['name']]}.name")
            names[component["name"]] = field
            columns = component["guide_columns"]
            if (columns is not None) != guided:
                fail(
                    _join(field, "guide_columns"),
                    f"is {'an array' if columns is not None else 'null'}, but components[0].guide_columns is "
                    f"{'an array' if guided else 'null'} (a model is guided in every component or in none)",
                )
            if columns is None:
                for key in ("guide_markers", "guide_axes"):
                    if component[key] is not None:
                        fail(_join(field, key), "must be null when guide_columns is null (a plain component)")
                expected = n_vars
            else:
                self.guide(component, field, columns, n_vars, n_dims, markers, columns_of)
                expected = columns.size
            direction = component["direction"]
            if direction.size != expected:
                fail(
                    _join(field, "direction"),
                    f"has {direction.size} values, but "
                    + (f"guide_columns has {expected}" if guided else f"{columns_text} (a plain component)"),
                )
            with np.errstate(over="ignore"):
                norm = float(np.sqrt(np.sum(direction**2)))
            if not abs(norm - 1.0) <= UNIT_TOLERANCE:
                fail(
                    _join(field, "direction"),
                    f"has length {norm:.9g}; a direction is a unit vector (within {UNIT_TOLERANCE:g})",
                )
            rows = component["coefficients"]
            if len(rows) != degree + 1:
                fail(
                    _join(field, "coefficients"),
                    f"has {_plural(len(rows), 'row')}, but degree {degree} needs {degree + 1} (degree + 1)",
                )
            for row_index, row in enumerate(rows):
                if row.size != n_vars:
                    fail(_join(_join(field, "coefficients"), row_index), f"has {row.size} values, but {columns_text}")
            if component["score_min"] > component["score_max"]:
                fail(
                    _join(field, "score_min"),
                    f"is {component['score_min']!r}, above score_max {component['score_max']!r}",
                )
        alignment = content["alignment"]
        if alignment is not None:
            self.alignment_consistency(alignment, n_dims)

    def guide(self, component, field, columns, n_vars, n_dims, markers, columns_of):
        def fail(key, problem):
            self.fail(_join(field, key), problem, "consistency")

        beyond = columns[columns >= n_vars]
        if beyond.size:
            index = int(np.argmax(columns >= n_vars))
            self.fail(
                _join(_join(field, "guide_columns"), index),
                f"{int(beyond[0])} is out of range: the model has {n_vars} columns (0 to {n_vars - 1})",
                "consistency",
            )
        guide_markers = component["guide_markers"]
        if markers is None:
            if guide_markers is not None:
                fail("guide_markers", "must be null when the file's markers is null")
            return
        if guide_markers is None:
            fail("guide_markers", "is null, but the file names its markers (a guided component lists its own)")
        own = list(dict.fromkeys(markers[int(c) // n_dims] for c in columns))
        if guide_markers != own:
            fail(
                "guide_markers",
                f"{_shorten(repr(guide_markers))} are not the markers of guide_columns ({_shorten(repr(own))})",
            )
        axes = component["guide_axes"]
        if axes is not None and columns_of is not None:
            context = _join(field, "guide_axes")
            try:
                expected = np.asarray(columns_of(markers, guide_markers, axes, n_dims=n_dims, context=context))
            except ValueError as error:
                problem = str(error).removeprefix(f"{context}: ")
                self.fail(context, problem, "consistency")
            if expected.shape != columns.shape or np.any(expected != columns):
                fail(
                    "guide_columns",
                    f"{_shorten(repr(columns.tolist()))} are not the columns of guide_markers with guide_axes "
                    f"{axes!r} ({_shorten(repr(expected.tolist()))})",
                )

    def alignment_consistency(self, alignment, n_dims):
        def fail(field, problem):
            self.fail(field, problem, "consistency")

        method, markers = alignment["method"], alignment["reference_markers"]
        needed = n_dims + 1 if method == "affine" else n_dims
        if len(markers) < needed:
            fail(
                "alignment.reference_markers",
                f"has {_plural(len(markers), 'marker')}, but method {method!r} needs at least {needed} in {n_dims}-D",
            )
        rows = alignment["reference"]
        if len(rows) != len(markers):
            fail(
                "alignment.reference",
                f"has {_plural(len(rows), 'row')}, but there are "
                f"{_plural(len(markers), 'reference marker')} (one row each)",
            )
        for index, row in enumerate(rows):
            if row.size != n_dims:
                fail(f"alignment.reference[{index}]", f"has {row.size} values, but n_dims is {n_dims}")
        weights = alignment.get("weights")
        if weights is not None:
            missing = [m for m in markers if m not in weights]
            extra = [m for m in weights if m not in markers]
            if missing or extra:
                fail(
                    "alignment.weights",
                    "must give one weight per reference marker"
                    + (f"; missing: {_shorten(repr(missing))}" if missing else "")
                    + (f"; not reference markers: {_shorten(repr(extra))}" if extra else ""),
                )
            if not sum(weights.values()) > 0:
                fail("alignment.weights", "are all 0; at least one weight must be > 0")


def check(document, *, source="model", columns_of=None):
    """Check a parsed model file completely; returns its content for :class:`gnome.Model`.

    Parameters
    ----------
    document : the parsed JSON (:func:`parse`, or a dict built in Python)
    source : str
        What the document is called in messages (the file's path).
    columns_of : callable or None
        ``columns_of(markers, guide_markers, axes, n_dims=..., context=...)`` giving a guided
        component's columns (:func:`gnome.model.guide_columns`); with it, guide columns are
        checked against their guide markers and axes.

    Returns
    -------
    dict
        ``n_frames``, ``n_dims``, ``markers`` (list or None), ``mean`` (ndarray, shape (n_vars,)),
        ``total_variance``, ``alignment`` (dict with ``reference`` as lists, or None),
        ``max_gap_frames``, ``model``, ``guide_set`` and ``components``: a list of dicts with
        ``guide_columns`` (ndarray of int or None), ``direction`` (ndarray),
        ``coefficients`` (ndarray, shape (degree + 1, n_vars)) and the scalars as floats.

    Raises
    ------
    ModelFileError
        At the first problem: first every field on its own, as the JSON Schema
        ``model.schema.json`` states them, then the rules relating fields.
    """
    checker = _Checker(str(source))
    content = checker.top(document)
    checker.consistency(content, columns_of)
    for component in content["components"]:
        component["coefficients"] = np.vstack(component["coefficients"])
    alignment = content["alignment"]
    if alignment is not None:
        alignment["reference"] = [row.tolist() for row in alignment["reference"]]
    return content
