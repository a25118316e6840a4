"""Held-out evaluation of the study's models: utterance folds, cross-validation, a bootstrap of the claims.

The measures of :mod:`gnome.evaluate` are in-sample: a model is judged on the
frames it was fitted on.  Here it is judged on utterances it has not seen.

Frames of one utterance are strongly autocorrelated (at 100 Hz a frame and the
next are almost the same face), so frames are never split at random: every
split is by whole utterances (:func:`utterance_folds`), and a model is fitted
on the training utterances only (:func:`cross_validate`).  The same holds for
the uncertainty of the paper's claims: :func:`bootstrap_claims` resamples whole
utterances (a cluster bootstrap), not frames.

References: D. R. Roberts et al., "Cross-validation strategies for data with
temporal, spatial, hierarchical, or phylogenetic structure", Ecography 40
(2017) 913-929; A. C. Davison and D. V. Hinkley, *Bootstrap Methods and their
Application* (1997), section 3.8 (resampling clusters), and B. Efron and
R. J. Tibshirani, *An Introduction to the Bootstrap* (1993), chapter 13
(percentile intervals).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
import pandas as pd

from .evaluate import NOT_POSSIBLE, model_metrics, paper_claims
from .model import MAX_DEGREE
from .study import MODEL_KINDS, fit_study_model, resolve_guide_set

#: Schemes of :func:`utterance_folds`.
FOLD_SCHEMES = ("leave-one-utterance-out", "k-fold", "leave-one-group-out")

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

#: The four models the claims compare, in the order of :data:`gnome.study.MODEL_KINDS`.
CLAIM_MODELS = tuple(MODEL_KINDS)

#: The percentiles of the resampled margins that :func:`bootstrap_claims` reports.
PERCENTILES = (2.5, 97.5)


class Fold(NamedTuple):
    """One split of a session: fit on ``train``, evaluate on ``test`` (utterance names)."""

    name: str
    train: tuple[str, ...]
    test: tuple[str, ...]


# --------------------------------------------------------------------------- folds


def _utterance_sizes(utterances, name="utterances"):
    """Distinct names in order of first appearance, and how often each occurs."""
    if isinstance(utterances, str):
        raise ValueError(f"{name} must be a sequence of utterance names, got the single string {utterances!r}")
    values = np.asarray(utterances)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence of utterance names, got shape {values.shape}")
    values = values.astype(str)
    names, first, counts = np.unique(values, return_index=True, return_counts=True)
    order = np.argsort(first, kind="stable")
    return [str(n) for n in names[order]], counts[order]


def vowel_groups(utterances):
    """The vowel context of each utterance named ``"vowel-consonant-vowel"`` (``"a-sh-a"`` -> ``"a"``).

    utterances : sequence of str, the utterance names (repeats allowed, e.g. one per frame)

    Returns a dict utterance -> vowel (the field before the first ``"-"``), in
    order of first appearance; for :func:`utterance_folds` with
    ``scheme="leave-one-group-out"``.  A name that is not three non-empty fields
    joined by ``"-"`` is refused: give such a session an explicit ``groups``
    mapping instead.
    """
    names, _ = _utterance_sizes(utterances)
    groups = {}
    for name in names:
        fields = name.split("-")
        if len(fields) != 3 or not all(fields):
            raise ValueError(
                f"utterances: {name!r} is not named vowel-consonant-vowel (like 'a-sh-a'), so its vowel "
                "context is unknown; pass utterance_folds an explicit groups mapping instead"
            )
        groups[name] = fields[0]
    return groups


def _check_integer(name, value, low, high=None):
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or value < low
        or (high is not None and value > high)
    ):
        span = f"from {low} to {high}" if high is not None else f"of at least {low}"
        raise ValueError(f"{name} must be an integer {span}, got {value!r}")
    return int(value)


def _check_seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def utterance_folds(utterances, *, scheme, k=None, seed=0, groups=None):
    """Splits of a session into training and test utterances; no utterance is ever split.

    Parameters
    ----------
    utterances : sequence of str
        The utterance of every frame, shape (n_frames,), or each utterance name
        once.  A name occurring n times counts as n frames, so with per-frame
        names the K folds are balanced in frames, with names given once in
        utterances.
    scheme : {"leave-one-utterance-out", "k-fold", "leave-one-group-out"}
        ``"leave-one-utterance-out"``: one fold per utterance, named by it;
        ``"k-fold"``: ``k`` folds ``"fold-1"``... of whole utterances.  The
        utterances are shuffled with ``seed`` and each in turn goes to the fold
        with the fewest frames so far, so the folds differ in frames by at most
        about one utterance and every fold has one utterance or more;
        ``"leave-one-group-out"``: one fold per group of ``groups`` (named by
        the group), trained on the other groups, e.g. trained on the a: and i:
        contexts and tested on u: with ``groups=vowel_groups(utterances)``.
    k : int, the number of folds of ``"k-fold"``, 2 to the number of utterances
    seed : int, the seed of the shuffle of ``"k-fold"``; the same inputs give the same folds
    groups : mapping utterance -> group, for ``"leave-one-group-out"`` only; it
        must give a group for every utterance and at least two groups.

    Returns
    -------
    list of Fold
        ``(name, train, test)``: tuples of utterance names, each in order of
        first appearance in ``utterances``.  With each scheme every utterance
        is in exactly one test set, and train and test never share one.
    """
    if scheme not in FOLD_SCHEMES:
        raise ValueError(f"scheme must be one of {list(FOLD_SCHEMES)}, got {scheme!r}")
    if k is not None and scheme != "k-fold":
        raise ValueError(f"k is only for scheme 'k-fold', got k={k!r} with scheme {scheme!r}")
    if groups is not None and scheme != "leave-one-group-out":
        raise ValueError(f"groups are only for scheme 'leave-one-group-out', got them with scheme {scheme!r}")
    seed = _check_seed(seed)
    names, sizes = _utterance_sizes(utterances)
    if len(names) < 2:
        raise ValueError(f"utterances: folds need at least 2 distinct utterances, got {names}")

    if scheme == "leave-one-utterance-out":
        tests = {name: [name] for name in names}
    elif scheme == "k-fold":
        if k is None:
            raise ValueError("k: scheme 'k-fold' needs the number of folds k")
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 2 <= k <= len(names):
            raise ValueError(f"k must be an integer from 2 to the number of utterances ({len(names)}), got {k!r}")
        k = int(k)
        order = np.random.default_rng(seed).permutation(len(names))
        load = np.zeros(k, dtype=np.int64)
        fold_of = np.empty(len(names), dtype=np.intp)
        for index in order:
            fold = int(np.argmin(load))  # the first of the lightest folds
            fold_of[index] = fold
            load[fold] += sizes[index]
        tests = {f"fold-{f + 1}": [n for n, g in zip(names, fold_of) if g == f] for f in range(k)}
    else:
        if groups is None:
            raise ValueError("groups: scheme 'leave-one-group-out' needs a mapping utterance -> group")
        if not isinstance(groups, Mapping):
            raise ValueError(f"groups must be a mapping utterance -> group, got {type(groups).__name__}")
        lacking = [name for name in names if name not in groups]
        if lacking:
            raise ValueError(f"groups: give no group for the utterances {lacking}")
        tests = {}
        for name in names:
            tests.setdefault(str(groups[name]), []).append(name)
        if len(tests) < 2:
            raise ValueError(
                f"groups: all {len(names)} utterances are in one group ({next(iter(tests))!r}); "
                "leave-one-group-out needs at least 2 groups"
            )
        distinct = {groups[name] for name in names}
        if len(distinct) != len(tests):
            raise ValueError(f"groups: different groups have the same name as text: {sorted(map(repr, distinct))}")
    folds = []
    for fold_name, test in tests.items():
        held_out = set(test)
        folds.append(Fold(fold_name, tuple(n for n in names if n not in held_out), tuple(test)))
    return folds


#: The schemes of the ``validation`` section of config (:func:`plan_folds`).
CONFIG_SCHEMES = ("k-fold", "leave-one-utterance-out", "leave-one-vowel-out")

class FoldPlan(NamedTuple):
    """The folds of a session for held-out evaluation, and a line saying what was decided.

    ``folds`` is empty when held-out evaluation is not possible; ``note`` then
    starts with :data:`NOT_POSSIBLE` and gives the reason.
    """

    scheme: str
    folds: tuple[Fold, ...]
    note: str

    @property
    def possible(self):
        return bool(self.folds)


def check_scheme_names(utterances, scheme):
    """Refuse a scheme that the utterance names cannot support, before any work.

    Only ``"leave-one-vowel-out"`` asks something of the names: each must be
    vowel-consonant-vowel (``"a-sh-a"``), so that its vowel context is known.
    utterances : the utterance names (repeats allowed); scheme : as in :func:`plan_folds`
    """
    if scheme not in CONFIG_SCHEMES:
        raise ValueError(f"config validation.scheme: {scheme!r} is not one of {', '.join(CONFIG_SCHEMES)}")
    if scheme != "leave-one-vowel-out":
        return
    names, _ = _utterance_sizes(utterances)
    for name in names:
        fields = name.split("-")
        if len(fields) != 3 or not all(fields):
            raise ValueError(
                f"config validation.scheme: leave-one-vowel-out needs utterances named vowel-consonant-vowel "
                f"(like 'a-sh-a'), and utterance {name!r} is not; choose validation.scheme k-fold or "
                "leave-one-utterance-out"
            )


def plan_folds(utterance, *, scheme, k=5, seed=0):
    """The folds a session allows, as the ``validation`` section of config asks for them.

    Parameters
    ----------
    utterance : sequence of str, the utterance of every frame (or each name once)
    scheme : {"k-fold", "leave-one-utterance-out", "leave-one-vowel-out"}
        ``"k-fold"``: ``min(k, n)`` folds of whole utterances for a session of n
        utterances (k larger than n is no error: each utterance is then a fold
        of its own); ``"leave-one-utterance-out"``: n folds;
        ``"leave-one-vowel-out"``: one fold per vowel context of utterances named
        vowel-consonant-vowel (:func:`vowel_groups`), trained on the others.
    k : int, 2 or more (config ``validation.k``); seed : the seed of the k-fold shuffle

    Returns
    -------
    FoldPlan
        With a session of one utterance, or with leave-one-vowel-out when
        every utterance has the same vowel context, no folds and a note that
        starts with ``"not possible: "`` and says why; otherwise the folds of
        :func:`utterance_folds` and a note such as ``"k-fold: 3 folds of whole
        utterances (validation.k is 5, but the session has 3 utterances)"``.

    Raises
    ------
    ValueError
        On an unknown scheme, a k below 2, or leave-one-vowel-out with an
        utterance name that is not vowel-consonant-vowel (:func:`check_scheme_names`).
    """
    check_scheme_names(utterance, scheme)
    k = _check_integer("config validation.k", k, 2)
    names, _ = _utterance_sizes(utterance)
    n = len(names)
    if n < 2:
        return FoldPlan(
            scheme,
            (),
            f"{NOT_POSSIBLE}: the session has one utterance ({names[0]!r}) after cleaning, "
            "and held-out evaluation needs 2 or more",
        )
    if scheme == "k-fold":
        used = min(k, n)
        folds = utterance_folds(utterance, scheme="k-fold", k=used, seed=seed)
        if used < k:
            note = (
                f"k-fold: {used} folds of one utterance each (validation.k is {k}, "
                f"but the session has {n} utterances after cleaning)"
            )
        else:
            note = f"k-fold: {used} folds of whole utterances (seed {seed})"
        return FoldPlan(scheme, tuple(folds), note)
    if scheme == "leave-one-utterance-out":
        folds = utterance_folds(utterance, scheme="leave-one-utterance-out")
        return FoldPlan(scheme, tuple(folds), f"leave-one-utterance-out: {n} folds of one utterance each")
    groups = vowel_groups(utterance)
    contexts = list(dict.fromkeys(groups.values()))
    if len(contexts) < 2:
        return FoldPlan(
            scheme,
            (),
            f"{NOT_POSSIBLE}: leave-one-vowel-out needs 2 or more vowel contexts, and all {n} utterances "
            f"of the session after cleaning are in context {contexts[0]!r}; choose validation.scheme k-fold "
            "or leave-one-utterance-out",
        )
    folds = utterance_folds(utterance, scheme="leave-one-group-out", groups=groups)
    return FoldPlan(
        scheme, tuple(folds), f"leave-one-vowel-out: {len(folds)} folds, one per vowel context ({', '.join(contexts)})"
    )


# --------------------------------------------------------------------------- held-out measures


def _check_coords(coords, markers, utterance=None):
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
    coords, _ = _check_coords(coords, None)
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

    For each fold the model (:func:`gnome.study.fit_study_model` with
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
        :func:`utterance_folds`; train and test must not share an utterance
    degree, n_components, guide_set : the model, as in :func:`gnome.study.fit_study_model`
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
    coords, utterance = _check_coords(coords, markers, utterance)
    n_dims = coords.shape[2]
    degree = _check_integer("degree", degree, 1, MAX_DEGREE)
    n_components = _check_integer("n_components", n_components, 1)
    folds = _check_folds(folds, np.unique(utterance))
    if guide_set is not None:
        resolve_guide_set(guide_set, list(markers), n_components=n_components, name=guide_set_name, n_dims=n_dims)
    needed = max(degree + 2, n_components + 1)
    masks = []
    for fold in folds:
        train = np.isin(utterance, fold.train)
        test = np.isin(utterance, fold.test)
        n_train = int(train.sum())
        if n_train < needed:
            raise ValueError(
                f"fold {fold.name!r}: its training set has {n_train} frames from {len(fold.train)} utterances, "
                f"too few for a degree-{degree} model with {n_components} components (at least {needed})"
            )
        masks.append((train, test))

    tables = []
    for fold, (train, test) in zip(folds, masks):
        try:
            model, _ = fit_study_model(
                coords[train], markers, degree=degree, n_components=n_components, guide_set=guide_set,
                guide_set_name=guide_set_name,
            )
        except ValueError as error:
            raise ValueError(f"fold {fold.name!r}: the model cannot be fitted on its training set: {error}") from None
        table = _held_out_metrics(model, coords[test], context=f"fold {fold.name!r}")
        table.insert(0, "fold", fold.name)
        table.insert(2, "n_train_frames", int(train.sum()))
        table.insert(3, "n_test_frames", int(test.sum()))
        tables.append(table)
    folds_table = pd.concat(tables, ignore_index=True)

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


# --------------------------------------------------------------------------- claims


def _relative_claim(model):
    return f"first_two_components_half_remaining_{model}"


#: The scalar behind each claim of :func:`gnome.evaluate.paper_claims`: its
#: margin, positive (or zero, where the claim allows equality) when the claim
#: holds.  VE is the variance explained and err the mean marker error at the
#: compared number of components, rel_1 and rel_2 the relative variance of
#: components 1 and 2.  claim -> (unit, definition, holds also at margin 0).
CLAIM_MARGINS = {
    "guided_linear_explains_least": (
        "variance explained (fraction)",
        "min over the other models of VE(other) - VE(guided-linear); holds if > 0",
        False,
    ),
    "plain_cubic_explains_most": (
        "variance explained (fraction)",
        "min over the other models of VE(plain-cubic) - VE(other); holds if > 0",
        False,
    ),
    "guided_cubic_explains_about_as_much_as_plain_linear": (
        "variance explained (fraction)",
        "tolerance - |VE(guided-cubic) - VE(plain-linear)|; holds if >= 0",
        True,
    ),
    "cubic_beats_linear_error_guided": (
        "mm",
        "err(guided-linear) - err(guided-cubic); holds if > 0",
        False,
    ),
    "cubic_beats_linear_error_plain": (
        "mm",
        "err(plain-linear) - err(plain-cubic); holds if > 0",
        False,
    ),
    "guided_cubic_lower_error_than_plain_linear": (
        "mm",
        "err(plain-linear) - err(guided-cubic); holds if > 0",
        False,
    ),
    **{
        _relative_claim(model): (
            "share of remaining variance",
            f"min(rel_1, rel_2) of {model} - relative_threshold; holds if >= 0",
            True,
        )
        for model in CLAIM_MODELS
    },
}


def _margins(ve, err, relative, *, tolerance, relative_threshold):
    """The margin of each claim (see :data:`CLAIM_MARGINS`) from per-model numbers.

    ve, err : dict model -> variance explained and mean marker error at the compared k
    relative : dict model -> (relative variance of component 1, of component 2)
    """
    gl, pc, gc, pl = "guided-linear", "plain-cubic", "guided-cubic", "plain-linear"
    margins = {
        "guided_linear_explains_least": min(ve[m] - ve[gl] for m in CLAIM_MODELS if m != gl),
        "plain_cubic_explains_most": min(ve[pc] - ve[m] for m in CLAIM_MODELS if m != pc),
        "guided_cubic_explains_about_as_much_as_plain_linear": tolerance - abs(ve[gc] - ve[pl]),
        "cubic_beats_linear_error_guided": err[gl] - err[gc],
        "cubic_beats_linear_error_plain": err[pl] - err[pc],
        "guided_cubic_lower_error_than_plain_linear": err[pl] - err[gc],
    }
    for model in CLAIM_MODELS:
        margins[_relative_claim(model)] = min(relative[model]) - relative_threshold
    return margins


def _holds(claim, margin):
    return margin >= 0.0 if CLAIM_MARGINS[claim][2] else margin > 0.0


def claim_margins(metrics, *, components=6, tolerance=0.02, relative_threshold=0.5):
    """The margin by which each claim of :func:`gnome.evaluate.paper_claims` holds on ``metrics``.

    metrics : the table of :func:`gnome.evaluate.model_metrics` for the four
        models of the study (column ``model``), as for ``paper_claims``.

    Returns a DataFrame: ``claim``, ``unit``, ``definition`` (from
    :data:`CLAIM_MARGINS`), ``margin`` and ``holds``, one row per claim in the
    order of ``paper_claims``; ``holds`` is what ``paper_claims`` says.
    """
    missing = sorted(set(CLAIM_MODELS) - set(metrics["model"]))
    if missing:
        raise ValueError(f"claims need the four models of the study; metrics lack: {missing}")

    def value(model, k, column):
        rows = metrics[(metrics["model"] == model) & (metrics["components"] == k)]
        if len(rows) != 1:
            raise ValueError(f"metrics have no single row for model {model!r} with {k} components")
        return float(rows[column].iloc[0])

    ve = {m: value(m, components, "variance_explained") for m in CLAIM_MODELS}
    err = {m: value(m, components, "mean_marker_error_mm") for m in CLAIM_MODELS}
    relative = {m: (value(m, 1, "relative_variance"), value(m, 2, "relative_variance")) for m in CLAIM_MODELS}
    margins = _margins(ve, err, relative, tolerance=tolerance, relative_threshold=relative_threshold)
    return pd.DataFrame(
        [
            {
                "claim": claim,
                "unit": CLAIM_MARGINS[claim][0],
                "definition": CLAIM_MARGINS[claim][1],
                "margin": margin,
                "holds": _holds(claim, margin),
            }
            for claim, margin in margins.items()
        ]
    )


def _check_models(models, markers, *, n_components, n_dims):
    """The four study models as {id: (degree, guide_set)}, refused before any fit if unusable."""
    if not isinstance(models, Mapping):
        raise ValueError(f"models must be a mapping model id -> dict(degree=..., guide_set=...), got {models!r}")
    missing = sorted(set(CLAIM_MODELS) - set(models))
    extra = sorted(set(models) - set(CLAIM_MODELS))
    if missing or extra:
        raise ValueError(
            f"models must be exactly the study's four {list(CLAIM_MODELS)}; "
            f"missing: {missing or 'none'}, unexpected: {extra or 'none'}"
        )
    checked = {}
    for name in CLAIM_MODELS:
        settings = models[name]
        if not isinstance(settings, Mapping) or "degree" not in settings:
            raise ValueError(
                f"models[{name!r}] must be a dict with 'degree' and optionally 'guide_set', got {settings!r}"
            )
        unknown = sorted(set(settings) - {"degree", "guide_set"})
        if unknown:
            raise ValueError(f"models[{name!r}]: unknown keys {unknown} (expected 'degree' and 'guide_set')")
        guide_set = settings.get("guide_set")
        if isinstance(guide_set, str):
            raise ValueError(
                f"models[{name!r}]: guide_set must be the guide set itself (a list of components), "
                f"not its name {guide_set!r}"
            )
        if guide_set is not None:
            resolve_guide_set(
                guide_set, markers, n_components=n_components, name=f"models[{name!r}] guide set", n_dims=n_dims
            )
        checked[name] = (_check_integer(f"models[{name!r}] degree", settings["degree"], 1, MAX_DEGREE), guide_set)
    return checked


def _fit_models(coords, markers, settings, *, n_components):
    """The four models fitted on frames ``coords``: {id: Model}."""
    return {
        name: fit_study_model(coords, markers, degree=degree, n_components=n_components, guide_set=guide_set)[0]
        for name, (degree, guide_set) in settings.items()
    }


def _in_sample_numbers(fitted, coords, *, components, repeats=None):
    """Per-model numbers behind the claims, in sample on the frames the models were fitted on.

    The variance explained and the relative variances come from each model's
    ``variance_explained_`` (``1 - |R_k|^2 / |X0|^2`` of the fit, the quantity
    :func:`gnome.evaluate.model_metrics` recomputes from a reconstruction), the
    mean marker error from one reconstruction with ``components`` components:
    the numbers of ``model_metrics`` without its other rows.  ``coords`` are
    the distinct training frames and ``repeats`` (n_frames,) how often each
    was in the training set (None: once), so a frame drawn twice is
    reconstructed once and counted twice.
    """
    n_frames, n_markers, n_dims = coords.shape
    X = coords.reshape(n_frames, -1)
    ve, err, relative = {}, {}, {}
    for name, model in fitted.items():
        explained = model.variance_explained_
        ve[name] = float(explained[components - 1])
        relative[name] = (float(explained[0]), float((explained[1] - explained[0]) / (1.0 - explained[0])))
        residual = (X - model.inverse_transform(model.transform(X)[:, :components])).reshape(
            n_frames, n_markers, n_dims
        )
        frame_error = np.sqrt(np.einsum("fmd,fmd->fm", residual, residual)).mean(axis=1)
        err[name] = float(np.average(frame_error, weights=repeats))
    return ve, err, relative


def bootstrap_claims(
    coords,
    markers,
    utterance,
    *,
    models,
    n_boot=200,
    seed=0,
    components=6,
    tolerance=0.02,
    relative_threshold=0.5,
):
    """Percentile intervals of the paper's claims by a cluster bootstrap over utterances.

    Each resample draws as many utterances as the session has, uniformly with
    replacement (an utterance drawn twice brings its frames twice), refits the
    four models on the frames of the drawn utterances and measures them in
    sample there, as the study does on the whole session.  Each claim of
    :func:`gnome.evaluate.paper_claims` is summarised by one scalar, its margin
    (:data:`CLAIM_MARGINS`): positive, or for the claims with a tolerance or a
    threshold zero or more, exactly when the claim holds:

    - ``guided_linear_explains_least``: min over the other models of
      VE(other) - VE(guided-linear);
    - ``plain_cubic_explains_most``: min over the other models of
      VE(plain-cubic) - VE(other);
    - ``guided_cubic_explains_about_as_much_as_plain_linear``:
      ``tolerance`` - |VE(guided-cubic) - VE(plain-linear)|;
    - ``cubic_beats_linear_error_guided``: err(guided-linear) - err(guided-cubic) (mm);
    - ``cubic_beats_linear_error_plain``: err(plain-linear) - err(plain-cubic) (mm);
    - ``guided_cubic_lower_error_than_plain_linear``: err(plain-linear) - err(guided-cubic) (mm);
    - ``first_two_components_half_remaining_<model>``: min(rel_1, rel_2) -
      ``relative_threshold``, rel_k the relative variance of component k;

    with VE the variance explained and err the mean marker error after
    ``components`` components.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), n_dims 2 or 3, aligned frames
    markers : sequence of str, the names of the markers in ``coords``
    utterance : ndarray of str, shape (n_frames,), the utterance of every frame
    models : mapping of the study's four model ids ("plain-linear",
        "guided-linear", "plain-cubic", "guided-cubic") to
        ``dict(degree=..., guide_set=...)``, ``guide_set`` being the list of
        components (not its name in config) or None for a plain model
    n_boot : int, the number of resamples (at least 1; a few hundred for
        2.5 % and 97.5 % percentiles worth reporting)
    seed : int; resample b draws row b of ``default_rng(seed).integers(0,
        n_utterances, (n_boot, n_utterances))``, so the same seed gives the
        same resamples and a larger ``n_boot`` only adds resamples
    components, tolerance, relative_threshold : as in :func:`gnome.evaluate.paper_claims`

    Returns
    -------
    DataFrame
        One row per claim, in the order of ``paper_claims``: ``claim``,
        ``statement``, ``components``, ``unit``, ``definition``, ``margin``
        (on the whole session), ``margin_p2_5`` and ``margin_p97_5`` (the 2.5 %
        and 97.5 % percentiles of the resampled margins, linear interpolation),
        ``share_holds`` (the share of resamples in which the claim holds),
        ``holds`` (on the whole session, as ``paper_claims`` says) and
        ``n_boot``.

    Raises
    ------
    ValueError
        Before any fit, on bad coordinates, models other than the four or an
        unusable guide set, fewer than 2 utterances, a bad ``n_boot`` or
        ``seed``; a resample on which a model cannot be fitted is named.
    """
    coords, utterance = _check_coords(coords, markers, utterance)
    n_boot = _check_integer("n_boot", n_boot, 1)
    names, _ = _utterance_sizes(utterance, name="utterance")
    if len(names) < 2:
        raise ValueError(f"utterance: a bootstrap over utterances needs at least 2 of them, got {names}")
    return _bootstrap_table(
        coords, markers, utterance, models=models, n_boot=n_boot, seed=seed, components=components,
        tolerance=tolerance, relative_threshold=relative_threshold,
    )


def _bootstrap_table(coords, markers, utterance, *, models, n_boot, seed, components, tolerance, relative_threshold):
    """:func:`bootstrap_claims` on checked coordinates; ``n_boot`` 0 gives the session's margins only.

    Without resamples the percentiles and ``share_holds`` are missing (NaN): what
    a session of one utterance, which cannot be resampled, can still report.
    """
    markers = list(markers)
    seed = _check_seed(seed)
    components = _check_integer("components", components, 1)
    n_components = max(components, 2)
    settings = _check_models(models, markers, n_components=n_components, n_dims=coords.shape[2])
    names, _ = _utterance_sizes(utterance, name="utterance")
    frames_of = [np.flatnonzero(utterance == name) for name in names]

    def fit(frame_index, context):
        try:
            return _fit_models(coords[frame_index], markers, settings, n_components=n_components)
        except ValueError as error:
            raise ValueError(f"{context}: a model cannot be fitted: {error}") from None

    def margins(fitted, frame_index, repeats=None):
        numbers = _in_sample_numbers(fitted, coords[frame_index], components=components, repeats=repeats)
        return _margins(*numbers, tolerance=tolerance, relative_threshold=relative_threshold)

    session = np.arange(coords.shape[0])
    session_models = fit(session, "the whole session")
    full = margins(session_models, session)
    sizes = np.array([f.size for f in frames_of])
    draws = np.random.default_rng(seed).integers(0, len(names), size=(n_boot, len(names)))
    samples = np.empty((n_boot, len(full)))
    for b, drawn in enumerate(draws):
        fitted = fit(np.concatenate([frames_of[u] for u in drawn]), f"bootstrap resample {b} (seed {seed})")
        times = np.bincount(drawn, minlength=len(names))
        distinct = np.flatnonzero(times)
        frame_index = np.concatenate([frames_of[u] for u in distinct])
        samples[b] = list(margins(fitted, frame_index, np.repeat(times[distinct], sizes[distinct])).values())

    # The statements, their order and whether they hold, from paper_claims on the session's metrics.
    metrics = pd.concat(
        [model_metrics(model, coords, name=name) for name, model in session_models.items()], ignore_index=True
    )
    statements = paper_claims(
        metrics, components=components, tolerance=tolerance, relative_threshold=relative_threshold
    )
    unknown = sorted(set(statements["claim"]) - set(CLAIM_MARGINS))
    if unknown:
        raise RuntimeError(
            f"gnome.evaluate.paper_claims makes claims {unknown} that bootstrap_claims has no margin for"
        )
    claims = list(full)
    if n_boot:
        low, high = np.percentile(samples, PERCENTILES, axis=0)
    else:
        low = high = np.full(len(full), np.nan)
    rows = []
    for row in statements.itertuples(index=False):
        c = claims.index(row.claim)
        held = [_holds(row.claim, m) for m in samples[:, c]]
        rows.append(
            {
                "claim": row.claim,
                "statement": row.statement,
                "components": int(row.components),
                "unit": CLAIM_MARGINS[row.claim][0],
                "definition": CLAIM_MARGINS[row.claim][1],
                "margin": full[row.claim],
                "margin_p2_5": float(low[c]),
                "margin_p97_5": float(high[c]),
                "share_holds": float(np.mean(held)) if held else float("nan"),
                "holds": bool(row.holds),
                "n_boot": n_boot,
            }
        )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- a session as config asks


#: Columns of the held-out table of :func:`validate_session` (``heldout.csv``).
HELDOUT_TABLE_COLUMNS = ("model", *CROSS_VALIDATION_COLUMNS, "scheme", "n_folds", "note")


def validate_session(
    coords,
    markers,
    utterance,
    *,
    models,
    plan,
    n_components,
    n_boot,
    seed=0,
    components=6,
    tolerance=0.02,
    relative_threshold=0.5,
    guide_set_names=None,
):
    """Held-out measures of the study's models over a fold plan, and the bootstrap of the claims.

    Parameters
    ----------
    coords, markers, utterance : the aligned frames, as for :func:`cross_validate`
    models : mapping model id -> dict(degree=..., guide_set=...), as for
        :func:`bootstrap_claims` (the study's four models)
    plan : FoldPlan, from :func:`plan_folds`
    n_components : components of each model (config ``n_components``)
    n_boot, seed : bootstrap resamples and their seed (config ``validation``)
    components, tolerance, relative_threshold : as for :func:`gnome.evaluate.paper_claims`
    guide_set_names : mapping model id -> how messages name its guide set

    Returns
    -------
    heldout : DataFrame, :data:`HELDOUT_TABLE_COLUMNS`
        :func:`cross_validate` of each model (its id in ``model``), and on
        every row the scheme, the number of folds and the plan's note.  When
        held-out evaluation is not possible, one row per model and number of
        components with fold ``"pooled"``, no test frames, missing measures,
        ``n_folds`` 0 and the reason in ``note``.
    bootstrap : DataFrame
        :func:`bootstrap_claims` with a column ``note``.  A session of one
        utterance cannot be resampled: its table has the margins on the whole
        session, missing percentiles and ``share_holds``, ``n_boot`` 0 and the
        reason in ``note``.
    """
    coords, utterance = _check_coords(coords, markers, utterance)
    if not isinstance(plan, FoldPlan):
        raise ValueError(f"plan must be a FoldPlan from plan_folds, got {type(plan).__name__}")
    n_components = _check_integer("n_components", n_components, 1)
    guide_set_names = dict(guide_set_names or {})
    n_folds = len(plan.folds)
    tables = []
    for name, settings in models.items():
        if plan.possible:
            table = cross_validate(
                coords, markers, utterance, folds=plan.folds, degree=settings["degree"], n_components=n_components,
                guide_set=settings.get("guide_set"), guide_set_name=guide_set_names.get(name, "guide set"),
            )
        else:
            table = pd.DataFrame(
                {
                    "fold": POOLED,
                    "components": np.arange(1, n_components + 1),
                    "n_train_frames": pd.NA,
                    "n_test_frames": 0,
                    **{column: np.nan for column in HELD_OUT_COLUMNS},
                }
            )
        table.insert(0, "model", name)
        table["scheme"] = plan.scheme
        table["n_folds"] = n_folds
        table["note"] = plan.note
        tables.append(table)
    heldout = pd.concat(tables, ignore_index=True)[list(HELDOUT_TABLE_COLUMNS)]
    heldout = heldout.astype({"components": "int64", "n_train_frames": "Int64", "n_test_frames": "int64"})

    names, _ = _utterance_sizes(utterance, name="utterance")
    if len(names) < 2:
        n_boot, note = 0, (
            f"{NOT_POSSIBLE}: the session has one utterance ({names[0]!r}) after cleaning, "
            "and a bootstrap over utterances needs 2 or more"
        )
    else:
        n_boot = _check_integer("n_boot", n_boot, 1)
        note = f"{n_boot} resamples of the session's {len(names)} utterances (seed {seed})"
    bootstrap = _bootstrap_table(
        coords, markers, utterance, models=models, n_boot=n_boot, seed=seed, components=components,
        tolerance=tolerance, relative_threshold=relative_threshold,
    )
    bootstrap["note"] = note
    return heldout, bootstrap
