"""Spikes in marker trajectories: samples that jump away from a marker's path and back.

:func:`find_spikes` finds them, with speed and acceleration thresholds given or set per
marker from the data's robust spread (:func:`spike_thresholds`); cleaning removes them so
that they become gaps (:mod:`gnome.gaps`).  Coordinates have the shape (n_frames, n_markers,
n_dims) with n_dims 2 or 3, NaN where missing.
"""

from __future__ import annotations

import numpy as np

from .gaps import check_coords, gap_runs

#: Default spike thresholds: this many median absolute deviations above the median.
DEFAULT_MAD_FACTOR = 10.0

#: Floors of the default thresholds: smooth (filtered or noise-free) data
#: have a tiny robust spread, and their real movements would exceed it.
DEFAULT_MIN_SPEED = 100.0  # mm/s
DEFAULT_MIN_ACCELERATION = 10_000.0  # mm/s^2, about 1 g

#: Default longest run of consecutive samples that can form one spike.
DEFAULT_MAX_SPIKE_FRAMES = 3

#: A spike's bridge must lower the acceleration at least this many times.
_BRIDGE_CONTRAST = 2.0


def _check_rate(rate_hz):
    try:
        rate_hz = float(rate_hz)
    except (TypeError, ValueError):
        raise ValueError(f"rate_hz must be a positive number of frames per second, got {rate_hz!r}") from None
    if not np.isfinite(rate_hz) or rate_hz <= 0:
        raise ValueError(f"rate_hz must be a positive number of frames per second, got {rate_hz!r}")
    return rate_hz


def _steps(coords, rate_hz):
    """Speeds (between adjacent present frames) and accelerations (where both neighbours are present)."""
    speed = np.linalg.norm(np.diff(coords, axis=0), axis=2) * rate_hz
    acceleration = np.linalg.norm(coords[2:] - 2 * coords[1:-1] + coords[:-2], axis=2) * rate_hz**2
    return speed, acceleration


def spike_thresholds(
    coords,
    rate_hz,
    *,
    mad_factor=DEFAULT_MAD_FACTOR,
    min_speed=DEFAULT_MIN_SPEED,
    min_acceleration=DEFAULT_MIN_ACCELERATION,
):
    """Per-marker speed and acceleration thresholds from the data's robust spread.

    For each marker, the speed of every step between adjacent present frames,
    ``|x[i+1] - x[i]| * rate_hz`` (mm/s), and the acceleration at every sample
    whose two neighbours are present, ``|x[i+1] - 2 x[i] + x[i-1]| * rate_hz**2``
    (mm/s^2), are pooled over ``coords``; each threshold is

        max(median + mad_factor * MAD, floor),   MAD = median(|value - median|)

    (the raw MAD, not scaled to a standard deviation), with floors ``min_speed``
    and ``min_acceleration``.  Median and MAD ignore the few spikes themselves,
    and they scale with the marker noise and the frame rate, so the default
    ``mad_factor = 10`` sits far above what noise and smooth articulator
    movements produce: on the simulated speaker at 100 Hz with 0.15 mm noise,
    about 140 mm/s and 23 000 mm/s^2, while a one-frame jump of 20 mm gives
    2000 mm/s and 400 000 mm/s^2.  The floors (100 mm/s, 10 000 mm/s^2, about
    1 g) matter for smooth data only (noise-free or low-pass filtered), whose
    spread is so small that real movements would exceed it.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), or a sequence of such
        arrays with the same markers (pooled, e.g. the utterances of a session)
    rate_hz : float, frames per second
    mad_factor : float > 0
    min_speed : float >= 0, mm/s
    min_acceleration : float >= 0, mm/s^2

    Returns
    -------
    max_speed : ndarray, shape (n_markers,), mm/s (NaN for a marker without two adjacent samples)
    max_acceleration : ndarray, shape (n_markers,), mm/s^2 (NaN without three)
    """
    rate_hz = _check_rate(rate_hz)
    if not (np.isfinite(mad_factor) and mad_factor > 0):
        raise ValueError(f"mad_factor must be a positive number, got {mad_factor!r}")
    for name, value in (("min_speed", min_speed), ("min_acceleration", min_acceleration)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a non-negative number, got {value!r}")
    arrays = [coords] if isinstance(coords, np.ndarray) else list(coords)
    if not arrays:
        raise ValueError("spike_thresholds needs at least one coords array")
    arrays = [check_coords(array) for array in arrays]
    n_markers = arrays[0].shape[1]
    if any(array.shape[1:] != arrays[0].shape[1:] for array in arrays):
        raise ValueError(
            "every coords array must have the same markers and dimensions, got shapes "
            + ", ".join(str(array.shape) for array in arrays)
        )
    speeds = [[] for _ in range(n_markers)]
    accelerations = [[] for _ in range(n_markers)]
    for array in arrays:
        speed, acceleration = _steps(array, rate_hz)
        for m in range(n_markers):
            speeds[m].append(speed[:, m][np.isfinite(speed[:, m])])
            accelerations[m].append(acceleration[:, m][np.isfinite(acceleration[:, m])])

    def threshold(values, floor):
        values = np.concatenate(values)
        if values.size == 0:
            return np.nan
        median = np.median(values)
        return max(float(median + mad_factor * np.median(np.abs(values - median))), floor)

    return (
        np.array([threshold(values, float(min_speed)) for values in speeds]),
        np.array([threshold(values, float(min_acceleration)) for values in accelerations]),
    )


def per_marker_threshold(name, value, n_markers):
    """A threshold as one non-negative float per marker (None stays None); ``name`` is the argument, for messages."""
    if value is None:
        return None
    value = np.asarray(value, dtype=np.float64)
    if value.ndim == 0:
        value = np.full(n_markers, float(value))
    if value.shape != (n_markers,) or np.any(np.isnan(value)) or np.any(value < 0):
        raise ValueError(f"{name} must be a non-negative number or {n_markers} of them (one per marker), got {value}")
    return value


def _run_spikes(points, rate_hz, max_speed, max_acceleration, max_run):
    """Spikes in one run of consecutive present samples, points of shape (n, n_dims).

    See :func:`find_spikes` for the rule.  The scan keeps the last three
    samples kept (``earlier``, ``before``, ``a``) and judges the step from
    ``a`` to the next sample ``j``.
    """
    n = len(points)
    spike = np.zeros(n, dtype=bool)
    if n < 3:
        return spike
    dt = 1.0 / rate_hz
    # A spike needs a step faster than max_speed into or out of it: skip ahead to
    # the steps that can enter a run of up to max_run samples left by a fast step.
    fast = np.flatnonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) * rate_hz > max_speed)
    if fast.size == 0:
        return spike
    fast = np.unique(np.clip(fast[:, None] - np.arange(max_run + 1)[None, :], 0, None))

    def speed(p, q):
        step = points[q] - points[p]
        return np.sqrt(step @ step) / ((q - p) * dt)

    def acceleration(p, q, r):
        # At sample q, from the velocities p -> q and q -> r (unequal spacing allowed).
        change = (points[r] - points[q]) / ((r - q) * dt) - (points[q] - points[p]) / ((q - p) * dt)
        return np.sqrt(change @ change) / ((r - p) * dt / 2)

    earlier, before, a = None, None, 0
    flagged_any = False
    j = 1
    while j < n:
        if a == j - 1:
            following = fast[np.searchsorted(fast, a) :]
            if following.size == 0:
                break
            k = int(following[0])
            if k > a:
                # Steps a .. k - 1 are slow, so plausible: keep their samples.
                earlier = k - 2 if k - 2 >= a else before
                before, a = k - 1, k
                j = k + 1
                continue
        # The step a -> j may leave the kept path when the velocity changes
        # sharply at a (at j for the first sample of the run).
        entry_fast = speed(a, j) > max_speed
        if before is not None:
            entry = acceleration(before, a, j)
        else:
            # Measured at j, past the step: only a fast step counts as leaving.
            entry = acceleration(a, j, j + 1) if entry_fast and j + 1 < n else 0.0
        if not entry > max_acceleration:
            earlier, before, a = before, a, j
            j += 1
            continue
        # Find the shortest run j..e left by an implausible step (sharp change of
        # velocity at e + 1, where the path resumes) whose removal leaves a
        # plausible bridge a -> e + 1, with an acceleration at least
        # _BRIDGE_CONTRAST times smaller than those of the jumps (a smooth path
        # shows no such contrast, whatever its speed).
        end = None
        for e in range(j, min(j + max_run, n - 1)):
            if e + 2 < n:
                leave = acceleration(e, e + 1, e + 2)
                leaves = leave > max_acceleration and (entry_fast or speed(e, e + 1) > max_speed)
                bridge = acceleration(a, e + 1, e + 2)
                if before is not None:
                    bridge = max(bridge, acceleration(before, a, e + 1))
                jump = min(entry, leave)
            else:
                # The step lands on the run's last sample, whose far side is
                # unknown: it must be fast itself.
                leaves = speed(e, e + 1) > max_speed
                bridge = acceleration(before, a, e + 1) if before is not None else 0.0
                jump = entry
            if not leaves:
                continue
            plausible = speed(a, e + 1) <= max_speed or bridge <= max_acceleration
            if plausible and bridge * _BRIDGE_CONTRAST <= jump:
                end = e
                break
        if end is not None:
            spike[j : end + 1] = True
            flagged_any = True
            earlier, before, a = before, a, end + 1
            j = end + 2
            continue
        # A short piece at either end of the run, cut off from the longer rest by
        # an implausible step, with the rest smooth next to the cut.
        if entry_fast and not flagged_any and a + 1 <= max_run and n - j > a + 1 and j + 2 < n:
            cut, rest = acceleration(a, j, j + 1), acceleration(j, j + 1, j + 2)
            if cut > max_acceleration and rest <= max_acceleration and rest * _BRIDGE_CONTRAST <= cut:
                spike[:j] = True
                flagged_any = True
                earlier, before, a = None, None, j
                j += 1
                continue
        if entry_fast and n - j <= max_run and n - j < j and earlier is not None:
            cut, rest = entry, acceleration(earlier, before, a)
            if rest <= max_acceleration and rest * _BRIDGE_CONTRAST <= cut:
                spike[j:] = True
                break
        earlier, before, a = before, a, j
        j += 1
    return spike


def find_spikes(
    coords,
    rate_hz,
    *,
    max_speed=None,
    max_acceleration=None,
    mad_factor=DEFAULT_MAD_FACTOR,
    max_spike_frames=DEFAULT_MAX_SPIKE_FRAMES,
):
    """Samples that jump away from a marker's path and back: spikes.

    Speeds are ``|x[q] - x[p]| / (t[q] - t[p])``; the acceleration at a sample
    q between samples p and r is the change of velocity from p -> q to q -> r
    divided by ``(t[r] - t[p]) / 2`` (second differences with the actual
    spacing).  Each run of consecutive present samples of a marker is scanned
    from its start; a run of at most ``max_spike_frames`` samples j..e, with a
    the sample kept before it, is a spike when

    1. the path breaks at both ends: the accelerations at a (path -> step a -> j)
       and at e + 1 (step e -> e + 1 -> path) both exceed ``max_acceleration``;
    2. the step in or the step out is faster than ``max_speed``;
    3. the bridge a -> e + 1 is plausible (not faster than ``max_speed``, or
       with accelerations at its ends within ``max_acceleration``), and its
       accelerations are at most half of the smaller break.

    Speed alone cannot tell a fast movement from a jump, and acceleration alone
    cannot tell a burst of noise from one: a break in the path on both sides,
    with a smooth bridge once the samples between are taken out, is what a
    spike looks like, and the contrast of condition 3 keeps smooth movements,
    however fast and however noise-free.  A jaw opening at 200 mm/s (its
    accelerations stay at the noise level) is kept; a one-frame jump of 20 mm
    at 100 Hz is removed.  On the simulated speaker (100 Hz, 0.15 mm noise,
    default thresholds) every injected spike of 1 to 3 frames and 5 to 20 mm
    is found, with no false positives.

    At the ends of a run (next to a gap or the recording's edge), where one
    side of the path is missing: a step back onto the run's last sample must
    be faster than ``max_speed`` itself; and a piece of at most
    ``max_spike_frames`` samples at the start or end, cut off from the longer
    rest by a fast step with a break above ``max_acceleration`` while the rest
    next to the cut stays within it (and at most half the break), is a spike.
    A jump that does not come back (a marker swap) is not a spike and is left
    alone.  Samples after a removed spike are judged against the samples kept.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), n_dims 2 or 3, NaN where missing
    rate_hz : float, frames per second
    max_speed : float (mm/s), ndarray of shape (n_markers,), or None
        None: per marker, the larger of median + ``mad_factor`` x MAD of its
        speeds and 100 mm/s (:func:`spike_thresholds`); ``np.inf`` finds nothing.
    max_acceleration : float (mm/s^2), ndarray of shape (n_markers,), or None
        None: per marker, the larger of median + ``mad_factor`` x MAD of its
        accelerations and 10 000 mm/s^2.
    mad_factor : float > 0, used only for thresholds left at None
    max_spike_frames : int >= 1, the longest run of samples that can be one spike

    Returns
    -------
    spikes : ndarray of bool, shape (n_frames, n_markers)
    """
    coords = check_coords(coords)
    rate_hz = _check_rate(rate_hz)
    n_frames, n_markers, _ = coords.shape
    if int(max_spike_frames) != max_spike_frames or max_spike_frames < 1:
        raise ValueError(f"max_spike_frames must be a whole number of frames, 1 or more, got {max_spike_frames!r}")
    thresholds = {
        "max_speed": per_marker_threshold("max_speed", max_speed, n_markers),
        "max_acceleration": per_marker_threshold("max_acceleration", max_acceleration, n_markers),
    }
    if max_speed is None or max_acceleration is None:
        default_speed, default_acceleration = spike_thresholds(coords, rate_hz, mad_factor=mad_factor)
        if max_speed is None:
            thresholds["max_speed"] = default_speed
        if max_acceleration is None:
            thresholds["max_acceleration"] = default_acceleration
    spikes = np.zeros((n_frames, n_markers), dtype=bool)
    missing = np.any(np.isnan(coords), axis=2)
    for m in range(n_markers):
        speed_limit = thresholds["max_speed"][m]
        acceleration_limit = thresholds["max_acceleration"][m]
        if not (np.isfinite(speed_limit) and np.isfinite(acceleration_limit)):
            continue
        for start, stop in gap_runs(~missing[:, m]):
            spikes[start:stop, m] = _run_spikes(
                coords[start:stop, m, :], rate_hz, speed_limit, acceleration_limit, int(max_spike_frames)
            )
    return spikes
