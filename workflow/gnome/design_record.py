"""The record of a guide design session, as the guide designer page exports it.

The page (:mod:`gnome.designer`) exports a JSON file of format ``gnome-designer-session``
version 1 (docs/designer.md): the session's size and markers, the degree, the guide set's name,
and per accepted step the plain component of the residual at that step, the guide chosen (name,
markers, axes), what its component explained and what plain PCA explained with as many
components. :func:`read_design_record` reads such a file for the audit, refusing before any use
a file that is too large, nested too deep, not JSON, of another format or version, or with a
field missing or of the wrong kind: one :class:`DesignRecordError` naming the file and the
field. Fields the format does not define are ignored.

:func:`design_steps` lays the steps out as a table; :func:`record_problems` says where a record
does not fit the run's data (its markers not among the run's, another number of dimensions):
the audit reports these beside the record rather than refusing it.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass

import pandas as pd

from .model import MAX_DEGREE, guide_axis_letters

__all__ = [
    "COMPONENT_MEASURES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_RECORD_BYTES",
    "MAX_RECORD_DEPTH",
    "PCA_MEASURES",
    "STEP_COLUMNS",
    "DesignRecord",
    "DesignRecordError",
    "DesignStep",
    "design_steps",
    "parse_design_record",
    "read_design_record",
    "record_problems",
]

FORMAT_NAME = "gnome-designer-session"
FORMAT_VERSION = 1
#: A session of a few hundred steps over a hundred markers takes under a megabyte; room fourfold.
MAX_RECORD_BYTES = 4 * 1024 * 1024
#: The format nests five deep (record, steps, step, plain, moves_most); a little room above.
MAX_RECORD_DEPTH = 8
#: The measures of a component, as the page's ``measures()`` gives them.
COMPONENT_MEASURES = ("component_variance", "relative_variance", "variance_explained", "mean_marker_error_mm")
#: The measures of plain PCA with as many components, as the page's ``pcaMeasures()`` gives them.
PCA_MEASURES = ("variance_explained", "mean_marker_error_mm")
#: What a step's table lists, in order (see :func:`design_steps`).
STEP_COLUMNS = (
    "step", "guide", "markers", "axes", "degree", "plain_share", "guided_share", "variance_explained",
    "plain_pca_variance_explained",
)

#: A JSON string, or a bracket outside strings. The closing quote is optional, so that the match
#: never fails and is never retried inside an unterminated string: the scan stays linear.
_STRING_OR_BRACKET = re.compile(r'"(?:[^"\\]+|\\.)*"?|[\[\]{}]', re.DOTALL)


class DesignRecordError(ValueError):
    """A design record that cannot be read: the message names the file and the field."""


@dataclass(frozen=True)
class DesignStep:
    """One accepted step: the plain component before it, the guide chosen, what it explained.

    ``plain`` and ``explained`` map :data:`COMPONENT_MEASURES` to floats (``plain`` is None when
    the page had no plain component at that step); ``plain_pca`` maps :data:`PCA_MEASURES` to
    floats, or is None when plain PCA has fewer components than the step's number.
    """

    step: int
    guide_name: str
    markers: tuple[str, ...]
    axes: str
    plain: dict | None
    moves_most: tuple[str, ...]
    explained: dict
    plain_pca: dict | None


@dataclass(frozen=True)
class DesignRecord:
    """A design session's record (format ``gnome-designer-session`` version 1)."""

    source: str
    n_frames: int
    n_dims: int
    markers: tuple[str, ...]
    degree: int
    guide_set: str | None
    replayed_from: str | None
    total_variance: float
    steps: tuple[DesignStep, ...]


def _kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value[:60]!r}"
    return f"a JSON {'list' if isinstance(value, list) else 'object'}"


class _Fields:
    """Checks of one record's fields, each error naming the file and the field."""

    def __init__(self, source):
        self.source = source

    def fail(self, field, expected, value):
        raise DesignRecordError(f"design record {self.source}: field {field}: expected {expected}, got {_kind(value)}")

    def get(self, mapping, key, field):
        if key not in mapping:
            raise DesignRecordError(f"design record {self.source}: field {field}{key} is missing")
        return mapping[key]

    def object(self, value, field):
        if not isinstance(value, dict):
            self.fail(field, "a JSON object", value)
        return value

    def integer(self, value, field, low, high=None):
        if isinstance(value, bool) or not isinstance(value, int) or value < low or (high is not None and value > high):
            self.fail(field, f"an integer from {low}" + (f" to {high}" if high is not None else " up"), value)
        return value

    def number(self, value, field):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(field, "a finite number", value)
        return float(value)

    def string(self, value, field, *, empty=False, null=False):
        if value is None and null:
            return None
        if not isinstance(value, str) or (not empty and not value):
            self.fail(field, "a non-empty string" + (" or null" if null else ""), value)
        return value

    def strings(self, value, field, *, empty=False):
        if not isinstance(value, list) or (not empty and not value):
            self.fail(field, "a " + ("" if empty else "non-empty ") + "list of strings", value)
        return tuple(self.string(item, f"{field}[{index}]") for index, item in enumerate(value))

    def measures(self, value, field, names, *, null=False):
        if value is None and null:
            return None
        self.object(value, field)
        return {name: self.number(self.get(value, name, f"{field}."), f"{field}.{name}") for name in names}


def _check_depth(text, source, max_depth):
    """Refuse nesting deeper than ``max_depth`` before the parser recurses into it."""
    depth = deepest = 0
    for bracket in _STRING_OR_BRACKET.finditer(text):
        if bracket.group()[0] == '"':
            continue
        depth += 1 if bracket.group() in "[{" else -1
        if depth > deepest:
            deepest = depth
            if deepest > max_depth:
                raise DesignRecordError(
                    f"design record {source}: nested deeper than {max_depth} lists and objects "
                    f"(at character {bracket.start()}); the format nests 5 deep"
                )


def _no_repeated_keys(pairs, source):
    keys = [key for key, _ in pairs]
    repeated = sorted({key for key in keys if keys.count(key) > 1})
    if repeated:
        raise DesignRecordError(f"design record {source}: field {repeated[0]!r} is given twice in one object")
    return dict(pairs)


def _refuse_constant(name, source):
    raise DesignRecordError(f"design record {source}: holds {name}, which is not JSON; numbers must be finite")


def parse_design_record(text: str, *, source: str = "<text>", max_depth: int = MAX_RECORD_DEPTH) -> DesignRecord:
    """A design record from its JSON text; ``source`` names it in errors.

    Raises
    ------
    DesignRecordError
        When the text is nested deeper than ``max_depth``, is not JSON, is not format
        ``gnome-designer-session`` version 1, or a field is missing or of the wrong kind.
    """
    _check_depth(text, source, max_depth)
    try:
        data = json.loads(
            text,
            object_pairs_hook=lambda pairs: _no_repeated_keys(pairs, source),
            parse_constant=lambda name: _refuse_constant(name, source),
        )
    except json.JSONDecodeError as error:
        raise DesignRecordError(
            f"design record {source}: not JSON (line {error.lineno}, column {error.colno}: {error.msg}); "
            "a cut-off file ends like this"
        ) from None
    except DesignRecordError:
        raise
    except ValueError as error:  # an integer of more digits than Python converts
        raise DesignRecordError(f"design record {source}: not readable as JSON: {error}") from None
    fields = _Fields(source)
    if not isinstance(data, dict):
        raise DesignRecordError(
            f"design record {source}: expected a JSON object of format {FORMAT_NAME!r}, got {_kind(data)}"
        )
    name = fields.get(data, "format", "")
    if name != FORMAT_NAME:
        fields.fail("format", repr(FORMAT_NAME) + " (a session record exported by the guide designer)", name)
    version = fields.get(data, "version", "")
    if isinstance(version, bool) or version != FORMAT_VERSION:
        fields.fail("version", f"{FORMAT_VERSION} (this gnoME reads version {FORMAT_VERSION})", version)

    n_frames = fields.integer(fields.get(data, "n_frames", ""), "n_frames", 2)
    n_dims = fields.integer(fields.get(data, "n_dims", ""), "n_dims", 2, 3)
    markers = fields.strings(fields.get(data, "markers", ""), "markers")
    repeated = sorted({m for m in markers if markers.count(m) > 1})
    if repeated:
        raise DesignRecordError(f"design record {source}: field markers: names repeat: {repeated[:5]}")
    degree = fields.integer(fields.get(data, "degree", ""), "degree", 1, MAX_DEGREE)
    guide_set = fields.string(fields.get(data, "guide_set", ""), "guide_set", null=True)
    replayed_from = fields.string(fields.get(data, "replayed_from", ""), "replayed_from", null=True)
    total_variance = fields.number(fields.get(data, "total_variance", ""), "total_variance")
    listed = fields.get(data, "steps", "")
    if not isinstance(listed, list):
        fields.fail("steps", "a list of steps", listed)
    letters = guide_axis_letters(n_dims)
    known = set(markers)
    steps = []
    for index, entry in enumerate(listed):
        where = f"steps[{index}]"
        fields.object(entry, where)
        step = fields.integer(fields.get(entry, "step", f"{where}."), f"{where}.step", 1)
        if step != index + 1:
            fields.fail(f"{where}.step", f"{index + 1} (steps are numbered from 1 in order)", step)
        guide = fields.object(fields.get(entry, "guide", f"{where}."), f"{where}.guide")
        guide_name = fields.string(fields.get(guide, "name", f"{where}.guide."), f"{where}.guide.name")
        guide_markers = fields.strings(fields.get(guide, "markers", f"{where}.guide."), f"{where}.guide.markers")
        unknown = [m for m in guide_markers if m not in known]
        if unknown:
            raise DesignRecordError(
                f"design record {source}: field {where}.guide.markers: {unknown[0]!r} is not one of the "
                "record's markers (field markers)"
            )
        axes = fields.string(fields.get(guide, "axes", f"{where}.guide."), f"{where}.guide.axes")
        if any(letter not in letters for letter in axes) or len(set(axes)) != len(axes):
            fields.fail(f"{where}.guide.axes", f"distinct letters of {letters!r} ({n_dims}-D data)", axes)
        plain = fields.get(entry, "plain", f"{where}.")
        moves_most = ()
        if plain is not None:
            fields.object(plain, f"{where}.plain")
            moves_most = fields.strings(plain.get("moves_most", []), f"{where}.plain.moves_most", empty=True)
        steps.append(
            DesignStep(
                step=step,
                guide_name=guide_name,
                markers=guide_markers,
                axes=axes,
                plain=fields.measures(plain, f"{where}.plain", COMPONENT_MEASURES, null=True),
                moves_most=moves_most,
                explained=fields.measures(
                    fields.get(entry, "explained", f"{where}."), f"{where}.explained", COMPONENT_MEASURES
                ),
                plain_pca=fields.measures(
                    fields.get(entry, "plain_pca", f"{where}."), f"{where}.plain_pca", PCA_MEASURES, null=True
                ),
            )
        )
    return DesignRecord(
        source=source,
        n_frames=n_frames,
        n_dims=n_dims,
        markers=markers,
        degree=degree,
        guide_set=guide_set,
        replayed_from=replayed_from,
        total_variance=total_variance,
        steps=tuple(steps),
    )


def read_design_record(path: str | os.PathLike, *, max_bytes: int = MAX_RECORD_BYTES) -> DesignRecord:
    """Read a design session's record (the guide designer's "Export the session record").

    Parameters
    ----------
    path : path-like
        A JSON file of format ``gnome-designer-session`` version 1, UTF-8.
    max_bytes : int
        Larger files are refused before they are read.

    Raises
    ------
    DesignRecordError
        Naming the file and the field (see :func:`parse_design_record`), or when the file does
        not exist, is larger than ``max_bytes`` or is not UTF-8.
    """
    source = os.fspath(path)
    try:
        with open(path, "rb") as stream:
            size = os.fstat(stream.fileno()).st_size
            if size > max_bytes:
                raise DesignRecordError(f"design record {source}: {size} bytes, more than the limit of {max_bytes}")
            raw = stream.read(max_bytes + 1)
    except FileNotFoundError:
        raise DesignRecordError(f"design record {source}: no such file") from None
    except IsADirectoryError:
        raise DesignRecordError(f"design record {source}: is a folder, not a file") from None
    if len(raw) > max_bytes:  # grew since its size was read
        raise DesignRecordError(f"design record {source}: more than the limit of {max_bytes} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise DesignRecordError(f"design record {source}: not UTF-8 text (byte {error.start})") from None
    return parse_design_record(text, source=source)


def design_steps(record: DesignRecord) -> pd.DataFrame:
    """The record's steps as a table, one row per step.

    Returns
    -------
    DataFrame with the columns of :data:`STEP_COLUMNS`: ``step`` (int), ``guide`` (its name),
    ``markers`` (joined by ", "), ``axes``, ``degree`` (the session's, int), ``plain_share`` (the
    share of the remaining variance the plain component took at that step; NaN without one),
    ``guided_share`` (the share the guide's component took), ``variance_explained`` (by the
    design up to that step) and ``plain_pca_variance_explained`` (by plain PCA with as many
    components; NaN beyond its rank).
    """
    rows = [
        (
            step.step,
            step.guide_name,
            ", ".join(step.markers),
            step.axes,
            record.degree,
            step.plain["relative_variance"] if step.plain else math.nan,
            step.explained["relative_variance"],
            step.explained["variance_explained"],
            step.plain_pca["variance_explained"] if step.plain_pca else math.nan,
        )
        for step in record.steps
    ]
    table = pd.DataFrame(rows, columns=list(STEP_COLUMNS))
    return table.astype({"step": "int64", "degree": "int64", "guide": object, "markers": object, "axes": object})


def record_problems(record: DesignRecord, markers, *, n_dims: int, n_frames: int | None = None) -> list[str]:
    """Where a record does not fit the run's data, one sentence each (empty when it fits).

    Parameters
    ----------
    record : DesignRecord
    markers : sequence of str
        The markers of the run's aligned frames.
    n_dims : int
        Their dimensions (2 or 3).
    n_frames : int, optional
        Their number of frames; a record of another number was designed on other data.
    """
    markers = {str(marker) for marker in markers}
    problems = []
    if record.n_dims != n_dims:
        problems.append(f"The record is of {record.n_dims}-D data; this run's frames are {n_dims}-D.")
    if n_frames is not None and record.n_frames != n_frames:
        problems.append(
            f"The record was designed on {record.n_frames} frames; this run has {n_frames}, so its numbers "
            "are of other data."
        )
    missing = [marker for marker in record.markers if marker not in markers]
    if missing:
        problems.append(
            f"{len(missing)} of the record's {len(record.markers)} markers are not in this run's frames: "
            + ", ".join(missing[:20]) + (", ..." if len(missing) > 20 else "") + "."
        )
    for step in record.steps:
        absent = [marker for marker in step.markers if marker not in markers]
        if absent:
            problems.append(
                f"Step {step.step} ({step.guide_name}): its guide's markers " + ", ".join(absent)
                + " are not in this run's frames, so this run cannot fit that guide."
            )
    return problems
