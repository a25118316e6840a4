import numpy as np
import pytest
from scipy.signal import sosfiltfilt, sosfreqz

from gnome.clean import clean_session
from gnome.recording import Recording
from gnome.lowpass import (
    butterworth,
    describe_lowpass,
    lowpass_filter,
    lowpass_table,
    marker_cutoffs,
    pad_length,
    response,
)

RATE = 200.0


def sinusoid(frequency_hz, n_frames, *, amplitude=1.0, n_markers=1, n_dims=3):
    t = np.arange(n_frames) / RATE
    wave = amplitude * np.sin(2 * np.pi * frequency_hz * t)
    return np.repeat(np.repeat(wave[:, None, None], n_markers, axis=1), n_dims, axis=2)


def interior_amplitude(signal, frequency_hz, margin):
    """Amplitude of the sinusoid of that frequency in the signal, by least squares, away from
    the ends (where the padding's transient has not died out)."""
    t = np.arange(len(signal))[margin:-margin] / RATE
    basis = np.stack([np.sin(2 * np.pi * frequency_hz * t), np.cos(2 * np.pi * frequency_hz * t)], axis=1)
    (a, b), *_ = np.linalg.lstsq(basis, signal[margin:-margin], rcond=None)
    return float(np.hypot(a, b))


@pytest.mark.parametrize("order", [2, 4, 5])
def test_the_butterworth_response_squared_is_the_gain_of_the_forward_backward_filter(order):
    # sosfiltfilt applies the filter twice, so its gain is |H(f)|^2, which the
    # module's closed form gives for scipy's digital Butterworth design.
    sos = butterworth(20.0, RATE, order)
    frequencies = np.array([2.0, 10.0, 20.0, 30.0, 50.0, 80.0])
    _, h = sosfreqz(sos, worN=frequencies, fs=RATE)
    np.testing.assert_allclose(np.abs(h) ** 2, response(frequencies, 20.0, RATE, order), rtol=1e-9, atol=1e-15)
    assert response(20.0, 20.0, RATE, order) == pytest.approx(0.5)


def test_a_sinusoid_well_below_the_cutoff_passes_within_a_tenth_of_a_percent():
    coords = sinusoid(3.0, 2000, amplitude=5.0)
    result = lowpass_filter(coords, RATE, cutoffs=np.array([20.0]), order=4)
    # |H(3 Hz)|^2 = 1 - 1e-7 for order 4 at a 20 Hz cutoff; the edges carry the padding's transient.
    margin = 100
    np.testing.assert_allclose(result.coords[margin:-margin], coords[margin:-margin], atol=5.0 * 1e-3)
    assert result.segments_filtered.tolist() == [1]


@pytest.mark.parametrize("order", [2, 4, 6])
@pytest.mark.parametrize("frequency", [25.0, 30.0, 40.0])
def test_a_sinusoid_above_the_cutoff_is_attenuated_as_the_order_says(order, frequency):
    cutoff = 20.0
    coords = sinusoid(frequency, 4000)
    result = lowpass_filter(coords, RATE, cutoffs=np.array([cutoff]), order=order)
    expected = response(frequency, cutoff, RATE, order)
    measured = interior_amplitude(result.coords[:, 0, 0], frequency, 400)
    # Within 1 % of the predicted gain (plus a floor for the tiny gains of the steepest filters).
    assert measured == pytest.approx(expected, rel=1e-2, abs=1e-6)
    # A higher order attenuates more: the gain is below that of the order below.
    assert measured < response(frequency, cutoff, RATE, order - 1)


def test_filtering_never_crosses_a_gap_and_leaves_missing_samples_missing():
    rng = np.random.default_rng(3)
    coords = np.cumsum(rng.normal(size=(300, 2, 2)), axis=0)
    coords[120:140, 0] = np.nan  # an unfilled gap of marker 0
    result = lowpass_filter(coords, RATE, cutoffs=np.array([15.0, 15.0]), order=4)
    assert np.isnan(result.coords[120:140, 0]).all()
    assert np.isfinite(result.coords[:120, 0]).all() and np.isfinite(result.coords[140:, 0]).all()
    sos = butterworth(15.0, RATE, 4)
    # Each side of the gap is filtered as if it were alone: nothing of one reaches the other.
    for start, stop in ((0, 120), (140, 300)):
        alone = sosfiltfilt(sos, coords[start:stop, 0], axis=0, padlen=pad_length(4))
        np.testing.assert_allclose(result.coords[start:stop, 0], alone, atol=1e-12)
    np.testing.assert_allclose(result.coords[:, 1], sosfiltfilt(sos, coords[:, 1], axis=0, padlen=pad_length(4)))
    assert result.segments_filtered.tolist() == [2, 1]


def test_a_run_too_short_to_pad_and_an_unfiltered_marker_are_left_as_they_are():
    rng = np.random.default_rng(4)
    coords = rng.normal(size=(200, 2, 3))
    coords[100 : 200 - pad_length(4), 0] = np.nan  # leaves a last run of exactly pad_length(4) samples
    result = lowpass_filter(coords, RATE, cutoffs=np.array([10.0, np.nan]), order=4)
    np.testing.assert_array_equal(result.coords[200 - pad_length(4) :, 0], coords[200 - pad_length(4) :, 0])
    assert not np.allclose(result.coords[:100, 0], coords[:100, 0])
    np.testing.assert_array_equal(result.coords[:, 1], coords[:, 1])
    assert result.segments_unfiltered.tolist() == [1, 0]
    assert result.samples_unfiltered.tolist() == [pad_length(4), 0]
    table = lowpass_table(["TT", "UL"], np.array([10.0, np.nan]), 4, [result])
    assert "1 runs of at most 15 present samples left unfiltered (15 samples; markers TT)" in describe_lowpass(table)
    assert "not filtered: UL" in describe_lowpass(table)


def test_the_pad_length_is_scipys_default():
    for order in range(1, 9):
        sos = butterworth(20.0, RATE, order)
        zeros = min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum())
        assert pad_length(order) == 3 * (2 * len(sos) + 1 - zeros)


def test_cutoffs_from_a_number_a_mapping_with_a_default_and_null():
    markers = ["TT", "TB", "UL"]
    assert np.isnan(marker_cutoffs(None, markers)).all()
    np.testing.assert_array_equal(marker_cutoffs(20, markers), [20.0, 20.0, 20.0])
    np.testing.assert_array_equal(marker_cutoffs({"default": 20, "TT": 40, "UL": None}, markers), [40, 20, np.nan])
    np.testing.assert_array_equal(marker_cutoffs({"TT": 40}, markers), [40, np.nan, np.nan])


def test_cutoffs_naming_an_unknown_marker_or_not_a_number_are_refused():
    with pytest.raises(ValueError, match=r"cleaning.lowpass_hz: names markers that are not in the recordings: JAW"):
        marker_cutoffs({"JAW": 10}, ["TT"])
    with pytest.raises(ValueError, match=r"cleaning.lowpass_hz.TT: the cutoff must be a positive number of Hz, got -1"):
        marker_cutoffs({"TT": -1}, ["TT"])
    with pytest.raises(ValueError, match=r"cleaning.lowpass_hz: the cutoff must be a number of Hz or null, got 'x'"):
        marker_cutoffs("x", ["TT"])


def test_a_cutoff_at_or_above_the_nyquist_frequency_is_refused_naming_the_key_and_the_rate():
    coords = sinusoid(3.0, 100)
    with pytest.raises(ValueError, match=r"cleaning.lowpass_hz: the cutoff 100 Hz of marker 'TT' is at or above "
                       r"the Nyquist frequency 100 Hz of recordings at 200 frames/s"):
        lowpass_filter(coords, RATE, cutoffs=np.array([100.0]), markers=["TT"])
    with pytest.raises(ValueError, match=r"the filter order must be a whole number of at least 1, got 0"):
        lowpass_filter(coords, RATE, cutoffs=np.array([10.0]), order=0)


def recording(coords, name):
    return Recording(coords, ["TT", "UL"], RATE, source=f"{name}.pos")


def test_clean_session_filters_after_filling_and_reports_the_cutoff_and_order():
    rng = np.random.default_rng(5)
    slow = sinusoid(2.0, 400, amplitude=4.0, n_markers=2)
    noisy = slow + sinusoid(60.0, 400, amplitude=1.0, n_markers=2)
    noisy[200:203, 0] = np.nan  # a short gap, filled and then filtered through
    noisy += rng.normal(scale=1e-3, size=noisy.shape)
    session = clean_session(
        {"u1": recording(noisy, "u1")}, max_gap=5, remove_spikes=False, lowpass_hz={"default": 20, "UL": None},
        lowpass_order=4,
    )
    tt = session.coords[:, session.markers.index("TT")]
    # 60 Hz loses all but |H|^2 ~ 2e-4 of its amplitude; the 2 Hz movement stays (away from
    # the ends and from the filled gap, where the spline did not follow the 60 Hz wave).
    away = np.r_[50:170, 235:350]
    np.testing.assert_allclose(tt[away], slow[away, 0], atol=0.01)
    assert np.isfinite(tt).all()
    ul = session.coords[:, session.markers.index("UL")]
    np.testing.assert_allclose(ul, noisy[:, 1])
    table = session.lowpass
    assert table.loc["TT", "cutoff_hz"] == 20 and table.loc["TT", "order"] == 4
    assert table.loc["TT", "segments_filtered"] == 1 and np.isnan(table.loc["UL", "cutoff_hz"])
    assert describe_lowpass(table).startswith(
        "low-pass filter: zero-phase Butterworth of order 4 (run forwards and backwards, so of effective order 8), "
        "cutoff 20 Hz for TT; not filtered: UL"
    )


def test_clean_session_without_a_cutoff_changes_nothing_and_says_so():
    coords = sinusoid(60.0, 100, n_markers=2)
    session = clean_session({"u1": recording(coords, "u1")}, max_gap=5, remove_spikes=False)
    np.testing.assert_array_equal(session.coords, coords)
    assert describe_lowpass(session.lowpass) == "low-pass filter: off (cleaning.lowpass_hz is null)"


def test_clean_session_refuses_a_cutoff_at_the_nyquist_frequency_before_any_work():
    coords = sinusoid(3.0, 100, n_markers=2)
    with pytest.raises(ValueError, match=r"cleaning.lowpass_hz: the cutoff 150 Hz of marker 'UL' is at or above the "
                       r"Nyquist frequency 100 Hz of recordings at 200 frames/s \(u1.pos\)"):
        clean_session({"u1": recording(coords, "u1")}, max_gap=5, lowpass_hz={"default": 20, "UL": 150})
