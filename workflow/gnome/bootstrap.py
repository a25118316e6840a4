"""Percentile intervals of the paper's claims by a cluster bootstrap over whole utterances.

Frames of one utterance are strongly autocorrelated, so the uncertainty of the
claims is found by resampling whole utterances (a cluster bootstrap), not
frames, and refitting the four models on each resample.

References: A. C. Davison and D. V. Hinkley, *Bootstrap Methods and their
Application* (1997), section 3.8 (resampling clusters), and B. Efron and
R. J. Tibshirani, *An Introduction to the Bootstrap* (1993), chapter 13
(percentile intervals).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from scipy.linalg.blas import dgemm

from .claim_numbers import (
    CLAIM_MODELS,
    IDENTITY_GUIDED_MODEL,
    ClaimNumbers,
    ClaimSettings,
    identity_from_scores,
    session_identity,
)
from .claims import CLAIMS, claim_margins, margin_holds, paper_claims
from .evaluate import model_metrics
from .folds import check_integer, check_seed, utterance_sizes
from .heldout import check_coords
from .model import MAX_DEGREE
from .specs import fit_study_models, resolve_guide_set


#: The percentiles of the resampled margins that :func:`bootstrap_claims` reports.
PERCENTILES = (2.5, 97.5)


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
        checked[name] = (check_integer(f"models[{name!r}] degree", settings["degree"], 1, MAX_DEGREE), guide_set)
    return checked


#: Rows of frames measured at a time by :func:`_errors_and_scores`: the residual of a block
#: and its squares stay in the processor's cache while every component is taken off.
BLOCK_ROWS = 512


def _component_basis(model, score, k, out):
    """``model._basis(score, k)`` written into ``out``, shape (len(score), degree + 1), C-ordered.

    The same operations in the same order as :meth:`gnome.Model._basis` (so the same
    numbers to the bit, which a test checks), without its temporary arrays: it runs once
    per component, block and resample.
    """
    z = out[:, 1]
    np.subtract(score, model.score_mean_[k], out=z)
    np.divide(z, model.score_std_[k], out=z)
    if out.shape[1] > 2:
        low = (model.score_min_[k] - model.score_mean_[k]) / model.score_std_[k]
        high = (model.score_max_[k] - model.score_mean_[k]) / model.score_std_[k]
        clipped = np.clip(z, low, high)
        np.multiply(clipped, clipped, out=out[:, 2])
        for power in range(3, out.shape[1]):
            np.multiply(out[:, power - 1], clipped, out=out[:, power])
    return out


def _errors_and_scores(model, X, *, n_dims, components, n_scores, work):
    """Mean marker error of ``model`` after 1..``components`` components on its training frames.

    X : ndarray, shape (n_frames, n_markers * n_dims), the frames the model was fitted on
    n_scores : how many of the first scores to return as well
    work : three float64 C-ordered buffers, shapes (BLOCK_ROWS, n_vars) twice and
        (BLOCK_ROWS, n_markers)

    Returns (errors, shape (components,); scores, shape (n_frames, n_scores)).  The
    residual after k components is built from ``X - mean_`` by taking off one component
    at a time as :meth:`gnome.Model.transform` scores it (the score of component k is the
    residual's guide columns times its direction), so the errors are those of
    :func:`gnome.evaluate.model_metrics` to rounding, without a reconstruction per k.
    """
    n_frames = X.shape[0]
    residual_buffer, squares_buffer, distance_buffer = work
    basis_buffer = np.ones((BLOCK_ROWS, model.degree_ + 1))
    totals = np.zeros(components)
    scores = np.empty((n_frames, n_scores))
    plain = model.guides is None
    for start in range(0, n_frames, BLOCK_ROWS):
        stop = min(start + BLOCK_ROWS, n_frames)
        rows = stop - start
        residual, squares, distance = residual_buffer[:rows], squares_buffer[:rows], distance_buffer[:rows]
        np.subtract(X[start:stop], model.mean_, out=residual)
        for k in range(components):
            direction = model.directions_[k]
            score = residual @ direction if plain else residual[:, model.guide_columns_[k]] @ direction
            if k < n_scores:
                scores[start:stop, k] = score
            basis = _component_basis(model, score, k, basis_buffer[:rows])
            # residual -= basis @ coefficients, in place (BLAS on the transposed, Fortran-ordered views).
            updated = dgemm(-1.0, model.coefficients_[k].T, basis.T, 1.0, residual.T, overwrite_c=1)
            if not np.shares_memory(updated, residual):
                residual[...] = updated.T
            np.multiply(residual, residual, out=squares)
            # Each marker's squared distance: its n_dims coordinate columns added.
            np.add(squares[:, 0::n_dims], squares[:, 1::n_dims], out=distance)
            for axis in range(2, n_dims):
                np.add(distance, squares[:, axis::n_dims], out=distance)
            np.sqrt(distance, out=distance)
            totals[k] += float(distance.sum())
    return totals / (n_frames * distance_buffer.shape[1]), scores


def _in_sample_numbers(fitted, X, *, n_markers, settings, truth):
    """:class:`gnome.claim_numbers.ClaimNumbers` of the four models on the frames they were fitted on.

    fitted : {model id: fitted Model}, the four models fitted on X, shape (n_frames, n_vars)
    truth : None, or (values, names): the true articulators of every frame of X, shape
        (n_frames, n_articulators), and their names

    The variance explained comes from each model's ``variance_explained_`` (``1 - |R_k|^2 /
    |X0|^2`` of the fit, which :func:`gnome.evaluate.model_metrics` recomputes from a
    reconstruction), the mean marker errors and the scores of Section 3.3's claim from
    :func:`_errors_and_scores`.
    """
    components = settings.components
    n_vars = X.shape[1]
    work = (np.empty((BLOCK_ROWS, n_vars)), np.empty((BLOCK_ROWS, n_vars)), np.empty((BLOCK_ROWS, n_markers)))
    ve, err, scores = {}, {}, {}
    for name, model in fitted.items():
        ve[name] = np.array(model.variance_explained_[:components], dtype=np.float64)
        n_scores = 2 if name == "plain-linear" else (components if name == IDENTITY_GUIDED_MODEL and truth is None else 0)
        err[name], scores[name] = _errors_and_scores(
            model, X, n_dims=n_vars // n_markers, components=components, n_scores=n_scores, work=work
        )
    if truth is not None:
        values, names = truth
        identity = identity_from_scores(
            scores["plain-linear"], values, names, [e["truth"] for e in settings.plain_articulators],
            source="ground truth",
        )
    else:
        guided = fitted[IDENTITY_GUIDED_MODEL]
        identity = identity_from_scores(
            scores["plain-linear"], scores[IDENTITY_GUIDED_MODEL], guided.component_names_[:components],
            [e["guide"] for e in settings.plain_articulators], source=f"{IDENTITY_GUIDED_MODEL} components",
        )
    return ClaimNumbers(ve, err, identity)


def _check_truth(truth, n_frames):
    """``truth`` (DataFrame of articulators, one row per frame) as (values, names), or None."""
    if truth is None:
        return None
    if not isinstance(truth, pd.DataFrame):
        raise ValueError(f"truth must be a DataFrame with one column per articulator, got {type(truth).__name__}")
    if len(truth) != n_frames:
        raise ValueError(f"truth has {len(truth)} rows but the session has {n_frames} frames")
    values = truth.to_numpy(dtype=np.float64)
    if not np.all(np.isfinite(values)):
        raise ValueError("truth: some articulator values are missing or not finite")
    return values, [str(name) for name in truth.columns]


def bootstrap_claims(coords, markers, utterance, *, models, n_boot=200, seed=0, settings=None, truth=None):
    """Percentile intervals of the paper's claims by a cluster bootstrap over utterances.

    Each resample draws as many utterances as the session has, uniformly with
    replacement (an utterance drawn twice brings its frames twice), refits the
    four models on the frames of the drawn utterances and measures them in
    sample there, as the study does on the whole session.  Each claim of
    :data:`gnome.claims.CLAIMS` is summarised by one scalar, its margin: positive
    (or, for the claims with a tolerance or a threshold, zero or more) exactly
    when the claim holds; a claim over several components takes the smallest of
    its per-component terms (``definition`` in the table says which).  Every
    margin is resampled, Section 3.3's correlations included (with the true
    articulators of the drawn frames, or the refitted guided-linear model's
    components).  A claim that needs more components than ``claims.components``
    has no margin (NaN) and no interval.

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
    settings : mapping like config ``claims:`` (or :class:`gnome.claim_numbers.ClaimSettings`);
        the models are fitted with ``claims.components`` components
    truth : DataFrame, one column per true articulator and one row per frame of ``coords``
        (:func:`gnome.evaluate.match_truth`), or None (Section 3.3's claim then uses the
        guided-linear model's components)

    Returns
    -------
    DataFrame
        One row per claim, in the order of :data:`gnome.claims.CLAIMS`: ``claim``,
        ``statement``, ``components``, ``checked_components``, ``unit``,
        ``definition``, ``margin`` (on the whole session), ``margin_p2_5`` and
        ``margin_p97_5`` (the 2.5 % and 97.5 % percentiles of the resampled margins,
        linear interpolation), ``share_holds`` (the share of resamples in which the
        claim holds), ``holds`` (on the whole session, as
        :func:`gnome.claims.paper_claims` says) and ``n_boot``.

    Raises
    ------
    ValueError
        Before any fit, on bad coordinates, models other than the four or an
        unusable guide set, fewer than 2 utterances, a bad ``n_boot``, ``seed``,
        settings or truth; a resample on which a model cannot be fitted is named.
    """
    coords, utterance = check_coords(coords, markers, utterance)
    n_boot = check_integer("n_boot", n_boot, 1)
    names, _ = utterance_sizes(utterance, name="utterance")
    if len(names) < 2:
        raise ValueError(f"utterance: a bootstrap over utterances needs at least 2 of them, got {names}")
    return bootstrap_table(
        coords, markers, utterance, models=models, n_boot=n_boot, seed=seed, settings=settings, truth=truth
    )


def bootstrap_table(coords, markers, utterance, *, models, n_boot, seed, settings=None, truth=None):
    """:func:`bootstrap_claims` on checked coordinates; ``n_boot`` 0 gives the session's margins only.

    Without resamples the percentiles and ``share_holds`` are missing (NaN): what
    a session of one utterance, which cannot be resampled, can still report.
    """
    markers = list(markers)
    seed = check_seed(seed)
    settings = ClaimSettings.of(settings)
    components = settings.components
    n_frames, n_markers, n_dims = coords.shape
    truth = _check_truth(truth, n_frames)
    checked = _check_models(models, markers, n_components=components, n_dims=n_dims)
    specs = {name: checked[name] for name in CLAIM_MODELS}
    names, _ = utterance_sizes(utterance, name="utterance")
    frames_of = [np.flatnonzero(utterance == name) for name in names]

    def fit_and_measure(frames, truth_rows, context):
        try:
            fitted, _ = fit_study_models(frames, markers, specs, n_components=components)
        except ValueError as error:
            raise ValueError(f"{context}: a model cannot be fitted: {error}") from None
        numbers = _in_sample_numbers(
            fitted, frames.reshape(len(frames), -1), n_markers=n_markers, settings=settings, truth=truth_rows
        )
        return fitted, claim_margins(numbers, settings)

    session_models, full = fit_and_measure(coords, truth, "the whole session")
    draws = np.random.default_rng(seed).integers(0, len(names), size=(n_boot, len(names)))
    samples = np.empty((n_boot, len(CLAIMS)))
    # The drawn frames go to one buffer kept from one resample to the next (grown when a
    # resample is longer): a fresh array of this size would cost more to map in than to fill.
    buffer = np.empty((0,))
    for b, drawn in enumerate(draws):
        frame_index = np.concatenate([frames_of[u] for u in drawn])
        rows = frame_index.size
        if buffer.size < rows * coords[0].size:
            buffer = np.empty((int(1.25 * rows), *coords.shape[1:]))
        frames = np.take(coords, frame_index, axis=0, out=buffer[:rows])
        truth_rows = None if truth is None else (truth[0][frame_index], truth[1])
        _, samples[b] = fit_and_measure(frames, truth_rows, f"bootstrap resample {b} (seed {seed})")

    # The statements and whether they hold, from paper_claims on the session's metrics.
    metrics = pd.concat(
        [model_metrics(model, coords, name=name) for name, model in session_models.items()], ignore_index=True
    )
    identity = session_identity(
        coords, session_models["plain-linear"], session_models[IDENTITY_GUIDED_MODEL],
        None if truth is None else pd.DataFrame(truth[0], columns=truth[1]), settings=settings,
    )
    statements = paper_claims(metrics, identity=identity, settings=settings)
    possible = np.isfinite(full)
    low = np.full(len(CLAIMS), np.nan)
    high = np.full(len(CLAIMS), np.nan)
    if n_boot and possible.any():
        low[possible], high[possible] = np.percentile(samples[:, possible], PERCENTILES, axis=0)
    rows = []
    for c, (claim, row) in enumerate(zip(CLAIMS, statements.itertuples(index=False))):
        share = float("nan")
        if n_boot and possible[c]:
            share = float(np.mean([margin_holds(claim.claim, m) for m in samples[:, c]]))
        rows.append(
            {
                "claim": claim.claim,
                "statement": claim.statement,
                "components": row.components,
                "checked_components": row.checked_components,
                "unit": claim.unit,
                "definition": claim.definition,
                "margin": float(full[c]),
                "margin_p2_5": float(low[c]),
                "margin_p97_5": float(high[c]),
                "share_holds": share,
                "holds": row.holds,
                "n_boot": n_boot,
            }
        )
    return pd.DataFrame(rows)
