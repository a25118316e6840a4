"""Zero-phase low-pass filtering of marker trajectories (config ``cleaning.lowpass_hz``).

Motion capture and articulography trajectories carry measurement noise far
above the frequencies of speech movements (most articulator energy lies below
15 Hz).  The usual preprocessing step is a Butterworth low-pass filter run
forwards and backwards (:func:`scipy.signal.sosfiltfilt`), so that it shifts
no event in time.  Running it twice squares its magnitude response: a sinusoid
of frequency f leaves with its amplitude multiplied by

    |H(f)|^2 = 1 / (1 + (tan(pi f / rate) / tan(pi cutoff / rate))^(2 order))

(the digital Butterworth response, by the bilinear transform with prewarping),
so at the cutoff the amplitude halves (-6 dB, not the single pass's -3 dB).

The filter runs on each contiguous run of present samples of a marker (after
gap filling), never across a gap left missing.  sosfiltfilt extends each run by
an odd reflection of ``3 * (order + 1)`` samples at both ends to settle the
filter; a run of that many samples or fewer cannot be extended so and is left
as it is, and counted (:attr:`LowpassResult.table`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

# scipy.signal is imported where a filter is built or run: it takes about 2 s to import (it
# loads scipy.stats), and the checks of the cutoffs when the workflow starts need none of it.

#: The key of a per-marker mapping that applies to every marker it does not name.
DEFAULT_KEY = "default"

#: Default order of the Butterworth filter (``cleaning.lowpass_order``).
DEFAULT_ORDER = 4

#: Columns of the per-marker table of :func:`lowpass_filter`.
TABLE_COLUMNS = ("cutoff_hz", "order", "segments_filtered", "segments_unfiltered", "samples_unfiltered")


def pad_length(order):
    """Samples of odd extension at each end of a run: 3 * (order + 1).

    This is scipy's own default for a Butterworth filter of this order in
    second-order sections (3 times the number of filter coefficients that are
    not zero, per end), given explicitly so the rule does not depend on it.
    """
    return 3 * (int(order) + 1)


def _check_order(order, key="cleaning.lowpass_order"):
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise ValueError(f"{key}: the filter order must be a whole number of at least 1, got {order!r}")
    return int(order)


def marker_cutoffs(lowpass_hz, markers, *, key="cleaning.lowpass_hz"):
    """The cutoff of each marker from the config's form of ``cleaning.lowpass_hz``.

    Parameters
    ----------
    lowpass_hz : None (no filtering), a number (every marker), or a mapping of
        marker name -> cutoff in Hz or None (that marker unfiltered), with the
        key ``"default"`` for the markers it does not name (without it they
        stay unfiltered)
    markers : marker names, in column order
    key : how messages name the setting

    Returns
    -------
    ndarray, shape (n_markers,), the cutoff in Hz, NaN where a marker is not filtered
    """
    markers = [str(m) for m in markers]
    if lowpass_hz is None:
        return np.full(len(markers), np.nan)
    if isinstance(lowpass_hz, Mapping):
        named = {str(name): value for name, value in lowpass_hz.items()}
        unknown = [name for name in named if name != DEFAULT_KEY and name not in markers]
        if unknown:
            raise ValueError(
                f"{key}: names markers that are not in the recordings: {', '.join(unknown)} "
                f"(markers are: {', '.join(markers)}; {DEFAULT_KEY!r} sets the rest)"
            )
        default = named.get(DEFAULT_KEY)
        values = [named.get(marker, default) for marker in markers]
        where = [f"{key}.{marker if marker in named else DEFAULT_KEY}" for marker in markers]
    else:
        values = [lowpass_hz] * len(markers)
        where = [key] * len(markers)
    cutoffs = np.full(len(markers), np.nan)
    for index, (value, name) in enumerate(zip(values, where)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"{name}: the cutoff must be a number of Hz or null, got {value!r}")
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name}: the cutoff must be a positive number of Hz, got {value!r}")
        cutoffs[index] = float(value)
    return cutoffs


def check_cutoffs(cutoffs, markers, rate_hz, *, key="cleaning.lowpass_hz", where=""):
    """Refuse cutoffs at or above the Nyquist frequency (half the frame rate).

    Returns the problems, one line each (empty when every cutoff is below it).
    """
    nyquist = float(rate_hz) / 2
    problems = []
    for marker, cutoff in zip(markers, np.asarray(cutoffs, dtype=np.float64)):
        if np.isfinite(cutoff) and cutoff >= nyquist:
            problems.append(
                f"{key}: the cutoff {cutoff:g} Hz of marker {marker!r} is at or above the Nyquist frequency "
                f"{nyquist:g} Hz of recordings at {float(rate_hz):g} frames/s{where}; give a cutoff below "
                f"{nyquist:g} Hz"
            )
    return problems


def butterworth(cutoff_hz, rate_hz, order):
    """Second-order sections of a digital Butterworth low-pass filter (:func:`scipy.signal.butter`)."""
    from scipy.signal import butter

    return butter(int(order), float(cutoff_hz), btype="lowpass", fs=float(rate_hz), output="sos")


def response(frequency_hz, cutoff_hz, rate_hz, order):
    """Amplitude gain of the forward-backward filter at ``frequency_hz``: |H(f)|^2 (module docstring)."""
    ratio = np.tan(np.pi * np.asarray(frequency_hz, dtype=np.float64) / rate_hz) / np.tan(np.pi * cutoff_hz / rate_hz)
    return 1.0 / (1.0 + ratio ** (2 * int(order)))


@dataclass
class LowpassResult:
    """Filtered coordinates and what was filtered.

    coords : ndarray, shape (n_frames, n_markers, n_dims), NaN where the input was
    segments_filtered, segments_unfiltered, samples_unfiltered : ndarray of int,
        shape (n_markers,); runs of present samples filtered, runs too short to
        filter (at most :func:`pad_length` samples) and the samples in them
    """

    coords: np.ndarray
    segments_filtered: np.ndarray
    segments_unfiltered: np.ndarray
    samples_unfiltered: np.ndarray


def present_runs(present):
    """Runs of True in a 1-D boolean array as (start, stop) pairs, stop exclusive."""
    padded = np.concatenate([[False], np.asarray(present, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist()))


def lowpass_filter(coords, rate_hz, *, cutoffs, order=DEFAULT_ORDER, markers=None, key="cleaning.lowpass_hz", where=""):
    """Low-pass filter each marker's runs of present samples, forwards and backwards.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), NaN where missing (a
        sample is missing as a whole)
    rate_hz : float, frames per second
    cutoffs : ndarray, shape (n_markers,), cutoff in Hz per marker, NaN for a
        marker left unfiltered (as from :func:`marker_cutoffs`)
    order : int >= 1, order of the Butterworth filter (applied twice)
    markers : marker names, for messages (default: the column numbers)
    key, where : how the message about a cutoff at or above the Nyquist frequency
        names the setting and the recording

    Returns
    -------
    LowpassResult
    """
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim != 3:
        raise ValueError(f"coords must have shape (n_frames, n_markers, n_dims), got {coords.shape}")
    n_frames, n_markers, _ = coords.shape
    cutoffs = np.asarray(cutoffs, dtype=np.float64)
    if cutoffs.shape != (n_markers,):
        raise ValueError(f"cutoffs must hold one value per marker ({n_markers}), got shape {cutoffs.shape}")
    order = _check_order(order)
    rate_hz = float(rate_hz)
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be a positive number of frames per second, got {rate_hz!r}")
    markers = [str(m) for m in (range(n_markers) if markers is None else markers)]
    problems = check_cutoffs(cutoffs, markers, rate_hz, key=key, where=where)
    if problems:
        raise ValueError("\n".join(problems))
    from scipy.signal import sosfiltfilt

    padlen = pad_length(order)
    filtered = coords.copy()
    done = np.zeros(n_markers, dtype=np.int64)
    short = np.zeros(n_markers, dtype=np.int64)
    short_samples = np.zeros(n_markers, dtype=np.int64)
    for m in np.flatnonzero(np.isfinite(cutoffs)):
        sos = butterworth(cutoffs[m], rate_hz, order)
        present = np.all(np.isfinite(coords[:, m, :]), axis=1)
        for start, stop in present_runs(present):
            if stop - start <= padlen:
                short[m] += 1
                short_samples[m] += stop - start
                continue
            filtered[start:stop, m, :] = sosfiltfilt(sos, coords[start:stop, m, :], axis=0, padtype="odd", padlen=padlen)
            done[m] += 1
    return LowpassResult(filtered, done, short, short_samples)


def lowpass_table(markers, cutoffs, order, results):
    """The per-marker table of a session's filtering (``results/clean/lowpass.csv``).

    markers : marker names; cutoffs : ndarray (n_markers,), NaN where not filtered;
    results : the :class:`LowpassResult` of each utterance (none when filtering is off).
    Columns: marker (the index), cutoff_hz (empty where not filtered), order,
    segments_filtered, segments_unfiltered, samples_unfiltered (summed over utterances).
    """
    n_markers = len(markers)

    def total(name):
        return np.sum([getattr(result, name) for result in results], axis=0, dtype=np.int64) if results else (
            np.zeros(n_markers, dtype=np.int64)
        )

    table = pd.DataFrame(
        {
            "cutoff_hz": np.asarray(cutoffs, dtype=np.float64),
            "order": np.where(np.isfinite(cutoffs), int(order), 0),
            "segments_filtered": total("segments_filtered"),
            "segments_unfiltered": total("segments_unfiltered"),
            "samples_unfiltered": total("samples_unfiltered"),
        },
        index=pd.Index([str(m) for m in markers], name="marker"),
    )
    return table


def describe_lowpass(table):
    """One line for logs and the audit: the cutoffs, the order and the runs left unfiltered."""
    filtered = table[np.isfinite(table["cutoff_hz"].astype(float))]
    if filtered.empty:
        return "low-pass filter: off (cleaning.lowpass_hz is null)"
    order = int(filtered["order"].iloc[0])
    groups = {}
    for marker, cutoff in filtered["cutoff_hz"].astype(float).items():
        groups.setdefault(cutoff, []).append(str(marker))
    if len(groups) == 1 and len(filtered) == len(table):
        cutoffs = f"cutoff {next(iter(groups)):g} Hz for every marker"
    else:
        cutoffs = "cutoff " + "; ".join(f"{cutoff:g} Hz for {', '.join(names)}" for cutoff, names in groups.items())
        unfiltered = [str(m) for m in table.index if m not in filtered.index]
        if unfiltered:
            cutoffs += f"; not filtered: {', '.join(unfiltered)}"
    text = (
        f"low-pass filter: zero-phase Butterworth of order {order} (run forwards and backwards, "
        f"so of effective order {2 * order}), {cutoffs}"
    )
    short = filtered[filtered["segments_unfiltered"].astype(int) > 0]
    if not short.empty:
        text += (
            f"; {int(short['segments_unfiltered'].astype(int).sum())} runs of at most {pad_length(order)} "
            f"present samples left unfiltered ({int(short['samples_unfiltered'].astype(int).sum())} samples; "
            f"markers {', '.join(map(str, short.index))})"
        )
    return text
