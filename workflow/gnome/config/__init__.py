"""The workflow's configuration: checked against its schema, completed, and checked against the data.

:func:`load_config` takes a config as read from YAML, checks it against
``workflow/schemas/config.schema.yaml`` (:mod:`gnome.config.schema`), fills every default
the schema states, derives what a short session config leaves out
(:mod:`gnome.config.derive`, :data:`DERIVED`), and cross-checks what the schema cannot (a
guide set that does not exist, more components compared than fitted;
:mod:`gnome.config.cross_checks`).  Every problem found is one line naming the key, what it
holds and what is expected; they are raised together as a :class:`ConfigError`.

:func:`check_recordings` checks the markers and utterances a config names against those of
the recordings (the table of :func:`recordings_table`), before any work is done on them
(:mod:`gnome.config.recordings`).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

from .cross_checks import RIGID_METHODS, cross_check
from .derive import DERIVED, EXTREME_COMPONENTS, STUDY_MODELS, UNGUIDED_COMPONENTS, derive, format_notes
from .recordings import (
    RECORDINGS_COLUMNS,
    check_markers,
    check_recordings,
    check_utterances,
    cleaning_arguments,
    file_problems,
    markers_cell,
    markers_from_cell,
    named_markers,
    recording_paths,
    recordings_table,
    textgrid_files,
)
from .schema import (
    NAME_ADVICE,
    SCHEMA_PATH,
    SCRIPT_BREAKERS,
    TYPE_NAMES,
    Config,
    ConfigError,
    fill_defaults,
    holds,
    load_schema,
    schema_problems,
    script_breaker,
)

__all__ = [
    "DERIVED",
    "EXTREME_COMPONENTS",
    "NAME_ADVICE",
    "RECORDINGS_COLUMNS",
    "RIGID_METHODS",
    "SCHEMA_PATH",
    "SCRIPT_BREAKERS",
    "STUDY_MODELS",
    "TYPE_NAMES",
    "UNGUIDED_COMPONENTS",
    "Config",
    "ConfigError",
    "check_markers",
    "check_recordings",
    "check_utterances",
    "cleaning_arguments",
    "format_notes",
    "load_config",
    "load_schema",
    "markers_cell",
    "markers_from_cell",
    "named_markers",
    "recording_paths",
    "recordings_table",
    "script_breaker",
    "textgrid_files",
]


def load_config(raw, *, base_dir=".", check_files=True):
    """Check a config, fill its defaults and derive what it leaves out.

    Parameters
    ----------
    raw : dict (or None for an empty config), as read from YAML; not modified
    base_dir : folder that relative paths in the config (recordings, intervals, truth)
        are relative to
    check_files : whether to check that the files the config names exist (the
        recordings, when they are read, the intervals and truth tables)

    Returns
    -------
    Config : the complete config, a dict whose ``notes`` say what was derived

    Raises
    ------
    ConfigError
        With every problem found, one line each.
    """
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise ConfigError([f"config: {holds(raw)}; expected a mapping of sections (corpus, cleaning, ...)"])
    schema = load_schema()
    raw = copy.deepcopy(dict(raw))
    for key, value in raw.items():
        # A section whose keys are all commented out reads as null: it means "all defaults".
        if value is None and schema["properties"].get(key, {}).get("type") == "object":
            raw[key] = {}
    problems = schema_problems(raw, schema)
    if problems:
        raise ConfigError(problems)
    config = copy.deepcopy(raw)
    fill_defaults(config, schema)
    notes = []
    problems = derive(config, raw, notes)
    if not problems:
        problems = cross_check(config, raw)
    if check_files:
        problems += file_problems(config, base_dir)
    if problems:
        raise ConfigError(problems)
    return Config(config, notes=notes)
