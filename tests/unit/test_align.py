import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples
from scipy.spatial.transform import Rotation

from gnome.align import (
    align_heads,
    fit_affine,
    fit_rigid,
    fit_similarity,
    flag_frames,
    mean_shape,
    reference_conditioning,
)

HEAD = np.array([[-70.0, -60.0, 0.0], [70.0, -60.0, 0.0], [0.0, -10.0, 40.0], [0.0, 0.0, 0.0]])


def test_kabsch_recovers_a_known_rotation_and_translation_under_noise():
    rng = np.random.default_rng(1)
    n_frames, noise = 200, 0.15
    rotations = Rotation.random(n_frames, random_state=2)
    translations = rng.normal(scale=20, size=(n_frames, 3))
    moved = np.einsum("fij,mj->fmi", rotations.as_matrix(), HEAD) + translations[:, None, :]
    moved += rng.normal(scale=noise, size=moved.shape)
    fit = fit_rigid(moved, HEAD)
    # The fit maps moved onto HEAD: its rotation is the inverse of the true one.
    recovered = Rotation.from_matrix(fit.rotation) * rotations
    angle_error = np.degrees(recovered.magnitude())
    # The rotation error about each axis has a standard error of about
    # noise / sqrt(sum of squared marker distances from the centroid); the
    # largest of 200 frames' 3-axis errors stays within 4 sqrt(3) of that.
    lever = np.sqrt(np.sum((HEAD - HEAD.mean(0)) ** 2))
    assert angle_error.max() < np.degrees(4 * np.sqrt(3) * noise / lever)
    assert np.median(angle_error) > np.degrees(0.2 * noise / lever)
    back = fit.apply(moved)
    # RMS marker distance left after fitting 6 parameters to 4 x 3 coordinates:
    # about noise * sqrt(3 * (12 - 6) / 12).
    assert np.median(fit.residual) == pytest.approx(noise * np.sqrt(3 * 6 / 12), rel=0.15)
    assert np.abs(back - HEAD).max() < 6 * noise
    assert np.allclose(np.linalg.det(fit.rotation), 1.0)


@settings(max_examples=examples(50), deadline=None)
@given(
    angles=st.tuples(*[st.floats(-180, 180)] * 3),
    shift=st.tuples(*[st.floats(-500, 500)] * 3),
)
def test_exact_rigid_motion_is_undone(angles, shift):
    rotation = Rotation.from_euler("xyz", angles, degrees=True)
    moved = rotation.apply(HEAD) + np.array(shift)
    fit = fit_rigid(moved, HEAD)
    np.testing.assert_allclose(fit.apply(moved), HEAD, atol=1e-8)
    assert fit.residual < 1e-8
    assert np.linalg.det(fit.rotation) == pytest.approx(1.0)


def test_a_reflection_is_never_returned():
    mirrored = HEAD * np.array([-1, 1, 1])
    fit = fit_rigid(mirrored, HEAD)
    assert np.linalg.det(fit.rotation) == pytest.approx(1.0)
    assert fit.residual > 1.0


def test_weights_favour_the_trusted_markers():
    moved = HEAD.copy()
    moved[2] += [0.0, 0.0, 5.0]  # a brow raise moves the forehead marker
    equal = fit_rigid(moved, HEAD)
    weighted = fit_rigid(moved, HEAD, weights=[1, 1, 1e-6, 1])
    others = [0, 1, 3]
    assert np.abs(weighted.apply(moved)[others] - HEAD[others]).max() < 0.01
    assert np.abs(equal.apply(moved)[others] - HEAD[others]).max() > 0.5


def test_align_heads_removes_head_motion_and_keeps_face_motion():
    rng = np.random.default_rng(3)
    n_frames = 50
    face = np.vstack([HEAD, [[0.0, 10.0, -80.0]]])  # a chin marker below the head markers
    chin_drop = np.linspace(0, 10, n_frames)
    rotations = Rotation.from_euler("xyz", rng.normal(scale=3, size=(n_frames, 3)), degrees=True)
    coords = np.empty((n_frames, 5, 3))
    for f in range(n_frames):
        shape = face.copy()
        shape[4, 2] -= chin_drop[f]
        coords[f] = rotations[f].apply(shape) + rng.normal(scale=5, size=3)
    markers = ["RTMP", "LTMP", "FHC", "NSR", "CHN"]
    aligned, fit, target = align_heads(coords, markers, ["RTMP", "LTMP", "FHC", "NSR"], reference="frame", reference_frame=0)
    # The reference is frame 0, so the aligned face is in frame 0's head pose.
    chin = aligned[:, 4, :] - aligned[0, 4, :]
    expected = -chin_drop[:, None] * rotations[0].apply([0.0, 0.0, 1.0])
    np.testing.assert_allclose(chin, expected, atol=1e-9)
    mean = mean_shape(coords[:, :4])
    np.testing.assert_allclose(np.linalg.norm(mean[0] - mean[1]), 140.0, atol=1e-9)


def test_alignment_errors_name_the_problem():
    coords = np.zeros((3, 4, 3)) + HEAD
    with pytest.raises(ValueError, match=r"reference marker\(s\) \['NSR'\] are not among the kept markers"):
        align_heads(coords, ["A", "B", "C", "D"], ["A", "B", "NSR"])
    with pytest.raises(ValueError, match="at least 3 reference markers"):
        fit_rigid(HEAD[:2], HEAD[:2])
    with pytest.raises(ValueError, match="collinear"):
        line = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
        fit_rigid(line, line)


# ------------------------------------------------------------ similarity (Umeyama)


def test_umeyama_recovers_a_known_scale_rotation_and_translation_under_noise():
    rng = np.random.default_rng(4)
    n_frames, noise, true_scale = 200, 0.15, 1.04
    rotations = Rotation.random(n_frames, random_state=5)
    translations = rng.normal(scale=20, size=(n_frames, 3))
    moved = true_scale * np.einsum("fij,mj->fmi", rotations.as_matrix(), HEAD) + translations[:, None, :]
    moved += rng.normal(scale=noise, size=moved.shape)
    fit = fit_similarity(moved, HEAD)
    # The fit maps moved onto HEAD: scale 1 / true_scale.  The scale is the
    # radial stretch of the configuration: its standard error is about
    # noise / (true_scale * lever), lever the root sum of squared marker
    # distances from the centroid; the largest of 200 frames stays within 4 of them.
    lever = np.sqrt(np.sum((HEAD - HEAD.mean(0)) ** 2))
    scale_error = np.abs(fit.scale * true_scale - 1)
    assert scale_error.max() < 4 * noise / (true_scale * lever)
    assert np.median(scale_error) > 0.1 * noise / lever
    recovered = Rotation.from_matrix(fit.rotation) * rotations
    assert np.degrees(recovered.magnitude()).max() < np.degrees(4 * np.sqrt(3) * noise / (true_scale * lever))
    # 7 parameters fitted to 12 coordinates; the noise is shrunk by the scale 1 / true_scale.
    expected = noise / true_scale * np.sqrt(3 * (12 - 7) / 12)
    assert np.median(fit.residual) == pytest.approx(expected, rel=0.15)
    # A rigid fit of the same frames leaves the 4 % size change in its residual.
    assert np.median(fit_rigid(moved, HEAD).residual) > 5 * np.median(fit.residual)


@settings(max_examples=examples(50), deadline=None)
@given(
    angles=st.tuples(*[st.floats(-180, 180)] * 3),
    shift=st.tuples(*[st.floats(-500, 500)] * 3),
    scale=st.floats(0.5, 2.0),
)
def test_exact_similarity_is_undone(angles, shift, scale):
    moved = scale * Rotation.from_euler("xyz", angles, degrees=True).apply(HEAD) + np.array(shift)
    fit = fit_similarity(moved, HEAD)
    np.testing.assert_allclose(fit.apply(moved), HEAD, atol=1e-8)
    assert fit.scale == pytest.approx(1 / scale, rel=1e-10)
    assert fit.residual < 1e-8
    assert np.linalg.det(fit.rotation) == pytest.approx(1.0)


# ------------------------------------------------------------------------ affine


def random_affine(rng, n_dims=3):
    """A well-conditioned affine map (singular values 0.8 to 1.25)."""
    u, _ = np.linalg.qr(rng.normal(size=(n_dims, n_dims)))
    v, _ = np.linalg.qr(rng.normal(size=(n_dims, n_dims)))
    return u @ np.diag(rng.uniform(0.8, 1.25, size=n_dims)) @ v.T, rng.normal(scale=50, size=n_dims)


@settings(max_examples=examples(50), deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_affine_is_exact_on_four_markers_and_carries_the_others(seed):
    rng = np.random.default_rng(seed)
    matrix, shift = random_affine(rng)
    face = np.vstack([HEAD, [[0.0, 10.0, -80.0], [30.0, 5.0, -60.0]]])
    moved = face @ matrix.T + shift
    fit = fit_affine(moved[:4], HEAD)
    np.testing.assert_allclose(fit.apply(moved[:4]), HEAD, atol=1e-8)
    assert fit.residual < 1e-8
    # The inverse map takes every marker back, not only the reference markers.
    np.testing.assert_allclose(fit.apply(moved), face, atol=1e-7)
    np.testing.assert_allclose(fit.matrix, np.linalg.inv(matrix), atol=1e-9)


def test_affine_from_more_markers_is_the_least_squares_fit():
    rng = np.random.default_rng(6)
    reference = rng.normal(scale=50, size=(7, 3))
    matrix, shift = random_affine(rng)
    points = reference @ matrix.T + shift + rng.normal(scale=0.5, size=(7, 3))
    fit = fit_affine(points, reference)
    # Independent solution: least squares in homogeneous coordinates.
    homogeneous = np.hstack([points, np.ones((7, 1))])
    solution, *_ = np.linalg.lstsq(homogeneous, reference, rcond=None)
    np.testing.assert_allclose(fit.matrix, solution[:3].T, atol=1e-10)
    np.testing.assert_allclose(fit.translation, solution[3], atol=1e-8)
    np.testing.assert_allclose(fit.residual, np.sqrt(np.mean(np.sum((homogeneous @ solution - reference) ** 2, axis=1))))
    assert fit.residual > 0.1


def test_affine_refuses_coplanar_references_and_too_few_markers():
    flat = HEAD.copy()
    flat[:, 2] = 0.0
    with pytest.raises(ValueError, match="reference markers are coplanar: the affine map is not determined"):
        fit_affine(flat, flat)
    with pytest.raises(ValueError, match="an affine fit needs at least 4 reference markers, got 3"):
        fit_affine(HEAD[:3], HEAD[:3])
    with pytest.raises(ValueError, match=r"an affine fit needs at least 4 distinct reference markers, got \['A', 'B', 'C'\]"):
        align_heads(np.zeros((2, 4, 3)) + HEAD, list("ABCD"), list("ABC"), method="affine")
    with pytest.raises(ValueError, match="reference markers are coplanar in frame 1"):
        frames = np.stack([HEAD, flat])
        fit_affine(frames, HEAD)


# -------------------------------------------------------------- the other methods


def test_weighted_alignment_equals_the_weighted_rigid_fit():
    moved = np.stack([HEAD, HEAD + [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 5.0], [0.0, 0.0, 0.0]]])
    markers = ["RTMP", "LTMP", "FHC", "NSR"]
    weights = {"RTMP": 1.0, "LTMP": 1.0, "FHC": 1e-6, "NSR": 1.0}
    aligned, fit, _ = align_heads(moved, markers, markers, reference="first", method="weighted", weights=weights)
    expected = fit_rigid(moved, HEAD, weights=[1.0, 1.0, 1e-6, 1.0])
    np.testing.assert_allclose(fit.rotation, expected.rotation, atol=1e-12)
    np.testing.assert_allclose(aligned, expected.apply(moved), atol=1e-12)
    # The trusted markers stay put; the brow raise stays in the data.
    np.testing.assert_allclose(aligned[1, [0, 1, 3]], HEAD[[0, 1, 3]], atol=1e-4)
    assert aligned[1, 2, 2] - HEAD[2, 2] == pytest.approx(5.0, abs=1e-4)
    with pytest.raises(ValueError, match="method 'weighted' needs weights, one per reference marker"):
        align_heads(moved, markers, markers, method="weighted")
    with pytest.raises(ValueError, match="method 'kabsch' weighs the markers equally; for weights use method 'weighted'"):
        align_heads(moved, markers, markers, weights=[1, 1, 1, 1])
    with pytest.raises(ValueError, match=r"weights lack the reference markers \['NSR'\]"):
        align_heads(moved, markers, markers, method="weighted", weights={"RTMP": 1, "LTMP": 1, "FHC": 1})
    with pytest.raises(ValueError, match=r"weights must have one value per reference marker \(4\), got shape \(3,\)"):
        align_heads(moved, markers, markers, method="weighted", weights=[1, 1, 1])


def test_none_returns_the_data_unchanged_with_the_distance_from_the_reference():
    rng = np.random.default_rng(7)
    coords = np.vstack([HEAD, [[0.0, 10.0, -80.0]]]) + rng.normal(scale=0.2, size=(30, 5, 3))
    markers = ["RTMP", "LTMP", "FHC", "NSR", "CHN"]
    aligned, fit, target = align_heads(coords, markers, markers[:4], method="none")
    np.testing.assert_array_equal(aligned, coords)
    assert aligned is not coords
    np.testing.assert_allclose(target, coords[:, :4].mean(axis=0))
    expected = np.sqrt(np.mean(np.sum((coords[:, :4] - target) ** 2, axis=2), axis=1))
    np.testing.assert_allclose(fit.residual, expected)
    # Exactly head-corrected data: residual zero.
    still = np.zeros((5, 5, 3)) + coords[0]
    _, still_fit, _ = align_heads(still, markers, markers[:4], method="none", reference="first")
    np.testing.assert_array_equal(still_fit.residual, 0.0)


def test_umeyama_alignment_with_a_similarity_mean_keeps_the_first_frames_size():
    rng = np.random.default_rng(8)
    scales = np.linspace(0.95, 1.05, 20)
    rotations = Rotation.random(20, random_state=9).as_matrix()
    coords = scales[:, None, None] * np.einsum("fij,mj->fmi", rotations, HEAD) + rng.normal(scale=10, size=(20, 1, 3))
    aligned, fit, target = align_heads(coords, list("ABCD"), list("ABCD"), method="umeyama")
    # Every frame is the same shape: the mean is frame 0 itself, up to rounding.
    np.testing.assert_allclose(target, coords[0], atol=1e-8)
    np.testing.assert_allclose(fit.scale, scales[0] / scales, rtol=1e-9)
    assert fit.residual.max() < 1e-8
    np.testing.assert_allclose(mean_shape(coords, scaling=True), coords[0], atol=1e-8)
    first = align_heads(coords, list("ABCD"), list("ABCD"), method="umeyama", reference="first")
    np.testing.assert_allclose(first[0], aligned, atol=1e-8)


def test_first_frame_reference_equals_frame_zero():
    rng = np.random.default_rng(10)
    coords = HEAD + rng.normal(scale=1.0, size=(10, 4, 3))
    first = align_heads(coords, list("ABCD"), list("ABCD"), reference="first")
    frame = align_heads(coords, list("ABCD"), list("ABCD"), reference="frame", reference_frame=0)
    np.testing.assert_array_equal(first[0], frame[0])
    with pytest.raises(ValueError, match="reference_frame is used only with reference='frame', got reference='first'"):
        align_heads(coords, list("ABCD"), list("ABCD"), reference="first", reference_frame=3)
    with pytest.raises(ValueError, match="reference must be 'mean', 'first' or 'frame', got 'median'"):
        align_heads(coords, list("ABCD"), list("ABCD"), reference="median")
    with pytest.raises(ValueError, match=r"method must be one of 'kabsch', 'weighted', 'umeyama', 'affine', 'none', got 'icp'"):
        align_heads(coords, list("ABCD"), list("ABCD"), method="icp")
    gappy = coords.copy()
    gappy[4, 2] = np.nan
    with pytest.raises(ValueError, match=r"reference markers are missing in frame 4 \(clean the data first\)"):
        align_heads(gappy, list("ABCD"), list("ABCD"))


# ------------------------------------------------------------------------- 2-D


@settings(max_examples=examples(50), deadline=None)
@given(angle=st.floats(-180, 180), shift=st.tuples(st.floats(-500, 500), st.floats(-500, 500)))
def test_2d_kabsch_undoes_a_planar_rotation(angle, shift):
    reference = HEAD[:, 1:]  # the midsagittal (y, z) plane
    theta = np.radians(angle)
    rotation = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    moved = reference @ rotation.T + np.array(shift)
    fit = fit_rigid(moved, reference)
    np.testing.assert_allclose(fit.rotation, rotation.T, atol=1e-9)
    np.testing.assert_allclose(fit.apply(moved), reference, atol=1e-8)
    assert np.linalg.det(fit.rotation) == pytest.approx(1.0)


def test_2d_alignment_recovers_a_known_planar_rotation_under_noise_from_two_markers():
    rng = np.random.default_rng(11)
    n_frames, noise = 300, 0.1
    reference = np.array([[0.0, 0.0], [-80.0, -20.0]])  # upper incisor and nose bridge sensors
    tongue = np.array([[-40.0, -30.0]])
    theta = np.radians(rng.normal(scale=5, size=n_frames))
    rotations = np.stack([np.stack([np.cos(theta), -np.sin(theta)], -1), np.stack([np.sin(theta), np.cos(theta)], -1)], -2)
    shape = np.vstack([reference, tongue])
    coords = np.einsum("fij,mj->fmi", rotations, shape) + rng.normal(scale=3, size=(n_frames, 1, 2))
    coords += rng.normal(scale=noise, size=coords.shape)
    _, fit, _ = align_heads(coords, ["UI", "NB", "TT"], ["UI", "NB"], reference="first")
    angle = np.arctan2(fit.rotation[:, 1, 0], fit.rotation[:, 0, 0])
    # The fit undoes each frame's rotation relative to frame 0.  The sensors' line
    # turns by the noise across it over their distance: a standard error of
    # noise * sqrt(2) / distance per frame, 2 * noise / distance relative to the
    # (noisy) frame 0; the largest of 300 frames stays within 4 of them.
    standard_error = 2 * noise / np.linalg.norm(reference[1] - reference[0])
    error = np.abs(angle + theta - theta[0])
    assert error.max() < 4 * standard_error
    assert np.median(error) > 0.2 * standard_error
    assert fit.conditioning == 1.0
    with pytest.raises(ValueError, match=r"a rigid fit needs at least 2 distinct reference markers in 2-D, got \['UI'\]"):
        align_heads(coords, ["UI", "NB", "TT"], ["UI"])
    with pytest.raises(ValueError, match="reference markers are all at one point in frame 0"):
        fit_rigid(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"an affine fit needs at least 3 reference markers in 2-D, got 2"):
        fit_affine(reference, reference)
    # 2-D affine and similarity fits run on three markers.
    assert align_heads(coords, ["UI", "NB", "TT"], ["UI", "NB", "TT"], method="affine")[1].residual.max() < 1e-9
    assert align_heads(coords, ["UI", "NB", "TT"], ["UI", "NB"], method="umeyama")[1].scale.shape == (n_frames,)


# ------------------------------------------------------------------ diagnostics


def test_marker_slips_are_flagged_with_the_slipped_marker_named():
    rng = np.random.default_rng(12)
    n_frames, noise = 100, 0.15
    rotations = Rotation.from_euler("xyz", rng.normal(scale=3, size=(n_frames, 3)), degrees=True)
    coords = np.einsum("fij,mj->fmi", rotations.as_matrix(), HEAD) + rng.normal(scale=5, size=(n_frames, 1, 3))
    coords += rng.normal(scale=noise, size=coords.shape)
    slipped = [20, 21, 22, 70]
    coords[20:23, 2] += [0.0, 0.0, 3.0]  # the forehead marker slides up for three frames
    coords[70, 0] += [2.5, 0.0, 2.5]  # a temple marker jumps in one frame
    markers = ["RTMP", "LTMP", "FHC", "NSR"]
    _, fit, _ = align_heads(coords, markers, markers, reference="mean")
    table = flag_frames(fit, 0.5, reference_markers=markers, frame=np.arange(n_frames))
    assert table.index[table["flagged"]].tolist() == slipped
    assert table.loc[slipped, "worst_marker"].tolist() == ["FHC", "FHC", "FHC", "RTMP"]
    assert table.loc[20, "reason"].startswith("residual ")
    assert "farthest marker FHC" in table.loc[20, "reason"]
    assert (table.loc[~table["flagged"], "reason"] == "").all()
    # The residual of good frames is the noise level (6 of 12 coordinates fitted).
    assert table.loc[~table["flagged"], "residual"].median() == pytest.approx(noise * np.sqrt(1.5), rel=0.2)
    # An exact affine fit absorbs the slip: only the deformation shows it.
    _, affine, _ = align_heads(coords, markers, markers, reference="mean", method="affine")
    assert affine.residual.max() < 1e-9
    # Noise stretches the thinnest direction of HEAD (singular value 29 mm) by
    # about noise * sqrt(2) / 29 mm = 0.7 %; 2.5 % is 3.4 of those.
    flags = flag_frames(affine, 0.5, max_deformation=0.025)
    assert flags.index[flags["flagged"]].tolist() == slipped
    assert flags.loc[20, "reason"].startswith("deformation ")
    with pytest.raises(ValueError, match="max_residual must be a non-negative number, got -1"):
        flag_frames(fit, -1)
    with pytest.raises(ValueError, match=r"frame must have shape \(100,\), one value per frame, got \(3,\)"):
        flag_frames(fit, 0.5, frame=np.arange(3))


def test_nearly_collinear_reference_markers_warn_and_report_their_conditioning():
    line = np.array([[-70.0, 0.0, 0.0], [0.0, 0.0, 0.0], [70.0, 0.0, 0.0], [0.0, 4.0, 0.0]])
    coords = np.zeros((5, 4, 3)) + line
    # Centred singular values: 98.99 along x and 3.46 along y, ratio 0.035.
    expected = reference_conditioning(line)
    assert expected == pytest.approx(np.sqrt(12) / np.sqrt(9800), rel=1e-9)
    with pytest.warns(UserWarning, match=r"reference markers A, B, C, D are close to collinear: .* is 0.035 \(< 0.1\)"):
        _, fit, _ = align_heads(coords, list("ABCD"), list("ABCD"))
    assert fit.conditioning == pytest.approx(expected)
    thin = np.vstack([HEAD[:3], [[0.0, -20.0, 3.0]]])
    thin[:, 2] *= 0.05
    with pytest.warns(UserWarning, match=r"reference markers A, B, C, D are close to coplanar"):
        align_heads(np.zeros((3, 4, 3)) + thin, list("ABCD"), list("ABCD"), method="affine")
    # The study's head markers are far from collinear: no warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        align_heads(np.zeros((3, 4, 3)) + HEAD, list("ABCD"), list("ABCD"))
    assert reference_conditioning(HEAD[:, 1:]) == 1.0  # 2-D rigid: two distinct points suffice
    assert reference_conditioning(np.zeros((3, 3))) == 0.0
