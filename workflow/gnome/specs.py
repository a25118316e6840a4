"""The study's models as specifications: the four kinds, a guide set resolved to columns, the fit.

What every user of a study model needs and nothing of the stages around it: the
four model kinds of the paper (:data:`MODEL_KINDS`), a guide set of config turned
into the column indices of each component (:func:`resolve_guide_set`), the fit of
one model on aligned coordinates (:func:`fit_study_model`), the marker
positions at a fitted model's extremes (:func:`extreme_positions`), and the model
file of a study model with the head alignment new recordings need
(:func:`save_study_model`, :func:`alignment_from_frames`).  Imports only
:mod:`gnome.model`.
"""

from __future__ import annotations

import numpy as np

from .model import Model, fit_models, guide_axis_letters, guide_columns


#: The study's four models: guided or plain, linear (degree 1) or cubic (degree 3).
MODEL_KINDS = {
    "plain-linear": {"guided": False, "degree": 1},
    "guided-linear": {"guided": True, "degree": 1},
    "plain-cubic": {"guided": False, "degree": 3},
    "guided-cubic": {"guided": True, "degree": 3},
}


def resolve_guide_set(guide_set, markers, *, n_components, name="guide set", n_dims=3):
    """Column indices of each component of a guide set.

    guide_set : list of dicts with ``name``, ``markers`` and optionally ``axes``
        (a string of axis letters such as ``"yz"``: x lateral, y anterior, z
        vertical; 2-D data have y and z only), in component order.
    markers : the marker names in column order.

    Returns (columns, component_names, axes), one entry per component.
    """
    if len(guide_set) < n_components:
        raise ValueError(
            f"{name}: has {len(guide_set)} components but the model needs {n_components}"
        )
    columns, names, axes = [], [], []
    for component in guide_set[:n_components]:
        context = f"{name}, component {component.get('name', '?')!r}"
        columns.append(
            guide_columns(markers, component.get("markers"), component.get("axes"), n_dims=n_dims, context=context)
        )
        names.append(component["name"])
        axes.append(component.get("axes") or guide_axis_letters(n_dims))
    return columns, names, axes


def fit_study_model(coords, markers, *, degree, n_components, guide_set=None, guide_set_name="guide set"):
    """Fit one of the study's models on aligned coordinates.

    coords : ndarray, shape (n_frames, n_markers, n_dims)
    guide_set : None for a plain model, else the guide set (see resolve_guide_set)
    Returns (model, guide_axes); guide_axes is None for a plain model.
    """
    coords = np.asarray(coords, dtype=np.float64)
    n_frames, n_markers, n_dims = coords.shape
    model, axes = _study_model(markers, n_dims, degree, n_components, guide_set, guide_set_name)
    model.fit(coords.reshape(n_frames, -1))
    return model, axes


def _study_model(markers, n_dims, degree, n_components, guide_set, guide_set_name):
    """The unfitted model of :func:`fit_study_model`, and its guide axes."""
    if guide_set is None:
        return Model(n_components, degree=degree), None
    columns, names, axes = resolve_guide_set(
        guide_set, markers, n_components=n_components, name=guide_set_name, n_dims=n_dims
    )
    return Model(n_components, degree=degree, guides=columns, component_names=names), axes


def fit_study_models(
    coords, markers, models, *, n_components, guide_set_names=None, residual_components=None, out=None,
    overwrite_coords=False,
):
    """:func:`fit_study_model` of several models on the same coordinates, sharing their preparation.

    coords : ndarray, shape (n_frames, n_markers, n_dims)
    models : mapping model id -> (degree, guide_set)
    guide_set_names : mapping model id -> how messages name its guide set
    residual_components : None, or k: also the in-sample residual of each model
        after k components, shape (n_frames, n_markers, n_dims)
    out : None, or mapping model id -> float64 C-ordered array of that shape to write it into
    overwrite_coords : float64 C-ordered ``coords`` may be overwritten (centred in place)

    The models are fitted in the order given, each as :func:`fit_study_model`
    fits it (the same model to the byte), by :func:`gnome.model.fit_models`.
    Returns ({id: model}, {id: residual} or None).
    """
    coords = np.asarray(coords, dtype=np.float64)
    n_frames, n_markers, n_dims = coords.shape
    guide_set_names = guide_set_names or {}
    built = {
        name: _study_model(
            markers, n_dims, degree, n_components, guide_set, guide_set_names.get(name, "guide set")
        )[0]
        for name, (degree, guide_set) in models.items()
    }
    flat_out = None
    if out is not None:
        for name in built:
            array = out[name]
            if array.shape != coords.shape or array.dtype != np.float64 or not array.flags.c_contiguous:
                raise ValueError(
                    f"out[{name!r}] must be float64, C-ordered, of shape {coords.shape}, "
                    f"got {array.dtype} {array.shape}"
                )
        flat_out = [out[name].reshape(n_frames, -1) for name in built]
    residuals = fit_models(
        built.values(), coords.reshape(n_frames, -1), residual_components=residual_components, out=flat_out,
        overwrite_x=overwrite_coords,
    )
    if residuals is None:
        return built, None
    return built, {name: r.reshape(coords.shape) for name, r in zip(built, residuals)}


def extreme_positions(model, n_markers, *, components, n_dims=3):
    """Marker positions at each component's minimum and maximum training score.

    All other components are at zero score.  Returns the neutral face (every
    score zero) and a list of (name, low, high), each of shape (n_markers, n_dims).
    """
    n_all = len(model.directions_)
    neutral = model.inverse_transform(np.zeros((1, n_all)))[0].reshape(n_markers, n_dims)
    extremes = []
    for k in range(min(components, n_all)):
        scores = np.zeros((2, n_all))
        scores[:, k] = [model.score_min_[k], model.score_max_[k]]
        low, high = model.inverse_transform(scores)
        extremes.append(
            (model.component_names_[k], low.reshape(n_markers, n_dims), high.reshape(n_markers, n_dims))
        )
    return neutral, extremes


def alignment_from_frames(frames):
    """The alignment block of a model file from aligned :class:`gnome.frames.Frames` (None if not aligned)."""
    method = frames.alignment_method
    if method is None or method == "none" or not frames.reference_markers.size:
        return None
    markers = frames.reference_markers.tolist()
    weights = frames.reference_weights
    use_weights = method == "weighted" and np.all(np.isfinite(weights))
    return {
        "method": method,
        "reference_markers": markers,
        "weights": dict(zip(markers, weights.tolist())) if use_weights else None,
        "reference": frames.reference_shape.tolist(),
    }


def save_study_model(model, path, *, frames, guide_axes, name, guide_set_name, max_gap):
    """Write a model fitted on an aligned frames file, with what encoding new recordings needs.

    The file records the markers, the model id and guide set name, how new
    recordings are brought into the model's head frame (:func:`alignment_from_frames`)
    and the gap filling used before fitting.
    """
    model.save(
        path,
        markers=frames.markers.tolist(),
        n_dims=frames.n_dims,
        guide_axes=guide_axes,
        extra={
            "model": name,
            "guide_set": guide_set_name,
            "alignment": alignment_from_frames(frames),
            "max_gap_frames": max_gap,
        },
    )
