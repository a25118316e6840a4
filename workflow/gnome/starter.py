"""A starter session config from the recordings themselves: what ``gnome init`` writes.

:func:`survey_session` reads what a config needs from a session's recordings:

- markers without data (every sample the same, as the unused channels of a Carstens
  AG501 hold zeros, or no valid sample at all): they go to ``cleaning.drop_markers``;
- markers that hold still (RMS movement below :data:`STILL_TOLERANCE_MM`): the head sensors
  of data that the recording system has already head-corrected, which hold nothing for a
  model; they are dropped too, and their presence means ``alignment.method: none``;
- otherwise, the head reference markers: the sets of at least 3 markers (in 3-D and 2-D)
  whose pairwise distances all vary by less than :data:`RIGID_TOLERANCE_MM` (RMS over the
  frames) are rigid; of these the one that moves least is the skull, which carries every
  articulator (the jaw, also rigid, moves with the head and more). With none rigid,
  ``method: none`` and a comment why;
- one guide set suggested by :func:`gnome.guides.suggest_guides` (QR pivoting) on the cleaned,
  aligned frames, at most :data:`MAX_SUGGESTED_COMPONENTS` components.

:func:`config_text` writes the config as commented YAML for the user to edit.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from .alignment import align_frames
from .clean import clean_session
from .guides import suggest_guides, suggestion_to_yaml
from .io import FORMAT_TITLES

#: Skin markers on the skull (temples, forehead, nose root) keep their distances to within
#: a few tenths of a mm RMS: optical marker noise (0.1-0.3 mm per coordinate) or an EMA
#: sensor's (about 0.3 mm) makes a distance vary by up to 0.4 mm, skin slide adds a little.
#: Markers on the lips, jaw skin or tongue vary by several mm against the skull. A set whose
#: pairwise distances all vary by less than 1 mm RMS, and by less than :data:`NOISE_FACTOR`
#: times the noise floor, is taken as rigid.
RIGID_TOLERANCE_MM = 1.0
#: The noise floor is the least variation of any pair of moving markers in the session: two
#: markers on one rigid body vary by their noise alone. Within twice that, a set is as rigid
#: as the data can show; a marker that moves against the others mostly across the line to
#: them (a lip against the temples) can stay under 1 mm but not under twice the noise.
NOISE_FACTOR = 2.0
#: The noise floor is taken as at least this (mm), so that two markers computed from one
#: another (noise-free copies) do not make every real marker set look loose.
MIN_NOISE_FLOOR_MM = 0.1
#: A marker whose RMS distance from its mean position is below this holds still: noise of
#: 0.2 mm per coordinate (a good optical system, an EMA sensor) comes to 0.35 mm in 3-D, and
#: a sensor the system used for head correction stays closer still; the upper lip, the
#: articulator that moves least in speech, moves by about 1 mm RMS, and a speaker's head by
#: several mm in a session.
STILL_TOLERANCE_MM = 0.5
#: A marker whose samples all lie within this of each other (mm) holds no data.
DEAD_TOLERANCE_MM = 1e-6
#: Markers of a rigid set, at least (a rigid fit needs 3 in 3-D; 2 in 2-D, but see survey_session).
MIN_RIGID_MARKERS = 3
#: The suggested guide set has one component per marker that may guide, at most this many.
MAX_SUGGESTED_COMPONENTS = 6
#: The claims compare models at 2 components at least (schema: claims.components).
MIN_COMPONENTS = 2


@dataclass
class Survey:
    """What :func:`survey_session` found, in the terms of a config.

    markers : every marker of the recordings, in recording order
    n_dims, rate_hz : of the recordings
    n_frames : frames of all recordings, before cleaning
    utterances : the utterance names, in order
    dead : marker -> why it holds no data
    movement_mm : kept marker -> RMS distance from its mean position over the kept frames
    variation_mm : DataFrame (marker x marker), RMS variation of each pairwise distance
    dropped_by_selection : markers cleaning's selection left out (gaps)
    still : markers that hold still (movement below :data:`STILL_TOLERANCE_MM`)
    rigid_sets : every rigid set found, as (markers, largest variation, mean movement), least movement first
    head_markers : the chosen head reference markers (empty for method none)
    method : ``"kabsch"`` or ``"none"``
    reason : one sentence: why this method and these markers
    guides : the table of :func:`gnome.guides.suggest_guides`
    """

    markers: list
    n_dims: int
    rate_hz: float
    n_frames: int
    utterances: list
    dead: dict
    movement_mm: dict
    variation_mm: pd.DataFrame
    dropped_by_selection: list
    still: list
    rigid_sets: list
    head_markers: list
    method: str
    reason: str
    guides: pd.DataFrame = field(repr=False)

    @property
    def drop_markers(self):
        """The markers the config drops: those without data, then those that hold still."""
        return [*self.dead, *self.still]


def dead_markers(recordings):
    """Markers that hold no data in any recording of a session.

    recordings : dict of name -> Recording, all with the same markers
    Returns a dict marker -> reason, in marker order: ``"no valid sample"``, ``"every
    sample is 0"`` or ``"every sample is (x, y, z)"`` (within :data:`DEAD_TOLERANCE_MM`).
    """
    recordings = list(recordings.values())
    markers = list(recordings[0].markers)
    dead = {}
    for index, marker in enumerate(markers):
        samples = np.concatenate([np.asarray(r.coords, dtype=np.float64)[:, index, :] for r in recordings])
        samples = samples[np.all(np.isfinite(samples), axis=1)]
        if samples.size == 0:
            dead[marker] = "no valid sample"
        elif np.max(np.ptp(samples, axis=0)) <= DEAD_TOLERANCE_MM:
            value = samples[0]
            if np.all(np.abs(value) <= DEAD_TOLERANCE_MM):
                dead[marker] = "every sample is 0"
            else:
                dead[marker] = "every sample is (" + ", ".join(f"{v:.6g}" for v in value) + ")"
    return dead


def marker_movement(coords):
    """RMS distance of each marker from its mean position, shape (n_markers,), mm.

    coords : ndarray, shape (n_frames, n_markers, n_dims), finite
    """
    coords = np.asarray(coords, dtype=np.float64)
    return np.sqrt(np.mean(np.sum((coords - coords.mean(axis=0)) ** 2, axis=2), axis=0))


def distance_variation(coords):
    """RMS variation (standard deviation over frames) of every pairwise marker distance, mm.

    coords : ndarray, shape (n_frames, n_markers, n_dims), finite
    Returns ndarray, shape (n_markers, n_markers), symmetric, zero on the diagonal.
    """
    coords = np.asarray(coords, dtype=np.float64)
    n_markers = coords.shape[1]
    variation = np.zeros((n_markers, n_markers))
    for i in range(n_markers):
        # One marker against all: (n_frames, n_markers) distances, never all pairs at once.
        distances = np.linalg.norm(coords - coords[:, i : i + 1, :], axis=2)
        variation[i] = distances.std(axis=0)
    return np.maximum(variation, variation.T)


def rigid_tolerance(variation, moving):
    """The variation (mm) below which a pair of markers counts as rigid.

    The smaller of :data:`RIGID_TOLERANCE_MM` and :data:`NOISE_FACTOR` times the noise floor:
    the least variation among the pairs of the ``moving`` markers (indices into
    ``variation``), at least :data:`MIN_NOISE_FLOOR_MM`.
    """
    moving = list(moving)
    if len(moving) < 2:
        return RIGID_TOLERANCE_MM
    block = variation[np.ix_(moving, moving)]
    floor = max(MIN_NOISE_FLOOR_MM, float(block[~np.eye(len(moving), dtype=bool)].min()))
    return min(RIGID_TOLERANCE_MM, NOISE_FACTOR * floor)


def rigid_sets(variation, *, tolerance, min_size):
    """The maximal sets of markers whose pairwise distances all vary by less than ``tolerance``.

    variation : ndarray, shape (n_markers, n_markers), from :func:`distance_variation`
    Returns a list of sorted index tuples with at least ``min_size`` markers: the maximal
    cliques of the graph whose edges are the pairs below ``tolerance``, found by the
    Bron-Kerbosch algorithm with pivoting (Bron and Kerbosch 1973; Tomita et al. 2006).
    """
    n_markers = variation.shape[0]
    neighbours = [
        {j for j in range(n_markers) if j != i and variation[i, j] < tolerance} for i in range(n_markers)
    ]
    found = []

    def extend(clique, candidates, excluded):
        if not candidates and not excluded:
            if len(clique) >= min_size:
                found.append(tuple(sorted(clique)))
            return
        pivot = max(candidates | excluded, key=lambda u: len(neighbours[u] & candidates))
        for vertex in sorted(candidates - neighbours[pivot]):
            extend(clique | {vertex}, candidates & neighbours[vertex], excluded & neighbours[vertex])
            candidates = candidates - {vertex}
            excluded = excluded | {vertex}

    extend(set(), set(range(n_markers)), set())
    return sorted(found)


def _names(markers):
    return ", ".join(markers)


def survey_session(recordings, *, cleaning, alignment=None):
    """Survey a session's recordings for a starter config.

    recordings : dict of utterance name -> Recording, as :func:`gnome.reading.read_session` gives
    cleaning : keyword arguments of :func:`gnome.clean.clean_session` (the config's cleaning
        section); the markers without data are added to its ``drop_markers``
    alignment : keyword arguments of :func:`gnome.alignment.align_frames` other than the method
        and reference markers (reference, thresholds), or None for its defaults

    Returns a :class:`Survey`.

    Raises
    ------
    ValueError
        If no marker has data, or fewer than :data:`MIN_COMPONENTS` markers move apart from
        the head reference markers (a model needs that many to guide its components).
    """
    if not recordings:
        raise ValueError("no recordings to survey")
    first = next(iter(recordings.values()))
    markers = list(first.markers)
    n_dims = int(np.shape(first.coords)[2])
    dead = dead_markers(recordings)
    if len(dead) == len(markers):
        raise ValueError(f"{first.source}: no marker holds data ({_names(f'{m}: {r}' for m, r in dead.items())})")
    cleaning = dict(cleaning)
    cleaning["drop_markers"] = list(dict.fromkeys([*cleaning.get("drop_markers", ()), *dead]))
    session = clean_session(recordings, **cleaning)
    kept = list(session.markers)
    movement = marker_movement(session.coords)
    variation = distance_variation(session.coords)
    still = [m for m, value in zip(kept, movement) if value < STILL_TOLERANCE_MM]
    # Three markers in 2-D too: a pair keeps its distance when both move alike (two tongue
    # sensors), a triangle keeps its shape only on one rigid body.
    min_size = MIN_RIGID_MARKERS
    tolerance = rigid_tolerance(variation, [i for i, m in enumerate(kept) if m not in still])
    candidates = []
    for indices in rigid_sets(variation, tolerance=tolerance, min_size=min_size):
        block = variation[np.ix_(indices, indices)]
        candidates.append(([kept[i] for i in indices], float(block.max()), float(movement[list(indices)].mean())))
    candidates.sort(key=lambda candidate: (candidate[2], candidate[1], candidate[0]))
    moving = [c for c in candidates if not set(c[0]) & set(still)]
    head_markers = []
    if still:
        method = "none"
        reason = (
            f"{_names(still)} hold still (RMS movement below {STILL_TOLERANCE_MM:g} mm), as the head sensors of "
            "data the recording system has already head-corrected do; a head that was not corrected moves "
            "by more, and every marker on it with it"
        )
    elif moving:
        head_markers, largest, mean_movement = moving[0]
        method = "kabsch"
        reason = (
            f"{_names(head_markers)} keep their pairwise distances to within {largest:.2f} mm RMS (rigid: "
            f"below {tolerance:.2f} mm, the lesser of {RIGID_TOLERANCE_MM:g} mm and {NOISE_FACTOR:g} x the "
            f"noise floor) and move by {mean_movement:.1f} mm RMS, the least of the {len(moving)} rigid "
            "set(s) found: the skull carries every articulator, so it moves least"
        )
    else:
        method = "none"
        reason = (
            f"no {min_size} markers keep their pairwise distances to within {tolerance:.2f} mm RMS, so none "
            "looks rigid with the skull; if the data are not head-corrected, name the head markers and use kabsch"
        )
    settings = dict(alignment or {})
    aligned = align_frames(
        session.coords, kept, session.utterance, session.frame,
        **{**settings, "method": method, "reference_markers": head_markers},
    )["aligned"]
    exclude = [*head_markers, *still]
    allowed = [m for m in kept if m not in exclude]
    if len(allowed) < MIN_COMPONENTS:
        raise ValueError(
            f"only {len(allowed)} marker(s) ({_names(allowed) or 'none'}) move apart from the head markers and those "
            f"that hold still ({_names(exclude) or 'none'}); a model needs {MIN_COMPONENTS} to guide its components"
        )
    guides = suggest_guides(
        aligned, kept, n_groups=min(MAX_SUGGESTED_COMPONENTS, len(allowed)), method="qr", exclude=exclude
    )
    return Survey(
        markers=markers,
        n_dims=n_dims,
        rate_hz=float(first.rate_hz),
        n_frames=int(sum(np.shape(r.coords)[0] for r in recordings.values())),
        utterances=list(recordings),
        dead=dead,
        movement_mm=dict(zip(kept, movement.tolist())),
        variation_mm=pd.DataFrame(variation, index=kept, columns=kept),
        dropped_by_selection=[m for m in markers if m not in kept and m not in dead],
        still=still,
        rigid_sets=candidates,
        head_markers=head_markers,
        method=method,
        reason=reason,
        guides=guides,
    )


def recordings_entry(paths, *, base_dir="."):
    """The ``corpus.recordings`` list for ``paths``, relative to ``base_dir`` (the config's folder).

    One glob pattern (``pos/*.pos``) when the files share a folder and an extension and the
    pattern matches exactly these files; else one entry per file. Files inside ``base_dir``
    are named relative to it (the project folder can move), others by their absolute path.
    """
    base_dir = Path(base_dir).resolve()

    def relative(path):
        path = Path(path).resolve()
        return path.relative_to(base_dir).as_posix() if path.is_relative_to(base_dir) else path.as_posix()

    paths = [Path(p) for p in paths]
    folders = {p.resolve().parent for p in paths}
    suffixes = {p.suffix for p in paths}
    if len(paths) > 1 and len(folders) == 1 and len(suffixes) == 1 and next(iter(suffixes)):
        folder, suffix = folders.pop(), suffixes.pop()
        matches = {p.resolve() for p in folder.glob(f"*{suffix}")}
        if matches == {p.resolve() for p in paths}:
            prefix = relative(folder)
            return [f"*{suffix}" if prefix == "." else f"{prefix}/*{suffix}"]
    return [relative(p) for p in paths]


def _scalar(text):
    """A name as a YAML scalar that reads back as the same string: plain where it can be, else quoted."""
    text = str(text)
    plain = text and text.strip() == text and not any(c in text for c in ",[]{}:#&*!|>'\"%@`")
    if plain and yaml.safe_load(text) == text:
        return text
    return json.dumps(text, ensure_ascii=False)


def _flow(value):
    """``value`` as one line of YAML flow style: names as :func:`_scalar`, other values as JSON."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_flow(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_flow(key)}: {_flow(item)}" for key, item in value.items()) + "}"
    if isinstance(value, str):
        return _scalar(value)
    return json.dumps(value, ensure_ascii=False)


def _comment_block(text, *, width=92, indent=""):
    """``text`` as comment lines of at most ``width`` characters."""
    return [f"{indent}# {line}" for line in textwrap.wrap(text, width=width - len(indent) - 2)]


def config_text(survey, *, recordings, format=None, options=None, axes=None, sources=()):
    """The starter config.yaml for a surveyed session, as commented YAML text.

    recordings : the ``corpus.recordings`` entries (see :func:`recordings_entry`)
    format, options, axes : the reader settings the recordings were read with
    sources : the files read, named in the first comment
    """
    options = dict(options or {})
    lines = [
        "# A session config written by `gnome init`: edit it, then run the workflow from this folder.",
        "# Keys that are not here take the defaults of workflow/schemas/config.schema.yaml or are derived",
        "# from the data (the run says which); every key is described there.",
        "#",
    ]
    title = FORMAT_TITLES.get(format, format) if format else "recordings"
    lines += _comment_block(
        f"Read: {len(sources)} {title} file(s) ({_names(str(s) for s in sources)}), {len(survey.markers)} "
        f"markers in {survey.n_dims}-D at {survey.rate_hz:g} Hz, {survey.n_frames} frames, utterances "
        f"{_names(survey.utterances)}."
    )
    lines.append("# Markers (RMS movement over the cleaned frames, mm):")
    width = max(len(m) for m in survey.markers)
    for marker in survey.markers:
        if marker in survey.dead:
            note = f"no data: {survey.dead[marker]}"
        elif marker in survey.dropped_by_selection:
            note = "dropped by cleaning's selection (gaps too long to fill)"
        else:
            note = f"{survey.movement_mm[marker]:7.2f}"
            if marker in survey.still:
                note += "  holds still"
            elif marker in survey.head_markers:
                note += "  head reference"
        lines.append(f"#   {marker:<{width}}  {note}")
    lines += ["", "corpus:", "  simulate: false", f"  recordings: {_flow(recordings)}"]
    lines.append(f"  format: {format}" if format else "  format: null  # detected from each file")
    if format == "pos" and "channels" not in options:
        lines += _comment_block(
            "The channels have the reader's names ch1, ch2, ...; name your sensors with a channel map, "
            "e.g. channels: {1: TT, 2: UL}, and use those names below.",
            indent="  ",
        )
    if options:
        lines.append(f"  options: {_flow(options)}")
    if axes:
        lines.append(f"  axes: {_flow(axes)}")
    drop = survey.drop_markers
    lines += ["", "cleaning:"]
    if drop:
        lines.append("  drop_markers:")
        if survey.dead:
            lines.append("    # no data: every sample the same (unused channels), or none valid")
            lines += [f"    - {_scalar(m)}" for m in survey.dead]
        if survey.still:
            lines.append(f"    # hold still (RMS movement below {STILL_TOLERANCE_MM:g} mm): nothing for a model")
            lines += [f"    - {_scalar(m)}" for m in survey.still]
    else:
        lines.append("  drop_markers: []")
    lines += ["", "alignment:"]
    lines += _comment_block(survey.reason + ".", indent="  ")
    if survey.method == "kabsch":
        lines.append("  # Check that they all sit on the skull (not on the jaw or the nose tip); drop any that do not.")
    lines.append(f"  method: {survey.method}")
    lines.append(f"  reference_markers: {_flow(survey.head_markers)}")
    guides = survey.guides
    lines.append("")
    lines += _comment_block(
        f"One guide set suggested from the data (QR factorization with column pivoting of the markers' "
        f"movement, Lucero and Munhall 2008): component k is guided by the marker that moves most "
        f"independently of the markers before it. Rename the components after their articulators, "
        f"group markers of one articulator (markers: [TB, TD]), reorder or shorten the list: "
        f"n_components, claims.components and figures.extreme_components follow its length "
        f"({len(guides)} here)."
    )
    lines.append("# Share of the remaining variance each suggested component explains:")
    for row in guides.itertuples(index=False):
        lines.append(f"#   {row.rank}. {' '.join(row.markers):<{width}}  {row.explained:.3f}")
    lines.append("guide_sets:")
    lines.append(suggestion_to_yaml(guides, name="suggested", indent=2).rstrip("\n"))
    return "\n".join(lines) + "\n"
