"""Carstens AG500 and AG501 electromagnetic articulography position files (.pos).

AG501. The file starts with a text header::

    AG50xDATA_V003
    00000123                   (the header's total size in bytes, 8 decimal digits as the
                                AG501 software writes it; other digit counts are read too)
    NumberOfChannels=16
    SamplingFrequencyHz=250
    ...                        (more key=value lines, then padding up to the size)

followed by the frames: for each frame and each channel, seven little-endian
float32 values x, y, z (mm), phi, theta (degrees), rms and an extra value.

AG500. The file has no header: frames of 12 channels x 7 little-endian float32
values, in the same order, at 200 Hz.

A ``NaN`` coordinate is a missing sample. Channels are numbered from 1 and named
``ch1``, ``ch2``, ... unless a mapping names them.

Versions. The first line ``AG50xDATA_V003`` is the only header version known
here (:data:`KNOWN_HEADERS`). A file that starts with any other header line (the
letters ``AG`` and two more letters or digits, or a line of 8 or more printable
ASCII characters and a line break) is refused, naming the line it found, rather
than read as headerless AG500 data: its header would become a frame of absurd
coordinates. Headerless AG500 data start like that by chance about once in a
million files.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..recording import Recording, RecordingError
from ._common import decimal, file_label, iter_lines, read_whole, whole_number

KIND = "Carstens .pos"
AG501_MAGIC = b"AG50xDATA_V003"
AG500_CHANNELS = 12
AG500_RATE_HZ = 200.0
VALUES_PER_CHANNEL = 7  # x, y, z, phi, theta, rms, extra
FLOAT_BYTES = 4

#: A header announcing more channels than this is taken as corrupt.
MAX_CHANNELS = 1024

#: First lines of the headers this reader knows, and the model each belongs to.
KNOWN_HEADERS = {AG501_MAGIC: "AG501"}

#: How a header line starts, as opposed to float32 data: ``AG`` and two letters or
#: digits, or 8 to 62 printable ASCII characters ending in a line break.
HEADER_LIKE = re.compile(rb"AG[0-9A-Za-z]{2}|[\x20-\x7e]{8,62}\r?\n")


def _header_line(data: bytes) -> bytes | None:
    """The first line of ``data`` (at most 64 bytes, without the line break) if the file
    starts like a text header, else None (headerless AG500 data)."""
    if not HEADER_LIKE.match(data):
        return None
    end = data.find(b"\n", 0, 64)
    return data[: end if end >= 0 else 64].rstrip(b"\r")


def _ag501_header(data: bytes, label: str) -> tuple[int, float, int]:
    """(number of channels, rate in Hz, header size in bytes) of an AG501 file."""
    first_end = data.find(b"\n", 0, 64)
    second_end = data.find(b"\n", first_end + 1, first_end + 1 + 32)
    size_text = data[first_end + 1 : second_end if second_end >= 0 else first_end + 1].strip()
    header_size = whole_number(size_text.decode("latin-1"))
    if second_end < 0 or header_size is None:
        raise RecordingError(
            f"{label}: the second line should be the header size in decimal digits, got {size_text[:20]!r}"
        )
    if header_size < second_end + 1 or header_size > len(data):
        raise RecordingError(
            f"{label}: header size {header_size} bytes does not fit a file of {len(data)} bytes "
            f"(the header text alone takes {second_end + 1}); truncated or corrupt"
        )
    text = data[second_end + 1 : header_size].split(b"\x00", 1)[0].decode("latin-1")
    entries = {}
    for _, line in iter_lines(text):
        key, equals, value = line.partition("=")
        if equals and key.strip() in ("NumberOfChannels", "SamplingFrequencyHz"):
            entries[key.strip()] = value.strip()
    absent = [key for key in ("NumberOfChannels", "SamplingFrequencyHz") if key not in entries]
    if absent:
        raise RecordingError(f"{label}: the header lacks {', '.join(absent)}")
    channels_text = entries["NumberOfChannels"]
    n_channels = whole_number(channels_text, max_digits=9)
    if n_channels is None or not 1 <= n_channels <= MAX_CHANNELS:
        raise RecordingError(
            f"{label}: NumberOfChannels {channels_text[:20]!r} is not a number of channels from 1 to {MAX_CHANNELS}"
        )
    try:
        rate_hz = decimal(entries["SamplingFrequencyHz"])
    except ValueError:
        rate_hz = math.nan
    if not math.isfinite(rate_hz) or rate_hz <= 0:
        raise RecordingError(
            f"{label}: SamplingFrequencyHz {entries['SamplingFrequencyHz'][:20]!r} is not a positive number"
        )
    return n_channels, rate_hz, header_size


def _channel_number(key, label: str, n_channels: int, option: str) -> int:
    text = str(key).strip()
    match = re.fullmatch(r"(?:ch)?(\d+)", text, flags=re.IGNORECASE)
    if isinstance(key, bool) or match is None:
        raise RecordingError(f"{label}: {option}: {key!r} is not a channel number")
    number = int(match.group(1))
    if not 1 <= number <= n_channels:
        raise RecordingError(f"{label}: {option} names channel {number}, but the file has channels 1 to {n_channels}")
    return number


def _selection(channels, drop, label: str, n_channels: int) -> list[tuple[int, str]]:
    """(channel number, marker name) pairs to keep, in output order."""
    if channels is None:
        chosen = [(number, f"ch{number}") for number in range(1, n_channels + 1)]
    elif isinstance(channels, Mapping):
        chosen = [
            (_channel_number(key, label, n_channels, "channels"), str(name))
            for key, name in channels.items()
            if name is not None
        ]
    elif isinstance(channels, Sequence) and not isinstance(channels, str):
        if len(channels) > n_channels:
            raise RecordingError(
                f"{label}: channels lists {len(channels)} names, but the file has {n_channels} channels"
            )
        chosen = [(index + 1, str(name)) for index, name in enumerate(channels) if name is not None and str(name) != ""]
    else:
        raise RecordingError(
            f"{label}: channels must be a mapping {{channel number: name}} or a list of names, "
            f"got {type(channels).__name__}"
        )
    numbers = [number for number, _ in chosen]
    twice = sorted({number for number in numbers if numbers.count(number) > 1})
    if twice:
        raise RecordingError(f"{label}: channels maps channel(s) {twice} more than once")
    if drop:
        if isinstance(drop, (str, int)):
            drop = [drop]
        names = {name: number for number, name in chosen}
        dropped = set()
        for item in drop:
            if isinstance(item, str) and item in names:
                dropped.add(names[item])
            else:
                dropped.add(_channel_number(item, label, n_channels, "drop"))
        chosen = [(number, name) for number, name in chosen if number not in dropped]
    if not chosen:
        raise RecordingError(f"{label}: no channel is left to read (channels and drop leave none)")
    return chosen


def read_pos(
    path: str | os.PathLike,
    *,
    channels: Mapping | Sequence | None = None,
    drop: Sequence | None = None,
) -> Recording:
    """Read a Carstens AG500 or AG501 .pos file.

    The model is told by the first line: ``AG50xDATA_V003`` makes an AG501 file
    (header as in the module notes), another header line is refused (see the
    module notes), and data without a header are a headerless AG500 file (12
    channels, 200 Hz).

    Parameters
    ----------
    path : str or path-like
        The .pos file.
    channels : mapping or list, optional
        Names for the channels: ``{1: "TT", 2: "UL"}`` (keys channel numbers from 1,
        as int or as text such as ``"3"`` or ``"ch3"``), or a list whose i-th name
        is channel i + 1 (``None`` or ``""`` skips a channel). With a mapping or a
        list only the named channels are kept, in the mapping's order. By default
        every channel is kept as ``ch1``, ``ch2``, ...
    drop : list, optional
        Channels to leave out, by number (or ``"ch3"``) or by their given name.

    Returns
    -------
    Recording
        ``coords`` (n_frames, n_channels kept, 3) in mm, NaN where a coordinate is
        NaN; ``markers`` the channel names; ``rate_hz`` SamplingFrequencyHz (AG501)
        or 200 (AG500); ``source`` the path. The angles, rms and extra values are
        not returned.

    Raises
    ------
    RecordingError
        If the file is empty, starts with a header of an unknown version, an
        AG501 header is malformed (bad size line, a missing or invalid
        NumberOfChannels or SamplingFrequencyHz),
        the data are not a whole number of frames (truncated or corrupt), a mapping
        names a channel the file does not have, or names repeat; the message names
        the file.
    """
    path = Path(path)
    data = read_whole(path, KIND)
    first_line = _header_line(data)
    if first_line is not None:
        if first_line not in KNOWN_HEADERS:
            known = ", ".join(f"{line.decode()!r} ({model})" for line, model in KNOWN_HEADERS.items())
            raise RecordingError(
                f"{file_label(KIND, path)}: wrong magic line, the file starts with the header line "
                f"{first_line[:40].decode('latin-1')!r}, which is not a known .pos version "
                f"(known: {known}; AG500 files have no header)"
            )
        model = KNOWN_HEADERS[first_line]
        label = file_label(f"Carstens {model} .pos", path)
        n_channels, rate_hz, header_size = _ag501_header(data, label)
    else:
        model = "AG500"
        label = file_label(f"Carstens {model} .pos", path)
        n_channels, rate_hz, header_size = AG500_CHANNELS, AG500_RATE_HZ, 0
    body = memoryview(data)[header_size:]
    frame_bytes = n_channels * VALUES_PER_CHANNEL * FLOAT_BYTES
    if len(body) == 0:
        raise RecordingError(f"{label}: has no frames")
    if len(body) % frame_bytes:
        raise RecordingError(
            f"{label}: its {len(body)} bytes of data are not a whole number of frames of {frame_bytes} bytes "
            f"({n_channels} channels x {VALUES_PER_CHANNEL} float32); truncated or corrupt"
        )
    chosen = _selection(channels, drop, label, n_channels)
    names = [name for _, name in chosen]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise RecordingError(f"{label}: channel names are repeated: {', '.join(repeated)}")
    frames = np.frombuffer(body, "<f4").reshape(-1, n_channels, VALUES_PER_CHANNEL)  # a view of the file
    coords = np.empty((frames.shape[0], len(chosen), 3))
    with np.errstate(invalid="ignore"):  # signalling NaNs warn when widened
        for position, (number, _) in enumerate(chosen):
            coords[:, position] = frames[:, number - 1, :3]
    return Recording(coords=coords, markers=names, rate_hz=rate_hz, source=str(path))
