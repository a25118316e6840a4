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

from .claims import CLAIM_MARGINS, CLAIM_MODELS, margin_holds, margins_from_numbers, paper_claims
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


def _fit_models(coords, markers, settings, *, n_components, components, out=None, overwrite_coords=False):
    """The four models fitted on frames ``coords``, and their residuals there: ({id: Model}, {id: residual}).

    Each residual, shape (n_frames, n_markers, n_dims), is the model's in-sample
    residual after ``components`` components, the fit's own (a frame drawn twice is
    in it twice), so no second pass reconstructs the frames; ``out`` and
    ``overwrite_coords`` as for :func:`gnome.specs.fit_study_models`.
    """
    return fit_study_models(
        coords, markers, settings, n_components=n_components, residual_components=components, out=out,
        overwrite_coords=overwrite_coords,
    )


def _in_sample_numbers(fitted, residuals, *, components):
    """Per-model numbers behind the claims, in sample on the frames the models were fitted on.

    The variance explained and the relative variances come from each model's
    ``variance_explained_`` (``1 - |R_k|^2 / |X0|^2`` of the fit, the quantity
    :func:`gnome.evaluate.model_metrics` recomputes from a reconstruction), the
    mean marker error from its residual after ``components`` components
    (``residuals``, as :func:`_fit_models` gives them), averaged over every frame
    of the fit: the numbers of ``model_metrics`` without its other rows.
    """
    ve, err, relative = {}, {}, {}
    for name, model in fitted.items():
        explained = model.variance_explained_
        ve[name] = float(explained[components - 1])
        relative[name] = (float(explained[0]), float((explained[1] - explained[0]) / (1.0 - explained[0])))
        residual = residuals[name]
        frame_error = np.sqrt(np.einsum("fmd,fmd->fm", residual, residual)).mean(axis=1)
        err[name] = float(frame_error.mean())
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
    :func:`gnome.claims.paper_claims` is summarised by one scalar, its margin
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
    components, tolerance, relative_threshold : as in :func:`gnome.claims.paper_claims`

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
    coords, utterance = check_coords(coords, markers, utterance)
    n_boot = check_integer("n_boot", n_boot, 1)
    names, _ = utterance_sizes(utterance, name="utterance")
    if len(names) < 2:
        raise ValueError(f"utterance: a bootstrap over utterances needs at least 2 of them, got {names}")
    return bootstrap_table(
        coords, markers, utterance, models=models, n_boot=n_boot, seed=seed, components=components,
        tolerance=tolerance, relative_threshold=relative_threshold,
    )


def bootstrap_table(coords, markers, utterance, *, models, n_boot, seed, components, tolerance, relative_threshold):
    """:func:`bootstrap_claims` on checked coordinates; ``n_boot`` 0 gives the session's margins only.

    Without resamples the percentiles and ``share_holds`` are missing (NaN): what
    a session of one utterance, which cannot be resampled, can still report.
    """
    markers = list(markers)
    seed = check_seed(seed)
    components = check_integer("components", components, 1)
    n_components = max(components, 2)
    settings = _check_models(models, markers, n_components=n_components, n_dims=coords.shape[2])
    names, _ = utterance_sizes(utterance, name="utterance")
    frames_of = [np.flatnonzero(utterance == name) for name in names]

    def fit_and_measure(frames, context, out=None, overwrite=False):
        try:
            fitted, residuals = _fit_models(
                frames, markers, settings, n_components=n_components, components=components, out=out,
                overwrite_coords=overwrite,
            )
        except ValueError as error:
            raise ValueError(f"{context}: a model cannot be fitted: {error}") from None
        numbers = _in_sample_numbers(fitted, residuals, components=components)
        return fitted, margins_from_numbers(*numbers, tolerance=tolerance, relative_threshold=relative_threshold)

    session_models, full = fit_and_measure(coords, "the whole session")
    draws = np.random.default_rng(seed).integers(0, len(names), size=(n_boot, len(names)))
    samples = np.empty((n_boot, len(full)))
    # The drawn frames and the four residuals of a resample go to buffers kept from one
    # resample to the next (grown when a resample is longer): fresh arrays of this size
    # would cost more to map in than to fill.
    buffers = np.empty((0,))
    for b, drawn in enumerate(draws):
        frame_index = np.concatenate([frames_of[u] for u in drawn])
        rows = frame_index.size
        if buffers.size < (1 + len(settings)) * rows * coords[0].size:
            buffers = np.empty((1 + len(settings), int(1.25 * rows), *coords.shape[1:]))
        # The drawn utterances' frames, taken out of coords once for the four models and centred in place.
        frames = np.take(coords, frame_index, axis=0, out=buffers[0, :rows])
        out = {name: buffers[1 + i, :rows] for i, name in enumerate(settings)}
        _, margins = fit_and_measure(frames, f"bootstrap resample {b} (seed {seed})", out, overwrite=True)
        samples[b] = list(margins.values())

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
            f"gnome.claims.paper_claims makes claims {unknown} that bootstrap_claims has no margin for"
        )
    claims = list(full)
    if n_boot:
        low, high = np.percentile(samples, PERCENTILES, axis=0)
    else:
        low = high = np.full(len(full), np.nan)
    rows = []
    for row in statements.itertuples(index=False):
        c = claims.index(row.claim)
        held = [margin_holds(row.claim, m) for m in samples[:, c]]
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
