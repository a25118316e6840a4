"""Recording sessions written the way labs' files are, for the tests of the workflow on own data.

Two sessions, both seeded (the same seed gives the same bytes) and small (a few seconds):

AG501 ``.pos`` takes (:func:`write_pos_session`): two takes, ``0021.pos`` and ``0022.pos``,
named as Carstens software numbers its sweeps. Each file follows Carstens' published layout
for the AG50x position files, version 3:

* line 1: ``AG50xDATA_V003``;
* line 2: the size of the whole header in bytes, as 8 decimal digits (``00000070``); the data
  start at that offset;
* the header text: ``NumberOfChannels=16`` and ``SamplingFrequencyHz=250``, one per line, then
  NUL bytes up to the header size;
* the frames: for every frame and channel seven little-endian float32 values, x, y, z (mm),
  phi, theta (degrees, the sensor's orientation), rms (the fit's residual) and an extra value.

The data are head-corrected, in the AG501's axes: x anterior, y lateral (+ towards the
speaker's left), z vertical (+ up), origin near the upper incisors. Channels 1 and 2 (HL, HR)
are head sensors behind the ears and hold still; channels 3 to 7 (TB, TD, TT, UL, LL) move with
a jaw that rotates about its condyles, a tongue (front and back, body height, tip raise) and the
lips (protrusion, lower-lip aperture, upper-lip raise), each a sum of smooth random
oscillations; channel 8 is a failing sensor (noisy, with drop-outs written as NaN); channels 9
to 16 are not connected and hold zeros in all seven values.

A MOCHA-TIMIT-like EMA table (:func:`write_mocha_session`): one file, ``0001.ema``, as
Edinburgh Speech Tools' ``ch_track`` writes a MOCHA track as ASCII (an EST track): an
``EST_File Track`` header whose ``Channel_<i>`` lines name the columns and which ends with
``EST_Header_End``, then one line per frame: the time in seconds, the break flag (1 where the
frame holds values, 0 where it does not), and x, y per coil in 1/100 mm, at 500 Hz. The coils
are midsagittal: lower incisor (jaw), upper and lower lip, tongue tip, body and dorsum, velum;
x is anterior, y vertical (+ up).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

POS_MAGIC = b"AG50xDATA_V003"
POS_RATE_HZ = 250
POS_N_CHANNELS = 16
POS_VALUES = ("x", "y", "z", "phi", "theta", "rms", "extra")
#: The header's size in bytes, as the second line states it (padded with NUL bytes).
POS_HEADER_BYTES = 70
POS_TAKES = {"0021": 3.0, "0022": 3.5}  # take name: duration in seconds
POS_CHANNEL_NAMES = {1: "HL", 2: "HR", 3: "TB", 4: "TD", 5: "TT", 6: "UL", 7: "LL", 8: "CH08"}
POS_HEAD_SENSORS = ("HL", "HR")
POS_MOVING_SENSORS = ("TB", "TD", "TT", "UL", "LL")

#: The issue's minimal session config, as a user writes it beside ``pos/0021.pos`` and ``pos/0022.pos``.
POS_CONFIG = """\
corpus:
  recordings: ["pos/*.pos"]
  format: pos
  options:
    channels: {1: HL, 2: HR, 3: TB, 4: TD, 5: TT, 6: UL, 7: LL, 8: CH08}
cleaning:
  drop_markers: [HL, HR, CH08]
alignment:
  method: none
guide_sets:
  tongue-and-lips:
    - {name: tongue tip, markers: [TT]}
    - {name: tongue body, markers: [TB, TD]}
    - {name: lower lip, markers: [LL]}
    - {name: upper lip, markers: [UL]}
"""
POS_GUIDES = [["TT"], ["TB", "TD"], ["LL"], ["UL"]]

# Rest positions in mm (x anterior, y to the speaker's left, z up; origin near the upper incisors).
REST_MM = {
    "HL": (-80.0, 62.0, 18.0),
    "HR": (-80.0, -62.0, 18.0),
    "TB": (-30.0, 0.5, -6.0),
    "TD": (-46.0, -0.5, -9.0),
    "TT": (-9.0, 0.0, -10.0),
    "UL": (11.0, 0.0, 12.0),
    "LL": (10.0, 0.0, -16.0),
    "CH08": (-60.0, 30.0, -40.0),
}
CONDYLE_MM = np.array([-88.0, 0.0, 6.0])
# How much of the jaw's rotation each sensor follows (the tongue rides partly on the jaw).
JAW_SHARE = {"TT": 0.8, "TB": 0.6, "TD": 0.45, "LL": 1.0, "UL": 0.0}
NOISE_MM = 0.08

MOCHA_RATE_HZ = 500
MOCHA_DURATION_S = 4.0
MOCHA_STEM = "0001"
#: MOCHA's coils in the order of the file's columns (after time and flag): name in the file, marker name.
MOCHA_COILS = {"li": "LI", "ul": "UL", "ll": "LL", "tt": "TT", "tb": "TB", "td": "TD", "v": "VEL"}
# The coils MOCHA has beyond the .pos session's sensors (x anterior, y lateral, z up; mm).
LOWER_INCISOR_MM = (2.0, 0.0, -12.0)
VELUM_MM = (-58.0, 0.0, 8.0)
#: Frames whose break flag is 0 (a short drop-out the gap filling bridges).
MOCHA_BREAK = slice(900, 905)


def smooth_signals(rng, n_frames, rate_hz, n_signals, *, low_hz=0.4, high_hz=4.0, terms=5):
    """Sums of sinusoids of random frequency, phase and weight, scaled to a peak of 1.

    Returns
    -------
    ndarray, shape (n_frames, n_signals)
    """
    time = np.arange(n_frames) / rate_hz
    frequency = rng.uniform(low_hz, high_hz, size=(terms, n_signals))
    phase = rng.uniform(0.0, 2 * np.pi, size=(terms, n_signals))
    weight = rng.uniform(0.3, 1.0, size=(terms, n_signals)) / frequency  # slower, larger
    signals = np.einsum("ts,fts->fs", weight, np.sin(2 * np.pi * frequency[None] * time[:, None, None] + phase[None]))
    return signals / np.abs(signals).max(axis=0)


def _rotate_about_condyle(points, angle_rad):
    """Rotate (n_frames, 3) points in the x-z plane about the condyle by angle (opening moves the front down)."""
    relative = points - CONDYLE_MM
    cos, sin = np.cos(angle_rad), np.sin(angle_rad)
    x = cos * relative[:, 0] + sin * relative[:, 2]
    z = -sin * relative[:, 0] + cos * relative[:, 2]
    return np.column_stack([x, relative[:, 1], z]) + CONDYLE_MM


def articulate(n_frames, rate_hz, rng):
    """Positions of the midsagittal sensors moved by jaw, tongue and lips, without noise.

    Returns
    -------
    dict of str to ndarray, shape (n_frames, 3): x anterior, y lateral, z vertical, in mm;
    and ``"articulators"``, shape (n_frames, 7): jaw angle (deg), tongue front/back, tongue
    height, tip raise, lip protrusion, lower-lip aperture, upper-lip raise (mm).
    """
    drive = smooth_signals(rng, n_frames, rate_hz, 7)
    jaw_deg = 6.0 + 6.0 * drive[:, 0]  # 0 to 12 degrees open
    front_back, height, tip = 6.0 * drive[:, 1], 5.0 * drive[:, 2], 5.0 * drive[:, 3]
    protrusion, aperture, raise_ = 2.0 + 2.0 * drive[:, 4], 3.0 * drive[:, 5], 2.0 * drive[:, 6]
    lateral = 0.3 * smooth_signals(rng, n_frames, rate_hz, 1)[:, 0]
    tongue_height = {"TT": (0.3, 1.0), "TB": (0.8, 0.4), "TD": (1.0, 0.1)}  # (body, tip) shares
    positions = {}
    for name, (body_share, tip_share) in tongue_height.items():
        moved = np.tile(REST_MM[name], (n_frames, 1))
        moved[:, 0] += front_back
        moved[:, 1] += lateral
        moved[:, 2] += body_share * height + tip_share * tip
        positions[name] = moved
    lower = np.tile(REST_MM["LL"], (n_frames, 1))
    lower[:, 0] += protrusion
    lower[:, 2] -= aperture
    positions["LL"] = lower
    upper = np.tile(REST_MM["UL"], (n_frames, 1))
    upper[:, 0] += 0.7 * protrusion
    upper[:, 2] += raise_
    positions["UL"] = upper
    for name, share in JAW_SHARE.items():
        positions[name] = _rotate_about_condyle(positions[name], np.radians(share * jaw_deg))
    positions["articulators"] = np.column_stack([jaw_deg, front_back, height, tip, protrusion, aperture, raise_])
    return positions


def pos_take(duration_s, seed):
    """One AG501 take's frames as the file holds them.

    Returns
    -------
    ndarray, shape (n_frames, 16, 7), float32: per channel x, y, z, phi, theta, rms, extra.
    """
    rng = np.random.default_rng(seed)
    n_frames = round(duration_s * POS_RATE_HZ)
    moved = articulate(n_frames, POS_RATE_HZ, rng)
    frames = np.zeros((n_frames, POS_N_CHANNELS, 7))
    for number, name in POS_CHANNEL_NAMES.items():
        channel = frames[:, number - 1]
        if name in moved:
            channel[:, :3] = moved[name] + rng.normal(scale=NOISE_MM, size=(n_frames, 3))
            share = JAW_SHARE[name]
            # The sensor's axis tilts with the jaw it rides on.
            channel[:, 3] = rng.uniform(-30.0, 30.0) + rng.normal(scale=0.3, size=n_frames)
            channel[:, 4] = 80.0 - share * moved["articulators"][:, 0] + rng.normal(scale=0.3, size=n_frames)
            channel[:, 5] = rng.uniform(2.0, 6.0) + np.abs(rng.normal(scale=0.5, size=n_frames))
        elif name in POS_HEAD_SENSORS:
            channel[:, :3] = np.asarray(REST_MM[name]) + rng.normal(scale=NOISE_MM / 2, size=(n_frames, 3))
            channel[:, 3] = (90.0 if name == "HL" else -90.0) + rng.normal(scale=0.1, size=n_frames)
            channel[:, 4] = rng.normal(scale=0.1, size=n_frames)
            channel[:, 5] = rng.uniform(2.0, 4.0) + np.abs(rng.normal(scale=0.3, size=n_frames))
        else:  # the failing sensor: loose, noisy, and lost now and then
            walk = np.cumsum(rng.normal(scale=1.5, size=(n_frames, 3)), axis=0)
            channel[:, :3] = np.asarray(REST_MM[name]) + walk + rng.normal(scale=4.0, size=(n_frames, 3))
            channel[:, 3:5] = rng.uniform(-180.0, 180.0, size=(n_frames, 2))
            channel[:, 5] = rng.uniform(40.0, 300.0, size=n_frames)
            for start in rng.choice(n_frames - 40, size=3, replace=False):
                channel[start : start + int(rng.integers(10, 40)), :6] = np.nan
    return frames.astype("<f4")


def pos_session(seed=21):
    """The takes of the AG501 session: ``{"0021": frames, "0022": frames}`` (see :func:`pos_take`)."""
    return {name: pos_take(duration, seed + index) for index, (name, duration) in enumerate(POS_TAKES.items())}


def ag501_bytes(frames, *, rate_hz=POS_RATE_HZ):
    """An AG501 version 3 .pos file holding ``frames``, shape (n_frames, n_channels, 7)."""
    text = f"NumberOfChannels={frames.shape[1]}\nSamplingFrequencyHz={rate_hz:g}\n".encode("ascii")
    lines = POS_MAGIC + b"\n" + b"%08d\n" % POS_HEADER_BYTES + text
    if len(lines) > POS_HEADER_BYTES:
        raise ValueError(f"the header text takes {len(lines)} bytes, more than the {POS_HEADER_BYTES} it states")
    return lines.ljust(POS_HEADER_BYTES, b"\x00") + np.ascontiguousarray(frames, dtype="<f4").tobytes()


def write_pos_session(folder, seed=21):
    """Write ``0021.pos`` and ``0022.pos`` into ``folder``; returns their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, frames in pos_session(seed).items():
        path = folder / f"{name}.pos"
        path.write_bytes(ag501_bytes(frames))
        paths.append(path)
    return paths


def mocha_coords(seed=1):
    """The MOCHA-like take's coil positions in mm, before rounding to 1/100 mm.

    Returns
    -------
    ndarray, shape (n_frames, 7, 2): per coil (in ``MOCHA_COILS`` order) x anterior, y vertical.
    """
    rng = np.random.default_rng(seed)
    n_frames = round(MOCHA_DURATION_S * MOCHA_RATE_HZ)
    moved = articulate(n_frames, MOCHA_RATE_HZ, rng)
    incisor = np.tile(LOWER_INCISOR_MM, (n_frames, 1))
    moved["LI"] = _rotate_about_condyle(incisor, np.radians(moved["articulators"][:, 0]))
    velum = smooth_signals(rng, n_frames, MOCHA_RATE_HZ, 1, low_hz=0.3, high_hz=2.0)[:, 0]
    moved["VEL"] = np.asarray(VELUM_MM) + np.column_stack([-1.5 * velum, np.zeros(n_frames), 3.0 * velum])
    coords = np.stack([moved[name][:, [0, 2]] for name in MOCHA_COILS.values()], axis=1)
    return coords + rng.normal(scale=NOISE_MM, size=coords.shape)


def mocha_text(seed=1):
    """The EST ASCII track of the MOCHA-like take (header, then time, flag, x y per coil in 1/100 mm)."""
    coords = mocha_coords(seed)
    n_frames = coords.shape[0]
    channels = [f"{coil}_{axis}" for coil in MOCHA_COILS for axis in "xy"]
    header = [
        "EST_File Track",
        "DataType ascii",
        f"NumFrames {n_frames}",
        f"NumChannels {len(channels)}",
        "NumAuxChannels 0",
        "EqualSpace 1",
        "BreaksPresent true",
        "CommentChar ;",
        *[f"Channel_{index} {name}" for index, name in enumerate(channels)],
        "EST_Header_End",
    ]
    units = np.rint(coords.reshape(n_frames, -1) * 100).astype(int)
    flags = np.ones(n_frames, dtype=int)
    flags[MOCHA_BREAK] = 0
    units[MOCHA_BREAK] = 0
    rows = [
        f"{frame / MOCHA_RATE_HZ:.6f} {flag} " + " ".join(str(value) for value in values)
        for frame, (flag, values) in enumerate(zip(flags, units))
    ]
    return "\n".join(header + rows) + "\n"


#: Lines before the first frame in :func:`mocha_text` (the table reader's ``skip_rows``).
MOCHA_HEADER_LINES = 8 + 2 * len(MOCHA_COILS) + 1

#: The table reader's options for the MOCHA-like file: time, flag, then x, y per coil in 1/100 mm.
MOCHA_OPTIONS = {
    "skip_rows": MOCHA_HEADER_LINES,
    "time_column": 0,
    "valid_column": 1,
    "scale_to_mm": 0.01,
    "markers": {name: [2 + 2 * index, 3 + 2 * index] for index, name in enumerate(MOCHA_COILS.values())},
}
MOCHA_GUIDES = [["LI"], ["TT"], ["TB", "TD"], ["UL", "LL"]]


def mocha_config():
    """A minimal table session config for ``mocha/0001.ema`` (YAML text)."""
    markers = ", ".join(f"{name}: {columns}" for name, columns in MOCHA_OPTIONS["markers"].items())
    return f"""\
corpus:
  recordings: ["mocha/{MOCHA_STEM}.ema"]
  format: table
  options:
    skip_rows: {MOCHA_HEADER_LINES}
    time_column: 0
    valid_column: 1
    scale_to_mm: 0.01
    markers: {{{markers}}}
alignment:
  method: none
guide_sets:
  midsagittal:
    - {{name: jaw, markers: [LI]}}
    - {{name: tongue tip, markers: [TT]}}
    - {{name: tongue body, markers: [TB, TD]}}
    - {{name: lips, markers: [UL, LL]}}
"""


def write_mocha_session(folder, seed=1):
    """Write ``0001.ema`` into ``folder``; returns its path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{MOCHA_STEM}.ema"
    path.write_text(mocha_text(seed))
    return path
