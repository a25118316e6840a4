"""Tests of gnome.synth: the simulated speakers.

Most tests describe the easy speaker (the articulatory model plus white noise), asked for by
name so that they hold whichever speaker the config's default is; the calibrated speaker's
tests are at the end, its calibration in test_calibration.py.
"""

from __future__ import annotations

import itertools
import re

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from gnome import synth
from gnome.io import read_c3d
from gnome.synth import (
    ARTICULATORS,
    BAD_MARKERS,
    CONDYLE_AXIS_POINT,
    FACE_ORIGIN_MM,
    HEAD_POSE_COLUMNS,
    MARKERS,
    NEUTRAL_FACE,
    REFERENCE_MARKERS,
    REST_POSE,
    articulate,
    articulator_variance,
    simulate_corpus,
    utterance_ids,
    write_corpus,
)

NOISE_MM = 0.15
GOOD_MARKERS = [label for label in MARKERS if label not in BAD_MARKERS]
SMALL = dict(
    speaker="easy",
    vowels=("a", "u"),
    consonants=("p", "sh", "t"),
    reliable_vowels=("a", "u"),
    reliable_consonants=("p", "sh"),
)


@pytest.fixture(scope="module")
def corpus():
    return simulate_corpus(speaker="easy")


def gap_runs(missing: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of each run of True in a 1-D bool array."""
    padded = np.concatenate([[False], missing, [False]]).astype(int)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def to_face_frame(coords: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Undo the head pose: coords (n_frames, n_markers, 3) lab -> face frame."""
    rotation = Rotation.from_euler("xyz", pose[:, :3], degrees=True).as_matrix()
    shifted = coords - (np.array(FACE_ORIGIN_MM) + pose[:, 3:])[:, None, :]
    return np.einsum("fji,fmj->fmi", rotation, shifted)  # R^T (p - T)


# ------------------------------------------------------------------ corpus layout


def test_markers_and_corpus_layout(corpus):
    assert MARKERS == (
        "RTMP", "LTMP", "FHC", "NSR", "RFH", "LFH", "NTIP", "RNOS", "LNOS",
        "RCHK", "LCHK", "RCHL", "LCHL", "ULC", "ULR", "ULL", "LLC", "LLR", "LLL",
        "RMC", "LMC", "CHN", "RCHN", "LCHN", "RJAW", "LJAW", "RJWA", "LJWA", "SUB1", "SUB2",
    )  # fmt: skip
    assert REFERENCE_MARKERS == ("RTMP", "LTMP", "FHC", "NSR")
    assert list(corpus.recordings) == utterance_ids(synth.VOWELS, synth.CONSONANTS)
    assert len(corpus.recordings) == 100
    assert utterance_ids(["a", "i"], ["p", "sh"]) == ["a-p-a", "a-sh-a", "i-p-i", "i-sh-i"]
    reliable = {f"{v}-{c}-{v}" for v in synth.RELIABLE_VOWELS for c in synth.RELIABLE_CONSONANTS}
    assert corpus.reliable == tuple(u for u in corpus.recordings if u in reliable)
    assert len(corpus.reliable) == 27
    for recording in corpus.recordings.values():
        assert recording.markers == list(MARKERS)
        assert recording.rate_hz == 100.0
        assert recording.coords.shape[1:] == (30, 3)
    assert list(corpus.truth.columns) == ["utterance", "frame", *ARTICULATORS, *HEAD_POSE_COLUMNS]
    for utterance, frames in corpus.truth.groupby("utterance", sort=False):
        assert frames["frame"].tolist() == list(range(corpus.recordings[utterance].n_frames))


def test_frame_counts(corpus):
    lengths = {utterance: recording.n_frames for utterance, recording in corpus.recordings.items()}
    assert 190 <= min(lengths.values()) and max(lengths.values()) <= 235
    assert 5600 <= sum(lengths[utterance] for utterance in corpus.reliable) <= 5850


def test_face_is_placed_in_the_lab(corpus):
    nose_root = np.concatenate([r.coords[:, MARKERS.index("NSR")] for r in corpus.recordings.values()])
    np.testing.assert_allclose(np.nanmean(nose_root, axis=0), FACE_ORIGIN_MM, atol=3.0)
    chin = np.array(NEUTRAL_FACE["CHN"])
    nose_tip = np.array(NEUTRAL_FACE["NTIP"])
    assert -105 < chin[2] < -85 and 5 < nose_tip[1] - chin[1] < 15
    assert abs(NEUTRAL_FACE["RTMP"][0] + 70) < 1e-9 and abs(NEUTRAL_FACE["LTMP"][0] - 70) < 1e-9


# ------------------------------------------------------------------ determinism


def test_same_seed_gives_the_same_bytes(tmp_path):
    first = write_corpus(simulate_corpus(speaker="easy"), tmp_path / "one", tmp_path / "one" / "truth.csv")
    second = write_corpus(simulate_corpus(speaker="easy"), tmp_path / "two", tmp_path / "two" / "truth.csv")
    assert [p.name for p in first] == [f"{u}.c3d" for u in utterance_ids(synth.VOWELS, synth.CONSONANTS)]
    for path_one, path_two in zip(first, second, strict=True):
        assert path_one.read_bytes() == path_two.read_bytes(), path_one.name
    assert (tmp_path / "one" / "truth.csv").read_bytes() == (tmp_path / "two" / "truth.csv").read_bytes()
    assert not [p for p in (tmp_path / "one").iterdir() if p.name.startswith(".")]  # no temporary files


def test_different_seed_gives_different_data():
    one = simulate_corpus(seed=1, **SMALL)
    two = simulate_corpus(seed=2, **SMALL)
    for utterance in one.recordings:
        a, b = one.recordings[utterance].coords, two.recordings[utterance].coords
        n = min(len(a), len(b))
        assert np.nanmax(np.abs(a[:n] - b[:n])) > 1.0


def test_subset_gives_the_same_data_as_the_full_corpus(corpus):
    small = simulate_corpus(**SMALL)
    assert list(small.recordings) == ["a-p-a", "a-sh-a", "a-t-a", "u-p-u", "u-sh-u", "u-t-u"]
    for utterance, recording in small.recordings.items():
        np.testing.assert_array_equal(recording.coords, corpus.recordings[utterance].coords)
    for utterance in small.recordings:
        pd.testing.assert_frame_equal(
            small.truth[small.truth["utterance"] == utterance].reset_index(drop=True),
            corpus.truth[corpus.truth["utterance"] == utterance].reset_index(drop=True),
        )


def test_written_corpus_reads_back(tmp_path):
    corpus = simulate_corpus(**SMALL)
    paths = write_corpus(corpus, tmp_path / "recordings", tmp_path / "tables" / "truth.csv")
    assert paths == [tmp_path / "recordings" / f"{u}.c3d" for u in corpus.recordings]
    for path, (utterance, recording) in zip(paths, corpus.recordings.items(), strict=True):
        read = read_c3d(path)
        assert read.markers == list(MARKERS)
        np.testing.assert_array_equal(read.missing, recording.missing)
        np.testing.assert_allclose(read.coords, recording.coords, atol=2e-4, equal_nan=True)
    truth = pd.read_csv(tmp_path / "tables" / "truth.csv")
    pd.testing.assert_frame_equal(truth, corpus.truth, atol=1e-6, check_exact=False)
    first_row = (tmp_path / "tables" / "truth.csv").read_text().splitlines()[1].split(",")
    assert first_row[:2] == ["a-p-a", "0"] and all(re.fullmatch(r"-?\d+\.\d{6}", v) for v in first_row[2:])


# ------------------------------------------------------------------------- gaps


def test_gaps_are_short_interior_and_separated(corpus):
    for utterance, recording in corpus.recordings.items():
        n = recording.n_frames
        for m, label in enumerate(MARKERS):
            runs = gap_runs(recording.missing[:, m])
            for start, stop in runs:
                assert start >= 3 and stop <= n - 3, (utterance, label, start, stop)
            for (_, stop), (next_start, _) in itertools.pairwise(runs):
                assert next_start - stop >= 5, (utterance, label)
            assert runs, f"{utterance} {label}: every marker has a few short gaps"


def test_reliable_utterances_have_only_short_gaps_in_good_markers(corpus):
    for utterance in corpus.reliable:
        missing = corpus.recordings[utterance].missing
        for label in GOOD_MARKERS:
            longest = max((b - a for a, b in gap_runs(missing[:, MARKERS.index(label)])), default=0)
            assert longest <= 5, (utterance, label, longest)


def test_unreliable_utterances_have_long_gaps_in_three_to_five_good_markers(corpus):
    for utterance, recording in corpus.recordings.items():
        if utterance in corpus.reliable:
            continue
        with_long_gap = [
            label
            for label in GOOD_MARKERS
            if any(b - a >= 30 for a, b in gap_runs(recording.missing[:, MARKERS.index(label)]))
        ]
        assert 3 <= len(with_long_gap) <= 5, (utterance, with_long_gap)


def test_bad_markers_have_long_gaps_in_most_utterances(corpus):
    for label in BAD_MARKERS:
        m = MARKERS.index(label)
        has_long = {
            u: any(b - a >= 40 for a, b in gap_runs(r.missing[:, m])) for u, r in corpus.recordings.items()
        }
        assert np.mean(list(has_long.values())) >= 0.85, label
        assert sum(has_long[u] for u in corpus.reliable) >= 22, label


# ---------------------------------------------------------------------- geometry


def test_reference_markers_move_rigidly(corpus):
    for recording in list(corpus.recordings.values())[:20]:
        for first, second in itertools.combinations(REFERENCE_MARKERS, 2):
            a, b = recording.coords[:, MARKERS.index(first)], recording.coords[:, MARKERS.index(second)]
            distance = np.linalg.norm(a - b, axis=1)
            neutral = np.linalg.norm(np.subtract(NEUTRAL_FACE[first], NEUTRAL_FACE[second]))
            # a distance between two points with noise sd s per coordinate has sd ~ s*sqrt(2)
            assert np.nanstd(distance) < 2 * NOISE_MM * np.sqrt(2), (first, second)
            assert abs(np.nanmean(distance) - neutral) < 0.1


def test_head_motion_is_smooth_and_of_a_few_degrees_and_mm(corpus):
    pose = corpus.truth[list(HEAD_POSE_COLUMNS)].to_numpy()
    rotation, translation = pose[:, :3], pose[:, 3:]
    assert np.abs(rotation).max() <= 4.0 and np.abs(rotation).max(axis=0).min() > 2.0
    assert np.abs(translation).max() <= 8.0 and np.abs(translation).max(axis=0).min() > 4.0
    for _, frames in corpus.truth.groupby("utterance"):
        steps = np.abs(np.diff(frames[list(HEAD_POSE_COLUMNS)].to_numpy(), axis=0))
        assert steps[:, :3].max() < 0.25 and steps[:, 3:].max() < 0.5  # deg / mm per frame


def test_recordings_are_the_articulated_face_moved_by_the_head_plus_noise(corpus):
    for utterance in ("a-p-a", "i-sh-i", "u-r-u", "e-k-e"):
        frames = corpus.truth[corpus.truth["utterance"] == utterance]
        face = to_face_frame(corpus.recordings[utterance].coords, frames[list(HEAD_POSE_COLUMNS)].to_numpy())
        residual = face - articulate(frames[list(ARTICULATORS)].to_numpy())
        assert np.nanstd(residual) == pytest.approx(NOISE_MM, rel=0.1)
        assert abs(np.nanmean(residual)) < 0.01


def test_no_noise_reproduces_the_model_exactly():
    corpus = simulate_corpus(noise_mm=0.0, **SMALL)
    frames = corpus.truth[corpus.truth["utterance"] == "a-sh-a"]
    face = to_face_frame(corpus.recordings["a-sh-a"].coords, frames[list(HEAD_POSE_COLUMNS)].to_numpy())
    expected = articulate(frames[list(ARTICULATORS)].to_numpy())
    np.testing.assert_allclose(face[~np.isnan(face)], expected[~np.isnan(face)], atol=1e-9)


def distance_to_condyle_axis(points: np.ndarray) -> np.ndarray:
    """Distance of points (..., 3) in the face frame to the axis along x through the condyles."""
    relative = points - np.array(CONDYLE_AXIS_POINT)
    return np.hypot(relative[..., 1], relative[..., 2])


def test_jaw_opening_moves_the_chin_on_an_arc():
    angles = np.linspace(0.0, 14.0, 57)
    values = np.tile([REST_POSE[name] for name in ARTICULATORS], (len(angles), 1))
    values[:, ARTICULATORS.index("jaw_open")] = angles
    coords = articulate(values)
    for label in ("CHN", "RCHN", "LCHN", "LLC"):
        path = coords[:, MARKERS.index(label)]
        radius = distance_to_condyle_axis(path)
        np.testing.assert_allclose(radius, radius[0], atol=1e-9)
        assert np.linalg.norm(path[-1] - path[0]) > 20.0  # mm at 14 degrees
        # the arc leaves its chord: sagitta r (1 - cos(half angle)) of the 14 degree arc
        chord = path[-1] - path[0]
        offsets = np.linalg.norm(np.cross(path - path[0], chord / np.linalg.norm(chord)), axis=1)
        assert offsets.max() == pytest.approx(radius[0] * (1 - np.cos(np.deg2rad(7.0))), rel=1e-3)
    # the chin moves down and back
    chin = coords[:, MARKERS.index("CHN")]
    assert chin[-1, 2] < chin[0, 2] - 20 and chin[-1, 1] < chin[0, 1]


def test_recorded_chin_stays_at_its_distance_from_the_moving_condyle_axis(corpus):
    for utterance in ("a-d-a", "a-p-a", "a-g-a"):
        frames = corpus.truth[corpus.truth["utterance"] == utterance]
        face = to_face_frame(corpus.recordings[utterance].coords, frames[list(HEAD_POSE_COLUMNS)].to_numpy())
        chin = face[:, MARKERS.index("CHN")].copy()
        chin[:, 1] -= frames["jaw_protrusion"].to_numpy()  # the condyles translate with the jaw
        radius = distance_to_condyle_axis(chin)
        assert np.nanmax(chin[:, 2]) - np.nanmin(chin[:, 2]) > 10.0  # it moves a lot ...
        assert np.nanstd(radius) < 0.3  # ... at constant distance (noise 0.15, tongue 0.05/mm)


def test_lower_cheeks_bulge_with_the_square_of_jaw_opening():
    values = np.tile([REST_POSE[name] for name in ARTICULATORS], (3, 1))
    values[:, 0] = [0.0, 6.0, 12.0]
    x = articulate(values)[:, MARKERS.index("LCHL"), 0]
    neutral = NEUTRAL_FACE["LCHL"][0]
    # lateral moves are the bulge (outward, ~theta**2) plus the jaw weight times jaw shift (0)
    assert x[2] - neutral == pytest.approx(4 * (x[1] - neutral), rel=1e-9) and x[2] - neutral > 2.0


# ------------------------------------------------------------------- articulators


def test_articulator_variance_ordering(corpus):
    variance = articulator_variance(corpus.truth, utterances=corpus.reliable).drop("all")
    order = ["jaw_open", "lip_round", "jaw_protrusion", "tongue_root", "lip_aperture", "jaw_shift"]
    for larger, smaller in itertools.pairwise(order):
        assert variance[larger] > 1.4 * variance[smaller], (larger, smaller, variance.to_dict())
    assert variance["jaw_open"] > 0.5 * variance.sum()


def test_articulators_are_weakly_correlated(corpus):
    reliable = corpus.truth[corpus.truth["utterance"].isin(corpus.reliable)]
    correlation = reliable[list(ARTICULATORS)].corr().to_numpy()
    assert abs(correlation[0, ARTICULATORS.index("lip_round")]) < 0.4
    off_diagonal = correlation[~np.eye(len(ARTICULATORS), dtype=bool)]
    assert np.abs(off_diagonal).max() < 0.5


def test_phonetic_targets(corpus):
    truth = corpus.truth

    def at_middle(utterance, name, part):
        """Value at the middle of the first vowel (part 0) or of the utterance (part 1)."""
        values = truth.loc[truth["utterance"] == utterance, name].to_numpy()
        return values[int(len(values) * (0.3 if part == 0 else 0.5))]

    jaw = {v: at_middle(f"{v}-h-{v}", "jaw_open", 0) for v in "aeiou"}
    assert jaw["a"] > 7 and jaw["a"] > jaw["o"] > jaw["u"] > jaw["i"]
    assert at_middle("u-h-u", "lip_round", 0) > 0.6 > -0.2 > at_middle("i-h-i", "lip_round", 0)
    assert at_middle("a-p-a", "lip_aperture", 1) < -2.5  # lips pressed
    assert at_middle("a-sh-a", "lip_round", 1) > 0.6  # rounded in an unrounded context
    assert at_middle("a-j-a", "tongue_root", 1) > at_middle("a-r-a", "tongue_root", 1) + 3


def test_rate_sets_time_not_frames():
    one = dict(speaker="easy", vowels=("a",), consonants=("p",), reliable_vowels=(), reliable_consonants=())
    slow = simulate_corpus(rate_hz=200.0, **one)
    normal = simulate_corpus(**one)
    assert slow.recordings["a-p-a"].rate_hz == 200.0
    assert abs(slow.recordings["a-p-a"].n_frames - 2 * normal.recordings["a-p-a"].n_frames) <= 5


# ---------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (dict(vowels=("a", "y")), "vowels: unknown vowel 'y' (valid vowels are: a, e, i, o, u)"),
        (dict(consonants=("p", "th")), "consonants: unknown consonant 'th' (valid consonants are: p, b,"),
        (dict(vowels=("a", "a")), "vowels: vowels given more than once: a"),
        (dict(vowels="aiu"), "vowels must be a sequence of vowel labels"),
        (dict(vowels=()), "vowels must name at least one vowel"),
        (dict(vowels=("a", "u")), "reliable_vowels: 'i' not among the simulated vowels (vowels are: a, u)"),
        (dict(reliable_consonants=("d", "q")), "reliable_consonants: unknown consonant 'q'"),
        (
            dict(consonants=("p", "d"), reliable_consonants=("d", "sh")),
            "reliable_consonants: 'sh' not among the simulated consonants (consonants are: p, d)",
        ),
        (dict(noise_mm=-0.1), "noise_mm must be a non-negative number of mm, got -0.1"),
        (dict(rate_hz=0), "rate_hz must be a positive number of frames per second, got 0"),
        (dict(seed=-1), "seed must be a non-negative integer, got -1"),
        (dict(speaker="hard"), "speaker must be one of calibrated, easy, got 'hard'"),
    ],
)
def test_bad_arguments_are_refused(arguments, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        simulate_corpus(**arguments)


def test_articulate_refuses_wrong_shape():
    with pytest.raises(ValueError, match=r"articulators must have shape \(n_frames, 7\).*got shape \(4, 6\)"):
        articulate(np.zeros((4, 6)))


# ------------------------------------------------------------------- speakers


def test_the_easy_speaker_is_the_speaker_of_earlier_releases():
    # Values the simulator gave before speakers were named: tests and sessions that need the
    # easy speaker get the same numbers (to rounding) by asking for it.
    corpus = simulate_corpus(**SMALL)
    coords = corpus.recordings["u-sh-u"].coords
    assert coords.shape == (212, 30, 3)
    np.testing.assert_allclose(coords[50, 13], [-1.424334919496025, 18.7747720265688, 1536.4457407750351], atol=1e-9)
    np.testing.assert_allclose(
        coords[120, 21], [-3.7045752750399927, 17.394742084383104, 1498.6526703311122], atol=1e-9
    )
    assert np.nansum(coords) == pytest.approx(9262637.930237396, abs=1e-5)
    np.testing.assert_allclose(
        corpus.truth.iloc[77, 2:].to_numpy(dtype=float),
        [8.59598133191107, -1.499455586112549, -0.05119655939758748, -0.5573584127738169, 0.9582997706439557,
         0.3109444146787525, -0.011375820228180268, -0.13269690931612926, -0.1042924433724535,
         2.747366923906871, 5.299838379773563, -4.2759188030062445, 4.19544710036606],
        atol=1e-12,
    )  # fmt: skip
    assert corpus.recordings["u-sh-u"].source == "gnome.synth seed=2008 u-sh-u"


@pytest.fixture(scope="module")
def calibrated():
    return simulate_corpus(**{**SMALL, "speaker": "calibrated"})


def test_speakers_share_timing_head_motion_and_gaps(calibrated):
    easy = simulate_corpus(**SMALL)
    for utterance, recording in easy.recordings.items():
        other = calibrated.recordings[utterance]
        np.testing.assert_array_equal(other.missing, recording.missing)
        assert other.source == f"gnome.synth speaker=calibrated seed=2008 {utterance}"
    pd.testing.assert_frame_equal(calibrated.truth[["utterance", "frame", *HEAD_POSE_COLUMNS]],
                                  easy.truth[["utterance", "frame", *HEAD_POSE_COLUMNS]])  # fmt: skip
    # jaw opening keeps its range; the articulators the speaker widens move further from rest
    np.testing.assert_array_equal(calibrated.truth["jaw_open"], easy.truth["jaw_open"])
    for name, factor in synth.SPEAKERS["calibrated"].articulator_range.items():
        spread = calibrated.truth[name].std() / easy.truth[name].std()
        assert 1.0 < spread <= factor + 1e-9, (name, spread, factor)


def skin_residual(corpus):
    """Face-frame recordings minus the articulated truth, shape (n_frames, n_markers, 3), all utterances."""
    parts = []
    for utterance, recording in corpus.recordings.items():
        frames = corpus.truth[corpus.truth["utterance"] == utterance]
        face = to_face_frame(recording.coords, frames[list(HEAD_POSE_COLUMNS)].to_numpy())
        parts.append(face - articulate(frames[list(ARTICULATORS)].to_numpy()))
    return np.concatenate(parts)


def test_calibrated_speaker_adds_smooth_skin_motion_that_spares_the_bone(calibrated):
    residual = skin_residual(calibrated)
    sd = np.sqrt(np.nanmean(residual**2, axis=0))  # (n_markers, 3)
    skin = synth.SPEAKERS["calibrated"].skin
    speaker = synth.SPEAKERS["calibrated"]
    for label in ("ULC", "LLC", "RMC", "LCHL"):
        # a fully mobile marker: skin (up to the amplitude; the smoothing takes a little) plus jitter and noise
        expected = np.sqrt(np.square(skin.amplitude_mm) + speaker.wobble_mm**2 + NOISE_MM**2)
        assert np.all(sd[MARKERS.index(label)] < 1.15 * expected), (label, sd[MARKERS.index(label)])
        assert np.all(sd[MARKERS.index(label)] > 0.6 * expected), (label, sd[MARKERS.index(label)])
    for label in REFERENCE_MARKERS:
        assert np.all(sd[MARKERS.index(label)] < 0.3), (label, sd[MARKERS.index(label)])
    # neighbouring lip markers move alike, markers far apart do not
    flat = residual.reshape(len(residual), -1)
    keep = ~np.isnan(flat).any(axis=1)

    def correlation(first, second, axis=2):
        a, b = flat[keep, 3 * MARKERS.index(first) + axis], flat[keep, 3 * MARKERS.index(second) + axis]
        return float(np.corrcoef(a, b)[0, 1])

    assert correlation("ULC", "ULR") > 0.6
    assert abs(correlation("ULC", "RJWA")) < 0.15


def test_calibrated_speaker_keeps_the_head_reference_nearly_rigid(calibrated):
    easy = simulate_corpus(**SMALL)
    for corpus, most in ((easy, 2 * NOISE_MM * np.sqrt(2)), (calibrated, 0.5)):
        for recording in corpus.recordings.values():
            for first, second in itertools.combinations(REFERENCE_MARKERS, 2):
                a, b = recording.coords[:, MARKERS.index(first)], recording.coords[:, MARKERS.index(second)]
                assert np.nanstd(np.linalg.norm(a - b, axis=1)) < most, (first, second)


def test_skin_motion_factor_gives_the_stated_covariance():
    skin = synth.SPEAKERS["calibrated"].skin
    factor = skin.factor()
    covariance = factor @ factor.T
    upper, lower = MARKERS.index("ULC"), MARKERS.index("LLC")
    distance = np.linalg.norm(np.subtract(NEUTRAL_FACE["ULC"], NEUTRAL_FACE["LLC"]))
    assert covariance[upper, upper] == pytest.approx(skin.mobility["ULC"] ** 2, abs=1e-9)
    assert covariance[upper, lower] == pytest.approx(np.exp(-(distance**2) / (2 * skin.correlation_mm**2)), abs=1e-9)
    assert set(skin.mobility) == set(MARKERS)
