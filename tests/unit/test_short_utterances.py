"""Cleaning drops utterances shorter than the stated minimum, and says so in the selection."""

import numpy as np
import pytest

from gnome.clean import DEFAULT_MIN_UTTERANCE_FRAMES, clean_session
from gnome.recording import Recording
from gnome.selection import select_complete

MARKERS = ["A", "B", "C"]


def test_selection_drops_utterances_below_the_minimum_with_the_reason():
    complete = np.ones((4, 3), dtype=bool)
    selection = select_complete(
        complete, [1, 3, 4, 50], MARKERS, ["one", "three", "four", "long"], min_utterance_frames=4
    )
    assert selection.utterances == ["four", "long"]
    assert selection.markers == MARKERS
    assert selection.dropped_utterances == {
        "one": "1 frame, shorter than the minimum of 4 frames (min_utterance_frames)",
        "three": "3 frames, shorter than the minimum of 4 frames (min_utterance_frames)",
    }
    table = selection.table(MARKERS, ["one", "three", "four", "long"]).set_index("name")
    assert table.loc["one", "kept"] == False  # noqa: E712 (a numpy bool)
    assert table.loc["three", "reason"].startswith("3 frames, shorter than the minimum")
    # A short utterance, incomplete in every marker, costs no marker its place.
    complete[0] = False
    again = select_complete(complete, [1, 3, 4, 50], MARKERS, ["one", "three", "four", "long"], min_utterance_frames=2)
    assert again.markers == MARKERS and again.utterances == ["three", "four", "long"]


def test_a_short_utterance_that_must_be_kept_and_a_bad_minimum_are_refused():
    complete = np.ones((2, 3), dtype=bool)
    with pytest.raises(ValueError, match=r"utterances one \(1 frame\) must be kept \(keep_utterances\) but are "
                                         r"shorter than the minimum of 4 frames \(min_utterance_frames\)"):
        select_complete(complete, [1, 9], MARKERS, ["one", "nine"], keep_utterances=["one"], min_utterance_frames=4)
    for bad in (0, 2.5, True, "4"):
        with pytest.raises(ValueError, match=rf"min_utterance_frames must be a whole number of frames, 1 or more, got {bad!r}"):
            select_complete(complete, [1, 9], MARKERS, ["one", "nine"], min_utterance_frames=bad)


def recording(n_frames, seed):
    rng = np.random.default_rng(seed)
    return Recording(coords=rng.normal(size=(n_frames, 3, 3)) * 0.1 + np.arange(3)[None, :, None], markers=MARKERS,
                     rate_hz=100.0)


def test_clean_session_drops_a_one_frame_utterance_by_default():
    recordings = {"a-d-a": recording(40, 0), "blip": recording(1, 1), "i-d-i": recording(30, 2)}
    session = clean_session(recordings, max_gap=5, remove_spikes=False)
    assert DEFAULT_MIN_UTTERANCE_FRAMES == 4
    assert session.selection.utterances == ["a-d-a", "i-d-i"]
    assert session.selection.dropped_utterances == {
        "blip": "1 frame, shorter than the minimum of 4 frames (min_utterance_frames)"
    }
    assert sorted(set(session.utterance.tolist())) == ["a-d-a", "i-d-i"] and session.coords.shape[0] == 70
    kept = clean_session(recordings, max_gap=5, remove_spikes=False, min_utterance_frames=1)
    assert "blip" in kept.selection.utterances
    with pytest.raises(ValueError, match=r"every utterance is shorter than the minimum of 50 frames "
                                         r"\(min_utterance_frames\); the longest has 40 frames"):
        clean_session(recordings, max_gap=5, remove_spikes=False, min_utterance_frames=50)
