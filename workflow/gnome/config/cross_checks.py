"""Checks between the keys of a complete config that the schema cannot state.

A model names a guide set that does not exist, more components are compared than fitted, an
alignment method lacks the reference markers it needs, a marker is both kept and dropped,
a sweep is half given: :func:`cross_check` returns one line per problem, naming the key.
"""

from __future__ import annotations

from collections import Counter

from ..textgrid import pattern_problems

RIGID_METHODS = ("kabsch", "weighted", "umeyama")


def cross_check(config, raw):
    """Problems between the keys of a complete ``config`` (``raw``: as given, to tell a default), one line each."""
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
        problems += textgrid_problems(corpus)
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


def textgrid_problems(corpus):
    """Problems of corpus.segments.textgrid: its pattern, and the keys it needs or excludes."""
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
