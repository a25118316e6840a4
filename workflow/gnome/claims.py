"""The paper's claims about its four models, one row per statement of its text.

Each claim of :data:`CLAIMS` is a statement of the paper with its words, where it stands
(section or figure), the components it speaks of (``1-6`` where the paper says "each of the
first six") and a *margin*: one scalar that is positive (or zero, where a tolerance or a
threshold allows equality) exactly when the claim holds.  A claim over several components
holds when it holds at each of them, so its margin is the smallest of its per-component
terms.  The margins are computed from :class:`gnome.claim_numbers.ClaimNumbers`: per model the cumulative
variance explained and the mean marker error after 1..K components, and the correlations
of plain PCA's first two components with the articulators (:class:`gnome.claim_numbers.Identity`).

:func:`paper_claims` checks every claim on in-sample metrics; :func:`heldout_claims` adds
the same claims on the pooled held-out measures and the bootstrap intervals of
:mod:`gnome.bootstrap`, which resamples :func:`claim_margins`.  A claim that needs more
components than the claims are checked with (``claims.components``) checks the part of its
range that exists, or is reported as not possible with the reason; nothing is forced.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .claim_numbers import (
    CLAIM_MODELS,
    GUIDED_MODELS,
    PAPER_RELATIVE_VARIANCE,
    ClaimSettings,
    numbers_from_metrics,
)
from .evaluate import with_shares
from .folds import NOT_POSSIBLE


@dataclass(frozen=True)
class Claim:
    """One statement of the paper, and how its margin is computed.

    components : the components the paper speaks of
    needs : how many of them must exist for any check (all of them when the statement
        compares two components); with fewer the claim is not possible
    terms : callable(numbers, settings, checked) -> list of (label, value): the per-component
        terms whose minimum is the margin
    describe : callable(numbers, checked) -> the numbers behind the claim, as text
    tolerance_key : the key of config ``claims:`` that sets the tolerance or threshold, or ""
    allows_zero : the claim also holds at margin 0 (a tolerance or threshold reached exactly)
    needs_scores : the claim needs component scores (:class:`gnome.claim_numbers.Identity`), which the held-out
        measures do not keep
    compares : the claim compares its components with each other (shown as ``5, 6``, not a range)
    """

    claim: str
    source: str
    quote: str
    statement: str
    components: tuple
    needs: int
    unit: str
    definition: str
    terms: object
    describe: object
    tolerance_key: str = ""
    allows_zero: bool = False
    needs_scores: bool = False
    compares: bool = False


def _pct(value):
    return f"{100 * value:.2f}" if np.isfinite(value) else "nan"


def _mm(value):
    return f"{value:.4f}" if np.isfinite(value) else "nan"


def _per_k(numbers, checked, models, kind):
    """``k=1: plain-linear 60.50, ...; k=2: ...`` for the variance explained (%) or the error (mm)."""
    table = numbers.variance_explained if kind == "ve" else numbers.error
    fmt = _pct if kind == "ve" else _mm
    head = "variance explained (%)" if kind == "ve" else "mean marker error (mm)"
    parts = [f"k={k}: " + ", ".join(f"{m} {fmt(table[m][k - 1])}" for m in models) for k in checked]
    return f"{head}: " + "; ".join(parts)


def _ordering(best, kind, higher):
    """Terms of "``best`` has the highest (``higher``) or lowest value of the four models at each k"."""

    def terms(numbers, settings, checked):
        table = numbers.variance_explained if kind == "ve" else numbers.error
        sign = 1.0 if higher else -1.0
        return [
            (str(k), min(sign * (table[best][k - 1] - table[m][k - 1]) for m in CLAIM_MODELS if m != best))
            for k in checked
        ]

    return terms


def _about_equal(numbers, settings, checked):
    ve = numbers.variance_explained
    return [
        (str(k), settings.variance_tolerance - abs(ve["guided-cubic"][k - 1] - ve["plain-linear"][k - 1]))
        for k in checked
    ]


def _lower_error(better, worse):
    def terms(numbers, settings, checked):
        err = numbers.error
        return [(str(k), err[worse][k - 1] - err[better][k - 1]) for k in checked]

    def describe(numbers, checked):
        return _per_k(numbers, checked, (better, worse), "err")

    return terms, describe


def _descending(numbers, settings, checked):
    terms = []
    for k in checked[:-1]:
        terms.append(
            (f"{k}>{k + 1}",
             min(numbers.component_variance(m)[k - 1] - numbers.component_variance(m)[k] for m in GUIDED_MODELS))
        )
    return terms


def _component_shares(numbers, checked):
    parts = [
        f"{m} " + ", ".join(f"{k}: {_pct(numbers.component_variance(m)[k - 1])}" for k in checked) for m in GUIDED_MODELS
    ]
    return "variance of each component (% of the original): " + "; ".join(parts)


def _six_over_five(numbers, settings, checked):
    cv = {m: numbers.component_variance(m) for m in GUIDED_MODELS}
    return [("6>5", min(cv[m][5] - cv[m][4] for m in GUIDED_MODELS))]


def _near_paper(numbers, settings, checked):
    relative = numbers.relative_variance("plain-linear")
    return [
        (str(k), settings.relative_variance_tolerance - abs(relative[k - 1] - PAPER_RELATIVE_VARIANCE[k]))
        for k in checked
    ]


def _relative_of_pca(numbers, checked):
    relative = numbers.relative_variance("plain-linear")
    return "plain-linear relative variance (%): " + ", ".join(
        f"{k}: {_pct(relative[k - 1])} (paper about {100 * PAPER_RELATIVE_VARIANCE[k]:.0f})" for k in checked
    )


def _over_half(numbers, settings, checked):
    return [
        (str(k), min(numbers.relative_variance(m)[k - 1] for m in CLAIM_MODELS) - settings.relative_variance_threshold)
        for k in checked
    ]


def _relative_of_all(numbers, checked):
    return "relative variance (%): " + "; ".join(
        f"{m} " + ", ".join(f"{k}: {_pct(numbers.relative_variance(m)[k - 1])}" for k in checked) for m in CLAIM_MODELS
    )


def _identity(numbers, settings, checked):
    identity = numbers.identity
    terms = []
    for k in checked:
        r = abs(identity.r[k - 1])
        other = abs(identity.other_r[k - 1]) if np.isfinite(identity.other_r[k - 1]) else 0.0
        terms.append((str(k), min(r - settings.identity_correlation, r - other)))
    return terms


def _identity_text(numbers, checked):
    identity = numbers.identity
    parts = []
    for k in checked:
        part = f"component {k}: r = {identity.r[k - 1]:+.3f} with {identity.targets[k - 1]}"
        if identity.other[k - 1]:
            part += f", next {identity.other[k - 1]} r = {identity.other_r[k - 1]:+.3f}"
        parts.append(part)
    return f"plain-linear against the {identity.source}: " + "; ".join(parts)


_FIGURE4 = (
    'guided linear worst, plain cubic best, and guided cubic about equal to plain PCA '
    '"with respect to each of the first six components"'
)
_SECTION41 = (
    "for the guided procedures, components still come in descending order of the variance they explain "
    "for the first five"
)
_FIGURE5 = (
    "in the guided analyses component 6 explains more variance than component 5 (the experimenter "
    "preferred lip open/close as fifth although it explained less)"
)
_FIGURE6 = (
    "each of the first two components explains nearly 60 % of the then remaining variance, the third "
    "about 34 %, the others about 25 %"
)
_FIGURE7 = (
    "the plain models are more accurate than their guided counterparts, cubic more than linear, guided "
    "cubic more than plain linear, for 1 to 6 components"
)
_SECTION33 = (
    "the first two components of the plain PCA are already mainly jaw opening and lip spreading/rounding"
)

_VE = "variance explained (fraction)"
_SIX = (1, 2, 3, 4, 5, 6)


def _claims():
    rows = [
        Claim(
            "guided_linear_explains_least", "Section 5 / Figure 4", _FIGURE4,
            "guided linear explains less variance than each of the other three models, at each number of components",
            _SIX, 1, _VE, "min over k and over the other models of VE_k(other) - VE_k(guided-linear); holds if > 0",
            _ordering("guided-linear", "ve", False), lambda n, c: _per_k(n, c, CLAIM_MODELS, "ve"),
        ),
        Claim(
            "plain_cubic_explains_most", "Section 5 / Figure 4", _FIGURE4,
            "plain cubic explains more variance than each of the other three models, at each number of components",
            _SIX, 1, _VE, "min over k and over the other models of VE_k(plain-cubic) - VE_k(other); holds if > 0",
            _ordering("plain-cubic", "ve", True), lambda n, c: _per_k(n, c, CLAIM_MODELS, "ve"),
        ),
        Claim(
            "guided_cubic_explains_about_as_much_as_plain_linear", "Section 5 / Figure 4", _FIGURE4,
            "guided cubic explains as much variance as plain linear (PCA) within the tolerance, at each number "
            "of components",
            _SIX, 1, _VE,
            "min over k of variance_tolerance - abs(VE_k(guided-cubic) - VE_k(plain-linear)); holds if >= 0",
            _about_equal, lambda n, c: _per_k(n, c, ("guided-cubic", "plain-linear"), "ve"),
            tolerance_key="variance_tolerance", allows_zero=True,
        ),
        Claim(
            "guided_components_descending_first_five", "Section 4.1 / Figure 5", _SECTION41,
            "in both guided models each of components 1 to 4 explains more of the original variance than the next",
            (1, 2, 3, 4, 5), 2, "variance of a component (fraction of the original)",
            "min over the guided models and k = 1..4 of CV_k - CV_(k+1); holds if > 0",
            _descending, _component_shares,
        ),
        Claim(
            "guided_component_6_explains_more_than_5", "Section 4.1 / Figure 5", _FIGURE5,
            "in both guided models component 6 explains more of the original variance than component 5",
            (5, 6), 2, "variance of a component (fraction of the original)",
            "min over the guided models of CV_6 - CV_5; holds if > 0",
            _six_over_five, _component_shares, compares=True,
        ),
        Claim(
            "relative_variance_first_two_nearly_60", "Figure 6", _FIGURE6,
            "in plain PCA components 1 and 2 each explain 60 % of the then remaining variance, within the tolerance",
            (1, 2), 1, "share of the remaining variance",
            "min over k = 1, 2 of relative_variance_tolerance - abs(RV_k(plain-linear) - 0.60); holds if >= 0",
            _near_paper, _relative_of_pca, tolerance_key="relative_variance_tolerance", allows_zero=True,
        ),
        Claim(
            "relative_variance_third_about_34", "Figure 6", _FIGURE6,
            "in plain PCA component 3 explains 34 % of the then remaining variance, within the tolerance",
            (3,), 1, "share of the remaining variance",
            "relative_variance_tolerance - abs(RV_3(plain-linear) - 0.34); holds if >= 0",
            _near_paper, _relative_of_pca, tolerance_key="relative_variance_tolerance", allows_zero=True,
        ),
        Claim(
            "relative_variance_others_about_25", "Figure 6", _FIGURE6,
            "in plain PCA components 4 to 6 each explain 25 % of the then remaining variance, within the tolerance",
            (4, 5, 6), 1, "share of the remaining variance",
            "min over k = 4..6 of relative_variance_tolerance - abs(RV_k(plain-linear) - 0.25); holds if >= 0",
            _near_paper, _relative_of_pca, tolerance_key="relative_variance_tolerance", allows_zero=True,
        ),
        Claim(
            "first_two_components_half_remaining", "Figure 6", _FIGURE6,
            "in each of the four models components 1 and 2 each explain at least the threshold share "
            "(half) of the then remaining variance",
            (1, 2), 1, "share of the remaining variance",
            "min over the four models and k = 1, 2 of RV_k - relative_variance_threshold; holds if >= 0",
            _over_half, _relative_of_all, tolerance_key="relative_variance_threshold", allows_zero=True,
        ),
    ]
    for claim, better, worse, statement in (
        ("plain_linear_more_accurate_than_guided_linear", "plain-linear", "guided-linear",
         "plain linear has a lower mean marker error than guided linear"),
        ("plain_cubic_more_accurate_than_guided_cubic", "plain-cubic", "guided-cubic",
         "plain cubic has a lower mean marker error than guided cubic"),
        ("cubic_beats_linear_error_plain", "plain-cubic", "plain-linear",
         "plain cubic has a lower mean marker error than plain linear"),
        ("cubic_beats_linear_error_guided", "guided-cubic", "guided-linear",
         "guided cubic has a lower mean marker error than guided linear"),
        ("guided_cubic_lower_error_than_plain_linear", "guided-cubic", "plain-linear",
         "guided cubic has a lower mean marker error than plain linear (PCA)"),
    ):
        terms, describe = _lower_error(better, worse)
        rows.append(
            Claim(
                claim, "Figure 7", _FIGURE7, f"{statement}, at each number of components", _SIX, 1, "mm",
                f"min over k of err_k({worse}) - err_k({better}); holds if > 0", terms, describe,
            )
        )
    rows.append(
        Claim(
            "plain_components_jaw_and_lips", "Section 3.3", _SECTION33,
            "plain PCA's component 1 follows jaw opening and component 2 lip spreading/rounding: each correlates "
            "with that articulator at least as strongly as the threshold, and more strongly than with any other",
            (1, 2), 2, "absolute correlation",
            "min over k = 1, 2 of min(abs(r_k) - identity_correlation, abs(r_k) - abs(r_k of the next articulator)); holds if >= 0",
            _identity, _identity_text, tolerance_key="identity_correlation", allows_zero=True, needs_scores=True,
        )
    )
    return tuple(rows)


#: Every claim, in the order of the table.
CLAIMS = _claims()
CLAIM_IDS = tuple(claim.claim for claim in CLAIMS)
_BY_ID = {claim.claim: claim for claim in CLAIMS}


def component_range(components, *, compares=False):
    """``(1, 2, 3)`` -> ``"1-3"``, ``(3,)`` -> ``"3"``, ``()`` -> ``""``; ``compares``: ``(5, 6)`` -> ``"5, 6"``."""
    components = list(components)
    if not components:
        return ""
    if compares or len(components) == 1:
        return ", ".join(str(k) for k in components)
    return f"{components[0]}-{components[-1]}"


def margin_holds(claim, margin):
    """Whether a claim holds at ``margin`` (NaN: it does not)."""
    if not np.isfinite(margin):
        return False
    return bool(margin >= 0.0) if _BY_ID[claim].allows_zero else bool(margin > 0.0)


def checked_components(claim, n_components):
    """The components of ``claim`` that exist with ``n_components``, or None when too few do."""
    checked = tuple(k for k in claim.components if k <= n_components)
    return checked if len(checked) >= claim.needs else None


def _not_possible_reason(claim, numbers, n_components):
    if checked_components(claim, n_components) is None:
        needed = sorted(claim.components)[claim.needs - 1]
        return (
            f"{NOT_POSSIBLE}: needs {needed} components, the claims are checked with {n_components} "
            "(claims.components)"
        )
    if claim.needs_scores:
        if numbers.identity is None:
            return f"{NOT_POSSIBLE}: no component scores were given to correlate"
        if numbers.identity.reason:
            return numbers.identity.reason
    return ""


@dataclass(frozen=True)
class ClaimResult:
    claim: Claim
    checked: tuple
    margin: float
    holds: object
    numbers: str
    fails_at: str


def claim_results(numbers, settings=None):
    """Each claim of :data:`CLAIMS` evaluated on ``numbers``: a list of :class:`ClaimResult`.

    ``holds`` is True or False, or ``"not possible"`` (and ``numbers`` the reason, the
    margin NaN) when the claim cannot be checked.
    """
    settings = ClaimSettings.of(settings)
    n_components = min(numbers.n_components, settings.components)
    results = []
    for claim in CLAIMS:
        reason = _not_possible_reason(claim, numbers, n_components)
        if reason:
            results.append(ClaimResult(claim, (), float("nan"), NOT_POSSIBLE, reason, ""))
            continue
        checked = checked_components(claim, n_components)
        terms = claim.terms(numbers, settings, checked)
        values = np.array([value for _, value in terms], dtype=np.float64)
        margin = float(np.min(values)) if np.all(np.isfinite(values)) else float("nan")
        fails = [label for label, value in terms if not margin_holds(claim.claim, value)]
        results.append(
            ClaimResult(
                claim, checked, margin, margin_holds(claim.claim, margin), claim.describe(numbers, checked),
                ", ".join(fails),
            )
        )
    return results


def claim_margins(numbers, settings=None):
    """The margin of each claim on ``numbers``, in the order of :data:`CLAIMS` (NaN where not possible)."""
    return np.array([result.margin for result in claim_results(numbers, settings)], dtype=np.float64)


def _tolerance(claim, settings):
    return getattr(settings, claim.tolerance_key) if claim.tolerance_key else 0.0


#: Columns of :func:`paper_claims`.
CLAIM_COLUMNS = (
    "claim", "source", "quote", "statement", "components", "checked_components", "numbers", "tolerance",
    "tolerance_key", "holds", "fails_at", "margin", "margin_unit", "margin_definition",
)


def paper_claims(metrics, *, identity=None, settings=None):
    """The paper's claims, each checked on in-sample ``metrics``: one row per claim.

    Parameters
    ----------
    metrics : DataFrame, :func:`gnome.evaluate.model_metrics` of the four models
        (columns ``model``, ``components``, ``variance_explained``, ``mean_marker_error_mm``)
    identity : :class:`gnome.claim_numbers.Identity` for Section 3.3's claim
        (:func:`gnome.claim_numbers.session_identity`), or None
        (the claim is then not possible)
    settings : mapping like config ``claims:``, or :class:`gnome.claim_numbers.ClaimSettings`;
        missing keys take :data:`gnome.claim_numbers.DEFAULT_SETTINGS`

    Returns
    -------
    DataFrame with :data:`CLAIM_COLUMNS`: ``components`` is the range the paper speaks of and
    ``checked_components`` the part of it checked (up to ``claims.components``); ``numbers``
    the values behind the claim; ``tolerance`` the tolerance or threshold (0 for a strict
    ordering) and ``tolerance_key`` its config key; ``holds`` True, False or "not possible"
    (``numbers`` then gives the reason); ``fails_at`` the components (or pairs) at which it
    fails; ``margin`` (see :data:`CLAIMS`), its unit and definition.  Nothing is forced: a
    claim that fails is reported as failing.
    """
    settings = ClaimSettings.of(settings)
    numbers = numbers_from_metrics(metrics, settings.components, identity=identity)
    return _table(claim_results(numbers, settings), settings)


def _table(results, settings):
    rows = []
    for result in results:
        claim = result.claim
        rows.append(
            {
                "claim": claim.claim,
                "source": claim.source,
                "quote": claim.quote,
                "statement": claim.statement,
                "components": component_range(claim.components, compares=claim.compares),
                "checked_components": component_range(result.checked, compares=claim.compares),
                "numbers": result.numbers,
                "tolerance": _tolerance(claim, settings),
                "tolerance_key": f"claims.{claim.tolerance_key}" if claim.tolerance_key else "",
                "holds": result.holds,
                "fails_at": result.fails_at,
                "margin": result.margin,
                "margin_unit": claim.unit,
                "margin_definition": claim.definition,
            }
        )
    return pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))


def _note(table):
    """The one note of a table (its ``note`` column, the same on every row), or ""."""
    if "note" not in table.columns or table.empty:
        return ""
    notes = list(dict.fromkeys(table["note"].fillna("").astype(str)))
    return "; ".join(note for note in notes if note)


#: Why a claim that needs component scores is not checked on the held-out measures.
HELDOUT_SCORES_REASON = (
    f"{NOT_POSSIBLE}: the held-out evaluation keeps each model's measures, not the component scores "
    "that the correlations need"
)


def heldout_claims(claims, heldout, bootstrap, *, settings=None):
    """The claims table with the held-out version of every claim and its bootstrap interval.

    claims : :func:`paper_claims` on the in-sample metrics
    heldout : per-fold held-out measures of the four models (column ``model``; fold
        ``"pooled"`` rows are used), as :func:`gnome.validation.validate_session` gives them
        (``heldout.csv``), optionally with ``n_folds`` and ``note``
    bootstrap : :func:`gnome.bootstrap.bootstrap_claims`, optionally with ``note``, or None
        (the table then has no bootstrap columns)
    settings : as for :func:`paper_claims`

    Adds ``heldout_numbers``, ``heldout_holds``, ``heldout_fails_at`` and
    ``heldout_margin`` (each claim checked on the pooled held-out measures, component
    shares derived from the cumulative variance explained), ``heldout_note`` (how the
    session was split), ``margin_p2_5``, ``margin_p97_5``, ``share_holds``,
    ``bootstrap_n_boot`` and ``bootstrap_note``.  Held out, a claim is ``"not possible"``
    with the reason in ``heldout_numbers`` when the session has no folds (``n_folds`` 0: one
    utterance), when it needs component scores (Section 3.3's), or when it is not possible
    in sample.
    """
    settings = ClaimSettings.of(settings)
    out = claims.copy()
    note = _note(heldout)
    no_folds = "n_folds" in heldout.columns and bool((pd.to_numeric(heldout["n_folds"]) == 0).all())
    if no_folds:
        reason = note or f"{NOT_POSSIBLE}: the held-out table has no folds"
        held = {claim: (reason, NOT_POSSIBLE, "", float("nan")) for claim in out["claim"]}
    else:
        pooled = heldout[heldout["fold"].astype(str) == "pooled"]
        table = pd.concat([with_shares(rows) for _, rows in pooled.groupby("model", sort=False)], ignore_index=True)
        numbers = numbers_from_metrics(table, settings.components, context="the pooled held-out measures")
        held = {}
        for result in claim_results(numbers, settings):
            if result.claim.needs_scores:
                held[result.claim.claim] = (HELDOUT_SCORES_REASON, NOT_POSSIBLE, "", float("nan"))
            else:
                held[result.claim.claim] = (result.numbers, result.holds, result.fails_at, result.margin)
    for position, column in enumerate(("heldout_numbers", "heldout_holds", "heldout_fails_at", "heldout_margin")):
        out[column] = [held[claim][position] for claim in out["claim"]]
    out["heldout_note"] = note
    if bootstrap is None:
        return out
    intervals = bootstrap.set_index("claim")
    for column in ("margin_p2_5", "margin_p97_5", "share_holds", "n_boot"):
        out[f"bootstrap_{column}" if column == "n_boot" else column] = out["claim"].map(intervals[column])
    out["bootstrap_note"] = _note(bootstrap)
    return out


def count_holding(values):
    """How many of ``values`` (a ``holds`` column, read back as text or as it was written) say True."""
    return int(sum(str(value).strip().lower() == "true" for value in values))
