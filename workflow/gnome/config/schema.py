"""The config schema: loaded, checked against, its defaults filled; problems one line each.

``workflow/schemas/config.schema.yaml`` (JSON Schema, Draft 2020-12) states every key, its
type, its default and a description.  :func:`schema_problems` turns each schema error into
one line naming the key, what it holds and what is expected; :func:`fill_defaults` fills
every default the schema states.  :class:`ConfigError` carries the lines, :class:`Config`
the complete config with notes on what was derived.  Strings that would break out of the
``<script>`` element of Snakemake's report are refused here too (:func:`script_breaker`).
"""

from __future__ import annotations

import copy
import difflib
import re
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path

import yaml
from jsonschema import Draft202012Validator

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "schemas" / "config.schema.yaml"

NAME_ADVICE = "names must be quoted, e.g. '0021'"
#: Sequences no config string or recording file name may hold: Snakemake's report pastes rule
#: parameters and input files as JSON into ``<script>`` elements without escaping them, and
#: ``</`` (as in ``</script>``) ends such an element, ``<!--`` hides its end from the parser.
SCRIPT_BREAKERS = ("</", "<!--")


class ConfigError(ValueError):
    """A config with problems; ``problems`` holds one line per problem."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class Config(dict):
    """A complete config (a dict); ``notes`` says what was derived, one line per key."""

    def __init__(self, *args, notes=(), **kwargs):
        super().__init__(*args, **kwargs)
        self.notes = list(notes)


@lru_cache(maxsize=1)
def _schema_text():
    return SCHEMA_PATH.read_text(encoding="utf-8")


def load_schema():
    """The config schema as a dict (a fresh copy)."""
    return yaml.safe_load(_schema_text())


def _key_path(path):
    """``['guide_sets', 'paper', 2, 'markers']`` -> ``guide_sets.paper[2].markers``."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        elif re.fullmatch(r"[A-Za-z0-9_-]+", str(part)):
            text += f".{part}" if text else str(part)
        else:
            text += f"[{part!r}]"
    return text


def _where(path):
    return f"config {_key_path(path)}" if path else "config"


def holds(value):
    """What a value is, for a message: ``holds 'six', a string``."""
    if value is None:
        return "holds null"
    if isinstance(value, bool):
        return f"holds {str(value).lower()}, a boolean"
    if isinstance(value, (int, float)):
        return f"holds {value!r}, a number"
    if isinstance(value, str):
        return f"holds {value!r}, a string"
    if isinstance(value, list):
        return "holds a list"
    if isinstance(value, Mapping):
        return "holds a mapping"
    return f"holds {value!r}"


TYPE_NAMES = {
    "string": "a string",
    "integer": "a whole number",
    "number": "a number",
    "boolean": "true or false",
    "array": "a list",
    "object": "a mapping (key: value)",
    "null": "null",
}


def _expected(types):
    types = [types] if isinstance(types, str) else list(types)
    return " or ".join(TYPE_NAMES.get(t, t) for t in types)


def _name_keys(instance, schema, path, problems):
    """Keys of name maps (models, guide sets, weights, ...) that YAML read as numbers or booleans."""
    if isinstance(instance, Mapping) and isinstance(schema, Mapping):
        properties = schema.get("properties", {})
        extra = schema.get("additionalProperties")
        for key, value in instance.items():
            if key in properties:
                _name_keys(value, properties[key], [*path, key], problems)
            elif isinstance(extra, Mapping):
                if not isinstance(key, str):
                    problems.append(f"{_where(path)}: the key {key!r} is not a name ({NAME_ADVICE})")
                    continue
                _name_keys(value, extra, [*path, key], problems)
    elif isinstance(instance, list) and isinstance(schema, Mapping) and isinstance(schema.get("items"), Mapping):
        for index, item in enumerate(instance):
            _name_keys(item, schema["items"], [*path, index], problems)


def script_breaker(text):
    """The first of :data:`SCRIPT_BREAKERS` that ``text`` holds, or None."""
    text = str(text)
    found = [(text.find(sequence), sequence) for sequence in SCRIPT_BREAKERS if sequence in text]
    return min(found)[1] if found else None


def _breaker_problem(where, what, sequence):
    return (
        f"{where}: {what} holds {sequence!r}, which would break out of the <script> element that "
        "Snakemake's report embeds rule parameters in, unescaped; use a name without '</' or '<!--'"
    )


def _script_breakers(instance, path, problems):
    """Every string of a config (keys too) that holds one of :data:`SCRIPT_BREAKERS`."""
    if isinstance(instance, Mapping):
        for key, value in instance.items():
            if isinstance(key, str) and (sequence := script_breaker(key)):
                problems.append(_breaker_problem(_where(path), f"the key {key!r}", sequence))
            _script_breakers(value, [*path, key], problems)
    elif isinstance(instance, list):
        for index, item in enumerate(instance):
            _script_breakers(item, [*path, index], problems)
    elif isinstance(instance, str) and (sequence := script_breaker(instance)):
        problems.append(_breaker_problem(_where(path), repr(instance), sequence))


def schema_problems(raw, schema):
    """Every problem of ``raw`` against ``schema``, one line each, in key order."""
    problems = []
    _name_keys(raw, schema, [], problems)
    _script_breakers(raw, [], problems)
    errors = sorted(
        Draft202012Validator(schema).iter_errors(raw),
        key=lambda e: ([str(p) for p in e.absolute_path], str(e.validator)),
    )
    typed = {tuple(e.absolute_path) for e in errors if e.validator == "type"}
    for error in errors:
        path = tuple(error.absolute_path)
        if path in typed and error.validator != "type":
            continue  # a value of the wrong type: its enum or pattern adds nothing
        problems.extend(_describe(error, list(path)))
    return list(dict.fromkeys(problems))


def _describe(error, path):
    """One line (or one per unknown key) for a jsonschema error."""
    where = _where(path)
    value = error.instance
    rule = error.validator
    bound = error.validator_value
    if rule == "additionalProperties":
        allowed = list(error.schema.get("properties", {}))
        lines = []
        for key in value:
            if key in allowed:
                continue
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            kind = "section" if not path else "key"
            lines.append(f"{where}: unknown {kind} {key!r} ({hint}allowed: {', '.join(allowed)})")
        return lines
    if rule == "required":
        return [f"{where}: lacks the key {key!r}" for key in bound if key not in value]
    if rule == "type":
        line = f"{where}: {holds(value)}; expected {_expected(bound)}"
        wants_name = bound == "string" or (isinstance(bound, list) and "string" in bound)
        if wants_name and isinstance(value, (bool, int, float)):
            line += f" ({NAME_ADVICE}; YAML reads 0021, 1e3, yes, no unquoted as numbers or booleans)"
        return [line]
    if rule == "enum":
        choices = [str(c) for c in bound if c is not None]
        return [f"{where}: {value!r} is not one of {', '.join(choices)}"]
    if rule == "pattern":
        if "propertyNames" in error.schema_path:
            return [f"{where}: {value!r} is not a valid name (letters, digits, '_' and '-' only: it names files)"]
        if path and path[-1] == "axes":
            return [f"{where}: {value!r} is not axis letters (one to three of x, y, z, e.g. 'yz')"]
        return [f"{where}: {value!r} does not match {bound!r}"]
    if rule == "minItems":
        if not value:
            return [f"{where}: is empty; expected at least {bound} item{'s' if bound > 1 else ''}"]
        return [f"{where}: has {len(value)} items; expected at least {bound}"]
    if rule == "maxItems":
        return [f"{where}: has {len(value)} items; expected at most {bound}"]
    if rule == "uniqueItems":
        seen, repeated = set(), []
        for item in value:
            key = repr(item)
            if key in seen and item not in repeated:
                repeated.append(item)
            seen.add(key)
        return [f"{where}: {item!r} appears more than once" for item in repeated]
    if rule == "minProperties":
        return [f"{where}: is empty; expected at least {bound} entr{'ies' if bound > 1 else 'y'}"]
    if rule == "minLength":
        return [f"{where}: is an empty name"]
    if rule == "minimum":
        return [f"{where}: {value!r} is less than the minimum, {bound}"]
    if rule == "exclusiveMinimum":
        return [f"{where}: {value!r} must be more than {bound}"]
    if rule == "maximum":
        return [f"{where}: {value!r} is more than the maximum, {bound}"]
    return [f"{where}: {error.message}"]


def fill_defaults(instance, schema):
    """Fill, in place, every default the schema states, at every depth."""
    if isinstance(instance, dict):
        properties = schema.get("properties", {})
        for key, sub in properties.items():
            if key not in instance and "default" in sub:
                instance[key] = copy.deepcopy(sub["default"])
        extra = schema.get("additionalProperties")
        for key, value in instance.items():
            sub = properties.get(key, extra if isinstance(extra, Mapping) else None)
            if isinstance(sub, Mapping):
                fill_defaults(value, sub)
    elif isinstance(instance, list) and isinstance(schema.get("items"), Mapping):
        for item in instance:
            fill_defaults(item, schema["items"])
