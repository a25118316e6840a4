"""Tests of gnome.recording (Recording, Segment) and gnome.io: C3D reading and writing, read_recording's detection and checks."""

from __future__ import annotations

import re
import struct
import tempfile
from pathlib import Path

import ezc3d
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from hypothesis_profiles import examples

from gnome.io import detect_format, read_c3d, read_recording, write_c3d
from gnome.recording import Recording, RecordingError, Segment, as_3d

# C3D stores float32: below 2048 mm the spacing is 1.2e-4 mm, rounding error <= 6.1e-5 mm.
FLOAT32_TOLERANCE_MM = 1e-4


def make_recording(*, n_frames=40, markers=("A", "B", "C"), seed=0, missing_fraction=0.1):
    rng = np.random.default_rng(seed)
    coords = rng.uniform(-1500.0, 1500.0, size=(n_frames, len(markers), 3))
    coords[rng.random((n_frames, len(markers))) < missing_fraction] = np.nan
    return Recording(coords=coords, markers=list(markers), rate_hz=100.0)


def write_with_ezc3d(path, *, labels, points_xyz, units="mm", rate=100.0, residuals=None, extra=None):
    """A C3D written by ezc3d directly; points_xyz has shape (n_frames, n_points, 3)."""
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = [units]
    for name, value in (extra or {}).items():
        c3d.add_parameter("POINT", name, value)
    n_frames, n_points, _ = points_xyz.shape
    points = np.ones((4, n_points, n_frames))
    points[:3] = np.transpose(points_xyz, (2, 1, 0))
    c3d["data"]["points"] = points
    if residuals is not None:
        c3d["data"]["meta_points"] = {
            "residuals": np.asarray(residuals, dtype=float).T[None],
            "camera_masks": np.zeros((7, n_points, n_frames), dtype=bool),
        }
    c3d.write(str(path))


def assert_same_recording(read, written, *, tolerance=FLOAT32_TOLERANCE_MM):
    assert read.markers == written.markers
    assert read.rate_hz == pytest.approx(written.rate_hz)
    np.testing.assert_array_equal(np.isnan(read.coords), np.isnan(written.coords))
    np.testing.assert_allclose(read.coords, written.coords, rtol=0, atol=tolerance, equal_nan=True)


# ----------------------------------------------------------------------- Recording


def test_recording_validates_shapes_and_labels():
    with pytest.raises(RecordingError, match=r"shape \(n_frames, n_markers, 3\), got \(4, 2\)"):
        Recording(coords=np.zeros((4, 2)), markers=["A", "B"], rate_hz=100)
    with pytest.raises(RecordingError, match="1 marker labels for 2 markers"):
        Recording(coords=np.zeros((4, 2, 3)), markers=["A"], rate_hz=100)
    with pytest.raises(RecordingError, match="repeated: A"):
        Recording(coords=np.zeros((4, 2, 3)), markers=["A", "A"], rate_hz=100)
    with pytest.raises(RecordingError, match="rate_hz must be a positive number, got 0"):
        Recording(coords=np.zeros((4, 2, 3)), markers=["A", "B"], rate_hz=0)
    with pytest.raises(RecordingError, match="recording 'take.c3d': coords contain infinite"):
        Recording(coords=np.full((4, 2, 3), np.inf), markers=["A", "B"], rate_hz=100, source="take.c3d")


def test_recording_makes_a_partly_missing_sample_wholly_missing():
    coords = np.ones((2, 1, 3))
    coords[0, 0, 1] = np.nan
    recording = Recording(coords=coords, markers=["A"], rate_hz=100)
    assert np.isnan(recording.coords[0, 0]).all()
    assert recording.missing.tolist() == [[True], [False]]


# ----------------------------------------------------------------- round trips


def test_round_trip_keeps_coordinates_labels_rate_and_gaps(tmp_path):
    written = make_recording(n_frames=120, markers=("CHN", "ULC", "LLC", "RTMP"), seed=1)
    path = tmp_path / "take.c3d"
    write_c3d(path, written)
    read = read_c3d(path)
    assert_same_recording(read, written)
    assert read.source == str(path)
    assert read.coords.dtype == np.float64
    assert read.coords.shape == (120, 4, 3)


def test_rewriting_gives_identical_bytes(tmp_path):
    recording = make_recording(seed=2)
    write_c3d(tmp_path / "first.c3d", recording)
    write_c3d(tmp_path / "second.c3d", recording)
    first = (tmp_path / "first.c3d").read_bytes()
    assert first == (tmp_path / "second.c3d").read_bytes()
    # read -> write is idempotent too: the coordinates are already float32 values
    write_c3d(tmp_path / "third.c3d", read_c3d(tmp_path / "first.c3d"))
    assert first == (tmp_path / "third.c3d").read_bytes()


def test_missing_samples_are_written_with_negative_residual(tmp_path):
    recording = make_recording(n_frames=10, markers=("A", "B"), seed=3, missing_fraction=0.0)
    coords = recording.coords.copy()
    coords[2:5, 1] = np.nan
    write_c3d(tmp_path / "gaps.c3d", Recording(coords=coords, markers=["A", "B"], rate_hz=100))
    raw = ezc3d.c3d(str(tmp_path / "gaps.c3d"))
    residuals = raw["data"]["meta_points"]["residuals"][0]  # (n_points, n_frames)
    assert (residuals[1, 2:5] == -1).all()
    assert (residuals[0] == 0).all() and (np.delete(residuals[1], [2, 3, 4]) == 0).all()


def test_write_is_atomic_and_leaves_no_temporary_files(tmp_path, monkeypatch):
    path = tmp_path / "take.c3d"
    write_c3d(path, make_recording(seed=4))
    before = path.read_bytes()

    def failing_write(self, *args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(ezc3d.c3d, "write", failing_write)
    with pytest.raises(OSError, match="disk full"):
        write_c3d(path, make_recording(seed=5))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["take.c3d"]


def test_write_refuses_empty_recording_and_missing_directory(tmp_path):
    empty = Recording(coords=np.zeros((0, 2, 3)), markers=["A", "B"], rate_hz=100)
    with pytest.raises(RecordingError, match=re.escape(str(tmp_path / "empty.c3d")) + ".*0 frames"):
        write_c3d(tmp_path / "empty.c3d", empty)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_c3d(tmp_path / "no" / "such" / "dir.c3d", make_recording())


finite_mm = st.floats(min_value=-2000.0, max_value=2000.0, allow_nan=False, width=64)


@st.composite
def recordings(draw):
    n_frames = draw(st.integers(min_value=1, max_value=30))
    n_markers = draw(st.integers(min_value=1, max_value=6))
    coords = draw(hnp.arrays(np.float64, (n_frames, n_markers, 3), elements=finite_mm))
    missing = draw(hnp.arrays(np.bool_, (n_frames, n_markers)))
    # (0, 0, 0) after rounding to float32 means "missing" in C3D: no present point there
    coords[np.all(coords.astype(np.float32) == 0.0, axis=2)] = 1.0
    coords[missing] = np.nan
    labels = [f"M{index}" for index in range(n_markers)]
    rate_hz = draw(st.sampled_from([50.0, 100.0, 120.0, 250.0]))
    return Recording(coords=coords, markers=labels, rate_hz=rate_hz)


@settings(max_examples=examples(40), deadline=None)
@given(recording=recordings())
def test_round_trip_property(recording):
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "take.c3d"
        write_c3d(path, recording)
        read = read_c3d(path)
    assert_same_recording(read, recording)


# ------------------------------------------------------------ reading other writers


@pytest.mark.parametrize(("units", "factor"), [("m", 1000.0), ("cm", 10.0), ("mm", 1.0)])
def test_units_are_converted_to_mm(tmp_path, units, factor):
    points_mm = np.random.default_rng(6).uniform(100.0, 1800.0, size=(5, 2, 3))
    path = tmp_path / f"units_{units}.c3d"
    write_with_ezc3d(path, labels=["A", "B"], points_xyz=points_mm / factor, units=units)
    read = read_c3d(path)
    np.testing.assert_allclose(read.coords, points_mm, rtol=1e-6)


def test_unknown_units_are_refused(tmp_path):
    path = tmp_path / "inches.c3d"
    write_with_ezc3d(path, labels=["A"], points_xyz=np.ones((3, 1, 3)), units="in")
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*POINT:UNITS 'in'"):
        read_c3d(path)


def test_labels_are_stripped_and_model_outputs_left_out(tmp_path):
    path = tmp_path / "vicon.c3d"
    points = np.arange(1.0, 1.0 + 4 * 5 * 3).reshape(4, 5, 3)
    labels = [" CHN ", "ULC", "LKneeAngles", "LHipForce", "LLC  "]
    write_with_ezc3d(path, labels=labels, points_xyz=points, extra={"ANGLES": ["LKneeAngles"], "FORCES": ["LHipForce"]})
    read = read_c3d(path)
    assert read.markers == ["CHN", "ULC", "LLC"]
    np.testing.assert_allclose(read.coords, points[:, [0, 1, 4]], rtol=1e-6)


def test_negative_residual_nan_and_origin_are_missing(tmp_path):
    points = np.full((4, 3, 3), 500.0)
    points[1, 1] = 0.0  # exactly the origin
    points[2, 2] = np.nan
    residuals = np.zeros((4, 3))
    residuals[3, 0] = -1.0  # coordinates present, but flagged invalid
    path = tmp_path / "flags.c3d"
    write_with_ezc3d(path, labels=["A", "B", "C"], points_xyz=points, residuals=residuals)
    missing = read_c3d(path).missing
    expected = np.zeros((4, 3), dtype=bool)
    expected[1, 1] = expected[2, 2] = expected[3, 0] = True
    np.testing.assert_array_equal(missing, expected)


# --------------------------------------------------------------------- bad files


def test_missing_file(tmp_path):
    path = tmp_path / "absent.c3d"
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*no such file"):
        read_c3d(path)


def test_corrupt_file(tmp_path):
    path = tmp_path / "corrupt.c3d"
    path.write_bytes(b"this is not a C3D file" * 40)
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*cannot be read"):
        read_c3d(path)


@pytest.mark.parametrize("keep_fraction", [0.05, 0.3, 0.6, 0.95])
def test_truncated_file(tmp_path, keep_fraction):
    path = tmp_path / "take.c3d"
    write_c3d(path, make_recording(n_frames=300, markers=tuple(f"M{i}" for i in range(10))))
    data = path.read_bytes()
    truncated = tmp_path / "truncated.c3d"
    truncated.write_bytes(data[: int(len(data) * keep_fraction)])
    with pytest.raises(RecordingError, match=re.escape(str(truncated))):
        read_c3d(truncated)


def test_truncated_data_section_names_the_frame_counts(tmp_path):
    path = tmp_path / "take.c3d"
    write_c3d(path, make_recording(n_frames=300, markers=tuple(f"M{i}" for i in range(10))))
    truncated = tmp_path / "truncated.c3d"
    truncated.write_bytes(path.read_bytes()[:-20_000])
    with pytest.raises(RecordingError, match=r"truncated, the header announces 300 frames but only \d+"):
        read_c3d(truncated)


def test_duplicate_labels_in_file_are_refused(tmp_path):
    path = tmp_path / "dupes.c3d"
    write_with_ezc3d(path, labels=["CHN", "ULC", "CHN"], points_xyz=np.ones((3, 3, 3)))
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*repeated: CHN"):
        read_c3d(path)


def test_zero_frames_are_refused(tmp_path):
    # ezc3d cannot write a file without frames: write one frame, then make the
    # header's last frame (word 5) precede its first frame (word 4).
    path = tmp_path / "empty.c3d"
    write_c3d(path, make_recording(n_frames=1, markers=("A", "B")))
    data = bytearray(path.read_bytes())
    assert struct.unpack_from("<HH", data, 6) == (1, 1)
    struct.pack_into("<H", data, 8, 0)
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*has no frames"):
        read_c3d(path)


# ------------------------------------------------------- C3D written from the specification

PROCESSORS = {"intel": 84, "dec": 85, "mips": 86}


def _c3d_floats(values, processor):
    values = np.asarray(values, dtype=np.float64).ravel()
    if processor == "dec":
        # VAX F-floating: the IEEE float32 of 4 * value with its two 16-bit words swapped.
        bits = (values * 4).astype("<f4").view("<u4")
        return np.stack([bits >> 16, bits & 0xFFFF], axis=1).astype("<u2").tobytes()
    return values.astype((">" if processor == "mips" else "<") + "f4").tobytes()


def build_c3d(
    points,
    labels,
    *,
    rate=100.0,
    units="mm",
    processor="intel",
    scale=-1.0,
    invalid=None,
    non_markers=None,
    n_analog=0,
    last_frame=None,
    frames_parameter=None,
):
    """The bytes of a C3D file written from the C3D.org specification, not by ezc3d.

    points : (n_frames, n_points, 3) in ``units``; invalid : (n_frames, n_points) bool,
    written as a negative fourth word; scale < 0 stores floats, > 0 int16 (value / scale).
    """
    order = ">" if processor == "mips" else "<"
    n_frames, n_points, _ = points.shape
    invalid = np.zeros((n_frames, n_points), dtype=bool) if invalid is None else invalid

    def i16(*values):
        return np.asarray(values, dtype=np.int64).astype(order + "i2").tobytes()

    def entry(group_id, name, content):
        name = name.encode()
        return struct.pack("bb", len(name), group_id) + name + struct.pack(order + "h", 2 + len(content)) + content

    def parameter(name, type_code, dims, payload, group=1):
        return entry(group, name, struct.pack("bB", type_code, len(dims)) + bytes(dims) + payload + b"\x00")

    def strings(name, values, group=1):
        width = max([len(value) for value in values] + [1])
        payload = b"".join(value.ljust(width).encode() for value in values)
        return parameter(name, -1, [width, len(values)], payload, group)

    width = max(len(label) for label in labels)
    entries = [
        entry(-1, "POINT", b"\x00"),
        parameter("USED", 2, [], i16(n_points)),
        parameter("SCALE", 4, [], _c3d_floats([scale], processor)),
        parameter("RATE", 4, [], _c3d_floats([rate], processor)),
        None,  # DATA_START, once the section's size is known
        parameter("FRAMES", 4, [], _c3d_floats([frames_parameter], processor))
        if frames_parameter is not None
        else parameter("FRAMES", 2, [], i16(n_frames)),
        parameter("LABELS", -1, [width, n_points], b"".join(label.ljust(width).encode() for label in labels)),
        parameter("UNITS", -1, [len(units)], units.encode()),
    ]
    for name, values in (non_markers or {}).items():
        entries.append(strings(name, values))
    if n_analog:  # n_analog channels, one sample per frame
        entries += [
            entry(-2, "ANALOG", b"\x00"),
            parameter("USED", 2, [], i16(n_analog), 2),
            parameter("RATE", 4, [], _c3d_floats([rate], processor), 2),
            parameter("GEN_SCALE", 4, [], _c3d_floats([1.0], processor), 2),
            parameter("SCALE", 4, [n_analog], _c3d_floats([1.0] * n_analog, processor), 2),
            parameter("OFFSET", 2, [n_analog], i16(*[0] * n_analog), 2),
            strings("LABELS", [f"EMG{index}" for index in range(n_analog)], 2),
            strings("UNITS", ["V"] * n_analog, 2),
        ]
    size = 4 + sum(len(item) for item in entries if item is not None) + len(parameter("DATA_START", 2, [], i16(0)))
    n_blocks = -(-size // 512)
    data_start = 2 + n_blocks
    entries[4] = parameter("DATA_START", 2, [], i16(data_start))
    # The last entry's offset is 0.
    entries[-1] = (
        entries[-1][: -len(entries[-1]) + 2 + entries[-1][0]] + b"\x00\x00" + entries[-1][4 + entries[-1][0] :]
    )
    section = bytes([1, 0x50, n_blocks, PROCESSORS[processor]]) + b"".join(entries)
    section = section.ljust(n_blocks * 512, b"\x00")

    header = bytearray(512)
    header[0], header[1] = 2, 0x50
    header[2:12] = i16(n_points, n_analog, 1, n_frames if last_frame is None else last_frame, 10)
    header[12:16] = _c3d_floats([scale], processor)
    header[16:20] = i16(data_start, 1 if n_analog else 0)
    header[20:24] = _c3d_floats([rate], processor)

    fourth = np.where(invalid, -1.0, 0.0)[:, :, None]
    if scale < 0:
        frame_points = np.concatenate([points, fourth], axis=2).reshape(n_frames, -1)
        analog = np.full((n_frames, n_analog), 7.0)
        data = _c3d_floats(np.concatenate([frame_points, analog], axis=1), processor)
    else:
        counts = np.concatenate([np.round(points / scale), fourth], axis=2).reshape(n_frames, -1)
        analog = np.full((n_frames, n_analog), 7)
        data = i16(*np.concatenate([counts, analog], axis=1).ravel())
    return bytes(header) + section + data


def spec_points(n_frames=6, n_points=3, seed=7):
    return np.random.default_rng(seed).uniform(-900.0, 900.0, size=(n_frames, n_points, 3))


@pytest.mark.parametrize("processor", ["intel", "dec", "mips"])
@pytest.mark.parametrize("scale", [-1.0, 0.05])
def test_c3d_written_to_the_specification_is_read(tmp_path, processor, scale):
    points = spec_points()
    invalid = np.zeros((6, 3), dtype=bool)
    invalid[2, 1] = invalid[5, 0] = True
    path = tmp_path / f"{processor}.c3d"
    path.write_bytes(
        build_c3d(points, ["TT", "UL", "LL"], processor=processor, scale=scale, invalid=invalid, n_analog=3)
    )
    read = read_c3d(path)
    # float32 storage: <= 6.1e-5 mm below 1024 mm; int16 storage: half the scale
    tolerance = 1e-4 if scale < 0 else scale / 2 + 1e-9
    expected = np.where(invalid[:, :, None], np.nan, points)
    assert read.markers == ["TT", "UL", "LL"]
    assert read.rate_hz == 100.0
    np.testing.assert_array_equal(read.missing, invalid)
    np.testing.assert_allclose(read.coords, expected, rtol=0, atol=tolerance)


def test_spec_file_reads_as_ezc3d_reads_it(tmp_path):
    # The hand-written file is what ezc3d, an independent implementation, reads too.
    points = spec_points(n_frames=20, n_points=4, seed=8)
    path = tmp_path / "spec.c3d"
    path.write_bytes(build_c3d(points, ["A", "B", "C", "D"], n_analog=2))
    reference = ezc3d.c3d(str(path))
    np.testing.assert_allclose(
        read_c3d(path).coords, np.transpose(reference["data"]["points"][:3], (2, 1, 0)), rtol=0, atol=1e-9
    )


def test_non_markers_can_be_included_without_unit_conversion(tmp_path):
    points = spec_points(n_frames=4, n_points=3) / 1000.0
    path = tmp_path / "angles.c3d"
    path.write_bytes(
        build_c3d(points, ["CHN", "LKneeAngles", "ULC"], units="m", non_markers={"ANGLES": ["LKneeAngles"]})
    )
    assert read_c3d(path).markers == ["CHN", "ULC"]
    everything = read_c3d(path, include_non_markers=True)
    assert everything.markers == ["CHN", "LKneeAngles", "ULC"]
    np.testing.assert_allclose(everything.coords[:, [0, 2]], points[:, [0, 2]] * 1000.0, rtol=1e-6)
    np.testing.assert_allclose(everything.coords[:, 1], points[:, 1], rtol=1e-6)  # angles as stored
    assert read_recording(path, include_non_markers=True).markers == everything.markers


def test_more_than_65535_frames_come_from_point_frames(tmp_path):
    # The header's 16-bit last frame is at its limit; POINT:FRAMES holds the count ...
    # ... as a float, the convention for counts beyond the 65535 of an unsigned int16.
    n_frames = 65_540
    points = np.ones((n_frames, 1, 3)) + np.arange(n_frames)[:, None, None] * 1e-3
    path = tmp_path / "long.c3d"
    path.write_bytes(build_c3d(points, ["A"], last_frame=0xFFFF, frames_parameter=float(n_frames)))
    read = read_c3d(path)
    assert read.n_frames == n_frames
    np.testing.assert_allclose(read.coords[-1, 0], points[-1, 0], rtol=1e-6)
    path.write_bytes(path.read_bytes()[: -16 * 10])
    with pytest.raises(RecordingError, match="truncated, the header announces 65540 frames but only 65530"):
        read_c3d(path)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda data: data.__setitem__(1, 0x51), "header byte 2 is 0x51"),
        (lambda data: data.__setitem__(512 + 3, 99), "processor type 99"),
        (lambda data: struct.pack_into("<H", data, 2, 5), "POINT:USED is 3 but the header says 5 points"),
        (lambda data: struct.pack_into("<H", data, 16, 9), "POINT:DATA_START is block 3 but the header says block 9"),
        (lambda data: data.__setitem__(0, 1), "parameter section at block 1, inside the header"),
    ],
)
def test_corrupt_c3d_structure_is_named(tmp_path, change, message):
    data = bytearray(build_c3d(spec_points(), ["TT", "UL", "LL"]))
    change(data)
    path = tmp_path / "corrupt.c3d"
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*cannot be read.*" + re.escape(message)):
        read_c3d(path)


def test_empty_c3d_file(tmp_path):
    path = tmp_path / "empty.c3d"
    path.write_bytes(b"")
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*is empty"):
        read_recording(path)


@st.composite
def corruptions(draw, size):
    """A random truncation point (or none) and up to four byte replacements."""
    cut = draw(st.one_of(st.none(), st.integers(min_value=0, max_value=size)))
    flips = draw(st.lists(st.tuples(st.integers(0, size - 1), st.integers(0, 255)), max_size=4))
    return cut, flips


def corrupt(data, change):
    cut, flips = change
    data = bytearray(data)
    for position, value in flips:
        data[position] = value
    return bytes(data[:cut] if cut is not None else data)


C3D_SAMPLES = {
    processor: build_c3d(spec_points(n_frames=8, n_points=3), ["TT", "UL", "LL"], processor=processor, n_analog=2)
    for processor in PROCESSORS
}


@settings(max_examples=examples(400), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(change=corruptions(len(C3D_SAMPLES["intel"])), processor=st.sampled_from(["intel", "dec", "mips"]))
def test_fuzzed_c3d_gives_a_recording_or_a_recording_error(tmp_path, change, processor):
    sample = C3D_SAMPLES[processor]
    path = tmp_path / "fuzzed.c3d"
    path.write_bytes(corrupt(sample, change))
    try:
        result = read_recording(path, format="c3d")
    except RecordingError as error:
        assert str(path) in str(error)
    else:
        assert isinstance(result, Recording)


# ------------------------------------------------------------- Recording and Segment


def test_recording_takes_2d_coordinates_and_defaults_to_no_segments():
    recording = Recording(np.zeros((5, 2, 2)), ["TT", "UL"], 500.0, source="mocha.txt")
    assert recording.n_dims == 2 and recording.segments == []
    assert Recording(np.zeros((5, 2, 3)), ["TT", "UL"], 100.0).n_dims == 3
    with pytest.raises(RecordingError, match=r"\(n_frames, n_markers, 2\).*got \(5, 2, 4\)"):
        Recording(np.zeros((5, 2, 4)), ["TT", "UL"], 100.0)


def test_recording_keeps_segments_and_refuses_other_objects():
    words = [Segment("THE", 0.2, 0.27, "word"), Segment("BIRCH", 0.27, 0.62, "word")]
    recording = Recording(np.ones((100, 1, 3)), ["TT"], 100.0, source="s.mat", segments=words)
    assert recording.segments == words and recording.segments is not words
    with pytest.raises(RecordingError, match="recording 's.mat': segments must be gnome.recording.Segment objects, got tuple"):
        Recording(np.ones((100, 1, 3)), ["TT"], 100.0, source="s.mat", segments=[("THE", 0.2, 0.27, "word")])


def test_segment_validates_its_times():
    segment = Segment("sp", 0, 1, "word")
    assert (segment.start_s, segment.end_s) == (0.0, 1.0) and isinstance(segment.start_s, float)
    with pytest.raises(RecordingError, match="segment 'THE': ends at 0.1 s before it starts at 0.2 s"):
        Segment("THE", 0.2, 0.1, "word")
    with pytest.raises(RecordingError, match="segment 'THE': times must be finite"):
        Segment("THE", 0.2, float("nan"), "word")


def test_2d_recording_is_written_to_c3d_with_z_zero(tmp_path):
    coords = np.random.default_rng(9).uniform(-50.0, 50.0, size=(12, 2, 2))
    coords[3, 1] = np.nan
    path = tmp_path / "midsagittal.c3d"
    write_c3d(path, Recording(coords, ["TT", "UL"], 500.0))
    read = read_c3d(path)
    assert read.n_dims == 3
    np.testing.assert_allclose(read.coords[:, :, :2], coords, rtol=0, atol=FLOAT32_TOLERANCE_MM)
    assert np.all(read.coords[~read.missing][:, 2] == 0.0)
    np.testing.assert_array_equal(read.missing, np.isnan(coords).any(axis=2))


# ---------------------------------------------------- read_recording: detection and checks


def test_c3d_is_detected_by_extension_and_by_its_header(tmp_path):
    recording = make_recording(n_frames=5, seed=10)
    write_c3d(tmp_path / "take.c3d", recording)
    renamed = tmp_path / "take.dat"
    renamed.write_bytes((tmp_path / "take.c3d").read_bytes())
    assert renamed.read_bytes()[1] == 0x50
    assert detect_format(tmp_path / "take.c3d") == detect_format(renamed) == "c3d"
    assert_same_recording(read_recording(renamed, allow_empty_markers=True), recording)


def test_unknown_format_extension_and_option_are_refused(tmp_path):
    path = tmp_path / "take.xyz"
    path.write_text("1 2 3\n")
    with pytest.raises(RecordingError, match=re.escape(str(path)) + ".*cannot tell the format.*'.xyz'.*pass format="):
        read_recording(path)
    with pytest.raises(RecordingError, match="format 'bvh' is not known"):
        read_recording(path, format="bvh")
    write_c3d(tmp_path / "take.c3d", make_recording(n_frames=5, missing_fraction=0.0))
    with pytest.raises(TypeError, match="format 'c3d' has no option 'chanels'.*include_non_markers"):
        read_recording(tmp_path / "take.c3d", chanels={1: "TT"})
    with pytest.raises(RecordingError, match="no such file"):
        read_recording(tmp_path / "absent.trc")


def test_a_marker_without_samples_is_an_error_unless_allowed(tmp_path):
    coords = np.random.default_rng(11).uniform(-100.0, 100.0, size=(6, 3, 3))
    coords[:, 1] = np.nan
    path = tmp_path / "empty_marker.c3d"
    write_c3d(path, Recording(coords, ["TT", "ghost", "UL"], 100.0))
    with pytest.raises(
        RecordingError, match=re.escape(str(path)) + ".*markers with no valid sample: ghost.*allow_empty_markers"
    ):
        read_recording(path)
    assert read_recording(path, allow_empty_markers=True).markers == ["TT", "ghost", "UL"]


def test_metres_declared_as_mm_are_refused(tmp_path):
    points_m = np.random.default_rng(12).uniform(-0.08, 0.08, size=(20, 4, 3))  # a face, in metres
    path = tmp_path / "metres.c3d"
    write_with_ezc3d(path, labels=["TT", "TB", "UL", "LL"], points_xyz=points_m, units="mm")
    with pytest.raises(
        RecordingError, match=re.escape(str(path)) + r".*within 0.\d+ mm of each other.*look like metres"
    ):
        read_recording(path)
    assert read_recording(path, check_units=False).n_markers == 4
    write_with_ezc3d(path, labels=["TT", "TB", "UL", "LL"], points_xyz=points_m, units="m")
    np.testing.assert_allclose(read_recording(path).coords, points_m * 1000.0, rtol=1e-6)


def test_as_3d_gives_a_2d_recording_z_zero_and_keeps_gaps():
    coords = np.array([[[1.0, 2.0], [np.nan, np.nan]], [[3.0, 4.0], [5.0, 6.0]]])
    recording = Recording(coords=coords, markers=["A", "B"], rate_hz=100.0)
    expected = np.array([[[1.0, 2.0, 0.0], [np.nan] * 3], [[3.0, 4.0, 0.0], [5.0, 6.0, 0.0]]])
    np.testing.assert_array_equal(as_3d(recording), expected)
    three = make_recording()
    assert as_3d(three) is three.coords
