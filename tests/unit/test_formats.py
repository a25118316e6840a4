"""Tests of the recording readers in gnome.formats (TRC, Vicon CSV, Carstens .pos, MVIEW, tables).

Every format is read from files the tests write to the format's description (in each
reader's module notes), plus the real Haskins MVIEW files where they are present.
Every reader is fuzzed: truncated or corrupted files give a Recording or a
RecordingError, nothing else, and quickly.
"""

from __future__ import annotations

import itertools
import re
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from hypothesis_profiles import examples

import gnome.formats.trc
from gnome.formats.matfile import MatFileError, MatStructArray, load_mat
from gnome.io import detect_format, read_recording, write_c3d, write_trc
from gnome.recording import Recording, RecordingError

# TRC keeps 6 decimals (5e-7 mm); C3D float32 keeps about 6.1e-5 mm below 1024 mm.
ROUND_TRIP_TOLERANCE_MM = 1e-4

HASKINS = Path(__file__).resolve().parents[3] / "shared" / "data" / "haskins-ieee-ema"
HASKINS_FILES = {"F01_B01_S01_R01_N.mat": 262, "M01_B01_S01_R01_N.mat": 270}
HASKINS_SENSORS = ["TR", "TB", "TT", "UL", "LL", "ML", "JAW", "JAWL"]
SENTENCE = "The birch canoe slid on the smooth planks."

needs_haskins = pytest.mark.skipif(
    not HASKINS.is_dir(),
    reason=f"the Haskins IEEE EMA sample files are not at {HASKINS} (they are not part of the repository)",
)


def assert_same_coords(read, written, tolerance=ROUND_TRIP_TOLERANCE_MM):
    np.testing.assert_array_equal(np.isnan(read), np.isnan(written))
    np.testing.assert_allclose(read, written, rtol=0, atol=tolerance, equal_nan=True)


# --------------------------------------------------------------------------- TRC

TRC_TEXT = (
    "PathFileType\t4\t(X/Y/Z)\tspeaker.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
    "120.00\t120.00\t3\t2\t{units}\t120.00\t1\t3\n"
    "Frame#\tTime\tTT\t\t\tUL\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n"
    "1\t0.000\t10.5\t-20.25\t30\t1\t2\t3\n"
    "2\t0.008\t11.5\t-21.25\t31\t\t\t\n"
    "3\t0.017\t12.5\t-22.25\t32\t4\t5\t6\n"
)
TRC_COORDS = np.array(
    [[[10.5, -20.25, 30], [1, 2, 3]], [[11.5, -21.25, 31], [np.nan] * 3], [[12.5, -22.25, 32], [4, 5, 6]]]
)


@pytest.mark.parametrize(("units", "factor"), [("mm", 1.0), ("cm", 10.0), ("m", 1000.0)])
def test_trc_is_read_with_units_and_gaps(tmp_path, units, factor):
    path = tmp_path / "speaker.trc"
    path.write_text(TRC_TEXT.format(units=units))
    recording = read_recording(path)
    assert recording.markers == ["TT", "UL"]
    assert recording.rate_hz == 120.0
    assert recording.source == str(path)
    assert_same_coords(recording.coords, TRC_COORDS * factor, tolerance=1e-9)


def test_trc_without_blank_line_with_crlf_and_short_gap_rows(tmp_path):
    text = TRC_TEXT.format(units="mm").replace("\n\n", "\n").replace("31\t\t\t\n", "31\n").replace("\n", "\r\n")
    path = tmp_path / "windows.trc"
    path.write_bytes(text.encode())
    assert_same_coords(read_recording(path).coords, TRC_COORDS, tolerance=1e-9)


def test_trc_round_trip_keeps_coordinates_gaps_names_and_rate(tmp_path):
    coords = np.random.default_rng(20).uniform(-1500.0, 1500.0, size=(50, 4, 3))
    coords[np.random.default_rng(21).random((50, 4)) < 0.1] = np.nan
    written = Recording(coords, ["CHN", "ULC", "LLC", "RTMP"], 250.0)
    path = tmp_path / "decoded.trc"
    write_trc(path, written)
    read = read_recording(path)
    assert read.markers == written.markers and read.rate_hz == 250.0
    assert_same_coords(read.coords, written.coords)
    # same recording, same bytes
    write_trc(tmp_path / "again.trc", read)
    assert path.read_text().splitlines()[1:] == (tmp_path / "again.trc").read_text().splitlines()[1:]
    assert path.read_text().splitlines()[0].endswith("\tdecoded.trc")


finite_mm = st.floats(min_value=-2000.0, max_value=2000.0, allow_nan=False, width=64)


@st.composite
def recordings(draw, n_dims=3):
    n_frames = draw(st.integers(min_value=1, max_value=20))
    n_markers = draw(st.integers(min_value=1, max_value=5))
    coords = draw(hnp.arrays(np.float64, (n_frames, n_markers, n_dims), elements=finite_mm))
    # (0, 0, 0) means "missing" in C3D, so no present point sits exactly there
    coords[np.all(coords.astype(np.float32) == 0.0, axis=2)] = 1.0
    coords[draw(hnp.arrays(np.bool_, (n_frames, n_markers)))] = np.nan
    rate_hz = draw(st.sampled_from([50.0, 100.0, 200.0, 250.0, 1000.0 / 3]))
    return Recording(coords, [f"M{index}" for index in range(n_markers)], rate_hz)


@settings(max_examples=examples(40), deadline=None)
@given(recording=recordings(), writer=st.sampled_from(["trc", "c3d"]))
def test_round_trip_property_trc_and_c3d(recording, writer):
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / f"take.{writer}"
        (write_trc if writer == "trc" else write_c3d)(path, recording)
        read = read_recording(path, allow_empty_markers=True, check_units=False)
    assert read.markers == recording.markers
    # C3D stores the rate as float32 (relative spacing 6e-8); TRC writes 10 digits
    assert read.rate_hz == pytest.approx(recording.rate_hz, rel=1e-7 if writer == "c3d" else 1e-9)
    assert_same_coords(read.coords, recording.coords)


@pytest.mark.parametrize("writer", [write_trc, write_c3d])
def test_2d_recordings_are_written_with_z_zero(tmp_path, writer):
    coords = np.random.default_rng(22).uniform(-40.0, 40.0, size=(30, 3, 2))
    coords[4, 2] = np.nan
    path = tmp_path / ("mocha.trc" if writer is write_trc else "mocha.c3d")
    writer(path, Recording(coords, ["TT", "TB", "UL"], 500.0))
    read = read_recording(path)
    assert read.n_dims == 3
    assert_same_coords(read.coords[:, :, :2], coords)
    assert np.all(read.coords[~read.missing][:, 2] == 0.0)


def test_trc_write_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "take.trc"
    write_trc(path, Recording(np.ones((3, 1, 3)), ["A"], 100.0))
    before = path.read_bytes()

    def failing_open(name, *args, **kwargs):
        with open(name, *args, **kwargs) as stream:
            stream.write("PathFileType\t4\t(X/Y/Z)\tpartial")
        raise OSError("disk full")

    monkeypatch.setattr(gnome.formats.trc, "open", failing_open, raising=False)
    with pytest.raises(OSError, match="disk full"):
        write_trc(path, Recording(np.zeros((3, 1, 3)), ["A"], 100.0))
    assert path.read_bytes() == before
    assert [item.name for item in tmp_path.iterdir()] == ["take.trc"]


def test_trc_write_refuses_what_it_cannot_write(tmp_path):
    with pytest.raises(RecordingError, match=r"take.trc'.*0 frames"):
        write_trc(tmp_path / "take.trc", Recording(np.zeros((0, 1, 3)), ["A"], 100.0))
    with pytest.raises(RecordingError, match="tab or line break cannot be written: \\['A\\\\tB'\\]"):
        write_trc(tmp_path / "take.trc", Recording(np.ones((2, 1, 3)), ["A\tB"], 100.0))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_trc(tmp_path / "no" / "take.trc", Recording(np.ones((2, 1, 3)), ["A"], 100.0))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda text: text.replace("PathFileType", "PathType"), "wrong magic line, the first line is 'PathType"),
        (lambda text: text.rsplit("3\t0.017", 1)[0], "truncated, NumFrames is 3 but the file has 2 data lines"),
        (lambda text: text[:-8], "truncated, the last line \\(9\\) stops after 5 of 8 cells"),
        (lambda text: text.replace("\t3\t2\tmm", "\t4\t2\tmm"), "truncated, NumFrames is 4 but the file has 3"),
        (lambda text: text.replace("\t3\t2\tmm", "\t3\t3\tmm"), "NumMarkers is 3 but line 4 names no marker.*\\[3\\]"),
        (lambda text: text.replace("\tUL\t", "\tTT\t"), "marker names are repeated: TT"),
        (lambda text: text.replace("\tmm\t", "\tin\t"), "Units 'in' is not a length unit"),
        (lambda text: text.replace("120.00\t120.00", "fast\t120.00"), "DataRate 'fast' is not a positive number"),
        (lambda text: text.replace("-21.25", "-21,25"), "line 8, column 4: '-21,25' is not a number"),
        (lambda text: "", "is empty"),
    ],
)
def test_bad_trc_files_are_named(tmp_path, change, message):
    path = tmp_path / "bad.trc"
    path.write_text(change(TRC_TEXT.format(units="mm")))
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*" + message):
        read_recording(path, format="trc")


# -------------------------------------------------------------------- Vicon CSV

VICON_TEXT = (
    "Devices\n"
    "1000\n"
    ",,Force Plate 1 - Force,,\n"
    "Frame,Sub Frame,Fx,Fy,Fz\n"
    ",,N,N,N\n"
    "1,0,0.1,0.2,0.3\n"
    "\n"
    "Trajectories\n"
    "100\n"
    ",,Speaker:TT,,,Speaker:UL,,,Speaker:LL,,\n"
    "Frame,Sub Frame,X,Y,Z,X,Y,Z,X,Y,Z\n"
    ",,{units},{units},{units},{units},{units},{units},{units},{units},{units}\n"
    "1,0,10.5,-20.25,30,1,2,3,7,8,9\n"
    "2,0,11.5,-21.25,31,,,,7.5,8.5,9.5\n"
    "3,0,12.5,-22.25,32,4,5,6,8,9,10\n"
    "\n"
    "Model Outputs\n"
    "100\n"
    ",,Speaker:JawAngle,,\n"
    "Frame,Sub Frame,X,Y,Z\n"
    ",,deg,deg,deg\n"
    "1,0,1,2,3\n"
)
VICON_COORDS = np.array(
    [
        [[10.5, -20.25, 30], [1, 2, 3], [7, 8, 9]],
        [[11.5, -21.25, 31], [np.nan] * 3, [7.5, 8.5, 9.5]],
        [[12.5, -22.25, 32], [4, 5, 6], [8, 9, 10]],
    ]
)


@pytest.mark.parametrize(("units", "factor"), [("mm", 1.0), ("m", 1000.0)])
def test_vicon_csv_trajectories_section_is_read(tmp_path, units, factor):
    path = tmp_path / "session.csv"
    path.write_text(VICON_TEXT.format(units=units))
    assert detect_format(path) == "vicon-csv"
    recording = read_recording(path)
    assert recording.markers == ["TT", "UL", "LL"]
    assert recording.rate_hz == 100.0
    assert_same_coords(recording.coords, VICON_COORDS * factor, tolerance=1e-9)


def test_vicon_csv_section_at_the_end_with_bom_and_subject_names_kept(tmp_path):
    text = VICON_TEXT.format(units="mm").split("\nModel Outputs")[0].split("\n\n", 1)[1]
    path = tmp_path / "only.csv"
    path.write_bytes(b"\xef\xbb\xbf" + text.replace("\n", "\r\n").encode())
    assert read_recording(path).markers == ["TT", "UL", "LL"]
    assert read_recording(path, strip_subject=False).markers == ["Speaker:TT", "Speaker:UL", "Speaker:LL"]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda text: text.replace("Trajectories", "Trajectory"),
            "has no Trajectories section \\(sections found: Devices, Trajectory, Model Outputs\\)",
        ),
        (
            lambda text: text.replace("3,0,12.5,-22.25,32,4,5,6,8,9,10", "3,0,12.5,-22.25,32,4,5"),
            "line 15 has 7 cells, fewer than the 11 of 3 markers",
        ),
        (
            lambda text: text.replace("Speaker:LL", "Listener:TT"),
            "marker names are repeated: TT \\(.*strip_subject=False\\)",
        ),
        (lambda text: text.replace("2,0,11.5", "2,0,eleven"), "line 14, column 3: 'eleven' is not a number"),
        (lambda text: text.replace("2,0,11.5", "2x,0,11.5"), "line 14, column 1: the frame '2x' is not a whole number"),
        (
            lambda text: text.replace("Trajectories\n100", "Trajectories\nfast"),
            "frame rate \\(line 9\\) 'fast' is not a positive number",
        ),
        (lambda text: text.replace(",,mm,mm,mm,mm", ",,mm,cm,mm,mm"), "marker 'TT' has mixed units"),
        (
            lambda text: text.replace(",,Speaker:TT,,,", ",Speaker:TT,,,,"),
            "line 10 should name each marker in the first of its three columns",
        ),
    ],
)
def test_bad_vicon_csv_files_are_named(tmp_path, change, message):
    path = tmp_path / "bad.csv"
    path.write_text(change(VICON_TEXT.format(units="mm")))
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*" + message):
        read_recording(path, format="vicon-csv")


# --------------------------------------------------------------- Carstens .pos


def pos_frames(n_frames=10, n_channels=4, seed=30):
    """(n_frames, n_channels, 7) float32: x, y, z in mm spread over a head, then angles, rms, extra."""
    rng = np.random.default_rng(seed)
    frames = rng.uniform(-60.0, 60.0, size=(n_frames, n_channels, 7)).astype("<f4")
    frames[:, :, 3:5] = rng.uniform(-180.0, 180.0, size=(n_frames, n_channels, 2))
    return frames


def build_ag501(frames, *, rate="250", magic=b"AG50xDATA_V003", pad_to=None, extra=""):
    """An AG501 .pos file: magic line, header size line, key=value lines, float32 frames."""
    text = f"NumberOfChannels={frames.shape[1]}\nSamplingFrequencyHz={rate}\n{extra}".encode()
    size = len(magic) + 1 + 9 + len(text)
    size = max(size, pad_to or 0)
    header = (magic + b"\n" + b"%08d\n" % size + text).ljust(size, b"\x00")
    return header + np.ascontiguousarray(frames, dtype="<f4").tobytes()


def test_ag501_is_read_with_channel_names_and_gaps(tmp_path):
    frames = pos_frames()
    frames[3, 1, :3] = np.nan
    path = tmp_path / "sweep.pos"
    path.write_bytes(build_ag501(frames, pad_to=512, extra="Comment=two words\n"))
    recording = read_recording(path)
    assert recording.markers == ["ch1", "ch2", "ch3", "ch4"]
    assert recording.rate_hz == 250.0
    np.testing.assert_array_equal(recording.coords, frames[:, :, :3].astype(np.float64))
    assert recording.missing.sum() == 1 and recording.missing[3, 1]


def test_ag501_renamed_dat_is_still_detected_by_its_first_line(tmp_path):
    path = tmp_path / "sweep.dat"
    path.write_bytes(build_ag501(pos_frames()))
    assert detect_format(path) == "pos"
    assert read_recording(path).n_markers == 4


def test_ag500_without_header_is_12_channels_at_200_hz(tmp_path):
    frames = pos_frames(n_frames=8, n_channels=12, seed=31)
    path = tmp_path / "ag500.pos"
    path.write_bytes(frames.tobytes())
    recording = read_recording(path)
    assert recording.rate_hz == 200.0 and recording.n_markers == 12 and recording.markers[-1] == "ch12"
    np.testing.assert_array_equal(recording.coords, frames[:, :, :3].astype(np.float64))


@pytest.mark.parametrize(
    ("options", "markers", "channels"),
    [
        ({"channels": {1: "TT", 3: "UL"}}, ["TT", "UL"], [0, 2]),
        ({"channels": {"ch4": "JAW", "2": "TB"}}, ["JAW", "TB"], [3, 1]),
        ({"channels": ["TT", None, "UL", ""]}, ["TT", "UL"], [0, 2]),
        ({"drop": [2, "ch3"]}, ["ch1", "ch4"], [0, 3]),
        ({"channels": {1: "TT", 2: "TB", 3: "UL"}, "drop": ["TB"]}, ["TT", "UL"], [0, 2]),
    ],
)
def test_carstens_channels_are_named_and_dropped(tmp_path, options, markers, channels):
    frames = pos_frames()
    path = tmp_path / "sweep.pos"
    path.write_bytes(build_ag501(frames))
    recording = read_recording(path, **options)
    assert recording.markers == markers
    np.testing.assert_array_equal(recording.coords, frames[:, channels, :3].astype(np.float64))


def test_unused_carstens_channel_must_be_dropped(tmp_path):
    frames = pos_frames(n_frames=8, n_channels=12)
    frames[:, 11, :3] = np.nan  # a channel with no sensor
    path = tmp_path / "ag500.pos"
    path.write_bytes(frames.tobytes())
    with pytest.raises(RecordingError, match="markers with no valid sample: ch12"):
        read_recording(path)
    assert read_recording(path, drop=[12]).n_markers == 11


@pytest.mark.parametrize(
    ("data", "options", "message"),
    [
        (
            build_ag501(pos_frames())[:-3],
            {},
            "AG501 .pos file '.*': its 1117 bytes of data are not a whole number of frames of 112 bytes \\(4 channels",
        ),
        (
            pos_frames(n_channels=12).tobytes()[:-4],
            {},
            "AG500 .pos file '.*': its 3356 bytes of data are not a whole number of frames of 336 bytes",
        ),
        (
            build_ag501(pos_frames(), magic=b"AG50xDATA_V002"),
            {},
            "wrong magic line, the file starts with the header line 'AG50xDATA_V002', which is not a known "
            "\\.pos version \\(known: 'AG50xDATA_V003' \\(AG501\\); AG500 files have no header\\)",
        ),
        (build_ag501(pos_frames()).replace(b"NumberOfChannels", b"Channels"), {}, "the header lacks NumberOfChannels"),
        (build_ag501(pos_frames(), rate="fast"), {}, "SamplingFrequencyHz 'fast' is not a positive number"),
        (build_ag501(pos_frames())[:40], {}, "header size .* does not fit a file of 40 bytes"),
        (
            pos_frames(n_channels=12).tobytes(),
            {"channels": {13: "TT"}},
            "channels names channel 13, but the file has channels 1 to 12",
        ),
        (build_ag501(pos_frames()), {"drop": [5]}, "drop names channel 5, but the file has channels 1 to 4"),
        (build_ag501(pos_frames()), {"channels": {1: "TT", 2: "TT"}}, "channel names are repeated: TT"),
        (
            build_ag501(pos_frames()),
            {"channels": ["a", "b", "c", "d", "e"]},
            "lists 5 names, but the file has 4 channels",
        ),
        (build_ag501(pos_frames(n_frames=0)), {}, "AG501 .pos file '.*': has no frames"),
    ],
)
def test_bad_carstens_files_and_mappings_are_named(tmp_path, data, options, message):
    path = tmp_path / "bad.pos"
    path.write_bytes(data)
    with pytest.raises(RecordingError, match="Carstens .*" + message) as raised:
        read_recording(path, **options)
    assert f"'{path}'" in str(raised.value)


# ------------------------------------------------------------------------- MVIEW


def write_mview(path, sensors, *, rate=100.0, words=(), phones=(), audio_rate=16000.0, compress=True):
    """An MVIEW struct array written by scipy.io.savemat: AUDIO, then one entry per sensor."""
    sensors = list(sensors.items()) if isinstance(sensors, dict) else list(sensors)  # (name, signal) pairs
    fields = ["NAME", "SRATE", "SIGNAL", "SOURCE", "SENTENCE", "WORDS", "PHONES", "LABELS"]
    entries = np.zeros((1, 1 + len(sensors)), dtype=[(field, "O") for field in fields])
    n_frames = sensors[0][1].shape[0]

    def segments(items):
        array = np.zeros((1, len(items)), dtype=[("LABEL", "O"), ("OFFS", "O")])
        for index, (label, start, end) in enumerate(items):
            array[0, index]["LABEL"], array[0, index]["OFFS"] = label, np.array([[start, end]])
        return array

    audio = entries[0, 0]
    audio["NAME"], audio["SRATE"] = "AUDIO", audio_rate
    audio["SIGNAL"] = np.zeros((int(n_frames / rate * audio_rate), 1), dtype=np.float32)
    audio["SOURCE"], audio["SENTENCE"] = "test", " ".join(label for label, _, _ in words if label != "sp")
    audio["WORDS"], audio["PHONES"], audio["LABELS"] = segments(words), segments(phones), np.zeros((0, 0))
    for index, (name, signal) in enumerate(sensors, start=1):
        entry = entries[0, index]
        entry["NAME"], entry["SRATE"], entry["SIGNAL"] = name, rate, np.asarray(signal, dtype=np.float32)
        for field in fields[3:]:
            entry[field] = np.zeros((0, 0))
    scipy.io.savemat(path, {Path(path).stem: entries}, do_compression=compress)


def sensor_signals(n_frames=40, names=("TT", "UL", "LL"), columns=6, seed=40):
    rng = np.random.default_rng(seed)
    base = {"TT": (-20.0, 0.0, -10.0), "UL": (10.0, 0.0, 5.0), "LL": (8.0, 0.0, -25.0), "TB": (-35.0, 0.0, -5.0)}
    signals = {}
    for name in names:
        signal = rng.normal(0.0, 2.0, size=(n_frames, columns))
        signal[:, : min(columns, 3)] += base[name][:columns]
        signals[name] = signal
    return signals


@needs_haskins
@pytest.mark.parametrize(("name", "n_frames"), sorted(HASKINS_FILES.items()))
def test_haskins_files_are_read(name, n_frames):
    recording = read_recording(HASKINS / name)
    assert recording.markers == HASKINS_SENSORS
    assert recording.coords.shape == (n_frames, 8, 3)
    assert recording.rate_hz == 100.0
    assert not recording.missing.any()
    # mm, origin at the upper incisors: everything within a few cm, the tongue behind the lips
    coords = recording.coords
    assert np.abs(coords).max() < 80.0
    index = {label: position for position, label in enumerate(recording.markers)}
    assert (
        np.median(coords[:, index["TR"], 0])
        < np.median(coords[:, index["TT"], 0])
        < np.median(coords[:, index["UL"], 0])
    )
    assert np.median(coords[:, index["LL"], 2]) < np.median(coords[:, index["UL"], 2])
    assert np.all(np.ptp(coords, axis=0)[:, [0, 2]] > 1.0)  # every sensor moves in x and z


@needs_haskins
@pytest.mark.parametrize(("name", "n_frames"), sorted(HASKINS_FILES.items()))
def test_haskins_words_and_phones_are_segments_in_seconds(name, n_frames):
    recording = read_recording(HASKINS / name)
    duration = n_frames / recording.rate_hz
    words = [segment for segment in recording.segments if segment.tier == "word"]
    phones = [segment for segment in recording.segments if segment.tier == "phone"]
    spoken = [segment.label for segment in words if segment.label != "sp"]
    assert spoken == SENTENCE.rstrip(".").upper().split()
    for tier in (words, phones):
        assert all(0.0 <= segment.start_s < segment.end_s <= duration for segment in tier)
        assert all(earlier.end_s == pytest.approx(later.start_s) for earlier, later in itertools.pairwise(tier))
        assert tier[0].start_s == 0.0 and tier[-1].end_s == pytest.approx(words[-1].end_s)
    phone_boundaries = np.array([segment.start_s for segment in phones] + [phones[-1].end_s])
    for word in words:  # every word begins and ends at a phone boundary
        assert np.min(np.abs(phone_boundaries - word.start_s)) < 1e-9
        assert np.min(np.abs(phone_boundaries - word.end_s)) < 1e-9


@needs_haskins
@pytest.mark.parametrize("name", sorted(HASKINS_FILES))
def test_matfile_parser_agrees_with_scipy_on_the_haskins_files(name):
    ours = load_mat((HASKINS / name).read_bytes())[Path(name).stem]
    theirs = scipy.io.loadmat(HASKINS / name, squeeze_me=True, struct_as_record=False)[Path(name).stem]
    assert isinstance(ours, MatStructArray) and len(ours) == len(theirs) == 9
    for mine, reference in zip(ours.records, theirs):
        assert mine["NAME"] == reference.NAME
        assert float(np.squeeze(mine["SRATE"])) == float(reference.SRATE)
        np.testing.assert_array_equal(np.squeeze(mine["SIGNAL"]), np.squeeze(reference.SIGNAL))
    for field in ("WORDS", "PHONES"):
        mine = [(item["LABEL"], np.ravel(item["OFFS"]).tolist()) for item in ours[0][field].records]
        reference = [(item.LABEL, np.ravel(item.OFFS).tolist()) for item in getattr(theirs[0], field)]
        assert mine == reference


@pytest.mark.parametrize("compress", [False, True])
def test_mview_written_by_savemat_is_read_with_segments_and_gaps(tmp_path, compress):
    signals = sensor_signals()
    signals["UL"][5:8] = np.nan
    path = tmp_path / "take.mat"
    words = [("sp", 0.0, 0.1), ("ONE", 0.1, 0.3), ("sp", 0.3, 0.4)]
    phones = [("sp", 0.0, 0.1), ("W", 0.1, 0.15), ("AH1", 0.15, 0.25), ("N", 0.25, 0.3), ("sp", 0.3, 0.4)]
    write_mview(path, signals, words=words, phones=phones, compress=compress)
    recording = read_recording(path)
    assert recording.markers == ["TT", "UL", "LL"] and recording.rate_hz == 100.0
    expected = np.stack([signals[name][:, :3].astype(np.float32) for name in ("TT", "UL", "LL")], axis=1)
    assert_same_coords(recording.coords, expected.astype(np.float64), tolerance=0.0)
    assert [(s.tier, s.label, s.start_s, s.end_s) for s in recording.segments] == (
        [("word", *word) for word in words] + [("phone", *phone) for phone in phones]
    )
    loaded = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)["take"]
    np.testing.assert_array_equal(load_mat(path.read_bytes())["take"][2]["SIGNAL"], loaded[2].SIGNAL)


def test_mview_two_column_sensors_give_2d(tmp_path):
    path = tmp_path / "midsagittal.mat"
    write_mview(path, sensor_signals(columns=2))
    assert read_recording(path).coords.shape == (40, 3, 2)


def test_bad_mview_files_are_named(tmp_path):
    path = tmp_path / "bad.mat"
    write_mview(path, sensor_signals(), words=[("ONE", 100.0, 300.0)])  # milliseconds, not seconds
    with pytest.raises(
        RecordingError, match=re.escape(str(path)) + ".*word 'ONE' at 100-300 s lies outside the 0.4 s.*seconds"
    ):
        read_recording(path)
    write_mview(path, [("TT", sensor_signals()["TT"]), ("UL", sensor_signals()["UL"]), ("TT", sensor_signals()["LL"])])
    with pytest.raises(RecordingError, match="sensor names are repeated: TT"):
        read_recording(path)
    signals = sensor_signals()
    signals["LL"] = signals["LL"][:30]
    write_mview(path, signals)
    with pytest.raises(RecordingError, match="sensors differ in frame count \\(TT 40, UL 40, LL 30\\)"):
        read_recording(path)
    scipy.io.savemat(path, {"bad": np.ones((3, 3))})
    with pytest.raises(RecordingError, match="holds no struct array \\(variables: bad\\)"):
        read_recording(path)
    path.write_bytes(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, HDF5 schema 1.00" + b" " * 200)
    with pytest.raises(RecordingError, match="MATLAB 7.3 \\(HDF5\\) MAT-files are not supported"):
        read_recording(path)
    write_mview(path, sensor_signals())
    path.write_bytes(path.read_bytes()[:-50])
    with pytest.raises(
        RecordingError,
        match="cannot be read as a MAT-file \\(top level: the variable at byte 128 claims \\d+ bytes, past the end",
    ):
        read_recording(path)


def test_matfile_parser_refuses_sparse_arrays():
    import io

    import scipy.sparse

    stream = io.BytesIO()
    scipy.io.savemat(stream, {"grid": scipy.sparse.eye(3, format="csc")})
    with pytest.raises(MatFileError, match="sparse arrays are not supported"):
        load_mat(stream.getvalue())


@pytest.mark.parametrize("compress", [False, True])
def test_matfile_char_arrays_agree_with_scipy(compress):
    import io

    rows = np.array(["abc", "déf", "g  "])
    stream = io.BytesIO()
    scipy.io.savemat(stream, {"one": "héllo wörld", "rows": rows, "empty": ""}, do_compression=compress)
    ours = load_mat(stream.getvalue())
    theirs = scipy.io.loadmat(stream, chars_as_strings=True)
    assert ours["one"] == "héllo wörld" == theirs["one"][0]
    assert isinstance(ours["rows"], np.ndarray) and ours["rows"].dtype.kind == "U"
    assert ours["rows"].tolist() == theirs["rows"].tolist() == ["abc", "déf", "g  "]
    assert ours["empty"] == ""


def test_matfile_char_codes_that_are_no_characters_become_replacement_characters():
    from gnome.formats.matfile import REPLACEMENT_CHARACTER

    codes = np.array([65, 0xD800, 0x110000, 66], dtype="<u4")  # A, a lone surrogate, past U+10FFFF, B
    content = (
        struct.pack("<II", 6, 8)
        + struct.pack("<II", 4, 0)
        + struct.pack("<II", 5, 8)
        + struct.pack("<ii", 1, 4)
        + struct.pack("<II", 1, 1)
        + b"t\0\0\0\0\0\0\0"
        + struct.pack("<II", 18, 16)
        + codes.tobytes()
    )
    header = b"MATLAB 5.0 MAT-file".ljust(116, b" ") + bytes(8) + struct.pack("<H", 0x0100) + b"IM"
    data = header + struct.pack("<II", 14, len(content)) + content
    assert load_mat(data)["t"] == "A" + chr(REPLACEMENT_CHARACTER) * 2 + "B"


@settings(max_examples=examples(300), deadline=None)
@given(st.text(alphabet="0123456789+-.eE_x inf\u0661", max_size=8))
def test_decimal_cells_follow_the_decimal_grammar_only(text):
    from gnome.formats._common import decimal

    grammar = re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", text, flags=re.ASCII)
    expected = grammar is not None and np.isfinite(float(text))
    try:
        value = decimal(text)
    except ValueError:
        assert not expected
    else:
        assert expected and value == float(text)


@settings(max_examples=examples(500), deadline=None)
@given(
    cells=st.lists(st.text(alphabet="019+-.eE_ xn", max_size=6), min_size=1, max_size=5),
    missing=st.sampled_from([("", "nan"), ("nan",), ("", "-1"), ()]),
)
def test_the_quick_way_through_cells_gives_what_parse_cell_gives(cells, missing):
    from gnome.formats._common import parse_cell, quick_cells

    quick = quick_cells(",".join(cells), cells, missing)
    try:
        slow = [parse_cell(cell, missing) for cell in cells]
    except ValueError:
        assert quick is None
    else:
        assert quick is None or np.array_equal(quick, slow, equal_nan=True)


@settings(max_examples=examples(300), deadline=None)
@given(text=st.text(alphabet="ab \r\n\x0b\u2028", max_size=40), chunk=st.integers(1, 8))
def test_lines_are_split_as_splitlines_splits_them_a_chunk_at_a_time(text, chunk):
    import gnome.formats._common as common

    original = common.LINE_CHUNK_CHARACTERS
    common.LINE_CHUNK_CHARACTERS = chunk
    try:
        assert list(common.iter_lines(text)) == list(enumerate(text.splitlines(), start=1))
    finally:
        common.LINE_CHUNK_CHARACTERS = original


# ------------------------------------------------------------------------- tables

MOCHA_TEXT = "".join(
    f"{frame * 0.002:.3f} {1 if frame != 2 else 0} {-2000 + frame} {150 + frame} {1100 - frame} {80} {900} {-1500}\n"
    for frame in range(6)
)
MOCHA_MAPPING = """
table:
  delimiter: whitespace
  skip_rows: 0
  time_column: 0
  rate_hz: null
  scale_to_mm: 0.01
  valid_column: 1
  markers: {TT: [2, 3], UL: [4, 5], LL: [6, 7]}
"""


def test_mocha_style_table_reads_from_a_yaml_mapping(tmp_path):
    path = tmp_path / "fsew0_001.txt"
    path.write_text(MOCHA_TEXT)
    mapping = yaml.safe_load(MOCHA_MAPPING)["table"]
    recording = read_recording(path, format="table", **mapping)
    assert recording.markers == ["TT", "UL", "LL"] and recording.n_dims == 2
    assert recording.rate_hz == pytest.approx(500.0)
    np.testing.assert_allclose(recording.coords[0], [[-20.0, 1.5], [11.0, 0.8], [9.0, -15.0]])
    np.testing.assert_array_equal(recording.missing[:, 0], [False, False, True, False, False, False])
    assert detect_format(path) == "table"


def test_csv_table_with_header_names_and_given_rate(tmp_path):
    path = tmp_path / "export.csv"
    path.write_text(
        "# exported by a lab script\nsession 4\n"
        "frame,TT_x,TT_y,TT_z,UL_x,UL_y,UL_z\n"
        "0,0.010,0.020,0.030,0.110,0.120,0.130\n"
        "1,0.011,NaN,0.031,0.111,0.121,0.131\n"
    )
    recording = read_recording(
        path,
        format="table",
        skip_rows=2,
        header=True,
        rate_hz=60,
        scale_to_mm=1000,
        markers={"TT": ["TT_x", "TT_y", "TT_z"], "UL": ["UL_x", "UL_y", "UL_z"]},
    )
    assert recording.rate_hz == 60.0 and recording.n_dims == 3
    assert_same_coords(
        recording.coords, np.array([[[10, 20, 30], [110, 120, 130]], [[np.nan] * 3, [111, 121, 131]]]), tolerance=1e-9
    )


@pytest.mark.parametrize(
    ("text", "options", "message"),
    [
        (MOCHA_TEXT, {"time_column": 0}, "a table needs a column mapping, markers="),
        (MOCHA_TEXT, {"markers": {"TT": [2, 3]}}, "give rate_hz or time_column"),
        (
            MOCHA_TEXT[:-8],
            {"time_column": 0, "markers": {"TT": [2, 3], "LL": [6, 7]}},
            "line 6 has 7 columns, the mapping needs 8 \\(a truncated file\\?\\)",
        ),
        (
            MOCHA_TEXT.replace("-1998", "x1998"),
            {"time_column": 0, "markers": {"TT": [2, 3]}},
            "line 3, column 2: 'x1998' is not a number",
        ),
        (
            MOCHA_TEXT.replace("0.006 ", "0.012 "),
            {"time_column": 0, "markers": {"TT": [2, 3]}},
            "lines 3-4: the time steps by 0.008 s.*dropped",
        ),
        (MOCHA_TEXT, {"rate_hz": 500, "markers": {"TT": [2, 3, 4], "UL": [4, 5]}}, "same number of columns"),
        (
            MOCHA_TEXT,
            {"rate_hz": 500, "markers": {"TT": [2, 3], "UL": [3, 4]}},
            "column\\(s\\) \\[3\\] are mapped more than once",
        ),
        (MOCHA_TEXT, {"rate_hz": 500, "markers": {"TT": ["x", "y"]}}, "column 'x' is named, but header is false"),
        (MOCHA_TEXT, {"rate_hz": -1, "markers": {"TT": [2, 3]}}, "rate_hz must be a positive number, got -1"),
        ("# nothing\n\n", {"rate_hz": 500, "markers": {"TT": [2, 3]}}, "has no data lines"),
    ],
)
def test_bad_tables_and_mappings_are_named(tmp_path, text, options, message):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*" + message):
        read_recording(path, format="table", **options)


def test_csv_without_vicon_title_or_mapping_says_what_to_pass(tmp_path):
    path = tmp_path / "unknown.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(RecordingError, match="a table needs a column mapping.*pass format="):
        read_recording(path)


# ------------------------------------------------------------------ detection


def test_formats_are_detected_by_content_whatever_the_extension(tmp_path):
    samples = {
        "trc": TRC_TEXT.format(units="mm").encode(),
        "vicon-csv": VICON_TEXT.format(units="mm").encode(),
        "pos": build_ag501(pos_frames()),
    }
    for format, data in samples.items():
        path = tmp_path / f"{format}.dat"
        path.write_bytes(data)
        assert detect_format(path) == format
    mview = tmp_path / "take.bin"
    write_mview(mview.with_suffix(".mat"), sensor_signals())
    mview.write_bytes(mview.with_suffix(".mat").read_bytes())
    assert detect_format(mview) == "mview"
    headerless = tmp_path / "ag500.pos"
    headerless.write_bytes(pos_frames(n_channels=12).tobytes())
    assert detect_format(headerless) == "pos"
    # A table can pass the weak C3D test by chance: 'XP' in bytes 1-2, then a processor
    # byte ('T' = 84) at the start of "block 88"; its extension decides first.
    text = "XPos,YPos\n" + "1,2\n" * 12_000
    position = (ord("X") - 1) * 512 + 3
    lookalike = tmp_path / "lookalike.csv"
    lookalike.write_text(text[:position] + "T" + text[position + 1 :])
    assert detect_format(lookalike) == "table"
    empty = tmp_path / "empty.trc"
    empty.write_bytes(b"")
    with pytest.raises(RecordingError, match=re.escape(str(empty)) + ".*is empty"):
        detect_format(empty)


# ---------------------------------------------------------------------- fuzzing


def _mview_sample():
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "take.mat"
        write_mview(path, sensor_signals(n_frames=8), words=[("ONE", 0.0, 0.05)], compress=False)
        uncompressed = path.read_bytes()
        write_mview(path, sensor_signals(n_frames=8), words=[("ONE", 0.0, 0.05)], compress=True)
        return uncompressed, path.read_bytes()


MVIEW_PLAIN, MVIEW_COMPRESSED = _mview_sample()

#: format name, file suffix, valid bytes, reader options
FUZZ_CASES = [
    ("trc", ".trc", TRC_TEXT.format(units="mm").encode(), {}),
    ("vicon-csv", ".csv", VICON_TEXT.format(units="mm").encode(), {}),
    ("pos", ".pos", build_ag501(pos_frames(n_frames=5)), {"channels": {1: "TT", 2: "UL", 4: "LL"}}),
    ("pos", ".pos", pos_frames(n_frames=3, n_channels=12).tobytes(), {}),
    ("mview", ".mat", MVIEW_PLAIN, {}),
    ("mview", ".mat", MVIEW_COMPRESSED, {}),
    ("table", ".txt", MOCHA_TEXT.encode(), yaml.safe_load(MOCHA_MAPPING)["table"]),
]
if HASKINS.is_dir():  # a real, compressed MVIEW file too
    FUZZ_CASES.append(("mview", ".mat", (HASKINS / "F01_B01_S01_R01_N.mat").read_bytes(), {}))


@st.composite
def fuzz_inputs(draw):
    format, suffix, data, options = draw(st.sampled_from(FUZZ_CASES))
    cut = draw(st.one_of(st.none(), st.integers(min_value=0, max_value=len(data))))
    flips = draw(st.lists(st.tuples(st.integers(0, len(data) - 1), st.integers(0, 255)), max_size=4))
    corrupted = bytearray(data)
    for position, value in flips:
        corrupted[position] = value
    corrupted = bytes(corrupted[:cut] if cut is not None else corrupted)
    detect = draw(st.booleans()) and not options
    return (None if detect else format), suffix, corrupted, options


@settings(max_examples=examples(1200), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=fuzz_inputs())
def test_fuzzed_files_give_a_recording_or_a_recording_error(tmp_path, case):
    format, suffix, data, options = case
    path = tmp_path / f"fuzzed{suffix}"
    path.write_bytes(data)
    try:
        result = read_recording(path, format=format, **options)
    except RecordingError as error:
        assert str(path) in str(error)
    else:
        assert isinstance(result, Recording)
