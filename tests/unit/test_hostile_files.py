"""Hostile recording files: every reader refuses them with a RecordingError naming the file and
what is wrong, and decompression bombs are refused within bounded time and memory.

The files are made here, at test time, and never committed: MAT-file zlib bombs (one variable
that declares 3 GB, one that declares 800 bytes and inflates to 3 GB, thirty that declare
100 MB each), a char bomb, a C3D whose parameter section declares absurd sizes, TRC and table
files with huge declared sizes, cells that Python's ``float`` reads but no format writes (``1_0``,
``0x10``, ``inf``), a ``.pos`` file with an unknown header version, and truncated files. The
limits are those of :mod:`gnome.formats._common` (docs/formats.md).

Resource bounds are measured in a fresh interpreter: peak resident memory
(the address space's high-water mark, VmHWM, the interpreter with numpy and gnome included) at most
200 MB, and the read at most 1 s (10 s for the large C3D file that is read, not refused). Both
are bounds, not benchmarks: the refusals take a few milliseconds and a few MB, where the readers
before these limits took gigabytes and minutes.
"""

from __future__ import annotations

import json
import re
import struct
import subprocess
import sys
import tracemalloc
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import gnome.formats._common
import gnome.resources
from gnome.formats.matfile import MatFileError, load_mat
from gnome.io import read_recording
from gnome.recording import RecordingError

MIB = 1 << 20

#: Peak resident memory of the interpreter that reads a hostile file, and the CPU time of the read (process time, so another job on the machine does not count).
#: These bound resources, they are not speed targets: a bomb must be refused in under a second
#: within 200 MB (the readers before the limits took gigabytes and minutes), and the refusals
#: measured take about 10 ms, so a loaded machine stays far inside the bound.
PEAK_RSS_LIMIT_MB = 200
READ_SECONDS_LIMIT = 1.0
#: The same kind of bound for the C3D file of 1.2 billion empty strings, which is read, not
#: refused (about 0.2 s): looser, as it only has to tell a reader that skips the strings from one
#: that builds an object per string (minutes).
LARGE_READ_SECONDS_LIMIT = 10.0

#: The child's address space is capped so that a regression fails with MemoryError instead of
#: taking the machine's memory.
CHILD_ADDRESS_SPACE_BYTES = 1 << 30

# ------------------------------------------------------------------ MAT-file builders


def mat_header() -> bytes:
    text = b"MATLAB 5.0 MAT-file, written by gnome's hostile-file tests".ljust(116, b" ")
    return text + bytes(8) + struct.pack("<H", 0x0100) + b"IM"


def mat_element(data_type: int, payload: bytes, *, padded: bool = True) -> bytes:
    element = struct.pack("<II", data_type, len(payload)) + payload
    return element + bytes(-len(element) % 8) if padded else element


def mat_array_head(name: str, array_class: int, dims, data_type: int, n_data_bytes: int, *, declared=None) -> bytes:
    """The start of an miMATRIX element up to its data: tag, flags, dimensions, name, data tag.

    The tag declares ``declared`` bytes if given, else the true size of the element's content.
    """
    content = (
        mat_element(6, struct.pack("<II", array_class, 0))
        + mat_element(5, struct.pack(f"<{len(dims)}i", *dims))
        + mat_element(1, name.encode())
        + struct.pack("<II", data_type, n_data_bytes)
    )
    size = len(content) + n_data_bytes + (-n_data_bytes % 8) if declared is None else declared
    return struct.pack("<II", 14, size) + content


def _raw_deflate(data: bytes) -> bytes:
    """``data`` as raw deflate blocks that end byte-aligned and refer to nothing before them."""
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    return compressor.compress(data) + compressor.flush(zlib.Z_FULL_FLUSH)


def deflate_bomb(prefix: bytes, n_units: int, unit: bytes = bytes(MIB)) -> bytes:
    """A zlib stream of ``prefix`` then ``unit`` ``n_units`` times, built in milliseconds.

    One unit is compressed once and its blocks repeated: a MiB of zeros takes about 1 KB, the
    ratio (about 1000) of the bombs the readers must refuse.
    """
    checksum = zlib.adler32(prefix)
    if not any(unit):  # zeros: the sum a stays, b grows by a per byte
        low, high = checksum & 0xFFFF, checksum >> 16
        checksum = ((high + low * len(unit) * n_units) % 65521) << 16 | low
    else:
        for _ in range(n_units):
            checksum = zlib.adler32(unit, checksum)
    final_block = zlib.compressobj(9, zlib.DEFLATED, -15).flush()
    body = _raw_deflate(prefix) + _raw_deflate(unit) * n_units + final_block
    return b"\x78\xda" + body + struct.pack(">I", checksum)


def zlib_bomb(n_mib: int = 3000, *, declared=None) -> bytes:
    """A MAT-file with one compressed double array of ``n_mib`` MiB of zeros (about n_mib KB)."""
    n_bytes = n_mib * MIB
    head = mat_array_head("bomb", 6, (n_bytes // 8, 1), 9, n_bytes, declared=declared)
    return mat_header() + mat_element(15, deflate_bomb(head, n_mib), padded=False)


def many_variables_bomb(n_variables: int = 30, n_mib: int = 100) -> bytes:
    """A MAT-file of ``n_variables`` compressed arrays of ``n_mib`` MiB each, every one honest."""
    variables = []
    for index in range(n_variables):
        head = mat_array_head(f"part{index}", 6, (n_mib * MIB // 8, 1), 9, n_mib * MIB)
        variables.append(mat_element(15, deflate_bomb(head, n_mib), padded=False))
    return mat_header() + b"".join(variables)


def char_bomb(n_mib: int = 100) -> bytes:
    """A MAT-file with one compressed char array of one-character rows: 'a' as UTF-16, n_mib MiB."""
    n_chars = n_mib * MIB // 2
    head = mat_array_head("text", 4, (n_chars, 1), 4, 2 * n_chars)
    return mat_header() + mat_element(15, deflate_bomb(head, n_mib, b"a\x00" * (MIB // 2)), padded=False)


def char_rows(n_chars: int, *, compress: bool) -> bytes:
    """A MAT-file with one char array of ``n_chars`` one-character rows (UTF-16), within the limits."""
    data = b"a\x00" * n_chars
    element = mat_array_head("text", 4, (n_chars, 1), 4, len(data)) + data + bytes(-len(data) % 8)
    if compress:
        return mat_header() + mat_element(15, zlib.compress(element), padded=False)
    return mat_header() + element


# ---------------------------------------------------------------------- C3D builder


def c3d_file(*, n_frames=4, labels=("A", "B"), n_analog=0, extra=b"", junk_parameters=0, label_dims=None) -> bytes:
    """A float C3D file (Intel) of ``labels`` points and ``n_analog`` analog samples per frame,
    from the C3D.org specification.

    ``extra`` is appended to the POINT group's parameters as raw entries; ``junk_parameters``
    adds that many parameters of 65025 empty strings each (dimensions 0 x 255 x 255), which
    take 12 bytes apiece in the file.
    """

    def entry(group_id: int, name: str, content: bytes, *, last: bool = False) -> bytes:
        raw = name.encode()
        offset = 0 if last else 2 + len(content)
        return struct.pack("<bb", len(raw), group_id) + raw + struct.pack("<h", offset) + content

    def parameter(name, type_code, dims, payload, *, group=1, last=False):
        return entry(group, name, struct.pack("<bB", type_code, len(dims)) + bytes(dims) + payload + b"\x00", last=last)

    n_points = len(labels)
    width = max(len(label) for label in labels)
    junk = b"".join(parameter(f"J{index}", -1, [0, 255, 255], b"", group=2) for index in range(junk_parameters))
    body = (
        entry(-1, "POINT", b"\x00")
        + parameter("USED", 2, [], struct.pack("<h", n_points))
        + parameter("SCALE", 4, [], struct.pack("<f", -1.0))
        + parameter("RATE", 4, [], struct.pack("<f", 100.0))
        + extra
        + (entry(-2, "JUNK", b"\x00") + junk if junk_parameters else b"")
        + parameter("UNITS", -1, [2], b"mm")
    )
    labels_entry = parameter(
        "LABELS",
        -1,
        label_dims or [width, n_points],
        b"".join(label.ljust(width).encode() for label in labels),
        last=True,
    )
    n_blocks = -(-(4 + len(body) + len(labels_entry)) // 512)
    section = (bytes([1, 0x50, min(n_blocks, 255), 84]) + body + labels_entry).ljust(n_blocks * 512, b"\x00")
    header = bytearray(512)
    header[0], header[1] = 2, 0x50
    header[2:12] = struct.pack("<5H", n_points, n_analog, 1, n_frames, 10)
    header[12:16] = struct.pack("<f", -1.0)
    header[16:20] = struct.pack("<2H", 2 + n_blocks, 0)
    header[20:24] = struct.pack("<f", 100.0)
    rng = np.random.default_rng(3)
    points = np.concatenate([rng.uniform(-100, 100, (n_frames, n_points, 3)), np.zeros((n_frames, n_points, 1))], 2)
    frames = np.concatenate([points.reshape(n_frames, -1), np.full((n_frames, n_analog), 7.0)], axis=1)
    return bytes(header) + section + frames.astype("<f4").tobytes()


# ------------------------------------------------------------------ text and .pos builders


def trc_text(*, frames="3", markers="2", cell="10") -> str:
    """A TRC file of 3 frames of TT and UL; line 3 declares ``frames`` and ``markers``, line 7
    (the first frame) holds ``cell`` in column 3."""
    lines = [
        "PathFileType\t4\t(X/Y/Z)\ttake.trc",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits",
        f"100\t100\t{frames}\t{markers}\tmm",
        "Frame#\tTime\tTT\t\t\tUL\t\t",
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2",
        "",
        f"1\t0.00\t{cell}\t20\t30\t40\t50\t60",
        "2\t0.01\t11\t21\t31\t41\t51\t61",
        "3\t0.02\t12\t22\t32\t42\t52\t62",
    ]
    return "\n".join(lines) + "\n"


VICON_TEXT = (
    "Trajectories\n100\n,,S:TT,,,S:UL,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n"
    "1,0,10.5,-20.25,30,1,2,3\n2,0,{cell},-21.25,31,4,5,6\n"
)

TABLE_TEXT = "0.00 1 10.0 20.0 30.0 40.0\n0.01 1 {cell} 21.0 31.0 41.0\n0.02 1 12.0 22.0 32.0 42.0\n"
TABLE_OPTIONS = {"time_column": 0, "markers": {"TT": [2, 3], "UL": [4, 5]}}


def ag501(header_line: bytes = b"AG50xDATA_V003", *, n_channels: str = "2", n_frames: int = 3) -> bytes:
    text = f"NumberOfChannels={n_channels}\nSamplingFrequencyHz=250\n".encode("latin-1")
    size = len(header_line) + 1 + 11 + len(text)
    frames = np.random.default_rng(5).uniform(-50, 50, (n_frames, 2, 7)).astype("<f4")
    return header_line + b"\n" + b"%010d\n" % size + text + frames.tobytes()


# ------------------------------------------------------------------------ the corpus


@dataclass(frozen=True)
class Hostile:
    """A hostile file: how to make it, how to read it, and the error it must get."""

    name: str
    suffix: str
    build: Callable[[], bytes]
    expected: str  # a regular expression the message must match after the file's name
    format: str | None = None
    options: dict = field(default_factory=dict)


CORPUS = [
    # MAT-files (MVIEW)
    Hostile(
        "mat-zlib-bomb-3GB-declared",
        ".mat",
        zlib_bomb,
        r"cannot be read as a MAT-file \(1 compressed variable\(s\), inflated, would take 3145728\d+ bytes, "
        r"past the \d+ bytes the parser builds from a file of \d+ bytes",
    ),
    Hostile(
        "mat-zlib-bomb-800-bytes-declared",
        ".mat",
        lambda: zlib_bomb(declared=800),
        r"compressed variable 1: compressed data expand past the 808 bytes their tag declares",
    ),
    Hostile(
        "mat-thirty-honest-variables",
        ".mat",
        many_variables_bomb,
        r"30 compressed variable\(s\), inflated, would take 3145729920 bytes",
    ),
    Hostile("mat-char-bomb", ".mat", char_bomb, r"1 compressed variable\(s\), inflated, would take 1048576\d\d bytes"),
    Hostile(
        "mat-compressed-stream-cut-short",
        ".mat",
        lambda: mat_header()
        + mat_element(15, zlib.compress(bytes(mat_array_head("x", 6, (4, 1), 9, 32)) + bytes(32))[:-9]),
        r"compressed variable 1: compressed data are cut short",
    ),
    Hostile(
        "mat-file-cut-short",
        ".mat",
        lambda: char_rows(1000, compress=False)[:-100],
        r"top level: the variable at byte 128 claims \d+ bytes, past the end of its container",
    ),
    Hostile(
        "mat-dimensions-larger-than-data",
        ".mat",
        lambda: mat_header() + mat_array_head("x", 6, (1 << 30, 1 << 30), 9, 16) + bytes(16),
        r"variable > x: 16 bytes of data for 1152921504606846976 values of 8 bytes",
    ),
    # C3D
    Hostile(
        "c3d-parameter-data-past-the-section",
        ".c3d",
        lambda: c3d_file(label_dims=[255, 255, 255, 255]),
        r"parameter 'LABELS': its 4228250625 bytes of data run past the parameter's end",
    ),
    Hostile(
        "c3d-parameter-with-a-billion-strings",
        ".c3d",
        lambda: c3d_file(
            extra=struct.pack("<bb", 1, 1) + b"X" + struct.pack("<hbB", 9, -1, 5) + bytes([0, 255, 255, 255, 255])
        ),
        r"parameter 'X': 4228250625 strings, more than 65535",
    ),
    Hostile(
        "c3d-parameter-pointing-past-the-section",
        ".c3d",
        lambda: c3d_file(extra=struct.pack("<bb", 1, 1) + b"X" + struct.pack("<hbB", 30000, 2, 0) + bytes(3)),
        r"parameter 'X' at byte \d+ points to byte \d+, outside the section",
    ),
    Hostile(
        "c3d-cut-short",
        ".c3d",
        lambda: c3d_file(n_frames=40)[:-100],
        r"truncated, the header announces 40 frames but only 36 could be read",
    ),
    # TRC
    Hostile(
        "trc-a-quadrillion-markers",
        ".trc",
        lambda: trc_text(markers=10**15).encode(),
        r"NumMarkers is 1000000000000000 but line 4 names no marker in column\(s\) 9, 12, 15, 18, 21 \.\.\.",
    ),
    Hostile(
        "trc-a-trillion-frames",
        ".trc",
        lambda: trc_text(frames=10**12).encode(),
        r"NumFrames 1000000000000 x NumMarkers 2 coordinates would take 96000000000000 bytes, more than a reader "
        r"builds from this file: \d+ bytes for a file of \d+ bytes \(32 bytes per byte of file",
    ),
    Hostile(
        "trc-frames-beyond-a-long",
        ".trc",
        lambda: trc_text(frames="9" * 5000).encode(),
        r"NumFrames '9{20}' is not a whole number",
    ),
    Hostile(
        "trc-superscript-digit", ".trc", lambda: trc_text(frames="²").encode(), r"NumFrames '²' is not a whole number"
    ),
    Hostile(
        "trc-underscore",
        ".trc",
        lambda: trc_text(cell="1_0").encode(),
        r"line 7, column 3: '1_0' is not a number \(a decimal",
    ),
    Hostile("trc-hex", ".trc", lambda: trc_text(cell="0x10").encode(), r"line 7, column 3: '0x10' is not a number"),
    Hostile("trc-inf", ".trc", lambda: trc_text(cell="inf").encode(), r"line 7, column 3: 'inf' is not a number"),
    Hostile(
        "trc-overflow", ".trc", lambda: trc_text(cell="1e999").encode(), r"line 7, column 3: '1e999' is not a number"
    ),
    Hostile(
        "trc-arabic-digits", ".trc", lambda: trc_text(cell="١٢").encode(), r"line 7, column 3: '١٢' is not a number"
    ),
    Hostile(
        "trc-cut-short",
        ".trc",
        lambda: trc_text().encode()[:-5],
        r"truncated, the last line \(9\) stops after 7 of 8 cells",
    ),
    # Vicon CSV
    Hostile(
        "vicon-underscore",
        ".csv",
        lambda: VICON_TEXT.format(cell="1_1").encode(),
        r"line 7, column 3: '1_1' is not a number",
    ),
    Hostile(
        "vicon-hex",
        ".csv",
        lambda: VICON_TEXT.format(cell="0x1A").encode(),
        r"line 7, column 3: '0x1A' is not a number",
    ),
    Hostile(
        "vicon-infinity",
        ".csv",
        lambda: VICON_TEXT.format(cell="-Infinity").encode(),
        r"line 7, column 3: '-Infinity' is not",
    ),
    Hostile(
        "vicon-cut-short",
        ".csv",
        lambda: VICON_TEXT.format(cell="1").encode()[:60],
        r"truncated, the Trajectories section \(line 1\) ends inside its header",
        format="vicon-csv",
    ),
    # tables
    Hostile(
        "table-underscore",
        ".txt",
        lambda: TABLE_TEXT.format(cell="1_0").encode(),
        r"line 2, column 2: '1_0' is not a number",
        "table",
        TABLE_OPTIONS,
    ),
    Hostile(
        "table-hex",
        ".txt",
        lambda: TABLE_TEXT.format(cell="0x10").encode(),
        r"line 2, column 2: '0x10' is not a number",
        "table",
        TABLE_OPTIONS,
    ),
    Hostile(
        "table-inf",
        ".txt",
        lambda: TABLE_TEXT.format(cell="inf").encode(),
        r"line 2, column 2: 'inf' is not a number",
        "table",
        TABLE_OPTIONS,
    ),
    Hostile(
        "table-nan-when-not-a-missing-value",
        ".txt",
        lambda: TABLE_TEXT.format(cell="nan").encode(),
        r"line 2, column 2: 'nan' is not a number",
        "table",
        {**TABLE_OPTIONS, "missing_values": [""]},
    ),
    Hostile(
        "table-column-a-billion-away",
        ".txt",
        lambda: TABLE_TEXT.format(cell="1").encode(),
        r"line 1 has 6 columns, the mapping needs 1000000001 \(a truncated file\?\)",
        "table",
        {"rate_hz": 100, "markers": {"TT": [2, 10**9]}},
    ),
    Hostile(
        "table-cut-short",
        ".txt",
        lambda: TABLE_TEXT.format(cell="1").encode()[:-12],
        r"line 3 has 4 columns, the mapping needs 6 \(a truncated file\?\)",
        "table",
        TABLE_OPTIONS,
    ),
    # Carstens .pos
    Hostile(
        "pos-ag49-header",
        ".pos",
        lambda: ag501(b"AG49xDATA_V003"),
        r"wrong magic line, the file starts with the header line 'AG49xDATA_V003', which is not a known \.pos "
        r"version \(known: 'AG50xDATA_V003' \(AG501\); AG500 files have no header\)",
    ),
    Hostile(
        "pos-other-text-header",
        ".pos",
        lambda: ag501(b"EMA POSITION DATA v2"),
        r"the header line 'EMA POSITION DATA v2', which is not a known \.pos version",
    ),
    Hostile(
        "pos-superscript-channel-count",
        ".pos",
        lambda: ag501(n_channels="²"),
        r"NumberOfChannels '²' is not a number of channels from 1 to 1024",
    ),
    Hostile(
        "pos-cut-short",
        ".pos",
        lambda: ag501()[:-5],
        r"its 163 bytes of data are not a whole number of frames of 56 bytes .*truncated or corrupt",
    ),
]


@pytest.mark.parametrize("hostile", CORPUS, ids=[hostile.name for hostile in CORPUS])
def test_each_hostile_file_gets_its_error(tmp_path, hostile):
    path = tmp_path / f"{hostile.name}{hostile.suffix}"
    path.write_bytes(hostile.build())
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*" + hostile.expected):
        read_recording(path, format=hostile.format, **hostile.options)


def test_the_bombs_are_well_formed_when_small():
    """The bomb builders make valid files: small ones, given room, inflate to their arrays."""
    values = load_mat(zlib_bomb(n_mib=2), max_bytes=4 * MIB)["bomb"]
    assert values.shape == (2 * MIB // 8, 1) and not values.any()
    text = load_mat(char_bomb(n_mib=1), max_bytes=16 * MIB)["text"]
    assert text.shape == (MIB // 2,) and set(text[:100].tolist()) == {"a"}
    assert len(load_mat(many_variables_bomb(n_variables=2, n_mib=1), max_bytes=4 * MIB)) == 2
    # Without the room, the default limit of 32 bytes per byte of file refuses them.
    with pytest.raises(
        MatFileError, match=r"would take 2097216 bytes, past the \d+ bytes the parser builds from a file"
    ):
        load_mat(zlib_bomb(n_mib=2))


# ------------------------------------------------------------- time and memory, measured

CHILD = r"""
import json, resource, sys, time


def peak_kb():
    # VmHWM belongs to this process's address space; ru_maxrss would carry over the peak of
    # the process that started it (the test runner), since Linux keeps it across exec.
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])


limit = int(sys.argv[3])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
from gnome.io import read_recording
from gnome.recording import RecordingError
before = peak_kb()
started = time.process_time()
try:
    recording = read_recording(sys.argv[1], **json.loads(sys.argv[2]))
    outcome = {"error": None, "shape": list(recording.coords.shape)}
except RecordingError as error:
    outcome = {"error": str(error)}
outcome["seconds"] = time.process_time() - started
outcome["before_mb"] = before / 1024
outcome["peak_mb"] = peak_kb() / 1024
print(json.dumps(outcome))
"""


def read_in_child(path: Path, **options) -> dict:
    """Read ``path`` in a fresh interpreter: the error (or shape), seconds, peak RSS in MB before
    the read (the interpreter, numpy and gnome) and after."""
    result = subprocess.run(
        [sys.executable, "-c", CHILD, str(path), json.dumps(options), str(CHILD_ADDRESS_SPACE_BYTES)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout)


BOMBS = {
    "mat-zlib-bomb-3GB-declared": (zlib_bomb, r"would take 3145728\d+ bytes"),
    "mat-zlib-bomb-800-bytes-declared": (lambda: zlib_bomb(declared=800), r"expand past the 808 bytes"),
    "mat-thirty-honest-variables": (many_variables_bomb, r"30 compressed variable\(s\)"),
    "mat-char-bomb": (char_bomb, r"would take 1048576\d\d bytes"),
}


@pytest.mark.parametrize("name", sorted(BOMBS))
def test_bombs_are_refused_in_a_second_within_200_mb(tmp_path, name):
    build, expected = BOMBS[name]
    path = tmp_path / f"{name}.mat"
    path.write_bytes(build())
    size = path.stat().st_size
    if name == "mat-char-bomb":
        assert 90_000 < size < 110_000  # the 100 KB char bomb
    else:
        assert 2_900_000 < size < 3_300_000  # the 3 MB bombs
    outcome = read_in_child(path)
    assert outcome["error"] is not None and str(path) in outcome["error"]
    assert re.search(expected, outcome["error"]), outcome["error"]
    assert outcome["seconds"] < READ_SECONDS_LIMIT, outcome
    assert outcome["peak_mb"] < PEAK_RSS_LIMIT_MB, outcome


def test_a_char_array_within_the_limits_is_decoded_without_an_object_per_character(tmp_path):
    """A 3 MB file of 1.5 million one-character rows (before: one Python string per character)."""
    path = tmp_path / "rows.mat"
    path.write_bytes(char_rows(1_500_000, compress=False))
    outcome = read_in_child(path)
    assert "holds no struct array (variables: text)" in outcome["error"]
    assert outcome["seconds"] < READ_SECONDS_LIMIT, outcome
    assert outcome["peak_mb"] < PEAK_RSS_LIMIT_MB, outcome


def test_a_flood_of_blank_lines_costs_a_chunk_of_lines_at_a_time(tmp_path):
    """A million lines of two spaces before the data: split a chunk at a time, not into a
    million strings at once (which took 60 MB more, 20 times the file)."""
    path = tmp_path / "flood.txt"
    path.write_bytes(b"  \n" * 1_000_000 + TABLE_TEXT.format(cell="11.0").encode())
    outcome = read_in_child(path, format="table", **TABLE_OPTIONS)
    assert outcome["error"] is None and outcome["shape"] == [3, 2, 2]
    size_mb = path.stat().st_size / MIB
    assert outcome["peak_mb"] - outcome["before_mb"] < 2 * size_mb + 10, outcome  # the bytes and the text


def test_a_parameter_section_of_empty_string_lists_costs_nothing(tmp_path):
    """19 000 parameters of 65 025 empty strings each (1.2 billion strings, 230 KB of file)."""
    path = tmp_path / "strings.c3d"
    path.write_bytes(c3d_file(junk_parameters=19_000))
    outcome = read_in_child(path)
    assert outcome["error"] is None and outcome["shape"] == [4, 2, 3]
    assert outcome["seconds"] < LARGE_READ_SECONDS_LIMIT, outcome
    assert outcome["peak_mb"] < PEAK_RSS_LIMIT_MB, outcome


# --------------------------------------------------- the memory multiple of ordinary reads


def traced_peak(read, *args, **options):
    """(result, peak bytes traced by tracemalloc during the call)."""
    tracemalloc.start()
    try:
        result = read(*args, **options)
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("kind", ["c3d-with-analog", "pos", "mview"])
def test_a_read_takes_the_file_what_it_inflates_and_twice_the_coordinates(tmp_path, kind):
    """The documented bound of an ordinary read (docs/formats.md), measured with tracemalloc."""
    rng = np.random.default_rng(8)
    inflated = 0
    if kind == "c3d-with-analog":
        # 60 analog samples per frame beside 10 points: only the points' x, y, z are converted.
        path = tmp_path / "take.c3d"
        path.write_bytes(c3d_file(n_frames=20_000, labels=[f"M{index}" for index in range(10)], n_analog=60))
    elif kind == "pos":
        path = tmp_path / "take.pos"
        text = b"NumberOfChannels=24\nSamplingFrequencyHz=250\n"
        frames = rng.uniform(-50, 50, (40_000, 24, 7)).astype("<f4")
        path.write_bytes(b"AG50xDATA_V003\n" + b"%010d\n" % (15 + 11 + len(text)) + text + frames.tobytes())
    else:
        n_frames = 40_000
        entries = np.zeros((1, 8), dtype=[("NAME", "O"), ("SRATE", "O"), ("SIGNAL", "O")])
        for index in range(8):
            entries[0, index]["NAME"], entries[0, index]["SRATE"] = f"S{index}", 100.0
            entries[0, index]["SIGNAL"] = rng.uniform(-50, 50, (n_frames, 6))
        path = tmp_path / "take.mat"
        scipy.io.savemat(path, {"take": entries}, do_compression=True)
        inflated = 8 * n_frames * 6 * 8
    recording, peak = traced_peak(read_recording, path)
    size, coords = path.stat().st_size, recording.coords.nbytes
    assert coords > 4 * MIB
    assert peak <= size + inflated + 2 * coords + MIB, (peak, size, inflated, coords)


def test_files_larger_than_the_limit_are_refused_before_they_are_read(tmp_path, monkeypatch):
    path = tmp_path / "take.trc"
    path.write_text(trc_text())
    monkeypatch.setattr(gnome.formats._common, "MAX_FILE_BYTES", 100)
    with pytest.raises(RecordingError, match=re.escape(str(path)) + r"': is \d+ bytes, more than the 100 bytes"):
        read_recording(path)


# ------------------------------------------------- the reading rules' declared memory holds

RULES = Path(__file__).resolve().parents[2] / "workflow" / "rules"


def declared_memory(rule: str):
    """The ``mem_mb`` declaration of a rule as its .smk file writes it, built as Snakemake builds it."""
    text = "".join(path.read_text() for path in sorted(RULES.glob("*.smk")))
    block = re.search(rf"^rule {rule}:\n(.*?)(?=^rule |\Z)", text, re.M | re.S).group(1)
    call = re.search(r"^        mem_mb=(recording_memory\(floor_mb=\d+, work_copies=\d+\)),$", block, re.M)
    assert call, f"rule {rule} must declare mem_mb=recording_memory(...)"
    return eval(call.group(1), {"recording_memory": gnome.resources.recording_memory}), call.group(1)


def mview_near_the_ratio(path: Path, *, n_frames: int, n_sensors: int = 8, every: int = 40) -> None:
    """An MVIEW file that inflates about 30 times (the limit is 32): constant signals with a
    random row every ``every`` rows, compressed."""
    rng = np.random.default_rng(3)
    entries = np.zeros((1, n_sensors), dtype=[("NAME", "O"), ("SRATE", "O"), ("SIGNAL", "O")])
    for index in range(n_sensors):
        signal = np.full((n_frames, 3), 10.0 * (index + 1))
        signal[::every] = rng.uniform(-50, 50, signal[::every].shape)
        entries[0, index]["NAME"], entries[0, index]["SRATE"] = f"S{index}", 100.0
        entries[0, index]["SIGNAL"] = signal
    scipy.io.savemat(path, {"take": entries}, do_compression=True)


@pytest.mark.parametrize("rule", ["check_session", "clean_recordings"])
def test_a_read_at_the_compression_limit_stays_within_the_rules_declared_memory(tmp_path, rule):
    """A 2.5 MB MVIEW file inflating 30 times (77 MB of coordinates) read in a fresh interpreter:
    its peak resident memory is within the rule's declared mem_mb, and the read's own part within
    the read term of gnome.resources (file + inflated + twice the coordinates)."""
    path = tmp_path / "near-limit.mat"
    n_frames, n_sensors = 400_000, 8
    mview_near_the_ratio(path, n_frames=n_frames, n_sensors=n_sensors)
    size = path.stat().st_size
    inflated = n_frames * n_sensors * 3 * 8
    assert 28 < inflated / size < gnome.formats._common.MAX_COMPRESSION_RATIO
    outcome = read_in_child(path, check_units=False)
    assert outcome["error"] is None and outcome["shape"] == [n_frames, n_sensors, 3], outcome
    memory, call = declared_memory(rule)
    declared = memory({}, {"recordings": [str(path)], "library": []})
    assert declared >= gnome.resources.INTERPRETER_MB + gnome.resources.read_peak_bytes(size) / MIB
    assert outcome["peak_mb"] <= declared, (call, declared, outcome)
    assert outcome["peak_mb"] - outcome["before_mb"] <= gnome.resources.read_peak_bytes(size) / MIB, outcome
    assert outcome["before_mb"] <= gnome.resources.INTERPRETER_MB, outcome
