"""Tests of gnome.designer: what the guide designer page embeds, its size limit, and every input it refuses.

The page's fitting runs in a browser: tests/browser/test_designer.py checks its numbers there.
"""

from __future__ import annotations

import base64
import html
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from gnome.designer import DEFAULT_GUIDE_SET_NAME, MAX_VALUES, build_designer, designer_page
from gnome.frames import Frames
from samples import FACE, FACE_MARKERS as MARKERS

GUIDE_SETS = {
    "lips-first": [
        {"name": "lips", "markers": ["ULC", "LLC"], "axes": "z"},
        {"name": "jaw", "markers": ["CHN"]},
    ],
    "needs-a-dropped-marker": [
        {"name": "jaw", "markers": ["CHN"]},
        {"name": "tongue", "markers": ["SUB1"]},
    ],
}


def make_coords(n_frames=60, n_dims=3, seed=0):
    """Frames of the sample face moved by two smooth articulators, plus noise (mm)."""
    rng = np.random.default_rng(seed)
    time = np.arange(n_frames) / 20.0
    neutral = FACE if n_dims == 3 else FACE[:, 1:]
    loadings = rng.normal(size=(2, *neutral.shape))
    return (
        neutral
        + np.sin(time)[:, None, None] * 4.0 * loadings[0]
        + np.cos(1.7 * time)[:, None, None] * 2.0 * loadings[1]
        + rng.normal(scale=0.05, size=(n_frames, *neutral.shape))
    )


def page_of(coords=None, markers=MARKERS, **options):
    coords = make_coords() if coords is None else coords
    options.setdefault("triangles", [[0, 1, 2], [3, 4, 5]])
    return designer_page(coords, markers, **options)


def embedded(page, element_id):
    match = re.search(rf'<script type="application/json" id="{element_id}">(.*?)</script>', page, re.S)
    assert match, element_id
    return json.loads(match.group(1))


def test_the_page_embeds_every_value_of_the_frames_exactly():
    coords = make_coords()
    page = page_of(coords)
    data = base64.b64decode(embedded(page, "gnome-designer-data"))
    np.testing.assert_array_equal(np.frombuffer(data, dtype="<f8").reshape(coords.shape), coords)
    view = embedded(page, "gnome-designer-view")
    assert view["markers"] == MARKERS and view["n_frames"] == 60 and view["n_dims"] == 3
    assert view["axis_letters"] == "xyz" and view["degree"] == 3 and view["limited"] is False
    assert view["triangles"] == [[0, 1, 2], [3, 4, 5]]
    assert [panel["id"] for panel in view["panels"]] == ["frontal", "profile"]
    assert view["guide_set_name"] == DEFAULT_GUIDE_SET_NAME
    # The drawn area holds every frame.
    bounds = np.array(view["bounds"])
    assert np.all(bounds[:, 0] < coords.min(axis=(0, 1))) and np.all(bounds[:, 1] > coords.max(axis=(0, 1)))
    assert page == page_of(coords)  # the same arguments give the same text


def test_the_config_guide_sets_are_offered_and_those_the_data_cannot_replay_say_why():
    view = embedded(page_of(guide_sets=GUIDE_SETS), "gnome-designer-view")
    lips, dropped = view["guide_sets"]
    assert lips == {
        "name": "lips-first",
        "components": [
            {"name": "lips", "markers": ["ULC", "LLC"], "axes": "z"},
            {"name": "jaw", "markers": ["CHN"], "axes": "xyz"},
        ],
        "problem": None,
    }
    assert dropped["name"] == "needs-a-dropped-marker"
    assert "marker 'SUB1' is not in the data" in dropped["problem"]
    assert "component 'tongue'" in dropped["problem"]


def test_two_dimensional_data_are_drawn_midsagittal_with_axes_y_and_z():
    coords = make_coords(n_dims=2)
    view = embedded(page_of(coords, guide_sets={"s": [{"name": "jaw", "markers": ["CHN"], "axes": "x"}]}), "gnome-designer-view")
    assert view["n_dims"] == 2 and view["axis_letters"] == "yz"
    assert [panel["id"] for panel in view["panels"]] == ["midsagittal"]
    assert view["panels"][0]["labels"] == ["anterior (mm)", "vertical (mm)"]
    assert "axis 'x' (lateral) is not in 2-D data" in view["guide_sets"][0]["problem"]


HOSTILE = ["</script><script>window.__pwned=1</script>", "<!--", "a&amp;b", "\u2028x", '"quoted"', "ULC", "LLC", "CHN"]


def test_hostile_names_reach_the_page_only_inside_json_escapes():
    guide_sets = {"s": [{"name": "<img src=x onerror=window.__pwned=2>", "markers": [HOSTILE[0], "CHN"]}]}
    page = page_of(markers=HOSTILE, guide_sets=guide_sets, title="<b>title</b>")
    for name in (HOSTILE[0], "<img src=x onerror", "<b>title</b>", "\u2028"):
        assert name not in page
    assert page.lower().count("</script") == 3  # the page's own three script elements
    assert "<!--" not in page
    assert "&lt;b&gt;title&lt;/b&gt;" in page
    view = embedded(page, "gnome-designer-view")
    assert view["markers"] == HOSTILE
    assert view["guide_sets"][0]["components"][0]["markers"] == [HOSTILE[0], "CHN"]


def test_above_the_size_limit_the_page_holds_no_data_and_shows_the_python_api(tmp_path):
    coords = make_coords(n_frames=60)
    page = page_of(coords, guide_sets=GUIDE_SETS, max_values=60 * 24 - 1)
    assert embedded(page, "gnome-designer-data") is None
    assert embedded(page, "gnome-designer-view")["limited"] is True
    text = html.unescape(re.sub(r"<[^>]+>", "", page.split('<section id="limit">')[1].split("</section>")[0]))
    assert "60 frames x 24 coordinates = 1440 values (the page's limit: 1439)" in text
    assert "gnome.Model with guides=" in text
    # The code it shows runs: fitted on the frames file of the session, with its first usable guide set.
    code = text.split("gnome.Model with guides=")[1].split("(docs/designer.md).")[1].strip()
    folder = tmp_path / "results" / "aligned"
    folder.mkdir(parents=True)
    Frames(coords=coords, markers=MARKERS, utterance=["u"] * len(coords), frame=np.arange(len(coords))).save(
        folder / "frames.npz"
    )
    (tmp_path / "design.py").write_text(code)
    done = subprocess.run(
        [sys.executable, "design.py"], cwd=tmp_path, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ""}
    )
    assert done.returncode == 0, done.stderr
    assert "guide_columns(markers, ['ULC', 'LLC'], 'z', n_dims=n_dims)" in code
    assert "component_names=['lips', 'jaw']" in code
    shares = [float(v) for v in done.stdout.strip().strip("[]").split()]
    assert len(shares) == 2 and 0 < shares[0] < shares[1] <= 1


def test_too_many_coordinates_is_a_limit_of_its_own():
    page = page_of(max_coordinates=23)
    assert embedded(page, "gnome-designer-data") is None
    assert "24 coordinates (the page&#x27;s limit: 23)" in page
    assert "values (the page" not in page  # 60 x 24 values are within MAX_VALUES
    assert 60 * 24 <= MAX_VALUES


def test_the_python_code_names_markers_as_python_strings_html_escaped():
    page = page_of(markers=HOSTILE, max_values=10)
    code = html.unescape(page.split("<pre><code>")[1].split("</code></pre>")[0])
    # Without a guide set, the first three markers, each a Python string literal.
    assert f"guide_columns(markers, {HOSTILE[:3]!r}, n_dims=n_dims)" in code
    compile(code, "design.py", "exec")
    assert HOSTILE[0] not in page


def test_build_designer_draws_the_mesh_of_the_mean_face_or_the_one_named():
    coords = make_coords()
    frames = Frames(coords=coords, markers=MARKERS, utterance=["u"] * len(coords), frame=np.arange(len(coords)))
    named = build_designer(frames, mesh=[["ULC", "LLC", "CHN"]], guide_sets=GUIDE_SETS)
    assert embedded(named, "gnome-designer-view")["triangles"] == [[3, 4, 7]]
    computed = embedded(build_designer(frames), "gnome-designer-view")["triangles"]
    assert len(computed) >= 6 and all(len(set(t)) == 3 for t in computed)
    with pytest.raises(ValueError, match=r"marker 'NOPE' is not one of the model's markers"):
        build_designer(frames, mesh=[["ULC", "LLC", "NOPE"]])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"coords": np.zeros((10, 8))}, r"coords must have shape \(n_frames, n_markers, 3\) or \(n_frames, n_markers, 2\), got \(10, 8\)"),
        ({"coords": make_coords()[:, :, :1]}, r"got \(60, 8, 1\)"),
        ({"coords": make_coords().astype(complex)}, r"coords must be real numbers, got dtype complex128"),
        ({"markers": MARKERS[:-1]}, r"7 marker names for 8 markers of data"),
        ({"markers": "FHL"}, r"markers must be a list of marker names"),
        ({"markers": ["A", "B", "A", "D", "E", "F", "G", "H"]}, r"marker names repeat: \['A'\]"),
        ({"coords": make_coords()[:1]}, r"coords has 1 frames; a design needs at least 2"),
        ({"coords": np.where(np.arange(60)[:, None, None] == 7, np.nan, make_coords())}, r"NaN or infinite values \(first in frame 7\)"),
        ({"coords": np.repeat(FACE[None], 5, axis=0)}, r"coords has no variance: every frame is the same"),
        ({"degree": 6}, r"degree must be an integer from 1 to 5, got 6"),
        ({"degree": True}, r"degree must be an integer from 1 to 5, got True"),
        ({"max_values": 0}, r"max_values must be a positive integer, got 0"),
        ({"max_coordinates": 2.5}, r"max_coordinates must be a positive integer, got 2.5"),
        ({"triangles": [[0, 1, 8]]}, r"designer_page: triangles must index markers 0..7"),
        ({"guide_sets": ["paper"]}, r"guide_sets must map guide set names to lists of components"),
        ({"guide_sets": {"paper": []}}, r"guide set 'paper': must be a non-empty list of components"),
        ({"guide_sets": {"paper": [{"markers": ["CHN"]}]}}, r"guide set 'paper', component 1: must have a name and markers"),
        ({"guide_sets": {"paper": [{"name": "jaw", "markers": "CHN"}]}}, r"component 'jaw': markers must be a list of names"),
        ({"guide_sets": {"paper": [{"name": "jaw", "markers": ["CHN"], "axes": 3}]}}, r"component 'jaw': axes must be letters"),
    ],
)
def test_bad_input_is_refused_naming_what_was_expected(change, message):
    arguments = {"coords": make_coords(), "markers": MARKERS, "triangles": [], **change}
    with pytest.raises(ValueError, match=message):
        designer_page(arguments.pop("coords"), arguments.pop("markers"), **arguments)


@pytest.mark.parametrize("name", ["designer_engine.js", "designer.js"])
def test_the_scripts_cannot_end_their_element(name):
    from importlib import resources

    script = resources.files("gnome").joinpath(name).read_text(encoding="utf-8")
    assert "</script" not in script.lower() and "<!--" not in script
    assert script in page_of()  # inlined whole
