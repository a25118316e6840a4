"""Removal of head motion by fits of head reference markers onto a reference configuration.

Every frame's reference markers are fitted onto a reference configuration and
the frame's transform is applied to all its markers.  The methods
(:func:`align_heads`, ``method=``):

``"kabsch"``
    Least-squares rigid transform, proper rotation (:func:`fit_rigid`).
``"weighted"``
    The same with per-marker weights (trusted markers count more).
``"umeyama"``
    Least-squares similarity transform: rotation, translation and one scale
    factor (:func:`fit_similarity`), for recordings whose scale drifts.
``"affine"``
    General affine map (:func:`fit_affine`): exact from 4 reference markers
    (3 in 2-D), least squares from more.  It absorbs any shear or stretch,
    including that of a slipping marker, so it hides what rigid fits show.
``"none"``
    No fit: for data already head-corrected (as EMA systems deliver it).

Both 3-D data (n_dims 3) and 2-D data (n_dims 2, e.g. midsagittal EMA, where
the rigid fit is a rotation in the plane) are handled.

Diagnostics: every fit carries the per-frame ``residual`` (RMS distance of the
reference markers from the reference after the fit), the per-marker
``distances`` and the ``conditioning`` of the reference configuration;
:func:`flag_frames` lists frames that fit badly, with reasons.

The module is a little over 600 lines: the four fits, the reference shape and the
diagnostics share one frame convention and weight handling, stated once here.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

#: Methods of :func:`align_heads`.
ALIGN_METHODS = ("kabsch", "weighted", "umeyama", "affine", "none")

#: Reference configurations of :func:`align_heads`.
REFERENCES = ("mean", "first", "frame")

#: :func:`align_heads` warns when the reference configuration's conditioning is below this.
DEFAULT_WARN_RATIO = 0.1

#: Relative size of a singular value below which a configuration counts as degenerate.
_DEGENERATE = 1e-12


def _apply(linear, translation, coords):
    """``coords @ linear.T + translation`` per frame, for one transform or one per frame."""
    coords = np.asarray(coords, dtype=np.float64)
    if linear.ndim == 2:
        return coords @ linear.T + translation
    return np.einsum("fij,fmj->fmi", linear, coords) + translation[:, None, :]


@dataclass(frozen=True)
class RigidFit:
    """Rigid transforms ``x -> x @ rotation.T + translation`` of each frame.

    rotation : ndarray, shape (n_frames, n_dims, n_dims), proper rotations (det +1)
    translation : ndarray, shape (n_frames, n_dims)
    residual : ndarray, shape (n_frames,)
        Root mean square distance (weighted, when the fit was), in the units of
        the points, between the transformed points and the reference after the fit.
    distances : ndarray, shape (n_frames, n_markers), each marker's distance from
        the reference after the fit
    conditioning : float, see :func:`reference_conditioning`

    A fit of one frame has the frame axis dropped.
    """

    rotation: np.ndarray
    translation: np.ndarray
    residual: np.ndarray
    distances: np.ndarray | None = None
    conditioning: float = float("nan")

    def apply(self, coords):
        """Apply each frame's transform to ``coords``, shape (n_frames, n_markers, n_dims).

        A fit of one frame (rotation of shape (n_dims, n_dims)) applies to points
        of shape (n_markers, n_dims) or to every frame of (n_frames, n_markers, n_dims).
        """
        return _apply(self.rotation, self.translation, coords)


@dataclass(frozen=True)
class SimilarityFit:
    """Similarity transforms ``x -> scale * x @ rotation.T + translation`` of each frame.

    rotation : ndarray, shape (n_frames, n_dims, n_dims), proper rotations
    translation : ndarray, shape (n_frames, n_dims)
    scale : ndarray, shape (n_frames,), positive
    residual, distances, conditioning : as in :class:`RigidFit`
    """

    rotation: np.ndarray
    translation: np.ndarray
    scale: np.ndarray
    residual: np.ndarray
    distances: np.ndarray | None = None
    conditioning: float = float("nan")

    @property
    def linear(self):
        """The linear part, ``scale * rotation``."""
        return np.asarray(self.scale)[..., None, None] * self.rotation

    def apply(self, coords):
        """Apply each frame's transform to ``coords``, shape (n_frames, n_markers, n_dims)."""
        return _apply(self.linear, self.translation, coords)


@dataclass(frozen=True)
class AffineFit:
    """Affine transforms ``x -> x @ matrix.T + translation`` of each frame.

    matrix : ndarray, shape (n_frames, n_dims, n_dims)
    translation : ndarray, shape (n_frames, n_dims)
    residual, distances, conditioning : as in :class:`RigidFit` (the residual
        is 0 with exactly n_dims + 1 markers: the fit is then exact)
    """

    matrix: np.ndarray
    translation: np.ndarray
    residual: np.ndarray
    distances: np.ndarray | None = None
    conditioning: float = float("nan")

    def apply(self, coords):
        """Apply each frame's transform to ``coords``, shape (n_frames, n_markers, n_dims)."""
        return _apply(self.matrix, self.translation, coords)


@dataclass(frozen=True)
class IdentityFit:
    """No transform (``method="none"``): the data are taken as head-corrected already.

    residual : ndarray, shape (n_frames,), RMS distance of the reference markers
        from the reference configuration without any transform (zero when they
        sit exactly on it; it shows how well the delivered head correction holds)
    distances, conditioning : as in :class:`RigidFit`
    """

    residual: np.ndarray
    distances: np.ndarray | None = None
    conditioning: float = float("nan")

    def apply(self, coords):
        """``coords`` unchanged (as a float64 copy)."""
        return np.array(coords, dtype=np.float64)


def _check_points(points, reference, weights, minimum, fit_name):
    """Validated (points with a frame axis, reference, normalised weights, single)."""
    points = np.asarray(points, dtype=np.float64)
    single = points.ndim == 2
    if single:
        points = points[None]
    reference = np.asarray(reference, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] not in (2, 3):
        raise ValueError(f"points must have shape (n_frames, n_markers, n_dims) with n_dims 2 or 3, got {points.shape}")
    if reference.shape != points.shape[1:]:
        raise ValueError(f"reference must have shape {points.shape[1:]} to match points, got {reference.shape}")
    n_markers, n_dims = reference.shape
    needed = minimum(n_dims)
    if n_markers < needed:
        raise ValueError(
            f"a{fit_name} fit needs at least {needed} reference markers"
            + (" in 2-D" if n_dims == 2 else "")
            + f", got {n_markers}"
        )
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(reference))):
        raise ValueError("points and reference must be finite (no missing reference markers)")
    if weights is None:
        weights = np.full(n_markers, 1.0 / n_markers)
    else:
        weights = np.asarray(weights, dtype=np.float64)
        if weights.shape != (n_markers,) or not np.all(np.isfinite(weights)) or np.any(weights < 0) or weights.sum() <= 0:
            raise ValueError(f"weights must be {n_markers} non-negative numbers with a positive sum, got {weights}")
        weights = weights / weights.sum()
    return points, reference, weights, single


def _singular_values(centred):
    """Singular values, largest first, of centred configurations (..., n_markers, n_dims)."""
    return np.linalg.svd(centred, compute_uv=False)


def reference_conditioning(reference, *, method="kabsch"):
    """How far a reference configuration is from the degenerate shape of a method, 0..1.

    The measure is a ratio of singular values of the centred configuration
    (n_markers x n_dims), largest first, s_1 >= s_2 >= s_3:

    - rigid and similarity fits in 3-D (``kabsch``, ``weighted``, ``umeyama``,
      ``none``): s_2 / s_1, 0 when the markers are collinear (the rotation
      about their line is then not determined; three non-collinear markers suffice);
    - the same in 2-D: 1 (a rotation in the plane needs only two distinct
      points), 0 when all markers coincide;
    - ``affine``: s_n_dims / s_1, 0 when the markers are coplanar (collinear
      in 2-D): the map off their plane is then not determined.

    Small values mean that marker noise turns into large rotation (or, for
    ``affine``, shear) errors: with a ratio r, the error of the poorly
    determined part grows about as 1 / r.

    Parameters
    ----------
    reference : ndarray, shape (n_markers, n_dims), n_dims 2 or 3
    method : one of :data:`ALIGN_METHODS`
    """
    reference = np.asarray(reference, dtype=np.float64)
    if reference.ndim != 2 or reference.shape[1] not in (2, 3):
        raise ValueError(f"reference must have shape (n_markers, n_dims) with n_dims 2 or 3, got {reference.shape}")
    if method not in ALIGN_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, ALIGN_METHODS))}, got {method!r}")
    n_dims = reference.shape[1]
    singular = np.zeros(n_dims)
    values = _singular_values(reference - reference.mean(axis=0))
    singular[: values.size] = values
    if singular[0] <= 0:
        return 0.0
    needed = n_dims if method == "affine" else n_dims - 1
    return float(singular[needed - 1] / singular[0])


def _finish(points, reference, weights, linear, translation):
    fitted = np.einsum("fij,fmj->fmi", linear, points) + translation[:, None, :]
    distances = np.linalg.norm(fitted - reference, axis=2)
    residual = np.sqrt(distances**2 @ weights)
    return distances, residual


def _procrustes(points, reference, weights, scaling):
    """Kabsch / Umeyama on validated input: (rotation, translation, scale) per frame."""
    n_dims = reference.shape[1]
    point_centre = np.einsum("m,fmi->fi", weights, points)
    reference_centre = weights @ reference
    centred = points - point_centre[:, None, :]
    reference_centred = reference - reference_centre
    cross = np.einsum("m,fmi,mj->fij", weights, centred, reference_centred)
    u, singular, vt = np.linalg.svd(cross)
    # 3-D needs two independent directions, 2-D one.
    degenerate = singular[:, n_dims - 2] <= _DEGENERATE * np.maximum(singular[:, 0], 1e-300)
    if np.any(degenerate):
        frame = int(np.flatnonzero(degenerate)[0])
        shape = "collinear" if n_dims == 3 else "all at one point"
        raise ValueError(f"reference markers are {shape} in frame {frame}: the rotation is not determined")
    sign = np.sign(np.linalg.det(np.einsum("fij,fjk->fik", u, vt)))
    sign[sign == 0] = 1.0
    correction = np.ones((len(sign), n_dims))
    correction[:, -1] = sign
    # R maps centred points onto the centred reference: R = V diag(1, .., 1, s) U^T.
    rotation = np.einsum("fji,fj,fkj->fik", vt, correction, u)
    if scaling:
        variance = np.einsum("m,fmi,fmi->f", weights, centred, centred)
        scale = np.sum(singular * correction, axis=1) / variance
    else:
        scale = np.ones(len(sign))
    translation = reference_centre - scale[:, None] * np.einsum("fij,fj->fi", rotation, point_centre)
    return rotation, translation, scale


def fit_rigid(points, reference, *, weights=None):
    """Least-squares rigid transform of ``points`` onto ``reference``, frame by frame.

    Minimises ``sum_m w_m |R p_m + t - q_m|^2`` over proper rotations R and
    translations t (the Kabsch algorithm: SVD of the weighted cross-covariance,
    with the sign of the smallest singular direction flipped where needed so
    that det R = +1; Kabsch 1976, Acta Cryst. A32:922).  In 2-D, R is a
    rotation in the plane.

    Parameters
    ----------
    points : ndarray, shape (n_frames, n_markers, n_dims) or (n_markers, n_dims), n_dims 2 or 3
    reference : ndarray, shape (n_markers, n_dims)
    weights : ndarray, shape (n_markers,), optional
        Non-negative weights of the markers; equal weights by default.

    Returns
    -------
    RigidFit
        With ``apply(points)`` close to ``reference`` and the weighted RMS residual.

    Raises
    ------
    ValueError
        With fewer than 3 markers (2 in 2-D), missing values, bad weights, or
        markers collinear (coincident in 2-D) in a frame.
    """
    points, reference, weights, single = _check_points(points, reference, weights, lambda d: d, " rigid")
    rotation, translation, _ = _procrustes(points, reference, weights, scaling=False)
    distances, residual = _finish(points, reference, weights, rotation, translation)
    conditioning = reference_conditioning(reference, method="kabsch")
    if single:
        return RigidFit(rotation[0], translation[0], residual[0], distances[0], conditioning)
    return RigidFit(rotation, translation, residual, distances, conditioning)


def fit_similarity(points, reference, *, weights=None):
    """Least-squares similarity transform of ``points`` onto ``reference``, frame by frame.

    Minimises ``sum_m w_m |c R p_m + t - q_m|^2`` over proper rotations R,
    translations t and scales c > 0 (Umeyama 1991, IEEE PAMI 13:376): R as in
    :func:`fit_rigid`, then ``c = trace(D S) / sigma_p^2`` with D the singular
    values of the weighted cross-covariance, S the sign correction and
    ``sigma_p^2 = sum_m w_m |p_m - p_mean|^2`` (weights summing to 1), and
    ``t = q_mean - c R p_mean``.

    Parameters and errors as :func:`fit_rigid`.

    Returns
    -------
    SimilarityFit
    """
    points, reference, weights, single = _check_points(points, reference, weights, lambda d: d, " similarity")
    rotation, translation, scale = _procrustes(points, reference, weights, scaling=True)
    distances, residual = _finish(points, reference, weights, scale[:, None, None] * rotation, translation)
    conditioning = reference_conditioning(reference, method="umeyama")
    if single:
        return SimilarityFit(rotation[0], translation[0], scale[0], residual[0], distances[0], conditioning)
    return SimilarityFit(rotation, translation, scale, residual, distances, conditioning)


def fit_affine(points, reference, *, weights=None):
    """Affine map of ``points`` onto ``reference``, frame by frame: exact from n_dims + 1 markers.

    Minimises ``sum_m w_m |A p_m + t - q_m|^2`` over all matrices A and
    translations t: 12 parameters in 3-D, 6 in 2-D.  With 4 markers (3 in 2-D)
    the map takes the frame's points exactly onto the reference (the
    homogeneous transform of the four points); with more it is the weighted
    least-squares fit.  Solved as ``t = q_mean - A p_mean`` and ``A^T =
    pinv(W^1/2 P) W^1/2 Q`` for the centred configurations P, Q, through the
    SVD of ``W^1/2 P`` (no normal equations).

    Raises
    ------
    ValueError
        With fewer than 4 markers (3 in 2-D), or when the reference or a
        frame's markers are coplanar (collinear in 2-D): the map is then not determined.
    """
    points, reference, weights, single = _check_points(points, reference, weights, lambda d: d + 1, "n affine")
    n_dims = reference.shape[1]
    shape = "coplanar" if n_dims == 3 else "collinear"
    root = np.sqrt(weights)[:, None]
    reference_centre = weights @ reference
    reference_values = _singular_values((reference - reference_centre) * root)
    if reference_values[n_dims - 1] <= _DEGENERATE * max(reference_values[0], 1e-300):
        raise ValueError(f"reference markers are {shape}: the affine map is not determined (use a rigid method)")
    point_centre = np.einsum("m,fmi->fi", weights, points)
    design = (points - point_centre[:, None, :]) * root
    u, singular, vt = np.linalg.svd(design, full_matrices=False)
    degenerate = singular[:, n_dims - 1] <= _DEGENERATE * np.maximum(singular[:, 0], 1e-300)
    if np.any(degenerate):
        frame = int(np.flatnonzero(degenerate)[0])
        raise ValueError(f"reference markers are {shape} in frame {frame}: the affine map is not determined")
    target = (reference - reference_centre) * root
    # A^T = V diag(1/s) U^T Y, per frame.
    transposed = np.einsum("fji,fj,fmj,mk->fik", vt, 1.0 / singular, u, target)
    matrix = np.transpose(transposed, (0, 2, 1))
    translation = reference_centre - np.einsum("fij,fj->fi", matrix, point_centre)
    distances, residual = _finish(points, reference, weights, matrix, translation)
    conditioning = reference_conditioning(reference, method="affine")
    if single:
        return AffineFit(matrix[0], translation[0], residual[0], distances[0], conditioning)
    return AffineFit(matrix, translation, residual, distances, conditioning)


def mean_shape(points, *, iterations=10, tolerance=1e-10, weights=None, scaling=False):
    """Generalised Procrustes mean of ``points``, shape (n_frames, n_markers, n_dims).

    Every frame is fitted onto the current mean (rigidly, or by a similarity
    transform when ``scaling``), the mean of the fitted frames becomes the new
    mean, until it moves less than ``tolerance``.  The mean starts at the first
    frame and is refitted onto it after every step, so its position and
    orientation (and, with ``scaling``, its size) are that frame's.
    """
    points = np.asarray(points, dtype=np.float64)
    fit = fit_similarity if scaling else fit_rigid
    reference = points[0]
    for _ in range(iterations):
        fitted = fit(points, reference, weights=weights).apply(points)
        new = fitted.mean(axis=0)
        # Keep the mean in the first frame's pose so the result does not drift.
        new = fit(new, points[0], weights=weights).apply(new)
        shift = np.max(np.abs(new - reference))
        reference = new
        if shift < tolerance:
            break
    return reference


def _marker_weights(weights, reference_markers):
    if weights is None:
        return None
    if isinstance(weights, dict):
        unknown = sorted(set(weights) - set(reference_markers))
        if unknown:
            raise ValueError(f"weights name markers {unknown} that are not reference markers ({', '.join(reference_markers)})")
        absent = [m for m in reference_markers if m not in weights]
        if absent:
            raise ValueError(f"weights lack the reference markers {absent}")
        return np.array([float(weights[m]) for m in reference_markers])
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape != (len(reference_markers),):
        raise ValueError(
            f"weights must have one value per reference marker ({len(reference_markers)}), got shape {weights.shape}"
        )
    return weights


def align_heads(
    coords,
    markers,
    reference_markers,
    *,
    reference="mean",
    reference_frame=None,
    method="kabsch",
    weights=None,
    warn_ratio=DEFAULT_WARN_RATIO,
):
    """Remove head motion from every frame.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), n_dims 2 or 3
    markers : sequence of str, the names of the markers in ``coords``
    reference_markers : sequence of str, markers that move with the skull: at
        least 3 (2 in 2-D) for the rigid and similarity fits, 4 (3 in 2-D) for
        ``affine``, 1 for ``none``
    reference : the reference configuration of the reference markers:
        ``"mean"``, their generalised Procrustes mean (:func:`mean_shape`;
        with scaling for ``umeyama``; rigid for ``affine``; for ``none`` their
        plain mean over frames, the data being head-corrected already),
        ``"first"``, their position in the first frame, or ``"frame"``, their
        position in frame ``reference_frame``
    reference_frame : int, index into ``coords`` when ``reference="frame"``
    method : ``"kabsch"`` (default), ``"weighted"``, ``"umeyama"``, ``"affine"``
        or ``"none"``; see the module notes
    weights : per-reference-marker weights, a sequence in the order of
        ``reference_markers`` or a dict marker -> weight; required by
        ``"weighted"``, optional for ``"umeyama"``, ``"affine"`` and ``"none"``
        (the weighted residual), refused by ``"kabsch"`` (equal weights)
    warn_ratio : float, warn (``UserWarning``, naming the markers) when
        :func:`reference_conditioning` of the reference configuration is below it

    Returns
    -------
    aligned : ndarray, shape (n_frames, n_markers, n_dims); for ``"none"`` the
        input values unchanged
    fit : RigidFit, SimilarityFit, AffineFit or IdentityFit, with per-frame
        ``residual`` and ``distances`` of the reference markers and the
        reference's ``conditioning``
    target : ndarray, shape (n_reference, n_dims), the reference configuration
    """
    if method not in ALIGN_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, ALIGN_METHODS))}, got {method!r}")
    if reference not in REFERENCES:
        raise ValueError(f"reference must be 'mean', 'first' or 'frame', got {reference!r}")
    coords = np.asarray(coords, dtype=np.float64)
    markers = list(markers)
    reference_markers = list(reference_markers)
    if coords.ndim != 3 or coords.shape[2] not in (2, 3):
        raise ValueError(f"coords must have shape (n_frames, n_markers, n_dims) with n_dims 2 or 3, got {coords.shape}")
    if coords.shape[1] != len(markers):
        raise ValueError(f"{len(markers)} marker names for {coords.shape[1]} markers in coords")
    if coords.shape[0] == 0:
        raise ValueError("coords has no frames")
    missing = [m for m in reference_markers if m not in markers]
    if missing:
        raise ValueError(
            f"reference marker(s) {missing} are not among the kept markers ({', '.join(markers)})"
        )
    n_dims = coords.shape[2]
    distinct = len(set(reference_markers))
    if method in ("kabsch", "weighted", "umeyama") and distinct < n_dims:
        raise ValueError(
            f"a rigid fit needs at least {n_dims} distinct reference markers"
            + (" in 2-D" if n_dims == 2 else "")
            + f", got {reference_markers}"
        )
    if method == "affine" and distinct < n_dims + 1:
        raise ValueError(
            f"an affine fit needs at least {n_dims + 1} distinct reference markers"
            + (" in 2-D" if n_dims == 2 else "")
            + f", got {reference_markers}"
        )
    if method == "none" and distinct < 1:
        raise ValueError("method 'none' needs at least 1 reference marker, for the residual")
    if method == "weighted" and weights is None:
        raise ValueError("method 'weighted' needs weights, one per reference marker")
    if method == "kabsch" and weights is not None:
        raise ValueError("method 'kabsch' weighs the markers equally; for weights use method 'weighted'")
    weights = _marker_weights(weights, reference_markers)
    if reference != "frame" and reference_frame is not None:
        raise ValueError(f"reference_frame is used only with reference='frame', got reference={reference!r}")
    index = [markers.index(m) for m in reference_markers]
    head = coords[:, index, :]
    if not np.all(np.isfinite(head)):
        frame = int(np.flatnonzero(~np.all(np.isfinite(head), axis=(1, 2)))[0])
        raise ValueError(f"reference markers are missing in frame {frame} (clean the data first)")
    if reference == "frame":
        if reference_frame is None or not 0 <= reference_frame < head.shape[0]:
            raise ValueError(f"reference_frame must be a frame index from 0 to {head.shape[0] - 1}, got {reference_frame}")
        target = head[reference_frame]
    elif reference == "first":
        target = head[0]
    elif method == "none":
        target = head.mean(axis=0)
    else:
        target = mean_shape(head, weights=weights, scaling=method == "umeyama")

    conditioning = reference_conditioning(target, method=method)
    if conditioning < warn_ratio:
        if method == "affine":
            shape, which = ("coplanar", "smallest") if n_dims == 3 else ("collinear", "smallest")
            consequence = "the affine map off their plane is poorly determined"
        else:
            shape, which = "collinear", "second"
            consequence = "rotations about their line are poorly determined"
        warnings.warn(
            f"reference markers {', '.join(reference_markers)} are close to {shape}: the ratio of the "
            f"{which} to the largest singular value of their centred configuration is "
            f"{conditioning:.3g} (< {warn_ratio:g}); {consequence}",
            UserWarning,
            stacklevel=2,
        )
    if method in ("kabsch", "weighted"):
        fit = fit_rigid(head, target, weights=weights)
    elif method == "umeyama":
        fit = fit_similarity(head, target, weights=weights)
    elif method == "affine":
        fit = fit_affine(head, target, weights=weights)
    else:
        _, _, normalised, _ = _check_points(head, target, weights, lambda d: 1, "")
        distances = np.linalg.norm(head - target, axis=2)
        fit = IdentityFit(np.sqrt(distances**2 @ normalised), distances, conditioning)
    return fit.apply(coords), fit, target


def deformation(fit):
    """Per-frame departure of a fit from a rigid transform: 0 for rigid fits and ``none``.

    ``|log scale|`` for a :class:`SimilarityFit`; for an :class:`AffineFit`
    the largest ``|log s_i|`` over the singular values s_i of its matrix
    (stretch or shrink in any direction).  0.01 is about 1 %.
    """
    if isinstance(fit, SimilarityFit):
        return np.abs(np.log(np.asarray(fit.scale, dtype=np.float64)))
    if isinstance(fit, AffineFit):
        singular = np.linalg.svd(np.asarray(fit.matrix), compute_uv=False)
        if np.any(singular <= 0):
            return np.full(singular.shape[:-1], np.inf)
        return np.max(np.abs(np.log(singular)), axis=-1)
    return np.zeros(np.shape(fit.residual))


def flag_frames(fit, max_residual, *, reference_markers=None, utterance=None, frame=None, max_deformation=None):
    """Frames whose reference markers fit badly, with the reasons.

    A frame is flagged when its ``residual`` exceeds ``max_residual`` (a marker
    slipped, the skin moved, or a reference marker was mistracked; the marker
    farthest from the reference is named), or, when ``max_deformation`` is
    given, when :func:`deformation` of its transform exceeds it (a similarity
    or affine fit absorbing a change of shape).  With exactly n_dims + 1
    markers an affine fit is exact and its residual always 0: only the
    deformation can show a slip.

    Parameters
    ----------
    fit : a fit from :func:`align_heads` or the fit functions, of several frames
    max_residual : float, in the units of the points (mm)
    reference_markers : names of the fit's markers, for the reasons (default: their indices)
    utterance, frame : ndarray, shape (n_frames,), optional, copied into the table
    max_deformation : float, optional

    Returns
    -------
    DataFrame, one row per frame: [utterance, frame,] residual, worst_marker,
    worst_distance, deformation, flagged, reason ("" when not flagged).
    ``table["flagged"].to_numpy()`` is the boolean mask, ``table[table.flagged]``
    the flagged frames.
    """
    import pandas as pd

    residual = np.atleast_1d(np.asarray(fit.residual, dtype=np.float64))
    n_frames = residual.shape[0]
    if not (np.isfinite(max_residual) and max_residual >= 0):
        raise ValueError(f"max_residual must be a non-negative number, got {max_residual!r}")
    if max_deformation is not None and not (np.isfinite(max_deformation) and max_deformation >= 0):
        raise ValueError(f"max_deformation must be a non-negative number, got {max_deformation!r}")
    distances = fit.distances
    if distances is None:
        distances = np.full((n_frames, 1), np.nan)
    distances = np.asarray(distances, dtype=np.float64).reshape(n_frames, -1)
    names = list(reference_markers) if reference_markers is not None else [str(i) for i in range(distances.shape[1])]
    if len(names) != distances.shape[1]:
        raise ValueError(f"reference_markers names {len(names)} markers, the fit has {distances.shape[1]}")
    columns = {}
    for name, values in (("utterance", utterance), ("frame", frame)):
        if values is not None:
            values = np.asarray(values)
            if values.shape != (n_frames,):
                raise ValueError(f"{name} must have shape ({n_frames},), one value per frame, got {values.shape}")
            columns[name] = values
    worst = np.argmax(np.nan_to_num(distances, nan=-np.inf), axis=1)
    worst_distance = distances[np.arange(n_frames), worst]
    departure = np.atleast_1d(deformation(fit)).astype(np.float64)
    reasons = []
    for f in range(n_frames):
        why = []
        if residual[f] > max_residual:
            why.append(
                f"residual {residual[f]:.3g} > {max_residual:g}; farthest marker {names[worst[f]]} "
                f"({worst_distance[f]:.3g})"
            )
        if max_deformation is not None and departure[f] > max_deformation:
            why.append(f"deformation {departure[f]:.3g} > {max_deformation:g}")
        reasons.append("; ".join(why))
    reasons = np.array(reasons, dtype=object)
    columns.update(
        residual=residual,
        worst_marker=np.array([names[i] for i in worst], dtype=object),
        worst_distance=worst_distance,
        deformation=departure,
        flagged=reasons != "",
        reason=reasons,
    )
    return pd.DataFrame(columns)
