import itertools
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples

from gnome.clean import clean_session
from gnome.gaps import fill_gaps, gap_runs
from gnome.recording import Recording
from gnome.segments import intervals_from_segments, segment_recording
from gnome.selection import select_complete
from gnome.spikes import find_spikes, spike_thresholds


def test_gap_runs():
    assert gap_runs([False, True, True, False, True]) == [(1, 3), (4, 5)]
    assert gap_runs([False, False]) == []


def test_short_gaps_are_filled_by_cubic_interpolation_and_long_or_edge_gaps_are_not():
    t = np.arange(100.0)
    cubic = 0.001 * (t - 50) ** 3 + 0.1 * t
    coords = np.stack([cubic, 2 * cubic, -cubic], axis=1)[:, None, :].repeat(2, axis=1)
    coords[10:14, 0] = np.nan  # 4 frames: filled
    coords[30:60, 0] = np.nan  # 30 frames: too long
    coords[0:2, 1] = np.nan  # touches the first frame: never extrapolated
    filled, counts = fill_gaps(coords, max_gap=10)
    # A cubic spline through samples of a cubic reproduces it exactly.
    np.testing.assert_allclose(filled[10:14, 0, 0], cubic[10:14], atol=1e-9)
    assert np.isnan(filled[30:60, 0]).all()
    assert np.isnan(filled[0:2, 1]).all()
    assert counts.tolist() == [4, 0]


def test_selection_drops_badly_tracked_markers_before_utterances():
    markers = [f"m{i}" for i in range(6)]
    utterances = [f"u{i}" for i in range(8)]
    complete = np.ones((8, 6), dtype=bool)
    complete[:7, 5] = False  # m5 badly tracked
    complete[:6, 4] = False  # m4 badly tracked
    complete[6, 0] = False  # u6 lost marker m0
    frames = np.full(8, 100)
    selection = select_complete(complete, frames, markers, utterances, keep_markers=["m0"])
    assert selection.markers == ["m0", "m1", "m2", "m3"]
    assert selection.utterances == [u for u in utterances if u != "u6"]
    assert selection.data_kept == 4 * 700
    assert set(selection.dropped_markers) == {"m4", "m5"}
    assert "m0" in selection.dropped_utterances["u6"]


def test_a_forced_marker_is_kept_at_the_cost_of_utterances():
    complete = np.array([[True, False], [True, True], [True, False]])
    selection = select_complete(complete, [10, 10, 10], ["a", "b"], ["u0", "u1", "u2"], keep_markers=["a", "b"])
    assert selection.markers == ["a", "b"]
    assert selection.utterances == ["u1"]
    with pytest.raises(ValueError, match=r"markers to keep \['c'\] are not in the recordings"):
        select_complete(complete, [10, 10, 10], ["a", "b"], ["u0", "u1", "u2"], keep_markers=["c"])


def test_clean_session_refuses_mixed_marker_sets():
    one = Recording(np.zeros((10, 2, 3)), ["A", "B"], 100.0, source="one.c3d")
    two = Recording(np.zeros((10, 2, 3)), ["A", "C"], 100.0, source="two.c3d")
    with pytest.raises(ValueError, match=r"two.c3d: its markers differ from those of one.c3d \(extra: \['C'\]"):
        clean_session({"one": one, "two": two}, max_gap=5)
    slow = Recording(np.zeros((10, 2, 3)), ["A", "B"], 50.0, source="slow.c3d")
    with pytest.raises(ValueError, match="slow.c3d: frame rate 50.0 Hz differs"):
        clean_session({"one": one, "slow": slow}, max_gap=5)


# ----------------------------------------------------------------- gap filling


def test_pchip_fills_without_overshoot_where_the_cubic_spline_overshoots():
    # A ramp into a plateau: the spline overshoots the plateau inside the gap, pchip does not.
    t = np.arange(60.0)
    ramp = np.clip(t - 20, 0, 10)
    coords = np.stack([ramp, ramp, ramp], axis=1)[:, None, :]
    coords[31:35, 0] = np.nan
    cubic, cubic_counts = fill_gaps(coords, max_gap=5)
    pchip, pchip_counts = fill_gaps(coords, max_gap=5, method="pchip")
    assert cubic_counts.tolist() == pchip_counts.tolist() == [4]
    assert cubic[31:35, 0, 0].max() > 10.05
    np.testing.assert_allclose(pchip[31:35, 0, 0], 10.0, atol=1e-12)


def test_fill_gaps_works_in_2d_and_refuses_bad_arguments():
    t = np.arange(50.0)
    line = np.stack([0.5 * t, -t], axis=1)[:, None, :]
    line[20:23, 0] = np.nan
    for method in ("cubic", "pchip"):
        filled, counts = fill_gaps(line, max_gap=3, method=method)
        np.testing.assert_allclose(filled[20:23, 0], np.stack([0.5 * t[20:23], -t[20:23]], axis=1), atol=1e-9)
        assert counts.tolist() == [3]
    with pytest.raises(ValueError, match=r"method must be one of 'cubic', 'pchip', got 'linear'"):
        fill_gaps(line, max_gap=3, method="linear")
    with pytest.raises(ValueError, match=r"coords must have shape \(n_frames, n_markers, n_dims\) with n_dims 2 or 3"):
        fill_gaps(np.zeros((10, 2, 4)), max_gap=3)
    with pytest.raises(ValueError, match="max_gap must be 0 or more frames, got -1"):
        fill_gaps(line, max_gap=-1)


# ---------------------------------------------------------------------- spikes

RATE = 100.0
NOISE = 0.15


def articulator(n_frames, n_dims=3, seed=0):
    """Three markers, 0.15 mm noise: a jaw opening 15 mm at up to 200 mm/s, a lip, a still marker."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / RATE
    frequency = 200.0 / (15.0 * np.pi)  # peak speed 15 mm * pi * f = 200 mm/s
    jaw = 7.5 * (1 - np.cos(2 * np.pi * frequency * t))
    lip = 4.0 * np.sin(2 * np.pi * 1.3 * t) ** 3
    coords = np.zeros((n_frames, 3, n_dims))
    coords[:, 0, -1] = -jaw
    coords[:, 0, 0] = 0.2 * jaw
    coords[:, 1, 1] = lip
    coords[:, 1, -1] = 0.5 * lip
    coords += rng.normal(scale=NOISE, size=coords.shape)
    return coords


def inject_spikes(coords, seed=1, per_marker=12):
    """Spikes of 1 to 3 frames and 5 to 20 mm in random directions, at least 10 frames apart."""
    rng = np.random.default_rng(seed)
    spiked = coords.copy()
    truth = np.zeros(coords.shape[:2], dtype=bool)
    n_frames, n_markers, n_dims = coords.shape
    for m in range(n_markers):
        starts = np.sort(rng.choice(np.arange(20, n_frames - 20, 15), size=per_marker, replace=False))
        for start in starts:
            length = int(rng.integers(1, 4))
            direction = rng.normal(size=n_dims)
            spiked[start : start + length, m] += direction / np.linalg.norm(direction) * rng.uniform(5, 20)
            truth[start : start + length, m] = True
    return spiked, truth


@pytest.mark.parametrize("n_dims", [3, 2])
def test_every_injected_spike_is_found_and_fast_smooth_movement_is_kept(n_dims):
    clean = articulator(1500, n_dims)
    speed = np.linalg.norm(np.diff(clean, axis=0), axis=2) * RATE
    assert speed[:, 0].max() > 200  # the jaw really moves at 200 mm/s (plus noise)
    assert not find_spikes(clean, RATE).any()
    spiked, truth = inject_spikes(clean)
    found = find_spikes(spiked, RATE)
    np.testing.assert_array_equal(found, truth)


def test_spikes_next_to_gaps_are_found_and_a_lasting_jump_is_not_a_spike():
    coords = articulator(600)
    coords[300:306, 0] = np.nan  # a gap
    coords[306, 0] += [0.0, 12.0, 0.0]  # first sample after the gap
    coords[298:300, 0] += [9.0, 0.0, 0.0]  # last two before it
    coords[400:, 1] += [0.0, 0.0, 20.0]  # the lip marker jumps and stays (a swap, not a spike)
    found = find_spikes(coords, RATE)
    assert np.flatnonzero(found[:, 0]).tolist() == [298, 299, 306]
    assert not found[:, 1].any()


def test_explicit_thresholds_decide():
    spiked, truth = inject_spikes(articulator(600))
    assert not find_spikes(spiked, RATE, max_speed=1e6).any()
    assert not find_spikes(spiked, RATE, max_acceleration=1e9).any()
    # Per-marker thresholds: the still marker's spikes are ignored when its limit is huge.
    found = find_spikes(spiked, RATE, max_speed=[300.0, 300.0, 1e6], max_acceleration=3e4)
    np.testing.assert_array_equal(found[:, :2], truth[:, :2])
    assert not found[:, 2].any()
    with pytest.raises(ValueError, match=r"max_speed must be a non-negative number or 3 of them \(one per marker\)"):
        find_spikes(spiked, RATE, max_speed=[1.0, 2.0])
    with pytest.raises(ValueError, match="rate_hz must be a positive number of frames per second, got 0"):
        find_spikes(spiked, 0)
    with pytest.raises(ValueError, match="max_spike_frames must be a whole number of frames, 1 or more, got 0"):
        find_spikes(spiked, RATE, max_spike_frames=0)


def test_spike_thresholds_are_median_plus_k_mad_with_floors():
    # Steps alternating 1 and 2 mm at 100 Hz: speeds 100 and 200 mm/s (median 150, MAD 50),
    # accelerations all 1 mm * 100^2 = 10000 mm/s^2 (MAD 0).
    x = np.concatenate([[0.0], np.cumsum(np.tile([1.0, 2.0], 50))])
    coords = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)[:, None, :]
    speed, acceleration = spike_thresholds(coords, RATE, min_speed=0, min_acceleration=0)
    assert speed[0] == pytest.approx(150 + 10 * 50)
    assert acceleration[0] == pytest.approx(1e4)
    speed, _ = spike_thresholds(coords, RATE, mad_factor=2, min_speed=0)
    assert speed[0] == pytest.approx(150 + 2 * 50)
    speed, acceleration = spike_thresholds(coords, RATE, min_speed=1000, min_acceleration=5e4)
    assert (speed[0], acceleration[0]) == (1000, 5e4)
    # Pooled over two copies: the same distribution, the same threshold.
    pooled, _ = spike_thresholds([coords, coords[::-1]], RATE, min_speed=0)
    assert pooled[0] == pytest.approx(650)
    with pytest.raises(ValueError, match="mad_factor must be a positive number, got -1"):
        spike_thresholds(coords, RATE, mad_factor=-1)
    with pytest.raises(ValueError, match="every coords array must have the same markers and dimensions"):
        spike_thresholds([coords, np.zeros((5, 2, 3))], RATE)


# ------------------------------------------------------------------- selection


def brute_force(complete, frames, forced, dropped, forced_rows=()):
    """The most data (markers x frames) over all allowed marker sets."""
    n_markers = complete.shape[1]
    free = [m for m in range(n_markers) if m not in forced and m not in dropped]
    best = 0
    for size in range(len(free) + 1):
        for chosen in itertools.combinations(free, size):
            mask = np.zeros(n_markers, dtype=bool)
            mask[list(forced) + list(chosen)] = True
            rows = complete[:, mask].all(axis=1)
            if not all(rows[r] for r in forced_rows):
                continue
            best = max(best, int(mask.sum()) * int(frames[rows].sum()))
    return best


@settings(max_examples=examples(150), deadline=None)
@given(data=st.data())
def test_exact_selection_equals_brute_force(data):
    n_utterances = data.draw(st.integers(1, 7), label="n_utterances")
    n_markers = data.draw(st.integers(1, 7), label="n_markers")
    complete = np.array(
        data.draw(st.lists(st.lists(st.booleans(), min_size=n_markers, max_size=n_markers),
                           min_size=n_utterances, max_size=n_utterances), label="complete"),
        dtype=bool,
    )
    frames = np.array(data.draw(st.lists(st.integers(1, 60), min_size=n_utterances, max_size=n_utterances)))
    forced = sorted(data.draw(st.sets(st.integers(0, n_markers - 1), max_size=2), label="forced"))
    dropped = sorted(data.draw(st.sets(st.integers(0, n_markers - 1), max_size=2), label="dropped") - set(forced))
    forced_rows = sorted(data.draw(st.sets(st.integers(0, n_utterances - 1), max_size=1), label="forced_rows"))
    assume(all(complete[r, m] for r in forced_rows for m in forced))
    markers = [f"m{i}" for i in range(n_markers)]
    utterances = [f"u{i}" for i in range(n_utterances)]
    kwargs = {
        "keep_markers": [markers[m] for m in forced],
        "drop_markers": [markers[m] for m in dropped],
        "keep_utterances": [utterances[r] for r in forced_rows],
    }
    selection = select_complete(complete, frames, markers, utterances, method="exact", **kwargs)
    best = brute_force(complete, frames, forced, dropped, forced_rows)
    assert selection.data_kept == best
    assert selection.optimal and selection.method == "branch-and-bound" and selection.upper_bound == best
    kept_m = [markers.index(m) for m in selection.markers]
    kept_u = [utterances.index(u) for u in selection.utterances]
    assert complete[np.ix_(kept_u, kept_m)].all()  # every kept marker in every kept utterance
    if kept_m:
        assert len(kept_m) * frames[kept_u].sum() == best
        # The utterances are all those complete in the kept markers.
        assert kept_u == np.flatnonzero(complete[:, kept_m].all(axis=1)).tolist()
    assert set(kwargs["keep_markers"]) <= set(selection.markers)
    assert not set(kwargs["drop_markers"]) & set(selection.markers)
    assert set(kwargs["keep_utterances"]) <= set(selection.utterances)
    greedy = select_complete(complete, frames, markers, utterances, method="greedy", **kwargs)
    assert greedy.data_kept <= best
    assert greedy.upper_bound >= best
    assert not greedy.optimal or greedy.data_kept == best  # "optimal" is only claimed when proven
    auto = select_complete(complete, frames, markers, utterances, **kwargs)
    assert auto.data_kept == best and auto.optimal


def test_the_exact_search_beats_the_greedy_where_the_greedy_goes_wrong():
    complete = np.array([[1, 0, 1, 1], [0, 1, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0]], dtype=bool)
    markers, utterances = ["m0", "m1", "m2", "m3"], ["u0", "u1", "u2", "u3", "u4"]
    frames = np.full(5, 10)
    greedy = select_complete(complete, frames, markers, utterances, method="greedy")
    exact = select_complete(complete, frames, markers, utterances)
    assert (greedy.markers, greedy.data_kept, greedy.optimal) == (["m0", "m2", "m3"], 30, False)
    assert (exact.markers, exact.utterances, exact.data_kept) == (["m1"], ["u1", "u2", "u3", "u4"], 40)
    assert exact.optimal and exact.method == "branch-and-bound" and exact.nodes > 0
    assert "keeping it would leave 0 marker-frames complete instead of 40" in exact.dropped_markers["m0"]
    # With a budget of one node the search stops: the best found, not proven optimal.
    stopped = select_complete(complete, frames, markers, utterances, node_budget=1)
    assert stopped.method == "branch-and-bound (node budget reached)"
    assert not stopped.optimal and stopped.data_kept >= greedy.data_kept
    assert stopped.upper_bound >= 40


def test_markers_and_utterances_can_be_forced_in_and_out():
    complete = np.ones((4, 3), dtype=bool)
    complete[0, 2] = False  # u0 lacks c
    markers, utterances, frames = ["a", "b", "c"], ["u0", "u1", "u2", "u3"], np.full(4, 10)
    plain = select_complete(complete, frames, markers, utterances)
    assert (plain.markers, plain.utterances) == (["a", "b", "c"], ["u1", "u2", "u3"])
    kept = select_complete(complete, frames, markers, utterances, keep_utterances=["u0"])
    assert (kept.markers, kept.utterances) == (["a", "b"], utterances)
    assert kept.dropped_markers["c"] == "incomplete in u0, which must be kept (keep_utterances)"
    out = select_complete(complete, frames, markers, utterances, drop_markers=["a"], drop_utterances=["u3"])
    assert (out.markers, out.utterances) == (["b", "c"], ["u1", "u2"])
    assert out.dropped_markers["a"] == "dropped by configuration (drop_markers)"
    assert out.dropped_utterances["u3"] == "dropped by configuration (drop_utterances)"
    assert out.dropped_utterances["u0"] == "unfilled gaps in c"
    with pytest.raises(ValueError, match=r"marker 'c' must be kept \(keep_markers\) but is incomplete in utterance\(s\) u0"):
        select_complete(complete, frames, markers, utterances, keep_markers=["c"], keep_utterances=["u0"])
    with pytest.raises(ValueError, match=r"markers \['a'\] are both to keep \(keep_markers\) and to drop"):
        select_complete(complete, frames, markers, utterances, keep_markers=["a"], drop_markers=["a"])
    with pytest.raises(ValueError, match=r"utterances \['u1'\] are both to keep"):
        select_complete(complete, frames, markers, utterances, keep_utterances=["u1"], drop_utterances=["u1"])
    with pytest.raises(ValueError, match=r"drop_utterances: utterance \['u9'\] are not in the recordings"):
        select_complete(complete, frames, markers, utterances, drop_utterances=["u9"])
    with pytest.raises(ValueError, match=r"drop_markers: marker \['z'\] are not in the recordings"):
        select_complete(complete, frames, markers, utterances, drop_markers=["z"])
    with pytest.raises(ValueError, match=r"method must be one of 'auto', 'exact', 'greedy', got 'ilp'"):
        select_complete(complete, frames, markers, utterances, method="ilp")


# ---------------------------------------------------------------- segmentation


def long_recording(n_frames=1000, rate_hz=100.0):
    coords = np.arange(n_frames * 2 * 3, dtype=float).reshape(n_frames, 2, 3) + 1.0
    return Recording(coords, ["A", "B"], rate_hz, source="take.c3d")


def test_segment_recording_cuts_half_open_intervals():
    recording = long_recording()
    intervals = pd.DataFrame({"utterance": ["aba", "ibi"], "start_s": [0.5, 2.0], "end_s": [1.25, 2.015]})
    pieces = segment_recording(recording, intervals)
    assert list(pieces) == ["aba", "ibi"]
    np.testing.assert_array_equal(pieces["aba"].coords, recording.coords[50:125])
    np.testing.assert_array_equal(pieces["ibi"].coords, recording.coords[200:202])  # 2.00 and 2.01 s
    assert pieces["aba"].markers == ["A", "B"] and pieces["aba"].rate_hz == 100.0
    assert "take.c3d" in pieces["aba"].source
    # Touching intervals do not overlap; the whole recording is inside.
    whole = segment_recording(recording, [("x", 0.0, 5.0), ("y", 5.0, 10.0)])
    assert whole["x"].n_frames == whole["y"].n_frames == 500


def test_segment_recording_names_the_bad_interval():
    recording = long_recording()
    with pytest.raises(ValueError, match=r"take.c3d: interval 1 \('b', 9.5-10.5 s\) reaches outside the recording \(0-10 s\)"):
        segment_recording(recording, [("a", 0.0, 1.0), ("b", 9.5, 10.5)])
    with pytest.raises(ValueError, match=r"interval 1 \('b', 0.5-2 s\) overlaps interval 0 \('a', 0-1 s\)"):
        segment_recording(recording, [("a", 0.0, 1.0), ("b", 0.5, 2.0)])
    with pytest.raises(ValueError, match=r"interval 1 \('a', 2-3 s\) has the same name as interval 0 \('a', 0-1 s\)"):
        segment_recording(recording, [("a", 0.0, 1.0), ("a", 2.0, 3.0)])
    with pytest.raises(ValueError, match=r"interval 0 \('a', 2-1 s\) must end after it starts"):
        segment_recording(recording, [("a", 2.0, 1.0)])
    with pytest.raises(ValueError, match=r"interval 0 \('a', 0.001-0.002 s\) holds no frame at 100 Hz"):
        segment_recording(recording, [("a", 0.001, 0.002)])
    with pytest.raises(ValueError, match=r"intervals must have columns utterance, start_s, end_s; missing \['end_s'\]"):
        segment_recording(recording, pd.DataFrame({"utterance": ["a"], "start_s": [0.0]}))
    overlapping = segment_recording(recording, [("a", 0.0, 1.0), ("b", 0.5, 2.0)], allow_overlap=True)
    assert overlapping["b"].n_frames == 150


def test_intervals_from_segments_filter_by_tier_and_label_and_number_repeats():
    recording = long_recording()

    def segment(label, start, end, tier):
        return SimpleNamespace(label=label, start_s=start, end_s=end, tier=tier)

    recording.segments = [
        segment("aba", 4.0, 4.5, "word"),
        segment("aba", 1.0, 1.5, "word"),
        segment("ibi", 2.0, 2.5, "word"),
        segment("b", 1.2, 1.3, "phone"),
    ]
    table = intervals_from_segments(recording, "word")
    assert table.to_dict("list") == {
        "utterance": ["aba_1", "ibi", "aba_2"],
        "start_s": [1.0, 2.0, 4.0],
        "end_s": [1.5, 2.5, 4.5],
    }
    only = intervals_from_segments(recording, "word", labels=["ibi"])
    assert only["utterance"].tolist() == ["ibi"]
    pieces = segment_recording(recording, table)
    np.testing.assert_array_equal(pieces["aba_2"].coords, recording.coords[400:450])
    with pytest.raises(ValueError, match=r"recording 'take.c3d': no segments in tier 'syllable' \(tiers are: phone, word\)"):
        intervals_from_segments(recording, "syllable")
    with pytest.raises(ValueError, match=r"no segment of tier 'word' has one of the labels \['ubu'\]"):
        intervals_from_segments(recording, "word", labels=["ubu"])
    bare = long_recording()  # a Recording without segments
    with pytest.raises(ValueError, match=r"no segments in tier 'word' \(tiers are: none\)"):
        intervals_from_segments(bare, "word")


# --------------------------------------------------------------------- session


def session_of(coords_by_name, rate_hz=RATE):
    """Stand-ins for Recordings (any n_dims): clean_session reads coords, markers, rate_hz, source."""
    return {
        name: SimpleNamespace(coords=coords, markers=["JAW", "LIP", "NSR"], rate_hz=rate_hz, source=f"{name}.c3d")
        for name, coords in coords_by_name.items()
    }


@pytest.mark.parametrize("n_dims", [3, 2])
def test_clean_session_removes_spikes_fills_them_and_counts_both(n_dims):
    smooth = {name: articulator(400, n_dims, seed=seed) for seed, name in enumerate(["u0", "u1", "u2"])}
    spiked = {name: coords.copy() for name, coords in smooth.items()}
    spiked["u0"][100, 0] += 15.0  # a one-frame spike on the jaw
    spiked["u1"][200:202, 1] -= 10.0  # a two-frame spike on the lip
    spiked["u1"][250:253, 1] = np.nan  # a 3-frame gap
    spiked["u2"][50:90, 2] = np.nan  # too long to fill: u2 goes
    session = clean_session(session_of(spiked), max_gap=5, keep_markers=["JAW", "LIP", "NSR"])
    assert session.spikes.loc["u0"].tolist() == [1, 0, 0]
    assert session.spikes.loc["u1"].tolist() == [0, 2, 0]
    assert session.spikes.to_numpy().sum() == 3
    assert session.filled.loc["u1"].tolist() == [0, 5, 0]  # the spike samples and the gap
    assert session.filled.loc["u0"].tolist() == [1, 0, 0]
    assert session.selection.utterances == ["u0", "u1"]
    assert session.coords.shape == (800, 3, n_dims)
    # The spike is replaced by a value on the smooth path (within a few noise sd).
    assert np.abs(session.coords[100, 0] - smooth["u0"][100, 0]).max() < 4 * NOISE
    assert list(session.spike_thresholds.columns) == ["max_speed_mm_s", "max_acceleration_mm_s2"]
    kept = clean_session(session_of(spiked), max_gap=5, remove_spikes=False)
    assert kept.spikes.to_numpy().sum() == 0
    assert kept.spike_thresholds.isna().all().all()
    pchip = clean_session(session_of(spiked), max_gap=5, fill_method="pchip", drop_markers=["NSR"])
    assert pchip.markers == ["JAW", "LIP"] and pchip.selection.utterances == ["u0", "u1", "u2"]


def test_clean_session_refuses_mixed_dimensions_and_unknown_options():
    three = articulator(50, 3)
    two = articulator(50, 2)
    with pytest.raises(ValueError, match=r"b.c3d: \(2,\) coordinates per marker, a.c3d has 3"):
        clean_session(session_of({"a": three, "b": two}), max_gap=5)
    with pytest.raises(ValueError, match="fill_method must be one of 'cubic', 'pchip', got 'spline'"):
        clean_session(session_of({"a": three}), max_gap=5, fill_method="spline")
    with pytest.raises(ValueError, match="selection_method must be one of 'auto', 'exact', 'greedy', got 'best'"):
        clean_session(session_of({"a": three}), max_gap=5, selection_method="best")
