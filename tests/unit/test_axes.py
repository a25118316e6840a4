"""Recording axes: mappings into the anatomical frame, each format's default, and what follows from them."""

from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples

from gnome.axes import (
    FORMAT_AXES,
    axes_from_array,
    axes_to_array,
    check_axes,
    default_axes,
    from_anatomical,
    orient,
    session_axes,
    to_anatomical,
)
from gnome.figures.layout import plot_marker_layout
from gnome.frames import Frames
from gnome.guides import order_guides
from gnome.io import FORMATS, read_recording, write_c3d, write_trc
from gnome.reading import read_session
from gnome.recording import Recording, Segment
from gnome.model import guide_columns
from gnome.specs import fit_study_model, resolve_guide_set

HASKINS = Path(__file__).resolve().parents[3] / "shared" / "data" / "haskins-ieee-ema"
needs_haskins = pytest.mark.skipif(
    not (HASKINS / "F01_B01_S01_R01_N.mat").is_file(), reason=f"the Haskins sample files are not in {HASKINS}"
)

CARSTENS = {"lateral": "+y", "anterior": "+x", "vertical": "+z"}
STUDY = {"lateral": "+x", "anterior": "+y", "vertical": "+z"}
PLANAR = {"anterior": "+x", "vertical": "+y"}

# A mouth seen by EMA, in the anatomical frame (lateral + speaker's left, anterior, vertical), mm:
# the lateral spread (mouth corners 50 mm apart) differs from the anterior one (70 mm, tongue
# back to lips) and the vertical one (30 mm), so each view shows which axis it draws.
SENSORS = ["TD", "TB", "TT", "UL", "LL", "MCL", "MCR"]
ANATOMICAL = np.array(
    [
        [0.0, -60.0, 0.0],
        [0.0, -40.0, 5.0],
        [0.0, -15.0, -5.0],
        [0.0, 10.0, 10.0],
        [0.0, 8.0, -20.0],
        [25.0, 0.0, -5.0],
        [-25.0, 0.0, -5.0],
    ]
)


def moving(positions, n_frames=60, seed=0):
    """(n_frames, n_markers, n_dims): ``positions`` plus smooth movement and a little noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / n_frames
    wave = np.sin(2 * np.pi * (t[:, None, None] * rng.uniform(1, 3, size=positions.shape) + rng.uniform(size=positions.shape)))
    return positions[None] + 2.0 * wave + rng.normal(scale=0.05, size=(n_frames, *positions.shape))


def ag501_bytes(coords, rate_hz=250):
    """An AG501 .pos file (Carstens' version 3 layout) of coords (n_frames, n_channels, 3)."""
    n_frames, n_channels, _ = coords.shape
    values = np.zeros((n_frames, n_channels, 7), dtype="<f4")
    values[:, :, :3] = coords
    text = f"NumberOfChannels={n_channels}\nSamplingFrequencyHz={rate_hz}\n".encode()
    magic = b"AG50xDATA_V003"
    size = len(magic) + 1 + 11 + len(text)
    return (magic + b"\n" + b"%010d\n" % size + text).ljust(size, b"\x00") + values.tobytes()


def write_pos(path, anatomical):
    """Write anatomical coordinates as a Carstens system stores them: x anterior, y lateral, z vertical."""
    recording_axes = anatomical[:, :, [1, 0, 2]]
    Path(path).write_bytes(ag501_bytes(recording_axes))
    return {"channels": {i + 1: name for i, name in enumerate(SENSORS)}}


def write_mview(path, signals, rate=100.0):
    """An MVIEW struct array (scipy.io.savemat): AUDIO, then one entry per sensor."""
    fields = ["NAME", "SRATE", "SIGNAL"]
    entries = np.zeros((1, 1 + len(signals)), dtype=[(field, "O") for field in fields])
    entries[0, 0]["NAME"], entries[0, 0]["SRATE"] = "AUDIO", 16000.0
    entries[0, 0]["SIGNAL"] = np.zeros((100, 1), dtype=np.float32)
    for index, (name, signal) in enumerate(signals.items(), start=1):
        entries[0, index]["NAME"], entries[0, index]["SRATE"] = name, rate
        entries[0, index]["SIGNAL"] = np.asarray(signal, dtype=np.float32)
    scipy.io.savemat(path, {Path(path).stem: entries})


def write_vicon_csv(path, coords, markers):
    """The Trajectories section of a Vicon Nexus CSV export."""
    lines = ["Trajectories", "100", ",," + ",,,".join(f"Speaker:{m}" for m in markers) + ",,",
             "Frame,Sub Frame," + ",".join(["X,Y,Z"] * len(markers)), ",," + ",".join(["mm"] * 3 * len(markers))]
    for index, frame in enumerate(coords):
        lines.append(f"{index + 1},0," + ",".join(f"{value:.6f}" for value in frame.ravel()))
    Path(path).write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------ mappings


@st.composite
def mappings(draw, n_dims=None):
    n_dims = n_dims or draw(st.sampled_from([2, 3]))
    directions = ("lateral", "anterior", "vertical") if n_dims == 3 else ("anterior", "vertical")
    letters = draw(st.permutations("xyz"[:n_dims]))
    signs = draw(st.lists(st.sampled_from("+-"), min_size=n_dims, max_size=n_dims))
    return dict(zip(directions, [sign + letter for sign, letter in zip(signs, letters)]))


finite = st.floats(-1e4, 1e4, allow_nan=False, width=64)


@settings(max_examples=examples(200), deadline=None)
@given(mapping=mappings(), data=st.data())
def test_from_anatomical_undoes_to_anatomical_exactly(mapping, data):
    n_dims = len(mapping)
    coords = np.array(data.draw(st.lists(st.lists(finite, min_size=n_dims, max_size=n_dims), min_size=1, max_size=6)))
    oriented = to_anatomical(coords, mapping)
    np.testing.assert_array_equal(from_anatomical(oriented, mapping), coords)
    # Column i is the named recording column times its sign: a signed permutation matrix.
    matrix = np.zeros((n_dims, n_dims))
    for row, value in enumerate(mapping.values()):
        matrix[row, "xyz".index(value[1])] = 1.0 if value[0] == "+" else -1.0
    np.testing.assert_array_equal(oriented, coords @ matrix.T)
    # Distances do not change: the mapping only renames and flips axes.
    np.testing.assert_allclose(np.linalg.norm(oriented, axis=1), np.linalg.norm(coords, axis=1), rtol=1e-15)


@settings(deadline=None)
@given(mapping=mappings())
def test_a_valid_mapping_is_accepted_in_any_key_order_case_and_spacing(mapping):
    shuffled = {key: f" {value.upper()} " for key, value in reversed(list(mapping.items()))}
    assert check_axes(shuffled, len(mapping)) == mapping
    assert list(check_axes(shuffled)) == list(mapping)  # the dimensions follow from the mapping itself
    assert axes_from_array(axes_to_array(mapping)) == mapping


def test_signs_and_permutations_by_hand():
    point = np.array([[1.0, 2.0, 3.0]])
    assert to_anatomical(point, STUDY).tolist() == [[1.0, 2.0, 3.0]]
    assert to_anatomical(point, CARSTENS).tolist() == [[2.0, 1.0, 3.0]]
    assert to_anatomical(point, {"lateral": "-z", "anterior": "-x", "vertical": "+y"}).tolist() == [[-3.0, -1.0, 2.0]]
    assert to_anatomical(np.array([[4.0, 5.0]]), {"anterior": "-y", "vertical": "+x"}).tolist() == [[-5.0, 4.0]]


def test_orient_keeps_everything_but_the_axes():
    coords = moving(ANATOMICAL[:, [1, 0, 2]], n_frames=20)
    coords[3, 2] = np.nan
    segments = [Segment("BIRCH", 0.01, 0.1, "word")]
    recording = Recording(coords, SENSORS, 250.0, source="take.pos", segments=segments)
    oriented = orient(recording, CARSTENS)
    np.testing.assert_array_equal(oriented.coords, coords[:, :, [1, 0, 2]])
    assert oriented.missing[3, 2] and oriented.missing.sum() == 1
    assert (oriented.markers, oriented.rate_hz, oriented.source, oriented.segments) == (
        SENSORS, 250.0, "take.pos", segments
    )
    np.testing.assert_array_equal(recording.coords, coords)  # the input is left as it was


@pytest.mark.parametrize(
    ("axes", "n_dims", "message"),
    [
        ("+x", 3, r"corpus\.axes: must be a mapping of lateral \(3-D data only\), anterior and vertical"),
        ({"forward": "+x", "lateral": "+y", "vertical": "+z"}, 3,
         r"corpus\.axes: 'forward' is not a direction \(directions are: lateral, anterior, vertical\)"),
        ({"lateral": "+y", "anterior": "+x"}, 3,
         r"corpus\.axes\.vertical: missing; 3-D data need lateral, anterior and vertical"),
        ({"lateral": "y", "anterior": "+x", "vertical": "+z"}, 3,
         r"corpus\.axes\.lateral: 'y' is not a sign and a recording axis \(one of \+x, -x, \+y, -y, \+z, -z\)"),
        ({"lateral": "+w", "anterior": "+x", "vertical": "+z"}, 3, r"corpus\.axes\.lateral: '\+w' is not a sign"),
        ({"lateral": 1, "anterior": "+x", "vertical": "+z"}, 3, r"corpus\.axes\.lateral: 1 is not a sign"),
        ({"lateral": "+y", "anterior": "-y", "vertical": "+z"}, 3,
         r"corpus\.axes: recording axis y is given twice \(lateral '\+y', anterior '-y'\); each recording axis "
         r"points one way"),
        ({"lateral": "+z", "anterior": "+x", "vertical": "+y"}, 2,
         r"corpus\.axes\.lateral: 2-D \(midsagittal\) data have no lateral axis; give anterior and vertical only"),
        ({"anterior": "+x", "vertical": "+z"}, 2,
         r"corpus\.axes\.vertical: '\+z': 2-D data have the recording axes x and y only"),
        ({"anterior": "+x", "vertical": "+x"}, 2, r"corpus\.axes: recording axis x is given twice"),
        ({"anterior": "+x", "vertical": "+z"}, None, r"corpus\.axes\.lateral: missing; 3-D data need"),
        ({"anterior": "+x", "vertical": "+y"}, 3, r"corpus\.axes\.lateral: missing; 3-D data need"),
    ],
)
def test_bad_mappings_are_refused_naming_the_key(axes, n_dims, message):
    with pytest.raises(ValueError, match=message):
        check_axes(axes, n_dims)


def test_errors_of_a_recording_name_the_key_and_the_recording():
    flat = Recording(moving(ANATOMICAL[:, 1:]), SENSORS, 100.0, source="0001.ema")
    with pytest.raises(ValueError, match=r"corpus\.axes\.lateral: 2-D \(midsagittal\) data have no lateral axis "
                                         r"\(recording '0001\.ema' is 2-D\)"):
        orient(flat, CARSTENS)
    with pytest.raises(ValueError, match=r"corpus\.axes\.lateral: missing \(recording 'take\.pos' is 3-D\)"):
        orient(Recording(moving(ANATOMICAL), SENSORS, 100.0, source="take.pos"), PLANAR)
    with pytest.raises(ValueError, match="n_dims must be 2 .midsagittal data. or 3, got 4"):
        check_axes(STUDY, 4)


# ------------------------------------------------------------------ defaults of the formats


@pytest.mark.parametrize(
    ("format", "expected"),
    [("c3d", STUDY), ("trc", STUDY), ("vicon-csv", STUDY), ("table", STUDY), ("pos", CARSTENS), ("mview", CARSTENS)],
)
def test_each_format_has_its_systems_convention(format, expected):
    assert default_axes(format, 3) == expected
    assert default_axes(format, 2) == PLANAR
    assert set(FORMAT_AXES) == set(FORMATS)


def test_an_unknown_format_has_no_default():
    with pytest.raises(ValueError, match=r"format 'bvh' is not known \(known: c3d, trc"):
        default_axes("bvh", 3)


def test_the_carstens_convention_is_right_handed():
    # Forward (x) cross up (z) points to the speaker's left in a right-handed system: that is +y.
    forward, up = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    left = np.cross(up, forward)
    assert CARSTENS["lateral"] == "+y" and left.tolist() == [0.0, 1.0, 0.0]


def test_carstens_files_are_read_into_the_anatomical_frame(tmp_path):
    truth = moving(ANATOMICAL)
    options = write_pos(tmp_path / "0021.pos", truth)
    session = read_session([tmp_path / "0021.pos"], options=options)
    np.testing.assert_allclose(session["0021"].coords, truth, atol=1e-4)  # float32 in the file
    # corpus.axes overrides the default: a system whose y grows to the speaker's right.
    flipped = read_session([tmp_path / "0021.pos"], options=options, axes={**CARSTENS, "lateral": "-y"})
    np.testing.assert_allclose(flipped["0021"].coords[..., 0], -truth[..., 0], atol=1e-4)
    np.testing.assert_allclose(flipped["0021"].coords[..., 1:], truth[..., 1:], atol=1e-4)


def test_mview_files_are_read_into_the_anatomical_frame(tmp_path):
    truth = moving(ANATOMICAL)
    signals = {}
    for index, name in enumerate(SENSORS):
        signal = np.zeros((truth.shape[0], 6))
        signal[:, :3] = truth[:, index][:, [1, 0, 2]]  # x anterior, y lateral, z vertical
        signals[name] = signal
    write_mview(tmp_path / "take.mat", signals)
    session = read_session([tmp_path / "take.mat"])
    assert session["take"].markers == SENSORS
    np.testing.assert_allclose(session["take"].coords, truth, atol=1e-4)


@pytest.mark.parametrize("writer", ["c3d", "trc", "vicon-csv"])
def test_motion_capture_files_keep_the_studys_axes(tmp_path, writer):
    truth = moving(ANATOMICAL + 100.0)
    path = tmp_path / f"take.{'csv' if writer == 'vicon-csv' else writer}"
    recording = Recording(truth, SENSORS, 100.0)
    {"c3d": write_c3d, "trc": write_trc, "vicon-csv": lambda p, r: write_vicon_csv(p, r.coords, r.markers)}[writer](
        path, recording
    )
    session = read_session([path])
    np.testing.assert_allclose(session["take"].coords, truth, atol=1e-3)


def test_two_dimensional_tables_are_anterior_then_vertical(tmp_path):
    truth = moving(ANATOMICAL[:, 1:])
    table = np.column_stack([np.arange(len(truth)) / 100.0, truth.reshape(len(truth), -1)])
    np.savetxt(tmp_path / "0001.txt", table, fmt="%.6f")
    options = {"delimiter": "whitespace", "time_column": 0,
               "markers": {name: [1 + 2 * i, 2 + 2 * i] for i, name in enumerate(SENSORS)}}
    session = read_session([tmp_path / "0001.txt"], format="table", options=options)
    np.testing.assert_allclose(session["0001"].coords, truth, atol=1e-5)
    # A recording whose first column grows backwards.
    backwards = read_session([tmp_path / "0001.txt"], format="table", options=options,
                             axes={"anterior": "-x", "vertical": "+y"})
    np.testing.assert_allclose(backwards["0001"].coords[..., 0], -truth[..., 0], atol=1e-5)
    with pytest.raises(ValueError, match=r"corpus\.axes\.lateral: 2-D \(midsagittal\) data have no lateral axis "
                                         r"\(recording '.*0001\.txt' is 2-D\)"):
        read_session([tmp_path / "0001.txt"], format="table", options=options, axes=CARSTENS)


def test_a_session_has_one_convention(tmp_path):
    truth = moving(ANATOMICAL)
    options = write_pos(tmp_path / "0021.pos", truth)
    write_c3d(tmp_path / "face.c3d", Recording(truth + 100.0, SENSORS, 100.0))
    write_trc(tmp_path / "face2.trc", Recording(truth + 100.0, SENSORS, 100.0))
    used = session_axes([tmp_path / "0021.pos"], n_dims=3)
    assert (used.axes, used.formats, used.from_config) == (CARSTENS, ("pos",), False)
    assert used.describe() == "lateral = +y, anterior = +x, vertical = +z (default of Carstens .pos files)"
    given = session_axes([tmp_path / "0021.pos"], axes={"vertical": "+z", "anterior": "-x", "lateral": "+y"}, n_dims=3)
    assert given.describe() == "lateral = +y, anterior = -x, vertical = +z (corpus.axes)"
    mixed = session_axes([tmp_path / "face.c3d", tmp_path / "face2.trc"], n_dims=3)
    assert mixed.axes == STUDY and mixed.formats == ("c3d", "trc")
    with pytest.raises(ValueError, match=r"corpus\.axes: the recordings are C3D files \(lateral = \+x, .*\) and "
                                         r"Carstens \.pos files \(lateral = \+y, .*\), whose default axes differ; "
                                         r"set corpus\.axes"):
        read_session([tmp_path / "face.c3d", tmp_path / "0021.pos"], options={})
    del options


def test_the_frames_file_records_the_axes_and_still_reads(tmp_path):
    coords = moving(ANATOMICAL, n_frames=5)
    path = tmp_path / "frames.npz"
    Frames(coords=coords, markers=SENSORS, utterance=["a"] * 5, frame=np.arange(5),
           recording_axes=axes_to_array(CARSTENS)).save(path)
    frames = Frames.load(path)
    assert frames.recording_axes.tolist() == ["+y", "+x", "+z"]
    assert axes_from_array(frames.recording_axes) == CARSTENS
    np.testing.assert_array_equal(frames.coords, coords)
    with pytest.raises(ValueError, match=r"recording_axes: expected 2 or 3 entries"):
        axes_from_array(["+x"])


@needs_haskins
def test_the_haskins_sample_has_its_left_side_sensors_on_the_speakers_left():
    session = read_session(sorted(HASKINS.glob("*.mat")))
    for recording in session.values():
        median = dict(zip(recording.markers, np.nanmedian(recording.coords, axis=0)))
        # ML (mouth corner) and JAWL (jaw, canine) sit on the left: + lateral; the others near the midline.
        assert median["ML"][0] > 10.0 and median["JAWL"][0] > 5.0
        assert all(abs(median[name][0]) < 8.0 for name in ("TT", "TB", "UL", "LL", "JAW"))
        assert median["UL"][1] > median["TT"][1] > median["TR"][1]  # lips in front of the tongue
        assert median["UL"][2] > median["LL"][2]  # upper lip above the lower


# ------------------------------------------------------------------ figures


def test_the_frontal_panel_of_a_carstens_session_shows_the_lateral_spread(tmp_path):
    truth = moving(ANATOMICAL)
    options = write_pos(tmp_path / "0021.pos", truth)
    mean = np.nanmean(read_session([tmp_path / "0021.pos"], options=options)["0021"].coords, axis=0)
    figure = plot_marker_layout(mean, SENSORS, [])
    frontal, profile = figure.axes[:2]
    lateral, anterior, vertical = (np.ptp(mean[:, axis]) for axis in range(3))
    assert lateral == pytest.approx(50.0, abs=2.0) and anterior == pytest.approx(70.0, abs=2.0)
    # Data limits drawn: the frontal panel spans the lateral spread, the profile the anterior one.
    face = next(line for line in frontal.get_lines() if line.get_label() == "face marker")
    assert np.ptp(face.get_xdata()) == pytest.approx(lateral, abs=1e-9)
    assert np.ptp(face.get_ydata()) == pytest.approx(vertical, abs=1e-9)
    assert np.diff(frontal.get_xlim())[0] == pytest.approx(lateral * 1.24, rel=1e-9)
    assert np.diff(profile.get_xlim())[0] == pytest.approx(anterior * 1.5, rel=1e-9)
    assert frontal.get_xlabel() == "lateral (mm, + speaker's left)"
    assert profile.get_xlabel() == "anterior (mm)" and frontal.get_ylabel() == "vertical (mm)"
    # The speaker's left corner is drawn on the viewer's right of the frontal view, and labelled in profile.
    assert face.get_xdata()[SENSORS.index("MCL")] > face.get_xdata()[SENSORS.index("MCR")]
    assert "MCL" in [text.get_text() for text in profile.texts]
    assert "MCR" not in [text.get_text() for text in profile.texts]


def test_a_two_dimensional_session_draws_one_midsagittal_panel_anterior_across_vertical_up():
    positions = ANATOMICAL[:5, 1:]
    figure = plot_marker_layout(positions, SENSORS[:5], [])
    (panel,) = figure.axes
    face = next(line for line in panel.get_lines() if line.get_label() == "face marker")
    np.testing.assert_allclose(face.get_xdata(), positions[:, 0])
    np.testing.assert_allclose(face.get_ydata(), positions[:, 1])
    assert (panel.get_title(), panel.get_xlabel(), panel.get_ylabel()) == ("midsagittal", "anterior (mm)", "vertical (mm)")
    assert panel.get_xlim()[0] < panel.get_xlim()[1] and panel.get_ylim()[0] < panel.get_ylim()[1]


# ------------------------------------------------------------------ guide letters


def test_guide_letters_of_3d_data_are_lateral_anterior_vertical():
    assert guide_columns(["A", "B"], ["B"], "x").tolist() == [3]
    assert guide_columns(["A", "B"], ["B"], "y").tolist() == [4]
    assert guide_columns(["A", "B"], ["B"], "z").tolist() == [5]


def test_guide_letters_of_2d_data_are_y_anterior_and_z_vertical():
    assert guide_columns(["A", "B"], ["B"], "y", n_dims=2).tolist() == [2]
    assert guide_columns(["A", "B"], ["B"], "z", n_dims=2).tolist() == [3]
    assert guide_columns(["A", "B"], ["A", "B"], "zy", n_dims=2).tolist() == [1, 0, 3, 2]
    assert guide_columns(["A", "B"], ["B"], n_dims=2).tolist() == [2, 3]
    columns, names, axes = resolve_guide_set(
        [{"name": "jaw", "markers": ["A"]}, {"name": "lips", "markers": ["B"], "axes": "z"}],
        ["A", "B"], n_components=2, n_dims=2,
    )
    assert [c.tolist() for c in columns] == [[0, 1], [3]] and axes == ["yz", "z"]
    with pytest.raises(ValueError, match=r"guide set 'ema', component 'lips': axis 'x' \(lateral\) is not in 2-D "
                                         r"data: midsagittal data have no lateral axis, only y \(anterior\) and z"):
        fit_study_model(moving(ANATOMICAL[:, 1:]), SENSORS, degree=1, n_components=1,
                        guide_set=[{"name": "lips", "markers": ["UL", "LL"], "axes": "xz"}],
                        guide_set_name="guide set 'ema'")
    with pytest.raises(ValueError, match=r"candidate 'jaw_shift': axis 'x' \(lateral\) is not in 2-D data"):
        order_guides(moving(ANATOMICAL[:, 1:]), SENSORS, {"jaw_shift": {"markers": ["LL"], "axes": "x"}},
                     n_components=1)


def test_a_2d_guided_model_file_says_yz_and_stores_columns(tmp_path):
    import json

    coords = moving(ANATOMICAL[:, 1:], n_frames=80)
    model, axes = fit_study_model(coords, SENSORS, degree=1, n_components=2,
                                  guide_set=[{"name": "tongue", "markers": ["TT", "TB"]},
                                             {"name": "lip height", "markers": ["LL"], "axes": "z"}])
    model.save(tmp_path / "m.json", markers=SENSORS, n_dims=2, guide_axes=axes)
    components = json.loads((tmp_path / "m.json").read_text())["components"]
    assert [c["guide_axes"] for c in components] == ["yz", "z"]
    assert [c["guide_columns"] for c in components] == [[4, 5, 2, 3], [9]]


def test_a_guide_on_y_of_carstens_data_follows_the_systems_x(tmp_path):
    truth = moving(ANATOMICAL)
    options = write_pos(tmp_path / "0021.pos", truth)
    coords = read_session([tmp_path / "0021.pos"], options=options)["0021"].coords
    raw = read_recording(tmp_path / "0021.pos", **options).coords  # the file's own axes
    columns = guide_columns(SENSORS, ["TT"], "y")
    # The anatomical anterior column of TT is the Carstens file's x of TT.
    np.testing.assert_array_equal(coords.reshape(len(coords), -1)[:, columns[0]], raw[:, SENSORS.index("TT"), 0])


def test_the_profile_of_ema_sensors_shows_the_midline_ones_in_front():
    # Haskins-like: tongue, lips and jaw a few mm off the midline, a mouth corner and a jaw sensor on the left.
    markers = ["TR", "TB", "TT", "UL", "LL", "ML", "JAW", "JAWL"]
    lateral = [-1.7, -3.4, -1.7, 0.4, 0.9, 28.4, -3.5, 14.5]
    anterior = [-48.3, -34.1, -16.2, 9.2, 5.8, -10.1, -4.8, -9.6]
    vertical = [-5.6, -3.0, -8.5, 4.4, -21.8, -11.7, -24.0, -20.6]
    positions = np.column_stack([lateral, anterior, vertical])
    profile = plot_marker_layout(positions, markers, []).axes[1]
    assert sorted(text.get_text() for text in profile.texts) == sorted(markers)
    # A face: the right side is behind the left in profile, the midline in front.
    face = np.array([[-30.0, 0.0, 0.0], [30.0, 0.0, 0.0], [0.0, 10.0, 0.0], [-6.0, 8.0, -10.0], [6.0, 8.0, -10.0]])
    profile = plot_marker_layout(face, ["R", "L", "M", "R2", "L2"], []).axes[1]
    assert sorted(text.get_text() for text in profile.texts) == ["L", "L2", "M"]
