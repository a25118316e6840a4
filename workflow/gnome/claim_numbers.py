"""The numbers the paper's claims are computed from, and how the claims are set.

:class:`ClaimSettings` holds config ``claims:`` (tolerances, thresholds, the number of
components, the articulators of Section 3.3); :class:`ClaimNumbers` the per-model cumulative
variance explained and mean marker error after 1..K components, from a metrics table
(:func:`numbers_from_metrics`) or measured in a bootstrap resample; :class:`Identity` the
correlations of plain PCA's first two components with named articulators: the ground truth,
or the guided-linear model's components where there is none (:func:`session_identity`).
:mod:`gnome.claims` turns these into the claims table.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .folds import NOT_POSSIBLE, check_integer
from .specs import MODEL_KINDS


#: The four models the claims compare, in the order of :data:`gnome.specs.MODEL_KINDS`.
CLAIM_MODELS = tuple(MODEL_KINDS)
GUIDED_MODELS = tuple(m for m, kind in MODEL_KINDS.items() if kind["guided"])

#: Plain PCA's share of the then remaining variance per component, read off the paper's
#: Figure 6 ("nearly 60 %" for each of the first two, "about 34 %" for the third, "about
#: 25 %" for the others), as fractions. The claims, Figure 6 and the calibration use it.
PAPER_RELATIVE_VARIANCE = {1: 0.60, 2: 0.60, 3: 0.34, 4: 0.25, 5: 0.25, 6: 0.25}

#: The settings of the claims (config ``claims:``) and their defaults.
DEFAULT_SETTINGS = {
    "components": 6,
    "variance_tolerance": 0.02,
    "relative_variance_tolerance": 0.05,
    "relative_variance_threshold": 0.5,
    "identity_correlation": 0.7,
    "plain_articulators": (
        {"truth": "jaw_open", "guide": "jaw open/close"},
        {"truth": "lip_round", "guide": "lip spread/round"},
    ),
}

#: The model whose components name the articulators when there is no ground truth.
IDENTITY_GUIDED_MODEL = "guided-linear"


@dataclass(frozen=True)
class ClaimSettings:
    """How the claims are checked (config ``claims:``; see :data:`DEFAULT_SETTINGS`)."""

    components: int = 6
    variance_tolerance: float = 0.02
    relative_variance_tolerance: float = 0.05
    relative_variance_threshold: float = 0.5
    identity_correlation: float = 0.7
    plain_articulators: tuple = field(default=DEFAULT_SETTINGS["plain_articulators"])

    @classmethod
    def of(cls, settings=None, **overrides):
        """Settings from a mapping like config ``claims:`` (keys it lacks take the defaults), checked."""
        if isinstance(settings, ClaimSettings) and not overrides:
            return settings
        if isinstance(settings, ClaimSettings):
            settings = settings.as_dict()
        if settings is not None and not isinstance(settings, Mapping):
            raise ValueError(f"claims settings must be a mapping like config claims:, got {settings!r}")
        values = {**DEFAULT_SETTINGS, **dict(settings or {}), **overrides}
        unknown = sorted(set(values) - set(DEFAULT_SETTINGS))
        if unknown:
            raise ValueError(f"claims settings: unknown keys {unknown} (known: {', '.join(DEFAULT_SETTINGS)})")
        values["components"] = check_integer("claims.components", values["components"], 2)
        for key in ("variance_tolerance", "relative_variance_tolerance", "relative_variance_threshold",
                    "identity_correlation"):
            value = values[key]
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not 0 <= value <= 1:
                raise ValueError(f"claims.{key} must be a number from 0 to 1, got {value!r}")
            values[key] = float(value)
        values["plain_articulators"] = _check_articulators(values["plain_articulators"])
        return cls(**values)

    def as_dict(self):
        return {key: getattr(self, key) for key in DEFAULT_SETTINGS}


def _check_articulators(entries):
    if isinstance(entries, (str, bytes, Mapping)) or not hasattr(entries, "__iter__"):
        raise ValueError(f"claims.plain_articulators must be a list of two {{truth, guide}} entries, got {entries!r}")
    entries = list(entries)
    if len(entries) != 2:
        raise ValueError(
            f"claims.plain_articulators must name the articulators of plain components 1 and 2 "
            f"(two entries), got {len(entries)}"
        )
    checked = []
    for number, entry in enumerate(entries, start=1):
        if not isinstance(entry, Mapping) or set(entry) != {"truth", "guide"}:
            raise ValueError(
                f"claims.plain_articulators entry {number} must have exactly the keys truth and guide, got {entry!r}"
            )
        if not all(isinstance(entry[key], str) and entry[key] for key in ("truth", "guide")):
            raise ValueError(f"claims.plain_articulators entry {number}: truth and guide must be names, got {entry!r}")
        checked.append({"truth": entry["truth"], "guide": entry["guide"]})
    return tuple(checked)


@dataclass(frozen=True)
class Identity:
    """How plain PCA's components 1 and 2 correlate with named articulators (Section 3.3's claim).

    source : what the articulators are, e.g. ``"ground truth"`` or ``"guided-linear components"``
    targets : the articulator each of components 1 and 2 should mainly be
    r : Pearson correlation of each of components 1 and 2 with its target
    other : the other articulator each correlates with most (in absolute value), "" when there is none
    other_r : that correlation (NaN when there is none)
    reason : when set (starting "not possible"), the claim cannot be checked and this says why
    """

    source: str
    targets: tuple = ()
    r: tuple = ()
    other: tuple = ()
    other_r: tuple = ()
    reason: str = ""


def _correlations(scores, references):
    """Pearson r of each column of ``scores`` (n, a) with each of ``references`` (n, b): (a, b)."""
    scores = np.asarray(scores, dtype=np.float64)
    references = np.asarray(references, dtype=np.float64)
    a = scores - scores.mean(axis=0)
    b = references - references.mean(axis=0)
    norm = np.outer(np.sqrt(np.einsum("ij,ij->j", a, a)), np.sqrt(np.einsum("ij,ij->j", b, b)))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (a.T @ b) / norm
    r[norm == 0] = np.nan
    return r


def identity_from_scores(plain_scores, references, names, targets, *, source):
    """:class:`Identity` of plain components 1 and 2 from their scores and the articulators'.

    plain_scores : ndarray, shape (n_frames, >= 2), plain PCA's scores (the first two are used)
    references : ndarray, shape (n_frames, n_articulators), the articulators' values per frame
    names : the articulators' names, one per column of ``references``
    targets : the articulator each of components 1 and 2 should mainly be
    source : what the articulators are, for the numbers text and the reasons
    """
    names = [str(name) for name in names]
    missing = [target for target in targets if target not in names]
    if missing:
        return Identity(
            source=source,
            targets=tuple(targets),
            reason=(
                f"{NOT_POSSIBLE}: the {source} have no {', '.join(repr(m) for m in missing)} "
                f"(they are: {', '.join(names) or 'none'}); name them in claims.plain_articulators"
            ),
        )
    r = _correlations(np.asarray(plain_scores)[:, :2], references)
    values, others, other_values = [], [], []
    for k, target in enumerate(targets):
        t = names.index(target)
        values.append(float(r[k, t]))
        rest = [(abs(r[k, j]), j) for j in range(len(names)) if j != t and np.isfinite(r[k, j])]
        if rest:
            j = max(rest)[1]
            others.append(names[j])
            other_values.append(float(r[k, j]))
        else:
            others.append("")
            other_values.append(float("nan"))
    return Identity(source, tuple(targets), tuple(values), tuple(others), tuple(other_values))


def session_identity(coords, plain_model, guided_model=None, truth=None, *, settings=None):
    """:class:`Identity` of a session's plain PCA (Section 3.3's claim), in sample.

    coords : ndarray, shape (n_frames, n_markers, n_dims), the frames the models were fitted on
    plain_model : the fitted plain-linear model
    guided_model : the fitted guided-linear model, whose components name the articulators
        when there is no ``truth``
    truth : DataFrame, one column per true articulator, rows matching ``coords``
        (:func:`gnome.evaluate.match_truth`), or None
    """
    settings = ClaimSettings.of(settings)
    X = np.asarray(coords, dtype=np.float64).reshape(len(coords), -1)
    plain_scores = plain_model.transform(X)
    if truth is not None:
        targets = [entry["truth"] for entry in settings.plain_articulators]
        return identity_from_scores(
            plain_scores, truth.to_numpy(dtype=np.float64), list(truth.columns), targets, source="ground truth"
        )
    if guided_model is None:
        return Identity(
            source="guided components",
            reason=f"{NOT_POSSIBLE}: there is neither a ground truth nor a guided model to name the articulators",
        )
    # The guided components the claims are checked with (claims.components), as the bootstrap refits them.
    used = settings.components
    targets = [entry["guide"] for entry in settings.plain_articulators]
    return identity_from_scores(
        plain_scores, guided_model.transform(X)[:, :used], list(guided_model.component_names_)[:used], targets,
        source=f"{IDENTITY_GUIDED_MODEL} components",
    )


@dataclass(frozen=True)
class ClaimNumbers:
    """The per-model numbers the claims are computed from.

    variance_explained, error : mapping model id -> ndarray, shape (K,): the cumulative
        variance explained (fraction) and the mean marker error (mm) after 1..K components
    identity : :class:`Identity`, or None when no scores were given
    """

    variance_explained: dict
    error: dict
    identity: Identity | None = None

    @property
    def n_components(self):
        return min(len(values) for values in self.variance_explained.values())

    def component_variance(self, model):
        """Each component's share of the original variance, shape (K,)."""
        ve = np.asarray(self.variance_explained[model], dtype=np.float64)
        return np.diff(ve, prepend=0.0)

    def relative_variance(self, model):
        """Each component's share of the then remaining variance, shape (K,)."""
        ve = np.asarray(self.variance_explained[model], dtype=np.float64)
        previous = np.concatenate([[0.0], ve[:-1]])
        with np.errstate(invalid="ignore", divide="ignore"):
            return (ve - previous) / (1.0 - previous)


def numbers_from_metrics(metrics, components, *, identity=None, context="metrics"):
    """:class:`ClaimNumbers` of the four models after 1..``components`` components.

    metrics : DataFrame with columns ``model``, ``components``, ``variance_explained`` and
        ``mean_marker_error_mm`` (:func:`gnome.evaluate.model_metrics`, or pooled held-out rows)
    """
    missing = sorted(set(CLAIM_MODELS) - set(metrics["model"]))
    if missing:
        raise ValueError(f"claims need the four models of the study; {context} lack: {missing}")
    ve, err = {}, {}
    for model in CLAIM_MODELS:
        rows = metrics[metrics["model"] == model]
        by_k = rows.set_index(pd.to_numeric(rows["components"]))
        if by_k.index.has_duplicates:
            raise ValueError(f"{context} have more than one row for model {model!r} and some number of components")
        lacking = [k for k in range(1, components + 1) if k not in by_k.index]
        if lacking:
            raise ValueError(
                f"{context} have no row for model {model!r} with {lacking} components "
                f"(the claims are checked with 1 to {components}: claims.components)"
            )
        ks = list(range(1, components + 1))
        ve[model] = by_k.loc[ks, "variance_explained"].to_numpy(dtype=np.float64)
        err[model] = by_k.loc[ks, "mean_marker_error_mm"].to_numpy(dtype=np.float64)
    return ClaimNumbers(ve, err, identity)
