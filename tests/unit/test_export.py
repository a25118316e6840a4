"""The aligned frames as a MAT-file and the models' scores as a table (gnome.export)."""

import io
import shutil
import subprocess
import time
from dataclasses import replace

import numpy as np
import pytest
import scipy.io
from samples import unavailable

from gnome import Model
from gnome.export import MAT_HEADER_TEXT, frames_mat, score_table
from gnome.files import read_table, write_csv
from gnome.frames import Frames

# Names a CSV or MAT reader could take for numbers or missing values, and one beyond ASCII.
MARKERS = ["CHN", "0021", "1e3", "nan", "Zunge_ü"]
UTTERANCES = ["0021", "a-d-a", "NA"]


def make_frames(n_dims=3, rate_hz=200.0, method="kabsch", seed=0):
    rng = np.random.default_rng(seed)
    lengths = [7, 5, 9]
    n_frames = sum(lengths)
    cleaned = Frames(
        coords=rng.normal(scale=10.0, size=(n_frames, len(MARKERS), n_dims)),
        markers=MARKERS,
        utterance=np.concatenate([np.full(n, name) for name, n in zip(UTTERANCES, lengths)]),
        frame=np.concatenate([np.arange(n) for n in lengths]),
        rate_hz=rate_hz,
    )
    return cleaned.aligned(
        cleaned.coords, method=method, reference_markers=MARKERS[:3], reference_shape=cleaned.coords[0, :3],
        weights={}, residual_mm=np.zeros(n_frames),
    )


def unaligned(frames):
    return Frames(coords=frames.coords, markers=frames.markers, utterance=frames.utterance, frame=frames.frame,
                  rate_hz=frames.rate_hz)


def read_mat(content):
    return scipy.io.loadmat(io.BytesIO(content))


def cell_strings(cell):
    return [str(entry[0]) if entry.size else "" for entry in cell.ravel()]


# ------------------------------------------------------------------ frames.mat
@pytest.mark.parametrize("n_dims, axes", [(3, ["lateral", "anterior", "vertical"]), (2, ["anterior", "vertical"])])
def test_frames_mat_reads_back_with_scipy(n_dims, axes):
    frames = make_frames(n_dims=n_dims)
    data = read_mat(frames_mat(frames))
    np.testing.assert_array_equal(data["coords"], frames.coords)
    assert data["coords"].shape == (21, len(MARKERS), n_dims)
    assert data["markers"].shape == (len(MARKERS), 1)
    assert cell_strings(data["markers"]) == MARKERS
    assert cell_strings(data["axes"]) == axes
    assert cell_strings(data["utterance"]) == frames.utterance.tolist()
    np.testing.assert_array_equal(data["frame"].ravel(), frames.frame)
    assert data["frame"].shape == (21, 1) and data["frame"][0, 0] == 0
    np.testing.assert_allclose(data["time_s"].ravel(), frames.frame / 200.0, rtol=0, atol=1e-15)
    assert data["rate_hz"].item() == 200.0
    assert data["alignment_method"].item() == "kabsch"


def test_frames_mat_is_the_same_bytes_whatever_the_clock(monkeypatch):
    frames = make_frames()
    first = frames_mat(frames)
    # savemat would stamp the header with time.asctime(); a later clock must change nothing.
    monkeypatch.setattr(time, "asctime", lambda *args: "Fri Jan  1 00:00:00 2100")
    assert frames_mat(make_frames()) == first
    assert first[:116].decode("ascii").rstrip() == MAT_HEADER_TEXT
    assert first[126:128] == b"IM"


def test_frames_mat_differs_when_the_frames_do():
    assert frames_mat(make_frames(seed=0)) != frames_mat(make_frames(seed=1))


def test_frames_mat_needs_the_rate_and_the_alignment():
    frames = make_frames()
    frames = replace(frames, rate_hz=None)
    with pytest.raises(ValueError, match=r"aligned/frames.npz: has no rate_hz \(the frame rate\)"):
        frames_mat(frames, source="results/aligned/frames.npz")
    with pytest.raises(ValueError, match=r"frames: rate_hz must be a positive number of frames per second, got 0.0"):
        frames_mat(make_frames(rate_hz=0.0))
    frames = make_frames()
    frames = unaligned(frames)
    with pytest.raises(ValueError, match="frames.npz: has no alignment_method; frames.mat is made from the aligned"):
        frames_mat(frames, source="frames.npz")


def test_octave_reads_names_and_sizes(tmp_path):
    if shutil.which("octave") is None:
        unavailable("octave is not installed")
    frames = make_frames()
    # Octave reads UTF-8 text as bytes and cuts a name beyond ASCII short; ASCII names are exact.
    frames = replace(frames, markers=np.array(["CHN", "0021", "1e3", "nan", "UL"]))
    (tmp_path / "frames.mat").write_bytes(frames_mat(frames))
    script = (
        "s = load('frames.mat');"
        "printf('%d ', size(s.coords)); printf('\\n');"
        "printf('%s|', class(s.markers), s.markers{:}); printf('\\n');"
        "printf('%s|', class(s.utterance), s.utterance{[1 8 21]}); printf('\\n');"
        "printf('%d %d %d\\n', numel(s.utterance), s.frame(1), s.frame(8));"
        "printf('%.17g %.17g %s\\n', s.time_s(3), s.rate_hz, s.alignment_method);"
        "printf('%.17g\\n', s.coords(4, 2, 3));"
    )
    result = subprocess.run(
        ["octave", "--no-gui", "--quiet", "--no-history", "--eval", script],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["21", "5", "3"]
    assert lines[1] == "cell|CHN|0021|1e3|nan|UL|"
    assert lines[2] == "cell|0021|a-d-a|NA|"
    assert lines[3] == "21 0 0"
    assert lines[4] == f"{2 / 200.0:.17g} 200 kabsch"
    assert float(lines[5]) == frames.coords[3, 1, 2]


# ------------------------------------------------------------------ score tables
def fitted_model(frames, tmp_path, degree=3):
    coords = frames.coords
    model = Model(2, degree=degree, component_names=["jaw open/close", "lips"]).fit(coords.reshape(len(coords), -1))
    path = tmp_path / "model.json"
    model.save(path, markers=MARKERS, n_dims=coords.shape[2])
    return Model.load(path)


@pytest.mark.parametrize("degree", [1, 3])
def test_score_table_is_the_model_transform(tmp_path, degree):
    frames = make_frames()
    model = fitted_model(frames, tmp_path, degree)
    table = score_table(model, frames)
    assert list(table.columns) == ["utterance", "frame", "time_s", "jaw open/close", "lips"]
    expected = model.transform(frames.coords.reshape(21, -1))
    np.testing.assert_allclose(table[["jaw open/close", "lips"]].to_numpy(), expected, rtol=0, atol=1e-12)
    assert table["utterance"].tolist() == frames.utterance.tolist()
    assert table["frame"].tolist() == frames.frame.tolist()
    np.testing.assert_allclose(table["time_s"], frames.frame / 200.0, rtol=0, atol=1e-15)


def test_score_table_keeps_names_through_its_csv(tmp_path):
    frames = make_frames()
    table = score_table(fitted_model(frames, tmp_path), frames)
    write_csv(table, tmp_path / "scores.csv")
    back = read_table(tmp_path / "scores.csv")
    assert back["utterance"].tolist()[:8] == ["0021"] * 7 + ["a-d-a"]
    assert back["utterance"].iloc[-1] == "NA"
    assert list(back.columns)[3:] == ["jaw open/close", "lips"]
    # write_csv keeps 10 significant digits.
    np.testing.assert_allclose(back["lips"], table["lips"], rtol=1e-9, atol=1e-12)


def test_score_table_refuses_a_model_of_other_frames(tmp_path):
    frames = make_frames()
    model = fitted_model(frames, tmp_path)
    frames = replace(frames, markers=np.array(["CHN", "0021", "1e3", "nan", "UL"]))
    with pytest.raises(ValueError, match=r"m.json: the model's markers \(CHN, 0021, 1e3, nan, Zunge_ü\) are not"):
        score_table(model, frames, source="m.json")


@pytest.mark.parametrize(
    "names, message",
    [
        (["frame", "lips"], "m.json: component 'frame' has the name of a column of the score table"),
        (["lips", "lips"], "m.json: component name 'lips' is given to 2 components"),
    ],
)
def test_score_table_refuses_clashing_component_names(names, message):
    frames = make_frames()
    coords = frames.coords
    model = Model(2, component_names=names).fit(coords.reshape(len(coords), -1))
    with pytest.raises(ValueError, match=message):
        score_table(model, frames, source="m.json")


def test_score_table_needs_the_rate(tmp_path):
    frames = make_frames()
    model = fitted_model(frames, tmp_path)
    frames = replace(frames, rate_hz=None)
    with pytest.raises(ValueError, match="aligned.npz: has no rate_hz"):
        score_table(model, frames, frames_source="aligned.npz")
