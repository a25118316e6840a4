"""Tests of gnome.explorer: what the page embeds, and every input it refuses.

The page's decoder itself runs in a browser: tests/browser/test_explorer.py checks it there.
"""

from __future__ import annotations

import html
import json
import re
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from gnome import Model
from gnome.explorer import (
    PLAYBACK_RATE_HZ,
    build_explorer,
    explorer_page,
    trajectories_from_frames,
)
from gnome.frames import Frames
from gnome.mesh import face_mesh, model_triangles
from samples import FACE, FACE_MARKERS as MARKERS

UTTERANCES = ["a-d-a", "i-p-i", "u-l-u"]
FRAMES_EACH = 40


def make_frames(n_dims=3, seed=0):
    """A frames file of 3 utterances: two smooth articulators, one acting quadratically, plus noise.

    The frames of the second utterance are stored in reverse order of their frame numbers.
    """
    rng = np.random.default_rng(seed)
    n_frames = FRAMES_EACH * len(UTTERANCES)
    time = np.arange(n_frames) / 25.0
    jaw = np.sin(time * 1.3) * 6.0
    lips = np.cos(time * 2.1 + 0.5) * 3.0
    neutral = FACE if n_dims == 3 else FACE[:, 1:]
    loadings = rng.normal(size=(3, *neutral.shape))
    coords = (
        neutral
        + jaw[:, None, None] * loadings[0]
        + lips[:, None, None] * loadings[1]
        + 0.05 * (jaw**2)[:, None, None] * loadings[2]
        + rng.normal(scale=0.05, size=(n_frames, *neutral.shape))
    )
    utterance = np.repeat(UTTERANCES, FRAMES_EACH)
    frame = np.tile(np.arange(FRAMES_EACH), len(UTTERANCES))
    frame[FRAMES_EACH : 2 * FRAMES_EACH] = frame[FRAMES_EACH : 2 * FRAMES_EACH][::-1]
    return Frames(coords=coords, markers=MARKERS, utterance=utterance, frame=frame, rate_hz=50.0)


def fit(frames, *, degree=3, names=("jaw <open>", "lips & 'round'", "c3")):
    coords = frames.coords
    n_dims = coords.shape[2]
    markers = frames.markers.tolist()
    guides = [
        [markers.index("CHN") * n_dims + a for a in range(n_dims)],
        [markers.index(m) * n_dims + a for m in ("ULC", "LLC") for a in range(n_dims)],
        list(range(coords.shape[1] * n_dims)),
    ]
    model = Model(3, degree=degree, guides=guides, component_names=list(names))
    return model.fit(coords.reshape(coords.shape[0], -1))


@pytest.fixture
def saved(tmp_path):
    """A guided cubic model of made-up 3-D frames, saved as a model file."""
    frames = make_frames()
    model = fit(frames)
    path = tmp_path / "model.json"
    model.save(path, markers=MARKERS, n_dims=3, extra={"model": "toy-cubic", "guide_set": "toy"})
    return path, model, frames


def embedded(page, name):
    """The JSON document in the page's ``<script id="gnome-{name}">`` element."""
    match = re.search(rf'<script type="application/json" id="gnome-{name}">(.*?)</script>', page, re.S)
    assert match, name
    return json.loads(match.group(1))


def test_the_page_embeds_the_model_file_unchanged_and_labels_each_slider(saved):
    path, model, frames = saved
    page = build_explorer(path, frames)
    assert embedded(page, "model") == json.loads(path.read_text())
    variance = np.diff(model.variance_explained_, prepend=0.0)
    for k, name in enumerate(model.component_names_):
        slider = re.search(rf'<input type="range" id="score-{k}"[^>]*>', page).group(0)
        assert float(re.search(r'min="([^"]+)"', slider).group(1)) == model.score_min_[k]
        assert float(re.search(r'max="([^"]+)"', slider).group(1)) == model.score_max_[k]
        row = re.search(rf'<div class="component" data-component="{k}">(.*?)</div>', page, re.S).group(1)
        assert f'<label for="score-{k}">{html.escape(name)}</label>' in row
        assert f"{100 * variance[k]:.2f} % of the variance" in row
        assert f"(cumulative {100 * model.variance_explained_[k]:.2f} %)" in row
    # Names are escaped, as HTML text and inside the embedded JSON.
    assert "jaw <open>" not in page and "lips & 'round'" not in page


def test_no_name_can_end_a_script_early(saved):
    document, arguments = page_arguments(saved)
    document["components"][0]["name"] = "</script><script>alert(1)//"
    document["model"] = "<!--"
    page = explorer_page(document, **arguments)
    assert embedded(page, "model") == document
    # The page's own five scripts: four JSON documents and the explorer.
    assert page.count("<script") == page.count("</script>") == 5
    assert "<!--" not in page


def test_the_page_embeds_the_encoded_utterances_the_mesh_and_the_playback_rate(saved):
    path, model, frames = saved
    page = build_explorer(path, frames)
    trajectories = embedded(page, "trajectories")
    assert [t["name"] for t in trajectories] == UTTERANCES
    flat = frames.coords.reshape(frames.coords.shape[0], -1)
    for t in trajectories:
        rows = np.flatnonzero(frames.utterance == t["name"])
        rows = rows[np.argsort(frames.frame[rows])]
        assert t["frame"] == list(range(FRAMES_EACH))
        # JSON keeps every float64 exactly, so the page plays Python's own scores.
        np.testing.assert_array_equal(np.array(t["scores"]), model.transform(flat[rows]))
        assert f'>{t["name"]} ({FRAMES_EACH} frames)</option>' in page
    neutral = model.inverse_transform(np.zeros((1, 3)))[0].reshape(-1, 3)
    np.testing.assert_array_equal(embedded(page, "mesh")["triangles"], face_mesh(neutral[:, [0, 2]]))
    view = embedded(page, "view")
    assert view["rate_hz"] == 50.0 and view["rate_known"] is True
    assert view["markers"] == MARKERS
    assert [p["axes"] for p in view["panels"]] == [[0, 2], [1, 2]]
    assert [p["labels"] for p in view["panels"]] == [
        ["lateral (mm, + speaker's left)", "vertical (mm)"],
        ["anterior (mm)", "vertical (mm)"],
    ]
    # Every embedded frame and every component's extremes lie inside the drawn area.
    extremes = np.zeros((6, 3))
    extremes[[0, 2, 4], [0, 1, 2]] = model.score_min_
    extremes[[1, 3, 5], [0, 1, 2]] = model.score_max_
    scores = np.concatenate([extremes, *[np.array(t["scores"]) for t in trajectories]])
    points = model.inverse_transform(scores).reshape(-1, 3)
    bounds = np.array(view["bounds"])
    assert (points >= bounds[:, 0]).all() and (points <= bounds[:, 1]).all()


def test_the_same_inputs_give_the_same_page(saved):
    path, _, frames = saved
    assert build_explorer(path, frames) == build_explorer(path, make_frames())


def test_the_page_draws_the_mesh_of_figure_3_and_the_animations(saved, tmp_path):
    path, _, frames = saved
    loaded = Model.load(path)
    mesh_file = tmp_path / "mesh.txt"
    mesh_file.write_text("ULC LCL LLC\nULC LLC LCR\n")
    for mesh in (None, [["ULC", "LCL", "LLC"]], str(mesh_file)):
        page = build_explorer(path, frames, mesh=mesh)
        # The very list plot_extremes and animate_model draw (gnome.mesh.model_triangles).
        assert embedded(page, "mesh")["triangles"] == model_triangles(loaded, mesh).tolist()
    assert embedded(page, "mesh")["triangles"] == [[3, 5, 4], [3, 4, 6]]


def test_the_explorer_loads_no_matplotlib():
    # The page is HTML and JavaScript: building it needs the mesh geometry, not a plotting library.
    script = "import json, sys; import gnome.explorer; print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')))"
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert json.loads(completed.stdout) == []


def test_a_two_dimensional_model_gets_one_midsagittal_panel(tmp_path):
    frames = make_frames(n_dims=2)
    model = fit(frames, degree=1)
    path = tmp_path / "ema.json"
    model.save(path, markers=MARKERS, n_dims=2, extra={"model": "ema"})
    page = build_explorer(path, frames)
    view = embedded(page, "view")
    assert view["panels"] == [
        {"id": "midsagittal", "title": "midsagittal", "axes": [0, 1], "labels": ["anterior (mm)", "vertical (mm)"]}
    ]
    assert len(view["bounds"]) == 2
    neutral = model.inverse_transform(np.zeros((1, 3)))[0].reshape(-1, 2)
    np.testing.assert_array_equal(embedded(page, "mesh")["triangles"], face_mesh(neutral))


def test_max_frames_takes_whole_utterances_in_order(saved):
    _, model, frames = saved
    taken = trajectories_from_frames(
        model, frames.coords, frames.utterance, frames.frame, max_frames=2 * FRAMES_EACH + 1
    )
    assert [name for name, _, _ in taken] == UTTERANCES[:2]
    # The first utterance is taken even when it alone is longer.
    taken = trajectories_from_frames(model, frames.coords, frames.utterance, frames.frame, max_frames=1)
    assert [(name, scores.shape) for name, _, scores in taken] == [(UTTERANCES[0], (FRAMES_EACH, 3))]
    # The second utterance is stored backwards; it is played in the order of its frame numbers.
    name, numbers, scores = trajectories_from_frames(
        model, frames.coords, frames.utterance, frames.frame
    )[1]
    assert numbers.tolist() == list(range(FRAMES_EACH))
    expected = model.transform(frames.coords[FRAMES_EACH : 2 * FRAMES_EACH][::-1].reshape(FRAMES_EACH, -1))
    np.testing.assert_array_equal(scores, expected)


def test_without_a_frame_rate_the_page_says_so(saved):
    path, _, frames = saved
    frames = replace(frames, rate_hz=None)
    page = build_explorer(path, frames)
    view = embedded(page, "view")
    assert view["rate_hz"] == PLAYBACK_RATE_HZ and view["rate_known"] is False
    assert "the capture rate is not recorded" in page


def page_arguments(saved):
    path, model, frames = saved
    document = json.loads(path.read_text())
    trajectories = trajectories_from_frames(model, frames.coords, frames.utterance, frames.frame)
    return document, {"triangles": [[0, 1, 2]], "trajectories": trajectories}


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d, a: d.update(format="other"), r"explorer_page: document: format: not a gnome-model file"),
        (lambda d, a: d.update(version=2), r"format version 2 is not supported"),
        (lambda d, a: d["components"][0].pop("coefficients"), r"components\[0\]\.coefficients: is missing"),
        (lambda d, a: d.update(markers=MARKERS[:-1]), r"markers: 7 markers x 3 dimensions make 21 columns, but mean has 24"),
        (lambda d, a: a.update(triangles=[[0, 1, 8]]), r"triangles must index markers 0\.\.7, got indices 0\.\.8"),
        (lambda d, a: a.update(triangles=[[0.0, 1.5, 2.0]]), r"triangles must hold integer marker indices"),
        (lambda d, a: a.update(triangles=[[0, 1]]), r"triangles must have shape \(n_triangles, 3\), got \(1, 2\)"),
        (lambda d, a: a.update(trajectories=[]), r"trajectories is empty"),
        (lambda d, a: a.update(trajectories={"a": 1}), r"trajectories must be a list of"),
        (lambda d, a: a.update(trajectories=[("x", [0], [[1.0, 2.0]])]), r"utterance 'x': scores must have shape \(n_frames >= 1, 3\), got \(1, 2\)"),
        (lambda d, a: a.update(trajectories=[("x", [0], [[1.0, np.nan, 2.0]])]), r"utterance 'x': scores hold NaN"),
        (lambda d, a: a.update(trajectories=[("x", [0, 1], [[1.0, 2.0, 3.0]])]), r"utterance 'x': frames must be 1 integer frame numbers"),
        (lambda d, a: a.update(trajectories=[("x", [0], [[1.0, 2.0, 3.0]])] * 2), r"utterance 'x' is given twice"),
        (lambda d, a: a.update(trajectories=[("x", [0])]), r"trajectories\[0\] must be a tuple \(utterance, frames, scores\)"),
        (lambda d, a: a.update(rate_hz=0), r"rate_hz must be a positive number of frames per second, got 0"),
        (lambda d, a: a.update(rate_hz="fast"), r"rate_hz must be a number of frames per second, got 'fast'"),
    ],
)
def test_bad_input_is_refused_with_a_message_naming_it(saved, change, message):
    document, arguments = page_arguments(saved)
    change(document, arguments)
    with pytest.raises(ValueError, match=message):
        explorer_page(document, **arguments)


def test_build_explorer_refuses_frames_of_other_markers_and_broken_files(saved, tmp_path):
    path, model, frames = saved
    frames = replace(frames, markers=np.array(MARKERS[::-1]))
    with pytest.raises(ValueError, match=r"model.json: the model's markers \['FHL'.*are not those of the frames \(\['CHN'"):
        build_explorer(path, frames)
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    with pytest.raises(ValueError, match=r"broken.json: not valid JSON"):
        build_explorer(broken, make_frames())
    with pytest.raises(ValueError, match=r"max_frames must be a positive integer, got 0"):
        trajectories_from_frames(model, frames.coords, frames.utterance, frames.frame, max_frames=0)
    with pytest.raises(ValueError, match=r"utterance and frame must have shape \(120,\), got \(3,\)"):
        trajectories_from_frames(model, frames.coords, UTTERANCES, frames.frame)
