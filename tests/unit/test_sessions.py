"""The test sessions of tests/sessions.py: written to the formats' specifications, and read by the project's readers."""

import re
import struct

import numpy as np
import pytest
import yaml
from sessions import (
    MOCHA_BREAK,
    MOCHA_COILS,
    MOCHA_HEADER_LINES,
    MOCHA_OPTIONS,
    MOCHA_RATE_HZ,
    POS_CHANNEL_NAMES,
    POS_CONFIG,
    POS_GUIDES,
    POS_HEADER_BYTES,
    POS_N_CHANNELS,
    POS_RATE_HZ,
    POS_TAKES,
    ag501_bytes,
    mocha_config,
    mocha_coords,
    mocha_text,
    pos_session,
    write_mocha_session,
    write_pos_session,
)

from gnome.io import detect_format, read_recording

CHANNEL = {name: number - 1 for number, name in POS_CHANNEL_NAMES.items()}


@pytest.fixture(scope="module")
def takes():
    return pos_session()


@pytest.fixture(scope="module")
def pos_files(tmp_path_factory):
    return write_pos_session(tmp_path_factory.mktemp("pos"))


def parse_ag501(data):
    """The AG50x version 3 layout, parsed from the bytes without the project's reader."""
    magic, size_line, rest = data.split(b"\n", 2)
    assert magic == b"AG50xDATA_V003"
    # The header size is a line of 8 decimal digits (9 bytes with its newline).
    assert re.fullmatch(rb"\d{8}", size_line), size_line
    header_size = int(size_line)
    text = data[len(magic) + len(size_line) + 2 : header_size]
    lines = text.rstrip(b"\x00").decode("ascii").splitlines()
    assert lines[0].startswith("NumberOfChannels=") and lines[1].startswith("SamplingFrequencyHz=")
    entries = dict(line.split("=", 1) for line in lines)
    n_channels, rate = int(entries["NumberOfChannels"]), float(entries["SamplingFrequencyHz"])
    body = data[header_size:]
    frame_bytes = n_channels * 7 * 4
    assert len(body) % frame_bytes == 0
    n_frames = len(body) // frame_bytes
    values = struct.unpack(f"<{n_frames * n_channels * 7}f", body)
    return n_channels, rate, np.array(values, dtype=np.float32).reshape(n_frames, n_channels, 7)


def test_pos_takes_follow_the_ag501_layout(takes, pos_files):
    assert [path.name for path in pos_files] == ["0021.pos", "0022.pos"]
    for path, (name, frames) in zip(pos_files, takes.items()):
        data = path.read_bytes()
        assert data[:POS_HEADER_BYTES].endswith(b"\x00")  # padded to the size line's offset
        n_channels, rate, values = parse_ag501(data)
        assert (n_channels, rate) == (POS_N_CHANNELS, POS_RATE_HZ)
        assert values.shape == (round(POS_TAKES[name] * POS_RATE_HZ), 16, 7)
        np.testing.assert_array_equal(values, frames)
        assert len(data) == POS_HEADER_BYTES + values.size * 4


def test_pos_channels_are_head_sensors_articulators_a_failing_sensor_and_zeros(takes):
    for frames in takes.values():
        xyz = frames[:, :, :3].astype(float)
        # Channels 9 to 16 are not connected: every value is zero.
        assert not frames[:, 8:].any()
        # The head sensors (head-corrected data) hold still, left at +y, right at -y.
        for name in ("HL", "HR"):
            assert np.std(xyz[:, CHANNEL[name]], axis=0).max() < 0.1
        assert xyz[:, CHANNEL["HL"], 1].mean() > 50 and xyz[:, CHANNEL["HR"], 1].mean() < -50
        # The articulators move by millimetres in the midsagittal plane, hardly sideways.
        for name in ("TB", "TD", "TT", "UL", "LL"):
            spread = np.ptp(xyz[:, CHANNEL[name]], axis=0)
            assert max(spread[0], spread[2]) > 3.0 and spread[1] < 2.5, (name, spread)
            assert np.isfinite(frames[:, CHANNEL[name]]).all()
        # The failing sensor is noisy and drops out (NaN), as the config's drop_markers expects.
        ch08 = xyz[:, CHANNEL["CH08"]]
        assert np.isnan(ch08).any(axis=1).sum() >= 10
        assert np.nanmedian(np.linalg.norm(np.diff(ch08, axis=0), axis=1)) > 2.0
        assert np.nanmin(frames[:, CHANNEL["CH08"], 5]) > 20  # its rms


def test_pos_sensors_lie_in_the_ag501_axes_and_move_smoothly_with_the_jaw(takes):
    frames = takes["0021"][:, :, :3].astype(float)
    mean = {name: frames[:, CHANNEL[name]].mean(axis=0) for name in ("TB", "TD", "TT", "UL", "LL")}
    # x anterior: lips ahead of the tongue tip, the tip ahead of body and dorsum.
    assert mean["UL"][0] > mean["TT"][0] > mean["TB"][0] > mean["TD"][0]
    # z vertical: the upper lip above the lower lip.
    assert mean["UL"][2] > mean["LL"][2] + 15
    # Opening the jaw lowers the lower lip and the tongue tip together.
    assert np.corrcoef(frames[:, CHANNEL["LL"], 2], frames[:, CHANNEL["TT"], 2])[0, 1] > 0.3
    # Smooth: speeds of speech (a few hundred mm/s at most), not jumps.
    speed = np.linalg.norm(np.diff(frames[:, [CHANNEL[n] for n in mean]], axis=0), axis=2) * POS_RATE_HZ
    assert np.percentile(speed, 99) < 400


def test_pos_session_is_seeded(takes, tmp_path):
    again = write_pos_session(tmp_path)
    assert again[0].read_bytes() == ag501_bytes(takes["0021"])
    other = pos_session(seed=99)
    assert not np.array_equal(other["0021"], takes["0021"])
    assert not np.array_equal(takes["0021"][:750], takes["0022"][:750])


def test_the_project_reads_the_pos_takes_as_written(takes, pos_files):
    for path, frames in zip(pos_files, takes.values()):
        assert detect_format(path) == "pos"
        every = read_recording(path)
        assert every.markers == [f"ch{number}" for number in range(1, 17)] and every.rate_hz == POS_RATE_HZ
        named = read_recording(path, format="pos", channels=POS_CHANNEL_NAMES)
        assert named.markers == list(POS_CHANNEL_NAMES.values())
        np.testing.assert_array_equal(named.coords, frames[:, :8, :3].astype(np.float64))


def test_mocha_table_is_an_est_ascii_track():
    text = mocha_text()
    lines = text.splitlines()
    assert lines[0] == "EST_File Track" and lines[1] == "DataType ascii"
    assert lines[MOCHA_HEADER_LINES - 1] == "EST_Header_End"
    header = dict(line.split(" ", 1) for line in lines[1 : MOCHA_HEADER_LINES - 1])
    rows = [line.split() for line in lines[MOCHA_HEADER_LINES:]]
    assert int(header["NumFrames"]) == len(rows) == 2000
    assert int(header["NumChannels"]) == 2 * len(MOCHA_COILS)
    assert [header[f"Channel_{i}"] for i in range(4)] == ["li_x", "li_y", "ul_x", "ul_y"]
    assert {len(row) for row in rows} == {2 + 2 * len(MOCHA_COILS)}
    times = np.array([float(row[0]) for row in rows])
    np.testing.assert_allclose(np.diff(times), 1 / MOCHA_RATE_HZ, atol=1e-9)
    flags = np.array([int(row[1]) for row in rows])
    assert flags[MOCHA_BREAK].tolist() == [0] * 5 and flags.sum() == len(rows) - 5
    # Coordinates in whole 1/100 mm.
    assert all(re.fullmatch(r"-?\d+", cell) for row in rows[:50] for cell in row[2:])


def test_the_project_reads_the_mocha_table_in_mm(tmp_path):
    path = write_mocha_session(tmp_path)
    assert path.name == "0001.ema"
    recording = read_recording(path, format="table", **MOCHA_OPTIONS)
    assert recording.markers == list(MOCHA_COILS.values()) and recording.rate_hz == MOCHA_RATE_HZ
    assert recording.coords.shape == (2000, 7, 2)
    expected = mocha_coords()
    expected[MOCHA_BREAK] = np.nan
    # Rounding to 1/100 mm moves a coordinate by at most 0.005 mm.
    np.testing.assert_allclose(recording.coords, expected, rtol=0, atol=0.005 + 1e-9)
    # x anterior, y vertical: lips ahead of and the upper lip above the others.
    mean = dict(zip(recording.markers, np.nanmean(recording.coords, axis=0)))
    assert mean["UL"][0] > mean["TT"][0] > mean["TB"][0] > mean["TD"][0] > mean["VEL"][0]
    assert mean["UL"][1] > mean["LL"][1]


def test_the_session_configs_name_what_the_files_hold():
    pos = yaml.safe_load(POS_CONFIG)
    assert pos["corpus"]["options"]["channels"] == POS_CHANNEL_NAMES
    assert [component["markers"] for component in pos["guide_sets"]["tongue-and-lips"]] == POS_GUIDES
    assert set(pos["cleaning"]["drop_markers"]) == {"HL", "HR", "CH08"}
    table = yaml.safe_load(mocha_config())
    assert table["corpus"]["options"]["markers"] == MOCHA_OPTIONS["markers"]
    assert table["corpus"]["options"]["skip_rows"] == MOCHA_HEADER_LINES


@pytest.mark.parametrize(
    "text, write",
    [
        (POS_CONFIG, lambda folder: write_pos_session(folder / "pos")),
        (mocha_config(), lambda folder: write_mocha_session(folder / "mocha")),
    ],
    ids=["pos", "table"],
)
def test_the_session_configs_are_complete_once_loaded(text, write, tmp_path):
    from gnome.config import load_config

    write(tmp_path)
    loaded = load_config(yaml.safe_load(text), base_dir=tmp_path)
    guide_set = next(iter(yaml.safe_load(text)["guide_sets"]))
    assert loaded["n_components"] == 4
    assert loaded["corpus"]["simulate"] is False
    assert {model["guide_set"] for model in loaded["models"].values()} == {None, guide_set}
