"""Held-out measures of one model: fitted per fold on the training utterances, measured on the rest.

The measures of :mod:`gnome.evaluate` are in-sample: a model is judged on the
frames it was fitted on.  Here it is judged on utterances it has not seen
(:func:`cross_validate`), with the folds of :mod:`gnome.folds`.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from .folds import Fold, check_integer
from .model import MAX_DEGREE
from .specs import fit_study_models, resolve_guide_set


#: The name of the rows of :func:`cross_validate` pooled over all folds.
POOLED = "pooled"


#: Columns of :func:`held_out_metrics` (after ``components``).
HELD_OUT_COLUMNS = (
    "variance_explained",
    "mean_marker_error_mm",
    "rms_error_mm",
    "residual_sum_squares",
    "reference_sum_squares",
)


#: Columns of :func:`cross_validate`.
CROSS_VALIDATION_COLUMNS = ("fold", "components", "n_train_frames", "n_test_frames", *HELD_OUT_COLUMNS)


def check_coords(coords, markers, utterance=None):
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim != 3 or coords.shape[2] not in (2, 3):
        raise ValueError(f"coords must have shape (n_frames, n_markers, n_dims) with n_dims 2 or 3, got {coords.shape}")
    bad = int(np.count_nonzero(~np.isfinite(coords)))
    if bad:
        raise ValueError(f"coords: {bad} values are not finite (NaN or infinite); clean the frames first")
    if markers is not None and len(markers) != coords.shape[1]:
        raise ValueError(f"markers names {len(markers)} markers but coords have {coords.shape[1]}")
    if utterance is None:
        return coords, None
    if isinstance(utterance, str):
        raise ValueError(f"utterance must give the utterance of every frame, got the single string {utterance!r}")
    utterance = np.asarray(utterance)
    if utterance.shape != (coords.shape[0],):
        raise ValueError(
            f"utterance must have shape (n_frames,) = ({coords.shape[0]},), one name per frame, got {utterance.shape}"
        )
    return coords, utterance.astype(str)


def held_out_metrics(model, coords):
    """Measures of a fitted model on frames ``coords``, after 1..n_components components.

    With ``Xhat_k`` the reconstruction of ``X`` from its first k scores and
    ``mean_`` the model's mean (that of its training frames):

    - ``residual_sum_squares`` = ``|X - Xhat_k|^2`` (mm^2);
    - ``reference_sum_squares`` = ``|X - mean_|^2`` (mm^2), the same for every k;
    - ``variance_explained`` = ``1 - residual_sum_squares / reference_sum_squares``;
    - ``mean_marker_error_mm``: mean over frames and markers of the distance
      between measured and reconstructed marker (in the ``n_dims`` dimensions);
    - ``rms_error_mm``: root mean square of that same distance, as in
      :func:`gnome.evaluate.model_metrics`.  (The RMS over single coordinates
      is ``rms_error_mm / sqrt(n_dims)``.)

    On the training frames themselves ``mean_`` is their mean and these are the
    in-sample measures of :func:`gnome.evaluate.model_metrics`; on other frames
    the variance explained can be negative.

    Parameters
    ----------
    model : gnome.Model, fitted on columns ``coords.reshape(n_frames, -1)``
    coords : ndarray, shape (n_frames, n_markers, n_dims)

    Returns a DataFrame: ``components`` and :data:`HELD_OUT_COLUMNS`, one row per k.

    A polynomial model (degree > 1) extrapolates on frames whose scores lie
    outside its training range, and the sequential scores carry the error on
    to later components: held-out measures of such frames can be huge or not
    finite.  They are reported as they come, with a RuntimeWarning when a
    reconstruction is not finite.
    """
    return _held_out_metrics(model, coords, context="held-out frames")


def _held_out_metrics(model, coords, *, context):
    coords, _ = check_coords(coords, None)
    n_frames, n_markers, n_dims = coords.shape
    X = coords.reshape(n_frames, -1)
    deviation = X - model.mean_
    reference = float(np.einsum("ij,ij->", deviation, deviation))
    rows, not_finite = [], []
    with np.errstate(over="ignore", invalid="ignore"):
        scores = model.transform(X)
        for k in range(1, scores.shape[1] + 1):
            residual = X - model.inverse_transform(scores[:, :k])
            remaining = float(np.einsum("ij,ij->", residual, residual))
            per_marker = residual.reshape(n_frames, n_markers, n_dims)
            distance = np.sqrt(np.einsum("fmd,fmd->fm", per_marker, per_marker))
            if not np.isfinite(remaining):
                not_finite.append(k)
            rows.append(
                {
                    "components": k,
                    "variance_explained": 1.0 - remaining / reference,
                    "mean_marker_error_mm": float(distance.mean()),
                    "rms_error_mm": float(np.sqrt(np.mean(distance**2))),
                    "residual_sum_squares": remaining,
                    "reference_sum_squares": reference,
                }
            )
    if not_finite:
        warnings.warn(
            f"{context}: the reconstruction is not finite with {not_finite} components: the scores of these "
            "frames lie far outside the model's training range, where its polynomials extrapolate",
            RuntimeWarning,
            stacklevel=3,
        )
    return pd.DataFrame(rows, columns=["components", *HELD_OUT_COLUMNS])


def _check_folds(folds, known):
    """Folds as Fold tuples, refused unless every name is known and train and test are disjoint."""
    if isinstance(folds, (str, bytes)) or not hasattr(folds, "__iter__"):
        raise ValueError(f"folds must be a list of (name, train, test), e.g. from utterance_folds, got {folds!r}")
    checked, seen = [], set()
    known = set(known)
    for entry in folds:
        try:
            name, train, test = entry
        except (TypeError, ValueError):
            raise ValueError(f"folds: each fold must be (name, train, test), got {entry!r}") from None
        name = str(name)
        if name == POOLED:
            raise ValueError(f"fold {name!r}: the name is taken by the pooled rows; rename the fold")
        if name in seen:
            raise ValueError(f"fold {name!r}: the name is used by more than one fold")
        seen.add(name)
        parts = {}
        for part, utterances in (("train", train), ("test", test)):
            if isinstance(utterances, str):
                raise ValueError(
                    f"fold {name!r}: {part} must be a list of utterance names, got the string {utterances!r}"
                )
            utterances = tuple(str(u) for u in utterances)
            if not utterances:
                raise ValueError(f"fold {name!r}: {part} names no utterance")
            unknown = sorted(set(utterances) - known)
            if unknown:
                raise ValueError(f"fold {name!r}: {part} utterances {unknown} are not in utterance")
            parts[part] = utterances
        shared = sorted(set(parts["train"]) & set(parts["test"]))
        if shared:
            raise ValueError(f"fold {name!r}: utterances {shared} are in both train and test")
        checked.append(Fold(name, parts["train"], parts["test"]))
    if not checked:
        raise ValueError("folds: no fold given")
    return checked


def cross_validate(
    coords, markers, utterance, *, folds, degree, n_components, guide_set=None, guide_set_name="guide set"
):
    """Held-out measures of one model, fitted per fold on the training utterances only.

    For each fold the model (:func:`gnome.specs.fit_study_model` with
    ``degree``, ``n_components`` and ``guide_set``) is fitted on the frames of
    the fold's training utterances, and nothing else; its test frames ``X_test``
    are then reconstructed from k = 1..n_components scores (the model truncated
    to k components, which is the model fitted with k: components are found one
    after another).  On the test frames:

    ``variance_explained = 1 - |X_test - Xhat_test|^2 / |X_test - mean_train|^2``

    where ``Xhat_test`` is the k-component reconstruction by the model trained
    on the other utterances and ``mean_train`` the mean of its training frames;
    ``mean_marker_error_mm`` and ``rms_error_mm`` are the mean and the root mean
    square of the distance between measured and reconstructed marker over test
    frames and markers (the RMS over single coordinates is ``rms_error_mm /
    sqrt(n_dims)``); see :func:`held_out_metrics`.  On a fold whose test set
    were its training set, these are the in-sample measures of
    :func:`gnome.evaluate.model_metrics`.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), n_dims 2 or 3, aligned frames
    markers : sequence of str, the names of the markers in ``coords``
    utterance : ndarray of str, shape (n_frames,), the utterance of every frame
    folds : sequence of (name, train utterances, test utterances), e.g. from
        :func:`gnome.folds.utterance_folds`; train and test must not share an utterance
    degree, n_components, guide_set : the model, as in :func:`gnome.specs.fit_study_model`
        (``guide_set`` is the list of components, or None for a plain model)
    guide_set_name : how messages name the guide set, e.g. ``"guide set 'paper'"``

    Returns
    -------
    DataFrame
        One row per fold and k, then one row per k with ``fold == "pooled"``:
        :data:`CROSS_VALIDATION_COLUMNS`.  The pooled rows sum the squares
        (``residual_sum_squares``, ``reference_sum_squares``, and the variance
        explained from those sums) and average the marker distances over every
        test frame of every fold, i.e. the folds' errors weighted by their test
        frames (``rms_error_mm`` as the root of the weighted mean square).
        Their ``n_test_frames`` is the sum over folds, ``n_train_frames`` is
        missing (<NA>).  ``residual_sum_squares`` and ``reference_sum_squares``
        are in mm^2.

    Raises
    ------
    ValueError
        Before any fit, on bad coordinates, folds naming unknown utterances or
        sharing an utterance between train and test, an unusable guide set, or
        a fold whose training set has too few frames for the model (fewer than
        ``max(degree + 2, n_components + 1)``); a fold whose fit fails is named
        in the message.
    """
    tables = cross_validate_models(
        coords, markers, utterance, folds=folds, n_components=n_components,
        models={None: {"degree": degree, "guide_set": guide_set}}, guide_set_names={None: guide_set_name},
    )
    return tables[None]


def cross_validate_models(coords, markers, utterance, *, folds, n_components, models, guide_set_names=None):
    """:func:`cross_validate` of several models over the same folds: {model id: table}.

    models : mapping model id -> dict(degree=..., guide_set=...)
    guide_set_names : mapping model id -> how messages name its guide set

    Every model is checked, and every fold's frames found, before any fit; each
    fold's training and test frames are then taken out of ``coords`` once and
    every model fitted on them in turn.  Each table is what :func:`cross_validate`
    gives for that model alone.
    """
    coords, utterance = check_coords(coords, markers, utterance)
    n_dims = coords.shape[2]
    n_components = check_integer("n_components", n_components, 1)
    guide_set_names = dict(guide_set_names or {})
    folds = _check_folds(folds, np.unique(utterance))
    masks = [(np.isin(utterance, fold.train), np.isin(utterance, fold.test)) for fold in folds]
    settings = {}
    for name, model in models.items():
        degree = check_integer("degree", model["degree"], 1, MAX_DEGREE)
        guide_set = model.get("guide_set")
        guide_set_name = guide_set_names.get(name, "guide set")
        if guide_set is not None:
            resolve_guide_set(guide_set, list(markers), n_components=n_components, name=guide_set_name, n_dims=n_dims)
        needed = max(degree + 2, n_components + 1)
        for fold, (train, _) in zip(folds, masks):
            n_train = int(train.sum())
            if n_train < needed:
                raise ValueError(
                    f"fold {fold.name!r}: its training set has {n_train} frames from {len(fold.train)} utterances, "
                    f"too few for a degree-{degree} model with {n_components} components (at least {needed})"
                )
        settings[name] = (degree, guide_set, guide_set_name)

    per_model = {name: [] for name in settings}
    specs = {name: (degree, guide_set) for name, (degree, guide_set, _) in settings.items()}
    names = {name: guide_set_name for name, (_, _, guide_set_name) in settings.items()}
    for fold, (train, test) in zip(folds, masks):
        train_coords, test_coords = coords[train], coords[test]
        try:
            fitted, _ = fit_study_models(
                train_coords, markers, specs, n_components=n_components, guide_set_names=names
            )
        except ValueError as error:
            raise ValueError(f"fold {fold.name!r}: the model cannot be fitted on its training set: {error}") from None
        for name, model in fitted.items():
            table = _held_out_metrics(model, test_coords, context=f"fold {fold.name!r}")
            table.insert(0, "fold", fold.name)
            table.insert(2, "n_train_frames", int(train.sum()))
            table.insert(3, "n_test_frames", int(test.sum()))
            per_model[name].append(table)
    return {name: _with_pooled_rows(pd.concat(tables, ignore_index=True)) for name, tables in per_model.items()}


def _with_pooled_rows(folds_table):
    """The per-fold table of one model followed by its rows pooled over the folds (see :func:`cross_validate`)."""
    pooled_rows = []
    for k, rows in folds_table.groupby("components", sort=True):
        weights = rows["n_test_frames"].to_numpy(dtype=np.float64)
        residual = float(rows["residual_sum_squares"].sum())
        reference = float(rows["reference_sum_squares"].sum())
        with np.errstate(over="ignore", invalid="ignore"):  # folds of extrapolating models (see held_out_metrics)
            mean_error = float(np.average(rows["mean_marker_error_mm"], weights=weights))
            rms_error = float(np.sqrt(np.average(rows["rms_error_mm"] ** 2, weights=weights)))
        pooled_rows.append(
            {
                "fold": POOLED,
                "components": int(k),
                "n_train_frames": pd.NA,
                "n_test_frames": int(weights.sum()),
                "variance_explained": 1.0 - residual / reference,
                "mean_marker_error_mm": mean_error,
                "rms_error_mm": rms_error,
                "residual_sum_squares": residual,
                "reference_sum_squares": reference,
            }
        )
    result = pd.concat([folds_table, pd.DataFrame(pooled_rows)], ignore_index=True)
    result = result[list(CROSS_VALIDATION_COLUMNS)]
    return result.astype({"components": "int64", "n_train_frames": "Int64", "n_test_frames": "int64"})
