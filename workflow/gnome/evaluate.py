"""Measures of the study: variance explained, marker error, the paper's claims, ground truth."""

from __future__ import annotations

import numpy as np
import pandas as pd

METRIC_COLUMNS = (
    "model",
    "components",
    "variance_explained",
    "component_variance",
    "relative_variance",
    "mean_marker_error_mm",
    "rms_error_mm",
    "reconstruction_variance_explained",
    "coordinate_rms_error_mm",
    "velocity_error_mm_s",
)


def model_metrics(model, coords, *, name, utterance=None, rate_hz=None):
    """Measures after 1..n_components components of a fitted model.

    With R_k the residual after k components and X0 the centred data:
    variance_explained = 1 - |R_k|^2 / |X0|^2;
    component_variance = (|R_(k-1)|^2 - |R_k|^2) / |X0|^2;
    relative_variance = (|R_(k-1)|^2 - |R_k|^2) / |R_(k-1)|^2;
    mean_marker_error_mm = mean over frames and markers of the distance between
    measured and reconstructed marker (in the available dimensions);
    rms_error_mm = root mean square of that distance;
    reconstruction_variance_explained = |Xhat - mean|^2 / |X0|^2 (the other
    definition, equal to variance_explained for PCA in sample);
    coordinate_rms_error_mm = RMS of the single coordinate errors (as the
    Grenoble literature reports: rms_error_mm / sqrt(n_dims));
    velocity_error_mm_s = RMS of the difference of marker velocities, within
    utterances (NaN without ``rate_hz``).

    Parameters
    ----------
    model : gnome.Model, fitted on columns ``coords.reshape(n_frames, -1)``
    coords : ndarray, shape (n_frames, n_markers, n_dims)
    name : str, the model id written in the ``model`` column
    utterance : ndarray of str, shape (n_frames,), optional: velocities are never
        taken across utterance boundaries
    rate_hz : float, optional, the frame rate for the velocity error
    """
    from .measures import coordinate_rms_error_mm, reconstruction_variance_explained, velocity_error

    coords = np.asarray(coords, dtype=np.float64)
    n_frames, n_markers, n_dims = coords.shape
    X = coords.reshape(n_frames, -1)
    centred = X - X.mean(axis=0)
    total = float(np.einsum("ij,ij->", centred, centred))
    scores = model.transform(X)
    rows = []
    previous = total
    for k in range(1, scores.shape[1] + 1):
        reconstruction = model.inverse_transform(scores[:, :k])
        residual = X - reconstruction
        remaining = float(np.einsum("ij,ij->", residual, residual))
        distance = np.linalg.norm(residual.reshape(n_frames, n_markers, n_dims), axis=2)
        rows.append(
            {
                "model": name,
                "components": k,
                "variance_explained": 1.0 - remaining / total,
                "component_variance": (previous - remaining) / total,
                "relative_variance": (previous - remaining) / previous,
                "mean_marker_error_mm": float(distance.mean()),
                "rms_error_mm": float(np.sqrt(np.mean(distance**2))),
                "reconstruction_variance_explained": reconstruction_variance_explained(
                    coords, reconstruction.reshape(coords.shape)
                ),
                "coordinate_rms_error_mm": coordinate_rms_error_mm(coords, reconstruction.reshape(coords.shape)),
                "velocity_error_mm_s": float("nan")
                if rate_hz is None
                else velocity_error(coords, reconstruction.reshape(coords.shape), rate_hz, utterance=utterance),
            }
        )
        previous = remaining
    return pd.DataFrame(rows, columns=list(METRIC_COLUMNS))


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


def truth_correlations(scores, truth, articulators, *, model, component_names):
    """Pearson correlation of each component's score with each true articulator.

    scores : ndarray, shape (n_frames, n_components)
    truth : DataFrame with one column per articulator, rows matching ``scores``
    Returns a long DataFrame: model, component, component_name, articulator, r,
    and ``best`` (True for the articulator with the largest |r| per component).
    """
    scores = np.asarray(scores, dtype=np.float64)
    if len(truth) != scores.shape[0]:
        raise ValueError(f"truth has {len(truth)} rows but the scores have {scores.shape[0]} frames")
    rows = []
    for k in range(scores.shape[1]):
        r_values = []
        for articulator in articulators:
            values = truth[articulator].to_numpy(dtype=np.float64)
            if np.std(values) == 0 or np.std(scores[:, k]) == 0:
                r = float("nan")
            else:
                r = float(np.corrcoef(scores[:, k], values)[0, 1])
            r_values.append(r)
        best = int(np.nanargmax(np.abs(r_values))) if np.any(np.isfinite(r_values)) else -1
        for a, (articulator, r) in enumerate(zip(articulators, r_values)):
            rows.append(
                {
                    "model": model,
                    "component": k + 1,
                    "component_name": component_names[k],
                    "articulator": articulator,
                    "r": r,
                    "best": a == best,
                }
            )
    return pd.DataFrame(rows)


def match_truth(truth, utterance, frame, *, source="truth"):
    """Rows of ``truth`` for the given frames, and the articulator columns.

    truth : DataFrame with columns utterance, frame and one per articulator
        (columns named ``head_*`` describe head pose and are not articulators)
    utterance, frame : arrays, shape (n_frames,)
    """
    for column in ("utterance", "frame"):
        if column not in truth.columns:
            raise ValueError(f"{source}: has no column {column!r}")
    keys = pd.DataFrame({"utterance": np.asarray(utterance, dtype=str), "frame": np.asarray(frame)})
    truth = truth.astype({"utterance": str})
    try:
        matched = keys.merge(truth, on=["utterance", "frame"], how="left", validate="one_to_one")
    except pd.errors.MergeError:
        raise ValueError(f"{source}: some (utterance, frame) pairs appear more than once") from None
    articulators = [c for c in truth.columns if c not in ("utterance", "frame") and not c.startswith("head_")]
    if not articulators:
        raise ValueError(f"{source}: has no articulator columns besides utterance and frame")
    lacking = matched[articulators].isna().any(axis=1)
    if lacking.any():
        first = keys[lacking].iloc[0]
        raise ValueError(
            f"{source}: has no values for {int(lacking.sum())} of the aligned frames "
            f"(first: utterance {first['utterance']!r}, frame {first['frame']})"
        )
    return matched, articulators


def combine_sweep(tables, combinations):
    """One table of a sweep: each combination's metrics with its alignment, guide set and degree.

    tables : list of DataFrames (one per combination, rows per number of components)
    combinations : list of dicts with keys alignment, guide_set, degree, in the same order
    """
    if len(tables) != len(combinations):
        raise ValueError(f"{len(tables)} metrics tables for {len(combinations)} combinations")
    parts = []
    for table, combination in zip(tables, combinations):
        part = table.copy()
        for position, key in enumerate(("alignment", "guide_set", "degree")):
            part.insert(position, key, combination[key])
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


#: What the held-out columns of :func:`heldout_claims` hold when the session cannot be split.
NOT_POSSIBLE = "not possible"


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
    bootstrap : :func:`gnome.validation.bootstrap_claims`, optionally with ``note``
    Adds ``heldout_numbers`` and ``heldout_holds`` (the claim checked on the pooled
    held-out measures; component shares derived from the cumulative variance
    explained), ``heldout_note`` (how the session was split), ``margin``,
    ``margin_p2_5``, ``margin_p97_5``, ``share_holds``, ``bootstrap_n_boot`` and
    ``bootstrap_note``.  When the held-out table has no folds (``n_folds`` 0: a
    session of one utterance), ``heldout_holds`` is ``"not possible"`` and
    ``heldout_numbers`` the reason; the in-sample columns are as always.
    """
    from .study import with_shares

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
