"""Held-out validation of a session as config asks for it: the stage behind the validation rules.

:func:`validate_session` cross-validates each of the study's four models over a
fold plan (:mod:`gnome.folds`, :mod:`gnome.heldout`) and bootstraps the claims
(:mod:`gnome.bootstrap`); :func:`evaluate_combination` fits one model of a sweep
and puts its in-sample and held-out measures side by side.  Scripts and the CLI
import these; the library's other modules do not.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .bootstrap import bootstrap_table
from .evaluate import model_metrics
from .folds import NOT_POSSIBLE, FoldPlan, check_integer, utterance_sizes
from .heldout import (
    CROSS_VALIDATION_COLUMNS,
    HELD_OUT_COLUMNS,
    POOLED,
    check_coords,
    cross_validate,
    cross_validate_models,
)
from .specs import fit_study_model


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
    claims=None,
    truth=None,
    guide_set_names=None,
):
    """Held-out measures of the study's models over a fold plan, and the bootstrap of the claims.

    Parameters
    ----------
    coords, markers, utterance : the aligned frames, as for :func:`gnome.heldout.cross_validate`
    models : mapping model id -> dict(degree=..., guide_set=...), as for
        :func:`gnome.bootstrap.bootstrap_claims` (the study's four models)
    plan : FoldPlan, from :func:`gnome.folds.plan_folds`
    n_components : components of each model (config ``n_components``)
    n_boot, seed : bootstrap resamples and their seed (config ``validation``)
    claims : mapping like config ``claims:``, as for :func:`gnome.claims.paper_claims`
    truth : DataFrame of the true articulators, one row per frame, or None, as for
        :func:`gnome.bootstrap.bootstrap_claims`
    guide_set_names : mapping model id -> how messages name its guide set

    Returns
    -------
    heldout : DataFrame, :data:`HELDOUT_TABLE_COLUMNS`
        :func:`gnome.heldout.cross_validate` of each model (its id in ``model``), and on
        every row the scheme, the number of folds and the plan's note.  When
        held-out evaluation is not possible, one row per model and number of
        components with fold ``"pooled"``, no test frames, missing measures,
        ``n_folds`` 0 and the reason in ``note``.
    bootstrap : DataFrame
        :func:`gnome.bootstrap.bootstrap_claims` with a column ``note``.  A session of one
        utterance cannot be resampled: its table has the margins on the whole
        session, missing percentiles and ``share_holds``, ``n_boot`` 0 and the
        reason in ``note``.
    """
    coords, utterance = check_coords(coords, markers, utterance)
    if not isinstance(plan, FoldPlan):
        raise ValueError(f"plan must be a FoldPlan from plan_folds, got {type(plan).__name__}")
    n_components = check_integer("n_components", n_components, 1)
    guide_set_names = dict(guide_set_names or {})
    n_folds = len(plan.folds)
    if plan.possible:
        # One pass over the folds: each fold's frames are taken out once for all four models.
        per_model = cross_validate_models(
            coords, markers, utterance, folds=plan.folds, n_components=n_components, models=models,
            guide_set_names=guide_set_names,
        )
    tables = []
    for name in models:
        if plan.possible:
            table = per_model[name]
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

    names, _ = utterance_sizes(utterance, name="utterance")
    if len(names) < 2:
        n_boot, note = 0, (
            f"{NOT_POSSIBLE}: the session has one utterance ({names[0]!r}) after cleaning, "
            "and a bootstrap over utterances needs 2 or more"
        )
    else:
        n_boot = check_integer("n_boot", n_boot, 1)
        note = f"{n_boot} resamples of the session's {len(names)} utterances (seed {seed})"
    bootstrap = bootstrap_table(
        coords, markers, utterance, models=models, n_boot=n_boot, seed=seed, settings=claims, truth=truth
    )
    bootstrap["note"] = note
    return heldout, bootstrap


#: The pooled held-out measures :func:`evaluate_combination` puts beside the in-sample ones.
POOLED_MEASURES = ("variance_explained", "mean_marker_error_mm", "rms_error_mm")


def heldout_measures(
    coords, markers, utterance, *, degree, n_components, guide_set, folds, name, guide_set_name="guide set"
):
    """:func:`gnome.heldout.cross_validate` of one model, with its id in a first column ``model``."""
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
    model, axes = fit_study_model(coords, markers, degree=degree, n_components=n_components, guide_set=guide_set)
    table = model_metrics(model, coords, name=name)
    per_fold = heldout_measures(
        coords, markers, utterance, degree=degree, n_components=n_components, guide_set=guide_set,
        folds=folds, name=name,
    )
    pooled = per_fold[per_fold["fold"] == POOLED].set_index("components")
    for column in POOLED_MEASURES:
        table[f"heldout_{column}"] = pooled[column].reindex(table["components"]).to_numpy()
    return model, axes, table, per_fold
