"""The study's stages in library calls: reading a session, alignment, models from marker names."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .model import Model, guide_axis_letters, guide_columns

MODEL_KINDS = {
    "plain-linear": {"guided": False, "degree": 1},
    "guided-linear": {"guided": True, "degree": 1},
    "plain-cubic": {"guided": False, "degree": 3},
    "guided-cubic": {"guided": True, "degree": 3},
}


def resolve_guide_set(guide_set, markers, *, n_components, name="guide set", n_dims=3):
    """Column indices of each component of a guide set.

    guide_set : list of dicts with ``name``, ``markers`` and optionally ``axes``
        (a string of axis letters such as ``"yz"``: x lateral, y anterior, z
        vertical; 2-D data have y and z only), in component order.
    markers : the marker names in column order.

    Returns (columns, component_names, axes), one entry per component.
    """
    if len(guide_set) < n_components:
        raise ValueError(
            f"{name}: has {len(guide_set)} components but the model needs {n_components}"
        )
    columns, names, axes = [], [], []
    for component in guide_set[:n_components]:
        context = f"{name}, component {component.get('name', '?')!r}"
        columns.append(
            guide_columns(markers, component.get("markers"), component.get("axes"), n_dims=n_dims, context=context)
        )
        names.append(component["name"])
        axes.append(component.get("axes") or guide_axis_letters(n_dims))
    return columns, names, axes


def fit_study_model(coords, markers, *, degree, n_components, guide_set=None, guide_set_name="guide set"):
    """Fit one of the study's models on aligned coordinates.

    coords : ndarray, shape (n_frames, n_markers, n_dims)
    guide_set : None for a plain model, else the guide set (see resolve_guide_set)
    Returns (model, guide_axes); guide_axes is None for a plain model.
    """
    coords = np.asarray(coords, dtype=np.float64)
    n_frames, n_markers, n_dims = coords.shape
    if guide_set is None:
        model = Model(n_components, degree=degree)
        axes = None
    else:
        columns, names, axes = resolve_guide_set(
            guide_set, markers, n_components=n_components, name=guide_set_name, n_dims=n_dims
        )
        model = Model(n_components, degree=degree, guides=columns, component_names=names)
    model.fit(coords.reshape(n_frames, -1))
    return model, axes


def extreme_positions(model, n_markers, *, components, n_dims=3):
    """Marker positions at each component's minimum and maximum training score.

    All other components are at zero score.  Returns the neutral face (every
    score zero) and a list of (name, low, high), each of shape (n_markers, n_dims).
    """
    n_all = len(model.directions_)
    neutral = model.inverse_transform(np.zeros((1, n_all)))[0].reshape(n_markers, n_dims)
    extremes = []
    for k in range(min(components, n_all)):
        scores = np.zeros((2, n_all))
        scores[:, k] = [model.score_min_[k], model.score_max_[k]]
        low, high = model.inverse_transform(scores)
        extremes.append(
            (model.component_names_[k], low.reshape(n_markers, n_dims), high.reshape(n_markers, n_dims))
        )
    return neutral, extremes


def frames_from_recordings(recordings, *, reference_markers=None, max_gap=10):
    """Clean and head-align recordings of one session for fitting.

    recordings : dict of name -> Recording
    reference_markers : head reference markers, or None for data already head-corrected
    Returns (coords (n_frames, n_markers, n_dims), markers, alignment) where
    alignment is the dict stored in a model file (or None): the method, the
    reference markers and their reference configuration.
    """
    from .clean import clean_session

    session = clean_session(recordings, max_gap=max_gap, reference_markers=reference_markers or ())
    if not reference_markers:
        return session.coords, session.markers, None
    aligned = align_frames(
        session.coords, session.markers, session.utterance, session.frame, reference_markers=reference_markers
    )
    return aligned["aligned"], session.markers, aligned["alignment"]


def prepare_for_model(model, recording, *, max_gap=None):
    """A recording's frames in the model's markers and head frame, ready for ``transform``.

    Gaps up to ``max_gap`` frames (default: the model file's ``max_gap_frames``,
    else 10) are filled; each frame is aligned onto the head reference stored in
    the model (if it has one) by the least-squares rigid fit.

    Returns
    -------
    coords : ndarray, shape (n_frames, n_markers, n_dims), NaN in unusable frames
    usable : ndarray of bool, shape (n_frames,), frames with every needed marker
    """
    from .align import fit_affine, fit_rigid, fit_similarity
    from .clean import fill_gaps

    source = recording.source or "recording"
    markers = getattr(model, "markers_", None)
    if not markers:
        raise ValueError("the model file names no markers, so recordings cannot be matched to it")
    alignment = getattr(model, "alignment_", None)
    reference_markers = list(alignment["reference_markers"]) if alignment else []
    needed = list(dict.fromkeys([*markers, *reference_markers]))
    absent = [m for m in needed if m not in recording.markers]
    if absent:
        raise ValueError(f"{source}: lacks the model's markers {absent} (it has: {', '.join(recording.markers)})")
    if recording.coords.shape[2] != model.n_dims_:
        raise ValueError(f"{source}: has {recording.coords.shape[2]}-D markers, the model {model.n_dims_}-D")
    if max_gap is None:
        max_gap = int(getattr(model, "max_gap_frames_", None) or 10)
    index = [recording.markers.index(m) for m in needed]
    filled, _ = fill_gaps(recording.coords[:, index, :], max_gap=max_gap)
    usable = ~np.any(np.isnan(filled), axis=(1, 2))
    coords = np.full((filled.shape[0], len(markers), filled.shape[2]), np.nan)
    model_index = [needed.index(m) for m in markers]
    if usable.any():
        frames = filled[usable]
        if alignment:
            head = frames[:, [needed.index(m) for m in reference_markers], :]
            target = np.asarray(alignment["reference"], dtype=np.float64)
            fit = {"kabsch": fit_rigid, "weighted": fit_rigid, "umeyama": fit_similarity, "affine": fit_affine}
            method = alignment.get("method", "kabsch")
            if method not in fit:
                raise ValueError(f"the model file's alignment method {method!r} is not one of {sorted(fit)}")
            weights = alignment.get("weights")
            weights = [weights[m] for m in reference_markers] if weights else None
            frames = fit[method](head, target, weights=weights).apply(frames)
        coords[usable] = frames[:, model_index, :]
    return coords, usable


def align_frames(
    coords,
    markers,
    utterance,
    frame,
    *,
    method="kabsch",
    reference_markers=(),
    weights=None,
    reference="mean",
    reference_utterance=None,
    reference_frame=0,
    residual_threshold_mm=0.5,
    warn_ratio=0.1,
):
    """Remove head motion from a session's frames, as the alignment section of config says.

    Returns a dict: ``aligned`` (n_frames, n_markers, n_dims), ``target`` (the
    reference configuration, (n_reference, n_dims), empty for method none without
    reference markers), ``residual`` (per frame, mm), ``flagged`` (the table of
    :func:`gnome.align.flag_frames`) and ``alignment`` (the block stored in model
    files so that new recordings are aligned the same way, None for method none).
    """
    import pandas as pd

    from .align import align_heads, flag_frames

    coords = np.asarray(coords, dtype=np.float64)
    reference_markers = list(reference_markers or [])
    if not reference_markers:
        if method != "none":
            raise ValueError(f"config alignment.reference_markers: method {method!r} needs head reference markers")
        residual = np.full(coords.shape[0], np.nan)
        flagged = pd.DataFrame(
            {"utterance": utterance, "frame": frame, "residual": residual, "flagged": False, "reason": ""}
        )
        return {
            "aligned": coords.copy(),
            "target": np.empty((0, coords.shape[2])),
            "residual": residual,
            "flagged": flagged,
            "alignment": None,
        }
    index = None
    if reference == "frame":
        name = reference_utterance or str(utterance[0])
        match = np.flatnonzero((np.asarray(utterance) == name) & (np.asarray(frame) == reference_frame))
        if match.size != 1:
            raise ValueError(
                f"config alignment: frame {reference_frame} of utterance {name!r} is not among the kept frames"
            )
        index = int(match[0])
    aligned, fit, target = align_heads(
        coords,
        markers,
        reference_markers,
        reference=reference,
        reference_frame=index,
        method=method,
        weights=weights or None,
        warn_ratio=warn_ratio,
    )
    flagged = flag_frames(
        fit, residual_threshold_mm, reference_markers=reference_markers, utterance=utterance, frame=frame
    )
    alignment = None
    if method != "none":
        alignment = {
            "method": method,
            "reference_markers": reference_markers,
            "weights": dict(weights) if weights else None,
            "reference": np.asarray(target).tolist(),
        }
    return {
        "aligned": aligned,
        "target": np.asarray(target),
        "residual": np.asarray(fit.residual, dtype=np.float64),
        "flagged": flagged,
        "alignment": alignment,
    }


def alignment_from_frames(frames):
    """The alignment block of a model file from an aligned frames file (None if not aligned)."""
    method = str(frames["alignment_method"]) if "alignment_method" in frames else "kabsch"
    if method == "none" or "reference_shape" not in frames or not frames["reference_markers"].size:
        return None
    markers = frames["reference_markers"].tolist()
    weights = frames.get("reference_weights")
    use_weights = method == "weighted" and weights is not None and np.all(np.isfinite(weights))
    return {
        "method": method,
        "reference_markers": markers,
        "weights": dict(zip(markers, np.asarray(weights).tolist())) if use_weights else None,
        "reference": np.asarray(frames["reference_shape"]).tolist(),
    }


def read_configured_session(paths, reading, *, intervals=None, axes=None):
    """:func:`read_session` with the workflow's reading options.

    reading : dict with ``format``, ``options`` and ``segments`` (config's corpus section)
    intervals : the intervals CSV as the rule has it as an input, in place of the config's
        path (None when the session is not cut by intervals)
    """
    segments = reading["segments"]
    if intervals is not None:
        segments = {**segments, "intervals": intervals}
    return read_session(paths, format=reading["format"], options=reading["options"], segments=segments, axes=axes)


def read_session(paths, *, format=None, options=None, segments=None, axes=None):
    """Read the recordings of one session as utterances, in the anatomical frame.

    paths : recording files; each is one utterance named by its file stem, unless
        ``segments`` cuts it.
    format, options : passed to :func:`gnome.io.read_recording` (``options`` are
        the reader's keyword options, such as a channel mapping or a table layout).
    segments : None, or a dict cutting every recording into utterances: either
        ``{"tier": "word", "labels": [...] or None}`` (the file's own segments),
        ``{"textgrid": "textgrids/{stem}.TextGrid", "tier": "word", "labels": ...}``
        (the labelled intervals of a tier of a Praat TextGrid per recording, see
        :mod:`gnome.textgrid`) or ``{"intervals": "table.csv"}`` (columns
        recording, utterance, start_s, end_s; recording is the file stem).  Cut
        utterances are named ``{stem}-{segment}``.
    axes : None, or the axes mapping of the recordings (config ``corpus.axes``, see
        :mod:`gnome.axes`): which recording axis, with its sign, points to the
        speaker's left, forward and up.  None takes the default of the files'
        format (:func:`gnome.axes.session_axes`).  Every recording is turned by
        :func:`gnome.axes.orient`, so its coordinates are lateral, anterior,
        vertical (2-D: anterior, vertical).

    Returns a dict of utterance name -> Recording, in file order.
    """
    from .axes import orient, session_axes
    from .clean import intervals_from_segments, segment_intervals, segment_recording
    from .files import read_table
    from .io import read_recording
    from .textgrid import textgrid_path, textgrid_segments

    options = dict(options or {})
    table = None
    if segments and segments.get("intervals"):
        try:
            # Recording stems and utterance names as written: "0021" is not 21.
            table = read_table(segments["intervals"], names=("recording", "utterance"))
        except FileNotFoundError:
            raise ValueError(f"config corpus.segments.intervals: no such file {segments['intervals']!r}") from None
        missing = {"recording", "utterance", "start_s", "end_s"} - set(table.columns)
        if missing:
            raise ValueError(f"{segments['intervals']}: lacks the columns {sorted(missing)}")
    recordings, mappings = {}, {}
    for path in paths:
        stem = Path(path).stem
        recording = read_recording(path, format=format, **options)
        # One mapping for the whole session (refused when the files' defaults differ).
        if recording.n_dims not in mappings:
            mappings[recording.n_dims] = (
                axes if axes is not None else session_axes(paths, format=format, n_dims=recording.n_dims).axes
            )
        recording = orient(recording, mappings[recording.n_dims])
        if not segments:
            parts = {stem: recording}
        else:
            if table is not None:
                intervals = table[table["recording"] == stem][["utterance", "start_s", "end_s"]]
            elif segments.get("textgrid"):
                textgrid = textgrid_path(segments["textgrid"], path)
                found = textgrid_segments(
                    textgrid,
                    segments["tier"],
                    duration_s=recording.coords.shape[0] / recording.rate_hz,
                    recording=path,
                )
                intervals = segment_intervals(found, segments["tier"], segments.get("labels"), where=textgrid)
            else:
                intervals = intervals_from_segments(recording, segments["tier"], segments.get("labels"))
            if len(intervals) == 0:
                raise ValueError(f"{path}: no interval to cut it by (config corpus.segments)")
            parts = {f"{stem}-{name}": part for name, part in segment_recording(recording, intervals).items()}
        for name, part in parts.items():
            if name in recordings:
                raise ValueError(f"{path}: utterance {name!r} is already taken by another recording")
            recordings[name] = part
    return recordings


def make_folds(utterance, *, scheme="leave-one-vowel-out", k=5, seed=0):
    """Folds of whole utterances for the validation section of config.

    ``leave-one-vowel-out`` trains on two vowel contexts and tests on the third
    (utterances named vowel-consonant-vowel); ``k-fold`` and
    ``leave-one-utterance-out`` as :func:`gnome.validation.utterance_folds`.
    """
    from .validation import utterance_folds, vowel_groups

    if scheme == "leave-one-vowel-out":
        return utterance_folds(utterance, scheme="leave-one-group-out", groups=vowel_groups(utterance))
    if scheme == "k-fold":
        return utterance_folds(utterance, scheme="k-fold", k=k, seed=seed)
    if scheme == "leave-one-utterance-out":
        return utterance_folds(utterance, scheme="leave-one-utterance-out")
    raise ValueError(f"config validation.scheme: {scheme!r} is not leave-one-vowel-out, k-fold or leave-one-utterance-out")


HELD_OUT_COLUMNS = ("variance_explained", "mean_marker_error_mm", "rms_error_mm")


def with_shares(table):
    """Add component_variance and relative_variance derived from cumulative variance_explained."""
    table = table.sort_values("components").copy()
    previous = np.concatenate([[0.0], table["variance_explained"].to_numpy()[:-1]])
    table["component_variance"] = table["variance_explained"].to_numpy() - previous
    table["relative_variance"] = table["component_variance"] / (1.0 - previous)
    return table


def heldout_measures(
    coords, markers, utterance, *, degree, n_components, guide_set, folds, name, guide_set_name="guide set"
):
    """:func:`gnome.validation.cross_validate` of one model, with its id in a first column ``model``."""
    from .validation import cross_validate

    per_fold = cross_validate(
        coords, markers, utterance, folds=folds, degree=degree, n_components=n_components, guide_set=guide_set,
        guide_set_name=guide_set_name,
    )
    per_fold.insert(0, "model", name)
    return per_fold


def evaluate_combination(coords, markers, utterance, *, degree, n_components, guide_set, folds, name):
    """Fit one model on all frames and cross-validate it: in-sample and held-out measures side by side.

    Returns (model, guide_axes, table, folds_table): ``table`` has the columns of
    :func:`gnome.evaluate.model_metrics` plus ``heldout_variance_explained``,
    ``heldout_mean_marker_error_mm`` and ``heldout_rms_error_mm`` (pooled over the
    folds); ``folds_table`` is :func:`heldout_measures`', per fold.
    """
    from .evaluate import model_metrics

    model, axes = fit_study_model(coords, markers, degree=degree, n_components=n_components, guide_set=guide_set)
    table = model_metrics(model, coords, name=name)
    per_fold = heldout_measures(
        coords, markers, utterance, degree=degree, n_components=n_components, guide_set=guide_set,
        folds=folds, name=name,
    )
    pooled = per_fold[per_fold["fold"] == "pooled"].set_index("components")
    for column in HELD_OUT_COLUMNS:
        table[f"heldout_{column}"] = pooled[column].reindex(table["components"]).to_numpy()
    return model, axes, table, per_fold


def save_study_model(model, path, *, frames, guide_axes, name, guide_set_name, max_gap):
    """Write a model fitted on an aligned frames file, with what encoding new recordings needs.

    The file records the markers, the model id and guide set name, how new
    recordings are brought into the model's head frame (:func:`alignment_from_frames`)
    and the gap filling used before fitting.
    """
    model.save(
        path,
        markers=frames["markers"].tolist(),
        n_dims=frames["coords"].shape[2],
        guide_axes=guide_axes,
        extra={
            "model": name,
            "guide_set": guide_set_name,
            "alignment": alignment_from_frames(frames),
            "max_gap_frames": max_gap,
        },
    )


# Parameters each head fit estimates, in 3-D and in 2-D (for the noise's degrees of freedom).
FITTED_PARAMETERS = {"kabsch": 6, "weighted": 6, "umeyama": 7, "affine": 12}
FITTED_PARAMETERS_2D = {"kabsch": 3, "weighted": 3, "umeyama": 4, "affine": 6}


def estimate_noise(frames):
    """The noise floor of an aligned frames file (see :func:`gnome.measures.noise_floor`).

    Uses the head reference markers' residual where a rigid, similarity or
    affine fit gave one, and the second differences of the aligned coordinates.
    """
    from .measures import noise_floor

    coords = frames["coords"]
    method = str(frames["alignment_method"]) if "alignment_method" in frames else "kabsch"
    residual = frames.get("reference_residual_mm")
    n_reference = int(frames["reference_markers"].size) if "reference_markers" in frames else 0
    use_residual = (
        residual is not None and method in FITTED_PARAMETERS and n_reference > 0 and np.all(np.isfinite(residual))
    )
    n_dims = coords.shape[2]
    fitted = FITTED_PARAMETERS if n_dims == 3 else FITTED_PARAMETERS_2D
    parameters = fitted.get(method, fitted["kabsch"])
    return noise_floor(
        residual=residual if use_residual else None,
        n_reference_markers=n_reference if use_residual else None,
        coords=coords,
        utterance=frames["utterance"],
        n_dims=n_dims,
        n_parameters=parameters,
    )


def noise_floor_mm(table):
    """The floor drawn on the marker error figure: per-marker noise from the alignment, else from differences."""
    rows = table.set_index("method")["marker_noise_mm"]
    return float(rows.get("alignment_residual", rows.iloc[0]))


def marker_errors(model, coords, markers):
    """Per-marker reconstruction error of a model with all its components (see gnome.measures.per_marker_error)."""
    from .measures import per_marker_error

    coords = np.asarray(coords, dtype=np.float64)
    X = coords.reshape(len(coords), -1)
    reconstruction = model.inverse_transform(model.transform(X)).reshape(coords.shape)
    return per_marker_error(coords, reconstruction, list(markers))
