"""The config against the files it names and the recordings they hold, before any work on them.

:func:`recording_paths` lists the recording files (paths and glob patterns), and
:func:`file_problems` checks that every file a config names exists (recordings, TextGrids
with their tier, intervals and truth tables, a mesh list, the audit's design records).
:func:`check_recordings` checks the markers and utterances a config names against those of
the recordings, from the table of :func:`recordings_table`.  :func:`cleaning_arguments` turns the config's cleaning section
into the arguments of :func:`gnome.clean.clean_session`.
"""

from __future__ import annotations

import glob
import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from ..design_record import DesignRecordError, read_design_record
from ..lowpass import DEFAULT_KEY, check_cutoffs, marker_cutoffs
from ..textgrid import TextGridError, textgrid_path, tier_names
from .cross_checks import RIGID_METHODS, textgrid_problems
from .schema import ConfigError, script_breaker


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


def file_problems(config, base_dir):
    """Files a config names that do not exist in ``base_dir``, or TextGrids without the tier: one line each."""
    corpus = config["corpus"]
    problems = []
    if not corpus["simulate"] and corpus["recordings"]:
        paths, path_problems = _recording_paths(config, base_dir)
        problems += path_problems
        segments = corpus["segments"] or {}
        if segments.get("textgrid") and not textgrid_problems(corpus):
            problems += _textgrid_file_problems(config, paths, base_dir)
    named = []
    if corpus["segments"] and "intervals" in corpus["segments"]:
        named.append(("corpus.segments.intervals", corpus["segments"]["intervals"]))
    if not corpus["simulate"] and corpus["truth"] is not None:
        named.append(("corpus.truth", corpus["truth"]))
    if isinstance(config["figures"]["mesh_triangles"], str):
        named.append(("figures.mesh_triangles", config["figures"]["mesh_triangles"]))
    named += [(f"audit.design_records[{index}]", path) for index, path in enumerate(config["audit"]["design_records"])]
    for key, path in named:
        if not (Path(base_dir) / path).is_file():
            problems.append(f"config {key}: no such file {path!r} (in {Path(base_dir).resolve()})")
        elif key.startswith("audit.design_records"):
            # Read now (bounded, cheap) so a malformed record stops the run before any work.
            try:
                read_design_record(Path(base_dir) / path)
            except DesignRecordError as error:
                problems.append(f"config {key}: {error}")
    return problems


def textgrid_files(config, paths):
    """The TextGrid of each recording file when corpus.segments.textgrid names them, else an empty list."""
    segments = config["corpus"]["segments"] or {}
    if not segments.get("textgrid"):
        return []
    return [textgrid_path(segments["textgrid"], path) for path in paths]


def _textgrid_file_problems(config, paths, base_dir):
    """Every recording's TextGrid exists and has the tier (the first few missing are named)."""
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


RECORDINGS_COLUMNS = ("file", "utterance", "n_frames", "rate_hz", "n_dims", "markers")


def markers_cell(markers):
    """A list of marker names as one table cell: a JSON list, since a name may hold spaces."""
    return json.dumps([str(marker) for marker in markers], ensure_ascii=False)


def markers_from_cell(cell):
    """The marker names of a cell written by :func:`markers_cell`."""
    return [str(marker) for marker in json.loads(cell)]


def recordings_table(recordings, files=None):
    """One row per utterance: file, utterance, n_frames, rate_hz, n_dims, markers (a JSON list).

    recordings : dict of utterance name -> gnome.io.Recording (as gnome.reading.read_session
        returns them)
    files : dict of utterance name -> file, where a recording's ``source`` does not say
    """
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
