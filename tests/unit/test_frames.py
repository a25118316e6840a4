"""The frames file contract (gnome.frames.Frames): the bytes it writes, what it reads back, what it refuses."""

import hashlib
import zipfile
from dataclasses import replace

import numpy as np
import pytest

from gnome.frames import Frames, FramesError

# sha256 of the files the workflow's cleaning and alignment wrote for these frames before
# Frames existed (numpy.savez, entries in a fixed order): the study's frames files keep their bytes.
CLEANED_SHA256 = "371a8f00f7d11aa3b5e20da1b76201de97532aadae89efb018b25c48186ee3aa"
ALIGNED_SHA256 = "adcc0cd0bb80b66ed7cefc9d6e1a38d9f563ad0a5e071dc301509c4a7ea6b66b"


def cleaned():
    coords = np.arange(2 * 3 * 3, dtype=np.float64).reshape(2, 3, 3) / 8
    coords[1, 2] = np.nan
    return Frames(
        coords=coords, markers=["RTMP", "1e3", "NSR"], utterance=["0021", "a"], frame=[0, 0],
        rate_hz=250.0, recording_axes=["+y", "+x", "+z"],
    )


def aligned():
    frames = cleaned()
    return frames.aligned(
        frames.coords, method="weighted", reference_markers=["RTMP", "NSR"],
        reference_shape=frames.coords[0, [0, 2]], weights={"RTMP": 2, "NSR": 1}, residual_mm=np.array([0.25, 0.5]),
    )


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_the_cleaned_and_aligned_files_keep_their_bytes(tmp_path):
    cleaned().save(tmp_path / "clean.npz")
    aligned().save(tmp_path / "aligned.npz")
    assert digest(tmp_path / "clean.npz") == CLEANED_SHA256
    assert digest(tmp_path / "aligned.npz") == ALIGNED_SHA256
    # Read back and written again: the same bytes.
    Frames.load(tmp_path / "aligned.npz").save(tmp_path / "again.npz")
    assert (tmp_path / "again.npz").read_bytes() == (tmp_path / "aligned.npz").read_bytes()


def test_what_is_read_back_is_what_was_written(tmp_path):
    aligned().save(tmp_path / "aligned.npz")
    frames = Frames.load(tmp_path / "aligned.npz")
    assert frames.source == str(tmp_path / "aligned.npz")
    assert frames.markers.tolist() == ["RTMP", "1e3", "NSR"] and frames.markers.dtype.kind == "U"
    assert frames.utterance.tolist() == ["0021", "a"] and frames.frame.dtype == np.int64
    np.testing.assert_array_equal(frames.coords, cleaned().coords)
    assert frames.rate_hz == 250.0 and frames.n_frames == 2 and frames.n_dims == 3
    assert frames.alignment_method == "weighted"
    assert frames.reference_markers.tolist() == ["RTMP", "NSR"]
    # Whole-number weights stay whole numbers (the model file writes them as given).
    assert frames.reference_weights.tolist() == [2, 1] and frames.reference_weights.dtype.kind == "i"
    np.testing.assert_array_equal(frames.reference_residual_mm, [0.25, 0.5])
    # The aligned file does not carry the recording axes over.
    assert frames.recording_axes is None


def test_parts_a_file_lacks_are_none(tmp_path):
    bare = Frames(coords=np.zeros((3, 1, 2)), markers=["TT"], utterance=["u"] * 3, frame=np.arange(3))
    bare.save(tmp_path / "bare.npz")
    with zipfile.ZipFile(tmp_path / "bare.npz") as archive:
        assert archive.namelist() == ["coords.npy", "markers.npy", "utterance.npy", "frame.npy"]
    frames = Frames.load(tmp_path / "bare.npz")
    assert frames.rate_hz is None and frames.recording_axes is None
    assert frames.alignment_method is None and frames.reference_markers is None
    assert frames.reference_shape is None and frames.reference_weights is None
    assert frames.reference_residual_mm is None


def test_a_reference_marker_without_a_weight_gets_nan():
    frames = cleaned()
    result = frames.aligned(
        frames.coords, method="kabsch", reference_markers=["RTMP", "NSR"], reference_shape=frames.coords[0, [0, 2]],
        weights={"NSR": 0.5}, residual_mm=np.zeros(2),
    )
    assert np.isnan(result.reference_weights[0]) and result.reference_weights[1] == 0.5


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(markers=["A", "B"]), r"frames: coords of shape \(2, 3, 3\) do not match 2 markers"),
        (dict(utterance=["a"]), r"frames: utterance must have shape \(2,\), got \(1,\)"),
        (dict(frame=[0.5, 1.0]), r"frames: frame must be whole numbers, got float64"),
        (dict(markers=[1, 2, 3]), r"frames: markers must be strings, got int64"),
        (dict(rate_hz=0.0), r"frames: rate_hz must be a positive number of frames per second, got 0.0"),
        (dict(rate_hz=float("nan")), r"rate_hz must be a positive number of frames per second, got nan"),
        (dict(reference_weights=None), r"has reference_residual_mm, .*alignment_method but not reference_weights; the alignment parts come"),
        (dict(reference_shape=np.zeros((3, 3))), r"reference_shape must have shape \(2, 3\), got \(3, 3\)"),
        (dict(reference_weights=[1.0]), r"1 reference_weights for 2 reference_markers"),
        (dict(reference_residual_mm=[1.0]), r"reference_residual_mm must have shape \(2,\), got \(1,\)"),
    ],
)
def test_frames_that_break_the_contract_are_refused(change, message):
    with pytest.raises(FramesError, match=message):
        replace(aligned(), **change)


def test_files_that_are_not_frames_files_are_refused(tmp_path):
    with pytest.raises(FramesError, match=r"missing.npz: no such frames file"):
        Frames.load(tmp_path / "missing.npz")
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(FramesError, match=r"text.npz: not a readable frames file"):
        Frames.load(tmp_path / "text.npz")
    np.savez(tmp_path / "short.npz", coords=np.zeros((1, 1, 3)), markers=np.array(["A"]))
    with pytest.raises(FramesError, match=r"short.npz: frames file lacks the arrays \['utterance', 'frame'\]"):
        Frames.load(tmp_path / "short.npz")
    np.savez(tmp_path / "other.npz", coords=np.zeros((1, 1, 3)), markers=np.array(["A"]), scores=np.zeros(1))
    with pytest.raises(FramesError, match=r"other.npz: not a frames file: unknown arrays \['scores'\]"):
        Frames.load(tmp_path / "other.npz")
    # Arrays of objects would need pickle, which the reader never runs.
    np.savez(tmp_path / "pickled.npz", coords=np.zeros((1, 1, 3)), markers=np.array(["A"], dtype=object),
             utterance=np.array(["u"]), frame=np.array([0]))
    with pytest.raises(FramesError, match=r"pickled.npz: not a readable frames file \(Object arrays cannot be loaded"):
        Frames.load(tmp_path / "pickled.npz")
    aligned().save(tmp_path / "whole.npz")
    whole = (tmp_path / "whole.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(whole[: len(whole) // 2])
    with pytest.raises(FramesError, match=r"cut.npz: not a readable frames file"):
        Frames.load(tmp_path / "cut.npz")


def test_a_file_whose_alignment_is_incomplete_names_the_file(tmp_path):
    np.savez(
        tmp_path / "partial.npz", coords=np.zeros((2, 1, 3)), markers=np.array(["A"]), utterance=np.array(["u", "u"]),
        frame=np.arange(2), alignment_method=np.asarray("kabsch"),
    )
    with pytest.raises(FramesError, match=r"frames file '.*partial.npz': has alignment_method but not reference_residual"):
        Frames.load(tmp_path / "partial.npz")


def test_save_is_atomic_and_leaves_no_temporary(tmp_path):
    cleaned().save(tmp_path / "clean.npz")
    assert [path.name for path in tmp_path.iterdir()] == ["clean.npz"]
