"""The workflow's configuration: checked against its schema, completed, and checked against the data.

:func:`load_config` takes a config as read from YAML, checks it against
``workflow/schemas/config.schema.yaml`` (JSON Schema, Draft 2020-12), fills every default
the schema states, derives what a short session config leaves out (:data:`DERIVED`), and
cross-checks what the schema cannot (a guide set that does not exist, more components
compared than fitted).  Every problem found is one line naming the key, what it holds and
what is expected; they are raised together as a :class:`ConfigError`.

:func:`check_recordings` checks the markers and utterances a config names against those of
the recordings (the table of :func:`recordings_table`), before any work is done on them.
"""

from __future__ import annotations

import copy
import difflib
import glob
import json
import re
from collections import Counter
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path

SCHEMA_PATH = Path(__file__).resolve().parent.parent / "schemas" / "config.schema.yaml"

#: The study's four models: id -> (degree, guided).
STUDY_MODELS = {
    "plain-linear": (1, False),
    "guided-linear": (1, True),
    "plain-cubic": (3, False),
    "guided-cubic": (3, True),
}
#: Components of every model when no model is guided and the config does not say.
UNGUIDED_COMPONENTS = 6
#: Components drawn at their extreme positions at most, unless the config says.
EXTREME_COMPONENTS = 5
#: Keys derived when a config leaves them out (the schema marks them ``x-derived``).
DERIVED = (
    "corpus.simulate",
    "models",
    "n_components",
    "claims.components",
    "figures.extreme_components",
    "guide_candidates",
)
RIGID_METHODS = ("kabsch", "weighted", "umeyama")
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
    import yaml

    return yaml.safe_load(_schema_text())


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
        raise ConfigError([f"config: {_holds(raw)}; expected a mapping of sections (corpus, cleaning, ...)"])
    schema = load_schema()
    raw = copy.deepcopy(dict(raw))
    for key, value in raw.items():
        # A section whose keys are all commented out reads as null: it means "all defaults".
        if value is None and schema["properties"].get(key, {}).get("type") == "object":
            raw[key] = {}
    problems = _schema_problems(raw, schema)
    if problems:
        raise ConfigError(problems)
    config = copy.deepcopy(raw)
    _fill_defaults(config, schema)
    notes = []
    problems = _derive(config, raw, notes)
    if not problems:
        problems = _cross_check(config, raw)
    if check_files:
        problems += _file_problems(config, base_dir)
    if problems:
        raise ConfigError(problems)
    return Config(config, notes=notes)


# ----------------------------------------------------------------------------- schema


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


def _holds(value):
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


def _schema_problems(raw, schema):
    from jsonschema import Draft202012Validator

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
        line = f"{where}: {_holds(value)}; expected {_expected(bound)}"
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


def _fill_defaults(instance, schema):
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
                _fill_defaults(value, sub)
    elif isinstance(instance, list) and isinstance(schema.get("items"), Mapping):
        for item in instance:
            _fill_defaults(item, schema["items"])


# ----------------------------------------------------------------------------- derivation


def _main_guide_set(config):
    """The guide set of the guided models (guided-cubic's when they differ), or None."""
    models = config["models"]
    names = [m["guide_set"] for m in models.values() if m["guide_set"] is not None]
    names = [name for name in dict.fromkeys(names) if name in config["guide_sets"]]
    if not names:
        return None
    cubic = models.get("guided-cubic", {}).get("guide_set")
    return cubic if len(names) > 1 and cubic in names else names[0]


def _derive(config, raw, notes):
    """Derive, in place, the keys of :data:`DERIVED` that ``raw`` leaves out; return problems."""
    problems = []
    corpus = config["corpus"]
    if "simulate" not in raw.get("corpus", {}):
        corpus["simulate"] = not corpus["recordings"]
        why = "corpus.recordings names the recordings" if corpus["recordings"] else "no corpus.recordings"
        notes.append(f"corpus.simulate: {str(corpus['simulate']).lower()} ({why})")
    guide_sets = config["guide_sets"]
    if "models" not in raw:
        if len(guide_sets) > 1 and "paper" not in guide_sets:
            example = next(iter(guide_sets))
            problems.append(
                f"config models: not given, and guide_sets holds {len(guide_sets)} sets ({', '.join(guide_sets)}); "
                f"name the models to fit, e.g. models: {{guided-cubic: {{degree: 3, guide_set: {example}}}}}, "
                "or name one guide set paper for the study's four models"
            )
            return problems
        chosen = None
        if guide_sets:
            chosen = next(iter(guide_sets)) if len(guide_sets) == 1 else "paper"
        config["models"] = {
            model: {"degree": degree, "guide_set": chosen if guided else None}
            for model, (degree, guided) in STUDY_MODELS.items()
            if chosen is not None or not guided
        }
        if chosen is None:
            notes.append("models: plain-linear and plain-cubic (there is no guide set for guided models)")
        else:
            why = "the config's only guide set" if len(guide_sets) == 1 else "the guide set named paper"
            notes.append(f"models: {', '.join(config['models'])}, the guided ones with guide set {chosen!r} ({why})")
    # Derived counts follow the guide sets that exist; unknown names are reported below.
    guided = {
        model: settings["guide_set"]
        for model, settings in config["models"].items()
        if settings["guide_set"] is not None and settings["guide_set"] in guide_sets
    }
    if "n_components" not in raw:
        lengths = {name: len(guide_sets[name]) for name in dict.fromkeys(guided.values())}
        if not lengths:
            config["n_components"] = UNGUIDED_COMPONENTS
            notes.append(f"n_components: {UNGUIDED_COMPONENTS} (no model is guided)")
        else:
            config["n_components"] = min(lengths.values())
            if len(lengths) == 1:
                why = f"the length of guide set {next(iter(lengths))!r}"
            else:
                why = "the shortest of the guide sets " + ", ".join(f"{n!r} ({k})" for n, k in lengths.items())
            notes.append(f"n_components: {config['n_components']} ({why})")
    n_components = config["n_components"]
    if "components" not in raw.get("claims", {}):
        config["claims"]["components"] = n_components
        notes.append(f"claims.components: {n_components} (n_components)")
        if n_components < 2:
            problems.append(
                f"config claims.components: derived from n_components ({n_components}), but the claims compare "
                "models at 2 components or more; set n_components to 2 or more"
            )
    if "extreme_components" not in raw.get("figures", {}):
        config["figures"]["extreme_components"] = min(EXTREME_COMPONENTS, n_components)
        notes.append(
            f"figures.extreme_components: {config['figures']['extreme_components']} "
            f"(the smaller of {EXTREME_COMPONENTS} and n_components)"
        )
    if "guide_candidates" not in raw:
        main = _main_guide_set(config)
        config["guide_candidates"] = {} if main is None else _candidates_of(guide_sets[main])
        if main is None:
            notes.append("guide_candidates: none (no model is guided)")
        else:
            notes.append(
                f"guide_candidates: the {len(guide_sets[main])} components of guide set {main!r} "
                "(for the automatic order of guides)"
            )
    return problems


def _candidates_of(guides):
    """Guide candidates (name -> markers, axes) from the components of a guide set."""
    names = [component["name"] for component in guides]
    repeated = len(set(names)) < len(names)
    candidates = {}
    for k, component in enumerate(guides):
        name = f"{k + 1} {component['name']}" if repeated else component["name"]
        candidates[name] = {key: copy.deepcopy(component[key]) for key in ("markers", "axes") if key in component}
    return candidates


# ----------------------------------------------------------------------------- cross-checks


def _cross_check(config, raw):
    problems = []
    guide_sets = config["guide_sets"]
    known = f"guide sets are: {', '.join(guide_sets)}" if guide_sets else "there are no guide sets"
    n_components = config["n_components"]
    for model, settings in config["models"].items():
        name = settings["guide_set"]
        if name is None:
            continue
        if name not in guide_sets:
            problems.append(f"config models.{model}.guide_set: {name!r} is not a guide set ({known})")
        elif len(guide_sets[name]) < n_components:
            problems.append(
                f"config models.{model}: guide set {name!r} has {len(guide_sets[name])} components "
                f"but n_components is {n_components}"
            )
    for key in ("claims.components", "figures.extreme_components"):
        section, name = key.split(".")
        value = config[section][name]
        if value > n_components:
            problems.append(f"config {key}: {value} exceeds n_components ({n_components})")
    problems += _figure_problems(config)
    problems += _corpus_problems(config)
    problems += _alignment_problems(config, raw)
    problems += _cleaning_problems(config)
    problems += _sweep_problems(config)
    return problems


def _figure_problems(config):
    mesh = config["figures"]["mesh_triangles"]
    problems = []
    if isinstance(mesh, list):
        for index, triangle in enumerate(mesh):
            repeated = [m for m, n in Counter(triangle).items() if n > 1]
            if repeated:
                problems.append(
                    f"config figures.mesh_triangles[{index}]: names the marker {repeated[0]!r} twice; "
                    "a triangle joins three different markers"
                )
    return problems


def _corpus_problems(config):
    corpus = config["corpus"]
    problems = []
    if corpus["simulate"] and corpus["recordings"]:
        problems.append(
            "config corpus.simulate: true, but corpus.recordings names files; set simulate: false to read "
            "them (or leave simulate out), or remove the recordings to simulate the speaker"
        )
    if not corpus["simulate"] and not corpus["recordings"]:
        problems.append("config corpus.recordings: names no files, and corpus.simulate is false")
    segments = corpus["segments"]
    if segments is not None and "textgrid" in segments:
        problems += _textgrid_problems(corpus)
    elif segments is not None:
        if "tier" in segments and "intervals" in segments:
            problems.append(
                "config corpus.segments: names both tier and intervals; cut by one, the file's own segments "
                "(tier) or a CSV of intervals (intervals)"
            )
        elif "tier" not in segments and "intervals" not in segments:
            problems.append(
                "config corpus.segments: names neither tier (the file's own segments) nor intervals "
                "(a CSV of intervals); give one, or null for one utterance per file"
            )
        elif "labels" in segments and "intervals" in segments:
            problems.append("config corpus.segments.labels: used only with tier, not with intervals")
    return problems


def _textgrid_problems(corpus):
    from .textgrid import pattern_problems

    segments = corpus["segments"]
    problems = pattern_problems(segments["textgrid"])
    if "intervals" in segments:
        problems.append(
            "config corpus.segments: names both textgrid and intervals; cut by one, TextGrids (textgrid) "
            "or a CSV of intervals (intervals)"
        )
    if "tier" not in segments:
        problems.append(
            "config corpus.segments.textgrid: needs corpus.segments.tier, the TextGrid tier whose labelled "
            "intervals become the utterances"
        )
    if corpus["simulate"]:
        problems.append(
            "config corpus.segments.textgrid: the simulated recordings have no TextGrids; set "
            "corpus.simulate: false to read recordings that have them, or remove corpus.segments"
        )
    return problems


def textgrid_files(config, paths):
    """The TextGrid of each recording file when corpus.segments.textgrid names them, else an empty list."""
    from .textgrid import textgrid_path

    segments = config["corpus"]["segments"] or {}
    if not segments.get("textgrid"):
        return []
    return [textgrid_path(segments["textgrid"], path) for path in paths]


def _textgrid_file_problems(config, paths, base_dir):
    """Every recording's TextGrid exists and has the tier (the first few missing are named)."""
    from .textgrid import TextGridError, tier_names

    segments = config["corpus"]["segments"]
    pattern, tier = segments["textgrid"], segments.get("tier")
    missing, problems = [], []
    for path, textgrid in zip(paths, textgrid_files(config, paths)):
        if not (Path(base_dir) / textgrid).is_file():
            missing.append(f"{textgrid!r} (for {path})")
            continue
        if tier is None:
            continue
        try:
            names = tier_names(Path(base_dir) / textgrid)
        except TextGridError as error:
            problems.append(f"config corpus.segments.textgrid: {error}")
            continue
        if tier not in names:
            problems.append(
                f"config corpus.segments.tier: TextGrid {textgrid!r} has no tier {tier!r}; its tiers are: "
                f"{', '.join(repr(name) for name in names) or 'none'}"
            )
    if missing:
        problems.insert(
            0,
            f"config corpus.segments.textgrid: pattern {pattern!r} names TextGrids that do not exist "
            f"(in {Path(base_dir).resolve()}): {_files_text(missing)}",
        )
    return problems


def _alignment_problems(config, raw):
    alignment = config["alignment"]
    method = alignment["method"]
    references = alignment["reference_markers"]
    weights = alignment["weights"]
    default = "" if "method" in raw.get("alignment", {}) else " (the default)"
    problems = []
    if method != "none" and not references:
        problems.append(
            f"config alignment.method: {method!r}{default} needs head reference markers, and "
            "alignment.reference_markers names none; name the markers that move with the skull only, "
            "or set method: none for head-corrected data (as EMA systems deliver them)"
        )
    elif method in RIGID_METHODS and len(references) < 2:
        problems.append(
            f"config alignment.reference_markers: method {method!r} needs at least 3 reference markers "
            f"(2 for 2-D data), got {len(references)} ({', '.join(references)})"
        )
    elif method == "affine" and len(references) < 3:
        problems.append(
            f"config alignment.reference_markers: method 'affine' needs at least 4 reference markers "
            f"(3 for 2-D data), got {len(references)} ({', '.join(references)})"
        )
    unknown = [m for m in weights if m not in references]
    for marker in unknown:
        problems.append(
            f"config alignment.weights: {marker!r} is not a reference marker "
            f"(alignment.reference_markers: {', '.join(references) or 'none'})"
        )
    if method == "weighted":
        absent = [m for m in references if m not in weights]
        if absent:
            problems.append(
                f"config alignment.weights: method 'weighted' needs a weight for each reference marker; "
                f"none for {', '.join(absent)}"
            )
    if method == "kabsch" and weights:
        problems.append(
            "config alignment.weights: method 'kabsch' weighs the reference markers equally; "
            "set method: weighted to use the weights, or remove them"
        )
    if alignment["reference"] != "frame" and alignment["reference_utterance"] is not None:
        problems.append(
            "config alignment.reference_utterance: used only with reference: frame "
            f"(reference is {alignment['reference']!r})"
        )
    return problems


def _cleaning_problems(config):
    cleaning = config["cleaning"]
    references = config["alignment"]["reference_markers"]
    problems = []
    for marker in cleaning["drop_markers"]:
        if marker in references:
            problems.append(
                f"config cleaning.drop_markers: {marker!r} is a head reference marker "
                "(alignment.reference_markers), which cleaning always keeps"
            )
        elif marker in cleaning["keep_markers"]:
            problems.append(f"config cleaning.drop_markers: {marker!r} is also in cleaning.keep_markers")
    for utterance in cleaning["drop_utterances"]:
        if utterance in cleaning["keep_utterances"]:
            problems.append(f"config cleaning.drop_utterances: {utterance!r} is also in cleaning.keep_utterances")
    return problems


def _sweep_problems(config):
    sweep = config["sweep"]
    problems = []
    lists = ("guide_sets", "degrees", "alignments")
    given = [key for key in lists if sweep[key]]
    if given and len(given) < len(lists):
        for key in lists:
            if not sweep[key]:
                problems.append(
                    f"config sweep.{key}: is empty, but sweep.{given[0]} is not; a sweep needs guide sets, "
                    "degrees and alignments (or none of them)"
                )
    names = ", ".join(["plain", *config["guide_sets"]])
    for index, name in enumerate(sweep["guide_sets"]):
        if name != "plain" and name not in config["guide_sets"]:
            problems.append(f"config sweep.guide_sets[{index}]: {name!r} is not a guide set (guide sets are: {names})")
    alignment = config["alignment"]
    for index, method in enumerate(sweep["alignments"]):
        if method != "none" and not alignment["reference_markers"]:
            problems.append(
                f"config sweep.alignments[{index}]: {method!r} needs head reference markers, and "
                "alignment.reference_markers names none"
            )
        elif method == "weighted" and any(m not in alignment["weights"] for m in alignment["reference_markers"]):
            problems.append(
                f"config sweep.alignments[{index}]: 'weighted' needs alignment.weights, one per reference marker"
            )
        elif method == "kabsch" and alignment["weights"]:
            problems.append(
                f"config sweep.alignments[{index}]: 'kabsch' weighs the reference markers equally, but "
                "alignment.weights are set"
            )
    return problems


# ----------------------------------------------------------------------------- files


def recording_paths(config, *, base_dir="."):
    """The recording files a config names (paths and glob patterns), relative as given.

    Each pattern is matched in ``base_dir``; the files are sorted within a pattern and
    kept once each.  Raises :class:`ConfigError` for a pattern that matches nothing, a
    file that does not exist, or two files that would be the same utterance.
    """
    paths, problems = _recording_paths(config, base_dir)
    if problems:
        raise ConfigError(problems)
    return paths


def _recording_paths(config, base_dir):
    problems = []
    files = []
    base_dir = Path(base_dir)
    for index, pattern in enumerate(config["corpus"]["recordings"]):
        if glob.has_magic(pattern):
            matches = sorted(glob.glob(pattern, root_dir=base_dir))
            if not matches:
                problems.append(
                    f"config corpus.recordings[{index}]: the pattern {pattern!r} matches no file "
                    f"(in {base_dir.resolve()})"
                )
            files.extend(matches)
        elif not (base_dir / pattern).is_file():
            problems.append(f"config corpus.recordings[{index}]: no such file {pattern!r} (in {base_dir.resolve()})")
        else:
            files.append(pattern)
    files = list(dict.fromkeys(files))
    stems = {}
    for path in files:
        stem = Path(path).stem
        if stem in stems:
            problems.append(f"config corpus.recordings: {stems[stem]} and {path} would both be utterance {stem!r}")
        stems[stem] = path
    return files, problems


def _file_problems(config, base_dir):
    corpus = config["corpus"]
    problems = []
    if not corpus["simulate"] and corpus["recordings"]:
        paths, path_problems = _recording_paths(config, base_dir)
        problems += path_problems
        segments = corpus["segments"] or {}
        if segments.get("textgrid") and not _textgrid_problems(corpus):
            problems += _textgrid_file_problems(config, paths, base_dir)
    named = []
    if corpus["segments"] and "intervals" in corpus["segments"]:
        named.append(("corpus.segments.intervals", corpus["segments"]["intervals"]))
    if not corpus["simulate"] and corpus["truth"] is not None:
        named.append(("corpus.truth", corpus["truth"]))
    if isinstance(config["figures"]["mesh_triangles"], str):
        named.append(("figures.mesh_triangles", config["figures"]["mesh_triangles"]))
    for key, path in named:
        if not (Path(base_dir) / path).is_file():
            problems.append(f"config {key}: no such file {path!r} (in {Path(base_dir).resolve()})")
    return problems


# ----------------------------------------------------------------------------- the recordings


RECORDINGS_COLUMNS = ("file", "utterance", "n_frames", "rate_hz", "n_dims", "markers")


def markers_cell(markers):
    """A list of marker names as one table cell: a JSON list, since a name may hold spaces."""
    return json.dumps([str(marker) for marker in markers], ensure_ascii=False)


def markers_from_cell(cell):
    """The marker names of a cell written by :func:`markers_cell`."""
    return [str(marker) for marker in json.loads(cell)]


def recordings_table(recordings, files=None):
    """One row per utterance: file, utterance, n_frames, rate_hz, n_dims, markers (a JSON list).

    recordings : dict of utterance name -> gnome.io.Recording (as gnome.study.read_session
        returns them)
    files : dict of utterance name -> file, where a recording's ``source`` does not say
    """
    import numpy as np
    import pandas as pd

    rows = []
    for name, recording in recordings.items():
        coords = np.asarray(recording.coords)
        rows.append(
            {
                "file": (files or {}).get(name) or recording.source or name,
                "utterance": name,
                "n_frames": coords.shape[0],
                "rate_hz": float(recording.rate_hz),
                "n_dims": coords.shape[2] if coords.ndim == 3 else 0,
                "markers": markers_cell(recording.markers),
            }
        )
    return pd.DataFrame(rows, columns=list(RECORDINGS_COLUMNS))


def _marker_groups(config):
    """Every guide component and guide candidate, as (key, component); candidates that repeat
    a component of a guide set (same markers and axes) are left out, the component covers them."""
    groups, seen = [], set()
    for name, guides in config["guide_sets"].items():
        for k, component in enumerate(guides):
            seen.add((tuple(component["markers"]), component.get("axes")))
            groups.append((f"guide_sets.{name}[{k}] {component['name']!r}", component))
    for name, candidate in config["guide_candidates"].items():
        if (tuple(candidate["markers"]), candidate.get("axes")) not in seen:
            groups.append((f"guide_candidates {name!r}", candidate))
    return groups


def named_markers(config):
    """Every marker list a config names, as (key, markers, kind) with kind "reference",
    "guide", "keep", "drop" or "mesh"."""
    alignment, cleaning = config["alignment"], config["cleaning"]
    named = [
        ("alignment.reference_markers", list(alignment["reference_markers"]), "reference"),
        ("alignment.weights", list(alignment["weights"]), "reference"),
    ]
    named += [(key, list(group["markers"]), "guide") for key, group in _marker_groups(config)]
    named.append(("cleaning.keep_markers", list(cleaning["keep_markers"]), "keep"))
    named.append(("cleaning.drop_markers", list(cleaning["drop_markers"]), "drop"))
    lowpass = cleaning.get("lowpass_hz")
    if isinstance(lowpass, Mapping):
        from .lowpass import DEFAULT_KEY

        named.append(("cleaning.lowpass_hz", [str(m) for m in lowpass if m != DEFAULT_KEY], "filter"))
    mesh = config["figures"]["mesh_triangles"]
    if isinstance(mesh, list):
        for k, triangle in enumerate(mesh):
            named.append((f"figures.mesh_triangles[{k}]", list(triangle), "mesh"))
    return named


def _files_text(files, limit=5):
    shown = ", ".join(files[:limit])
    return shown + (f" and {len(files) - limit} more" if len(files) > limit else "")


def check_markers(config, markers_by_recording, *, n_dims=None):
    """Problems with the markers a config names, checked against those of the recordings.

    Parameters
    ----------
    config : a complete config (:func:`load_config`)
    markers_by_recording : dict of recording file -> its marker names
    n_dims : coordinates per marker of the recordings (2 or 3), to check the number of
        head reference markers and the guide axes; None skips those checks

    Returns
    -------
    list of str, one line per problem (a marker missing from some recordings names them)
    """
    files = list(markers_by_recording)
    every = list(dict.fromkeys(m for markers in markers_by_recording.values() for m in markers))
    present = {file: set(markers) for file, markers in markers_by_recording.items()}
    dropped = set(config["cleaning"]["drop_markers"])
    problems = []
    for key, markers, kind in named_markers(config):
        for marker in dict.fromkeys(markers):
            lacking = [file for file in files if marker not in present[file]]
            if len(lacking) == len(files):
                problems.append(
                    f"config {key}: marker {marker!r} is not in the recordings (markers are: {', '.join(every)})"
                )
            elif lacking:
                problems.append(
                    f"config {key}: marker {marker!r} is missing from {len(lacking)} of {len(files)} "
                    f"recordings: {_files_text(lacking)}"
                )
            elif kind in ("guide", "mesh") and marker in dropped:
                problems.append(f"config {key}: marker {marker!r} is dropped by cleaning.drop_markers")
    if n_dims is not None:
        problems += _dimension_problems(config, n_dims, every)
    return problems


def _dimension_problems(config, n_dims, markers):
    alignment = config["alignment"]
    references = [m for m in dict.fromkeys(alignment["reference_markers"]) if m in markers]
    problems = []
    method = alignment["method"]
    needed = {"affine": n_dims + 1, **{m: n_dims for m in RIGID_METHODS}}.get(method)
    if needed and references and len(references) < needed:
        problems.append(
            f"config alignment.reference_markers: method {method!r} needs at least {needed} reference "
            f"markers in {n_dims}-D, got {len(references)} ({', '.join(references)})"
        )
    if n_dims == 2:
        for key, group in _marker_groups(config):
            axes = group.get("axes")
            if axes and "x" in axes:
                problems.append(
                    f"config {key}: axes {axes!r} name x (lateral), but the recordings are 2-D "
                    "(midsagittal: y anterior, z vertical)"
                )
    return problems


def _names_text(names, limit=20):
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def check_utterances(config, frames_by_utterance):
    """Problems with the utterances a config names (cleaning, the alignment's reference frame).

    frames_by_utterance : dict of utterance name -> number of frames (None where not known yet)
    """
    cleaning, alignment = config["cleaning"], config["alignment"]
    names = list(frames_by_utterance)
    problems = []
    for key in ("keep_utterances", "drop_utterances"):
        for utterance in cleaning[key]:
            if utterance not in frames_by_utterance:
                problems.append(
                    f"config cleaning.{key}: utterance {utterance!r} is not in the recordings "
                    f"(utterances are: {_names_text(names)})"
                )
    if alignment["reference"] == "frame":
        utterance = alignment["reference_utterance"]
        if utterance is not None and utterance not in frames_by_utterance:
            problems.append(
                f"config alignment.reference_utterance: utterance {utterance!r} is not in the recordings "
                f"(utterances are: {_names_text(names)})"
            )
        elif names:
            utterance = utterance if utterance is not None else names[0]
            n_frames = frames_by_utterance[utterance]
            if n_frames is not None and alignment["reference_frame"] >= n_frames:
                problems.append(
                    f"config alignment.reference_frame: {alignment['reference_frame']} is not a frame of "
                    f"utterance {utterance!r} (frames 0 to {n_frames - 1})"
                )
    return problems


def check_recordings(config, table):
    """Every problem of a config against the recordings, from the table of :func:`recordings_table`.

    A recording file whose path holds one of :data:`SCRIPT_BREAKERS` is a problem too: the
    files are rule inputs, which Snakemake's report embeds unescaped in a ``<script>`` element.
    """
    breakers = []
    for file in dict.fromkeys(str(file) for file in table["file"]):
        if sequence := script_breaker(file):
            breakers.append(
                f"recording file {file!r}: its path holds {sequence!r}, which would break out of the <script> "
                "element that Snakemake's report lists rule inputs in, unescaped; rename the file or folder"
            )
    markers_by_recording = {}
    for file, markers in zip(table["file"], table["markers"]):
        markers_by_recording.setdefault(str(file), markers_from_cell(markers))
    dims = sorted(set(int(d) for d in table["n_dims"]))
    frames = {str(u): None if n is None or n != n else int(n) for u, n in zip(table["utterance"], table["n_frames"])}
    return (
        breakers
        + check_markers(config, markers_by_recording, n_dims=dims[0] if len(dims) == 1 else None)
        + check_utterances(config, frames)
        + _lowpass_problems(config, table)
    )


def _lowpass_problems(config, table):
    """Cutoffs of cleaning.lowpass_hz at or above the Nyquist frequency of the recordings."""
    from .lowpass import check_cutoffs, marker_cutoffs

    lowpass = config["cleaning"].get("lowpass_hz")
    if lowpass is None:
        return []
    problems = []
    for file, rate_hz, markers in zip(table["file"], table["rate_hz"], table["markers"]):
        markers = markers_from_cell(markers)
        try:
            cutoffs = marker_cutoffs(lowpass, markers)
        except ValueError:
            continue  # a marker the recordings lack: check_markers names it
        problems += check_cutoffs(cutoffs, markers, float(rate_hz), key="config cleaning.lowpass_hz", where=f" ({file})")
        if problems:
            # One rate is enough to show: the session has one frame rate.
            break
    return problems


def format_notes(notes):
    """The derived keys, for the terminal at the start of a run."""
    if not notes:
        return ""
    return "Derived from the config (keys it leaves out):\n" + "".join(f"  {note}\n" for note in notes)


def cleaning_arguments(config):
    """Keyword arguments of :func:`gnome.clean.clean_session` from a complete config.

    One mapping for the workflow's cleaning rule and the ``gnome`` command's ``--config``, so
    that both clean a session alike.
    """
    cleaning = config["cleaning"]
    return {
        "max_gap": cleaning["max_gap_frames"],
        "min_utterance_frames": cleaning["min_utterance_frames"],
        "fill_method": cleaning["fill_method"],
        "remove_spikes": cleaning["remove_spikes"],
        "max_speed": cleaning["max_speed_mm_s"],
        "max_acceleration": cleaning["max_acceleration_mm_s2"],
        "selection_method": cleaning["selection"],
        "lowpass_hz": cleaning["lowpass_hz"],
        "lowpass_order": cleaning["lowpass_order"],
        "reference_markers": list(config["alignment"]["reference_markers"]),
        "keep_markers": list(cleaning["keep_markers"]),
        "drop_markers": list(cleaning["drop_markers"]),
        "keep_utterances": list(cleaning["keep_utterances"]),
        "drop_utterances": list(cleaning["drop_utterances"]),
    }
