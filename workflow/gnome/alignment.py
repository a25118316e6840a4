"""Head alignment as the stages use it: a session's frames, and new recordings.

The geometry (rigid, similarity and affine fits, the reference shape) is
:mod:`gnome.align`; here it is applied as the ``alignment`` section of config
says (:func:`align_frames`), and to a new recording before a model encodes it
(:func:`prepare_for_model`), as the model file records it
(:func:`gnome.specs.alignment_from_frames`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .align import align_heads, fit_affine, fit_rigid, fit_similarity, flag_frames
from .gaps import fill_gaps


def align_frames(
    coords,
    markers,
    utterance,
    frame,
    *,
    method="kabsch",
    reference_markers=(),
    weights=None,
    reference="mean",
    reference_utterance=None,
    reference_frame=0,
    residual_threshold_mm=0.5,
    warn_ratio=0.1,
):
    """Remove head motion from a session's frames, as the alignment section of config says.

    Returns a dict: ``aligned`` (n_frames, n_markers, n_dims), ``target`` (the
    reference configuration, (n_reference, n_dims), empty for method none without
    reference markers), ``residual`` (per frame, mm), ``flagged`` (the table of
    :func:`gnome.align.flag_frames`) and ``alignment`` (the block stored in model
    files so that new recordings are aligned the same way, None for method none).
    """
    coords = np.asarray(coords, dtype=np.float64)
    reference_markers = list(reference_markers or [])
    if not reference_markers:
        if method != "none":
            raise ValueError(f"config alignment.reference_markers: method {method!r} needs head reference markers")
        residual = np.full(coords.shape[0], np.nan)
        flagged = pd.DataFrame(
            {"utterance": utterance, "frame": frame, "residual": residual, "flagged": False, "reason": ""}
        )
        return {
            "aligned": coords.copy(),
            "target": np.empty((0, coords.shape[2])),
            "residual": residual,
            "flagged": flagged,
            "alignment": None,
        }
    index = None
    if reference == "frame":
        name = reference_utterance or str(utterance[0])
        match = np.flatnonzero((np.asarray(utterance) == name) & (np.asarray(frame) == reference_frame))
        if match.size != 1:
            raise ValueError(
                f"config alignment: frame {reference_frame} of utterance {name!r} is not among the kept frames"
            )
        index = int(match[0])
    aligned, fit, target = align_heads(
        coords,
        markers,
        reference_markers,
        reference=reference,
        reference_frame=index,
        method=method,
        weights=weights or None,
        warn_ratio=warn_ratio,
    )
    flagged = flag_frames(
        fit, residual_threshold_mm, reference_markers=reference_markers, utterance=utterance, frame=frame
    )
    alignment = None
    if method != "none":
        alignment = {
            "method": method,
            "reference_markers": reference_markers,
            "weights": dict(weights) if weights else None,
            "reference": np.asarray(target).tolist(),
        }
    return {
        "aligned": aligned,
        "target": np.asarray(target),
        "residual": np.asarray(fit.residual, dtype=np.float64),
        "flagged": flagged,
        "alignment": alignment,
    }


def prepare_for_model(model, recording, *, max_gap=None):
    """A recording's frames in the model's markers and head frame, ready for ``transform``.

    Gaps up to ``max_gap`` frames (default: the model file's ``max_gap_frames``,
    else 10) are filled; each frame is aligned onto the head reference stored in
    the model (if it has one) by the least-squares rigid fit.

    Returns
    -------
    coords : ndarray, shape (n_frames, n_markers, n_dims), NaN in unusable frames
    usable : ndarray of bool, shape (n_frames,), frames with every needed marker
    """
    source = recording.source or "recording"
    markers = getattr(model, "markers_", None)
    if not markers:
        raise ValueError("the model file names no markers, so recordings cannot be matched to it")
    alignment = getattr(model, "alignment_", None)
    reference_markers = list(alignment["reference_markers"]) if alignment else []
    needed = list(dict.fromkeys([*markers, *reference_markers]))
    absent = [m for m in needed if m not in recording.markers]
    if absent:
        raise ValueError(f"{source}: lacks the model's markers {absent} (it has: {', '.join(recording.markers)})")
    if recording.coords.shape[2] != model.n_dims_:
        raise ValueError(f"{source}: has {recording.coords.shape[2]}-D markers, the model {model.n_dims_}-D")
    if max_gap is None:
        max_gap = int(getattr(model, "max_gap_frames_", None) or 10)
    index = [recording.markers.index(m) for m in needed]
    filled, _ = fill_gaps(recording.coords[:, index, :], max_gap=max_gap)
    usable = ~np.any(np.isnan(filled), axis=(1, 2))
    coords = np.full((filled.shape[0], len(markers), filled.shape[2]), np.nan)
    model_index = [needed.index(m) for m in markers]
    if usable.any():
        frames = filled[usable]
        if alignment:
            head = frames[:, [needed.index(m) for m in reference_markers], :]
            target = np.asarray(alignment["reference"], dtype=np.float64)
            fit = {"kabsch": fit_rigid, "weighted": fit_rigid, "umeyama": fit_similarity, "affine": fit_affine}
            method = alignment.get("method", "kabsch")
            if method not in fit:
                raise ValueError(f"the model file's alignment method {method!r} is not one of {sorted(fit)}")
            weights = alignment.get("weights")
            weights = [weights[m] for m in reference_markers] if weights else None
            frames = fit[method](head, target, weights=weights).apply(frames)
        coords[usable] = frames[:, model_index, :]
    return coords, usable
