"""In-sample measures of the study: variance explained, marker error, noise floor, ground truth.

Every measure here judges a fitted model on the frames it is given (the held-out
ones are :mod:`gnome.heldout`, the claims :mod:`gnome.claims`).  The formulas of
the single measures are :mod:`gnome.measures`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .measures import (
    coordinate_rms_error_mm,
    noise_floor,
    per_marker_error,
    reconstruction_variance_explained,
    velocity_error,
)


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


def with_shares(table):
    """Add component_variance and relative_variance derived from cumulative variance_explained."""
    table = table.sort_values("components").copy()
    previous = np.concatenate([[0.0], table["variance_explained"].to_numpy()[:-1]])
    table["component_variance"] = table["variance_explained"].to_numpy() - previous
    table["relative_variance"] = table["component_variance"] / (1.0 - previous)
    return table


def marker_errors(model, coords, markers):
    """Per-marker reconstruction error of a model with all its components (see gnome.measures.per_marker_error)."""
    coords = np.asarray(coords, dtype=np.float64)
    X = coords.reshape(len(coords), -1)
    reconstruction = model.inverse_transform(model.transform(X)).reshape(coords.shape)
    return per_marker_error(coords, reconstruction, list(markers))


# Parameters each head fit estimates, in 3-D and in 2-D (for the noise's degrees of freedom).
FITTED_PARAMETERS = {"kabsch": 6, "weighted": 6, "umeyama": 7, "affine": 12}


FITTED_PARAMETERS_2D = {"kabsch": 3, "weighted": 3, "umeyama": 4, "affine": 6}


def estimate_noise(frames):
    """The noise floor of an aligned frames file (see :func:`gnome.measures.noise_floor`).

    Uses the head reference markers' residual where a rigid, similarity or
    affine fit gave one, and the second differences of the aligned coordinates.
    """
    coords = frames.coords
    method = frames.alignment_method or "kabsch"
    residual = frames.reference_residual_mm
    n_reference = int(frames.reference_markers.size) if frames.reference_markers is not None else 0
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
        utterance=frames.utterance,
        n_dims=n_dims,
        n_parameters=parameters,
    )


def noise_floor_mm(table):
    """The floor drawn on the marker error figure: per-marker noise from the alignment, else from differences."""
    rows = table.set_index("method")["marker_noise_mm"]
    return float(rows.get("alignment_residual", rows.iloc[0]))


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
