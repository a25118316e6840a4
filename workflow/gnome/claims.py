"""The paper's claims about its four models: checked on metrics, their margins, held out.

:func:`paper_claims` checks each claim on the in-sample metrics of
:func:`gnome.evaluate.model_metrics`; :data:`CLAIM_MARGINS` and
:func:`claim_margins` summarise each claim by one scalar that is positive when it
holds (what the bootstrap of :mod:`gnome.bootstrap` resamples);
:func:`heldout_claims` adds the held-out version of every claim and its interval.
"""

from __future__ import annotations

import pandas as pd

from .evaluate import with_shares
from .folds import NOT_POSSIBLE
from .specs import MODEL_KINDS


def _value(metrics, model, components, column):
    rows = metrics[(metrics["model"] == model) & (metrics["components"] == components)]
    if len(rows) != 1:
        raise ValueError(f"metrics have no single row for model {model!r} with {components} components")
    return float(rows[column].iloc[0])


def paper_claims(metrics, *, components=6, tolerance=0.02, relative_threshold=0.5):
    """The paper's claims about its four models, each checked on ``metrics``.

    Returns a DataFrame with one row per claim: ``claim`` (an id), ``statement``,
    ``components``, ``numbers`` (the values behind it, as text), ``tolerance``
    and ``holds`` (bool).  Nothing is forced: a claim that fails is reported
    as failing.
    """
    needed = {"plain-linear", "guided-linear", "plain-cubic", "guided-cubic"}
    missing = needed - set(metrics["model"])
    if missing:
        raise ValueError(f"claims need the four models of the study; missing: {sorted(missing)}")
    k = components
    ve = {m: _value(metrics, m, k, "variance_explained") for m in sorted(needed)}
    err = {m: _value(metrics, m, k, "mean_marker_error_mm") for m in sorted(needed)}

    def fmt(values, unit=""):
        return "; ".join(f"{m} {v:.4f}{unit}" for m, v in values.items())

    rows = [
        {
            "claim": "guided_linear_explains_least",
            "statement": "guided linear explains the least variance of the four models",
            "numbers": "variance explained: " + fmt(ve),
            "tolerance": 0.0,
            "holds": all(ve["guided-linear"] < v for m, v in ve.items() if m != "guided-linear"),
        },
        {
            "claim": "plain_cubic_explains_most",
            "statement": "plain cubic explains the most variance of the four models",
            "numbers": "variance explained: " + fmt(ve),
            "tolerance": 0.0,
            "holds": all(ve["plain-cubic"] > v for m, v in ve.items() if m != "plain-cubic"),
        },
        {
            "claim": "guided_cubic_explains_about_as_much_as_plain_linear",
            "statement": "guided cubic explains about as much variance as plain linear (PCA)",
            "numbers": f"guided-cubic {ve['guided-cubic']:.4f}; plain-linear {ve['plain-linear']:.4f}; "
            f"difference {ve['guided-cubic'] - ve['plain-linear']:+.4f}",
            "tolerance": tolerance,
            "holds": abs(ve["guided-cubic"] - ve["plain-linear"]) <= tolerance,
        },
        {
            "claim": "cubic_beats_linear_error_guided",
            "statement": "guided cubic has a lower mean marker error than guided linear",
            "numbers": f"mean marker error: guided-cubic {err['guided-cubic']:.4f} mm; "
            f"guided-linear {err['guided-linear']:.4f} mm",
            "tolerance": 0.0,
            "holds": err["guided-cubic"] < err["guided-linear"],
        },
        {
            "claim": "cubic_beats_linear_error_plain",
            "statement": "plain cubic has a lower mean marker error than plain linear",
            "numbers": f"mean marker error: plain-cubic {err['plain-cubic']:.4f} mm; "
            f"plain-linear {err['plain-linear']:.4f} mm",
            "tolerance": 0.0,
            "holds": err["plain-cubic"] < err["plain-linear"],
        },
        {
            "claim": "guided_cubic_lower_error_than_plain_linear",
            "statement": "guided cubic reconstructs the markers more accurately than plain linear (PCA)",
            "numbers": f"mean marker error: guided-cubic {err['guided-cubic']:.4f} mm; "
            f"plain-linear {err['plain-linear']:.4f} mm",
            "tolerance": 0.0,
            "holds": err["guided-cubic"] < err["plain-linear"],
        },
    ]
    for model in ("plain-linear", "guided-linear", "plain-cubic", "guided-cubic"):
        shares = [_value(metrics, model, c, "relative_variance") for c in (1, 2)]
        rows.append(
            {
                "claim": f"first_two_components_half_remaining_{model}",
                "statement": f"in {model}, components 1 and 2 each explain at least half of the then remaining variance",
                "numbers": f"relative variance: component 1 {shares[0]:.4f}; component 2 {shares[1]:.4f}",
                "tolerance": relative_threshold,
                "holds": min(shares) >= relative_threshold,
            }
        )
    table = pd.DataFrame(rows)
    table.insert(2, "components", [k] * 6 + [2] * 4)
    return table


#: The four models the claims compare, in the order of :data:`gnome.specs.MODEL_KINDS`.
CLAIM_MODELS = tuple(MODEL_KINDS)


def _relative_claim(model):
    return f"first_two_components_half_remaining_{model}"


#: The scalar behind each claim of :func:`paper_claims`: its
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


def margins_from_numbers(ve, err, relative, *, tolerance, relative_threshold):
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


def margin_holds(claim, margin):
    return margin >= 0.0 if CLAIM_MARGINS[claim][2] else margin > 0.0


def claim_margins(metrics, *, components=6, tolerance=0.02, relative_threshold=0.5):
    """The margin by which each claim of :func:`paper_claims` holds on ``metrics``.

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
    margins = margins_from_numbers(ve, err, relative, tolerance=tolerance, relative_threshold=relative_threshold)
    return pd.DataFrame(
        [
            {
                "claim": claim,
                "unit": CLAIM_MARGINS[claim][0],
                "definition": CLAIM_MARGINS[claim][1],
                "margin": margin,
                "holds": margin_holds(claim, margin),
            }
            for claim, margin in margins.items()
        ]
    )


def _note(table):
    """The one note of a table (its ``note`` column, the same on every row), or ""."""
    if "note" not in table.columns or table.empty:
        return ""
    notes = list(dict.fromkeys(table["note"].fillna("").astype(str)))
    return "; ".join(note for note in notes if note)


def heldout_claims(claims, heldout, bootstrap, *, components=6, tolerance=0.02, relative_threshold=0.5):
    """The claims table with the held-out version of every claim and its bootstrap interval.

    claims : :func:`paper_claims` on the in-sample metrics
    heldout : per-fold held-out measures of the four models (column ``model``;
        fold ``"pooled"`` rows are used), as :func:`gnome.validation.validate_session`
        gives them (``heldout.csv``), optionally with ``n_folds`` and ``note``
    bootstrap : :func:`gnome.bootstrap.bootstrap_claims`, optionally with ``note``
    Adds ``heldout_numbers`` and ``heldout_holds`` (the claim checked on the pooled
    held-out measures; component shares derived from the cumulative variance
    explained), ``heldout_note`` (how the session was split), ``margin``,
    ``margin_p2_5``, ``margin_p97_5``, ``share_holds``, ``bootstrap_n_boot`` and
    ``bootstrap_note``.  When the held-out table has no folds (``n_folds`` 0: a
    session of one utterance), ``heldout_holds`` is ``"not possible"`` and
    ``heldout_numbers`` the reason; the in-sample columns are as always.
    """
    out = claims.copy()
    note = _note(heldout)
    no_folds = "n_folds" in heldout.columns and bool((pd.to_numeric(heldout["n_folds"]) == 0).all())
    if no_folds:
        out["heldout_numbers"] = note or f"{NOT_POSSIBLE}: the held-out table has no folds"
        out["heldout_holds"] = NOT_POSSIBLE
    else:
        pooled = heldout[heldout["fold"].astype(str) == "pooled"]
        table = pd.concat([with_shares(rows) for _, rows in pooled.groupby("model", sort=False)], ignore_index=True)
        held = paper_claims(table, components=components, tolerance=tolerance, relative_threshold=relative_threshold)
        held = held.set_index("claim")
        out["heldout_numbers"] = out["claim"].map(held["numbers"])
        out["heldout_holds"] = out["claim"].map(held["holds"])
    out["heldout_note"] = note
    intervals = bootstrap.set_index("claim")
    for column in ("margin", "margin_p2_5", "margin_p97_5", "share_holds", "n_boot"):
        out[f"bootstrap_{column}" if column == "n_boot" else column] = out["claim"].map(intervals[column])
    out["bootstrap_note"] = _note(bootstrap)
    return out
