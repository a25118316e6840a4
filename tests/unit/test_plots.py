"""Tests of gnome.figures and gnome.mesh: every figure is checked through the numbers it draws."""

from __future__ import annotations

import gc
import json
import re
import subprocess
import sys
import textwrap
import weakref

import matplotlib.artist
import matplotlib.colors
import matplotlib.text
import numpy as np
import pandas as pd
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from gnome import Model
from gnome.figures.extremes import plot_extremes, row_title
from gnome.figures.layout import plot_marker_layout
from gnome.figures.marker_error import plot_marker_error, plot_marker_error_map
from gnome.figures.quality import plot_alignment_residual, plot_availability
from gnome.figures.style import MODEL_COLORS, MODEL_LABELS, MODEL_ORDER, model_colors, ordered_models, save_figure
from gnome.figures.sweep import plot_sweep
from gnome.figures.variance import (
    PAPER_LABEL,
    plot_component_variance,
    plot_cumulative_variance,
    plot_relative_variance,
    significant,
)
from gnome.mesh import face_mesh, mesh_edges, profile_mesh
from gnome.specs import extreme_positions
from samples import FACE, FACE_MARKERS as MARKERS

# Coordinates are compared after a float round trip through matplotlib (float64 throughout).
ATOL = 1e-9


# --------------------------------------------------------------------------------------------
# Fixtures: small, made-up but plausible inputs
# --------------------------------------------------------------------------------------------

REFERENCE = ["FHL", "FHR"]

#: Midsagittal EMA coils (MOCHA-TIMIT-like): incisors, lips, tongue tip/body/dorsum, velum; (n, 2) in mm.
EMA_MARKERS = ["UI", "LI", "UL", "LL", "TT", "TB", "TD", "V"]
EMA_POSITIONS = np.array(
    [[0.0, 0.0], [-2.0, -9.0], [10.0, 10.0], [9.0, -14.0], [-10.0, -4.0], [-26.0, 3.0], [-42.0, 1.0], [-52.0, 14.0]]
)


def metrics_table(models=MODEL_ORDER, n_components=6) -> pd.DataFrame:
    """Metrics of nested models with known numbers, rows shuffled so order must be restored."""
    rows = []
    for number, model in enumerate(models):
        remaining, cumulative = 1.0, 0.0
        for component in range(1, n_components + 1):
            relative = 0.6 - 0.05 * component - 0.02 * number
            variance = remaining * relative
            cumulative += variance
            remaining -= variance
            rows.append(
                dict(
                    model=model,
                    components=component,
                    variance_explained=cumulative,
                    component_variance=variance,
                    relative_variance=relative,
                    mean_marker_error_mm=3.0 * np.sqrt(1 - cumulative) + 0.1 * number,
                )
            )
    table = pd.DataFrame(rows)
    return table.iloc[np.random.default_rng(1).permutation(len(table))].reset_index(drop=True)


def lines_by_label(axes) -> dict:
    return {line.get_label(): line for line in axes.get_lines() if not line.get_label().startswith("_")}


def bars_by_label(axes) -> dict:
    return {container.get_label(): container for container in axes.containers}


# --------------------------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------------------------


def test_model_order_labels_and_colours_are_fixed():
    assert MODEL_ORDER == ("plain-linear", "guided-linear", "plain-cubic", "guided-cubic")
    assert set(MODEL_LABELS) == set(MODEL_ORDER)
    assert MODEL_LABELS["plain-linear"] == "PCA"
    assert MODEL_LABELS["guided-cubic"] == "gnoME"
    assert len(set(MODEL_COLORS.values())) == len(MODEL_ORDER)


def test_unknown_models_follow_in_sorted_order_with_further_colours():
    models = ["zeta", "guided-cubic", "alpha", "plain-linear"]
    assert ordered_models(models) == ["plain-linear", "guided-cubic", "alpha", "zeta"]
    colours = model_colors(models)
    assert colours["plain-linear"] == MODEL_COLORS["plain-linear"]
    assert colours["guided-cubic"] == MODEL_COLORS["guided-cubic"]
    assert len(set(colours.values())) == 4
    assert not {colours["alpha"], colours["zeta"]} & set(MODEL_COLORS.values())


# --------------------------------------------------------------------------------------------
# Saving
# --------------------------------------------------------------------------------------------

_SAVE_SCRIPT = textwrap.dedent(
    """
    import json, sys
    import numpy as np, pandas as pd
    from gnome.figures.layout import plot_marker_layout
    from gnome.figures.quality import plot_availability
    from gnome.figures.style import save_figure
    positions = np.array({positions})
    markers = {markers}
    figure = plot_marker_layout(positions, markers, {reference})
    save_figure(figure, sys.argv[1] + ".png", sys.argv[1] + ".svg")
    availability = pd.DataFrame([[1.0, 0.5], [0.25, 0.0]], index=["u1", "u2"], columns=["A", "B"])
    figure = plot_availability(availability, ["A"], ["u1"])
    save_figure(figure, sys.argv[1] + "-image.png", sys.argv[1] + "-image.svg")
    print(json.dumps({{
        "snakemake": any(name.split(".")[0] == "snakemake" for name in sys.modules),
        "pyplot": "matplotlib.pyplot" in sys.modules,
    }}))
    """
).format(positions=FACE.tolist(), markers=MARKERS, reference=REFERENCE)


def test_save_figure_gives_identical_files_across_processes(tmp_path):
    outputs = []
    for run in ("first", "second"):
        folder = tmp_path / run
        folder.mkdir()
        completed = subprocess.run(
            [sys.executable, "-c", _SAVE_SCRIPT, str(folder / "figure")],
            capture_output=True,
            text=True,
            check=True,
        )
        outputs.append(json.loads(completed.stdout.strip().splitlines()[-1]))
    assert outputs[0] == {"snakemake": False, "pyplot": False}
    for name in ("figure.svg", "figure-image.svg", "figure.png", "figure-image.png"):
        assert (tmp_path / "first" / name).read_bytes() == (tmp_path / "second" / name).read_bytes(), name
    svg = (tmp_path / "first" / "figure.svg").read_bytes()
    assert b"<dc:date>" not in svg
    assert b"Matplotlib v" not in svg
    png = (tmp_path / "first" / "figure.png").read_bytes()
    assert png.startswith(b"\x89PNG")
    assert b"Software" not in png and b"matplotlib" not in png.lower()
    # Nothing but the finished files is left behind.
    assert sorted(path.name for path in (tmp_path / "first").iterdir()) == sorted(
        ["figure.png", "figure.svg", "figure-image.png", "figure-image.svg"]
    )


def test_save_figure_names_clip_paths_by_their_order_not_by_the_last_bit_of_a_position(tmp_path):
    # The constrained layout may place an axes differently in the last bit from one process to the
    # next; matplotlib would then hash the clip rectangle to another id.
    from matplotlib.figure import Figure

    from gnome.figures.style import save_figure

    files = []
    for run, left in (("first", 0.1), ("second", np.nextafter(0.1, 1.0))):
        figure = Figure(figsize=(3, 2))
        axes = figure.add_axes((left, 0.1, 0.8, 0.8))
        axes.plot([0, 1], [0, 1])
        save_figure(figure, tmp_path / f"{run}.png", tmp_path / f"{run}.svg")
        files.append((tmp_path / f"{run}.svg").read_bytes())
    assert files[0] == files[1]
    assert b'clip-path="url(#clip1)"' in files[0] and b'<clipPath id="clip1">' in files[0]
    assert not re.search(rb'id="p[0-9a-f]{10}"', files[0])


def test_save_figure_writes_png_at_150_dpi(tmp_path):
    from PIL import Image

    figure = plot_marker_error(metrics_table())
    save_figure(figure, tmp_path / "sub" / "error.png", tmp_path / "sub" / "error.svg")
    with Image.open(tmp_path / "sub" / "error.png") as image:
        width, height = image.size
    np.testing.assert_allclose([width, height], np.array(figure.get_size_inches()) * 150, atol=1)
    assert (tmp_path / "sub" / "error.svg").read_bytes().lstrip().startswith(b"<?xml")


class _BrokenArtist(matplotlib.artist.Artist):
    def draw(self, renderer):
        raise RuntimeError("broken artist")


def test_save_figure_leaves_no_file_when_rendering_fails(tmp_path):
    figure = plot_marker_error(metrics_table())
    figure.axes[0].add_artist(_BrokenArtist())
    with pytest.raises(RuntimeError, match="broken artist"):
        save_figure(figure, tmp_path / "a.png", tmp_path / "a.svg")
    assert list(tmp_path.iterdir()) == []


def test_save_figure_refuses_a_non_figure(tmp_path):
    with pytest.raises(TypeError, match="save_figure: figure must be a matplotlib.figure.Figure, got str"):
        save_figure("not a figure", tmp_path / "a.png", tmp_path / "a.svg")
    with pytest.raises(ValueError, match="save_figure: png_path and svg_path are the same file"):
        save_figure(plot_marker_error(metrics_table()), tmp_path / "a", tmp_path / "a")
    assert list(tmp_path.iterdir()) == []


def test_figures_are_freed_once_unreferenced():
    figure = plot_cumulative_variance(metrics_table())
    reference = weakref.ref(figure)
    del figure
    gc.collect()
    assert reference() is None


# --------------------------------------------------------------------------------------------
# Marker layout and extremes
# --------------------------------------------------------------------------------------------


def test_marker_layout_draws_every_marker_and_marks_references():
    figure = plot_marker_layout(FACE, MARKERS, REFERENCE)
    frontal, profile = figure.axes[:2]
    lines = lines_by_label(frontal)
    reference = lines["head reference"]
    np.testing.assert_allclose(reference.get_xdata(), FACE[[0, 1], 0], atol=ATOL)
    np.testing.assert_allclose(reference.get_ydata(), FACE[[0, 1], 2], atol=ATOL)
    face = lines["face marker"]
    np.testing.assert_allclose(face.get_xdata(), FACE[2:, 0], atol=ATOL)
    np.testing.assert_allclose(face.get_ydata(), FACE[2:, 2], atol=ATOL)
    assert sorted(text.get_text() for text in frontal.texts) == sorted(MARKERS)
    # The profile labels the speaker's left (x > 0) and the midline only.
    assert sorted(text.get_text() for text in profile.texts) == sorted(set(MARKERS) - {"FHL", "LCR"})
    assert reference.get_color() != face.get_color() and reference.get_marker() != face.get_marker()
    legend_texts = [text.get_text() for text in figure.legends[0].get_texts()]
    assert "head reference" in legend_texts
    assert frontal.get_aspect() == 1.0 and profile.get_aspect() == 1.0
    assert frontal.get_ylim() == profile.get_ylim()
    # Labelled by anatomical direction.
    assert frontal.get_title() == "frontal, facing the speaker"
    assert profile.get_title() == "profile, from the speaker's left"
    assert (frontal.get_xlabel(), frontal.get_ylabel()) == ("lateral (mm, + speaker's left)", "vertical (mm)")
    assert (profile.get_xlabel(), profile.get_ylabel()) == ("anterior (mm)", "vertical (mm)")


def test_marker_layout_refuses_unknown_reference_and_shape_mismatch():
    with pytest.raises(ValueError, match="plot_marker_layout: reference marker.*NSB not in markers"):
        plot_marker_layout(FACE, MARKERS, ["NSB"])
    with pytest.raises(
        ValueError, match=r"plot_marker_layout: positions must have shape \(7, 2\) or \(7, 3\), got \(8, 3\)"
    ):
        plot_marker_layout(FACE, MARKERS[:-1], REFERENCE)
    with pytest.raises(
        ValueError, match=r"plot_marker_layout: positions must have shape \(7, 2\) or \(7, 3\), got \(8, 2\)"
    ):
        plot_marker_layout(EMA_POSITIONS, EMA_MARKERS[:-1], [])
    with pytest.raises(
        ValueError, match=r"plot_marker_layout: positions must have shape \(8, 2\) or \(8, 3\), got \(8, 4\)"
    ):
        plot_marker_layout(np.zeros((8, 4)), MARKERS, [])


def legend_texts(figure) -> list[str]:
    return [text.get_text() for text in figure.legends[0].get_texts()]


def test_marker_layout_of_2d_data_is_one_midsagittal_panel():
    figure = plot_marker_layout(EMA_POSITIONS, EMA_MARKERS, ["UI"])
    assert len(figure.axes) == 1
    axes = figure.axes[0]
    lines = lines_by_label(axes)
    # Anterior (column 0) across, vertical (column 1) up.
    np.testing.assert_allclose(lines["head reference"].get_xdata(), EMA_POSITIONS[[0], 0], atol=ATOL)
    np.testing.assert_allclose(lines["head reference"].get_ydata(), EMA_POSITIONS[[0], 1], atol=ATOL)
    np.testing.assert_allclose(lines["face marker"].get_xdata(), EMA_POSITIONS[1:, 0], atol=ATOL)
    np.testing.assert_allclose(lines["face marker"].get_ydata(), EMA_POSITIONS[1:, 1], atol=ATOL)
    # Nothing is on a far side in one plane: every marker is labelled, none drawn hollow.
    assert sorted(text.get_text() for text in axes.texts) == sorted(EMA_MARKERS)
    assert [line.get_label() for line in axes.get_lines() if "far side" in line.get_label()] == []
    # The mesh is face_mesh over the face markers' own 2-D positions.
    face = np.arange(1, len(EMA_MARKERS))
    edges = face[mesh_edges(face_mesh(EMA_POSITIONS[face]))]
    mesh = next(collection for collection in axes.collections if collection.get_label() == "_mesh")
    np.testing.assert_allclose(np.array(mesh.get_segments()), EMA_POSITIONS[edges], atol=ATOL)
    assert axes.get_title() == "midsagittal"
    assert axes.get_xlabel() == "anterior (mm)"
    assert axes.get_ylabel() == "vertical (mm)"
    assert axes.get_aspect() == 1.0
    assert legend_texts(figure) == ["face marker", "head reference"]
    assert figure.get_suptitle() == "Marker layout: 8 markers, mean positions"
    # A midsagittal plane is wide: the figure stays within a page.
    assert figure.get_size_inches()[0] <= 9.0


@pytest.mark.parametrize("positions", [FACE, EMA_POSITIONS], ids=["3-D", "2-D"])
def test_marker_layout_without_reference_markers(positions):
    figure = plot_marker_layout(positions, MARKERS, [])
    for axes in figure.axes:
        face = lines_by_label(axes)["face marker"]
        far = [line for line in axes.get_lines() if line.get_label() == "_face marker (far side)"]
        drawn = np.concatenate([face.get_xdata()] + [line.get_xdata() for line in far])
        assert len(drawn) == len(MARKERS)
        assert len(lines_by_label(axes)["head reference"].get_xdata()) == 0
    # No legend entry for head references that are not there.
    assert "head reference" not in legend_texts(figure)
    assert "face marker" in legend_texts(figure)


def extremes_input():
    neutral = FACE.copy()
    jaw = np.zeros_like(neutral)
    jaw[[4, 7], 2] = -10.0
    lips = np.zeros_like(neutral)
    lips[[3, 4], 1] = 5.0
    extremes = [("jaw", neutral - jaw, neutral + jaw), ("lip protrusion", neutral - lips, neutral + 2 * lips)]
    triangles = face_mesh(neutral[:, [0, 2]])
    return neutral, extremes, triangles


def collections_by_label(axes) -> dict:
    return {collection.get_label(): collection for collection in axes.collections}


def origin_note(figure) -> str:
    """The legend's title, which says where the origin is, with its line breaks as spaces."""
    return " ".join(figure.legends[0].get_title().get_text().split())


def marker_lines(axes) -> dict:
    return {line.get_label(): line for line in axes.get_lines()}


def test_extremes_draw_head_centred_positions_with_the_neutral_face_on_top():
    neutral, extremes, triangles = extremes_input()
    figure = plot_extremes(neutral, extremes, triangles, title="test model", markers=MARKERS,
                           reference_markers=REFERENCE)
    assert len(figure.axes) == 2 * len(extremes)
    # The origin is the centroid of the head reference markers FHL and FHR: (0, 80, 90).
    origin = neutral[[0, 1]].mean(axis=0)
    np.testing.assert_allclose(origin, [0.0, 80.0, 90.0])
    near = np.array([name != "LCR" and name != "FHL" for name in MARKERS])  # the speaker's left and the midline
    views = [((0, 2), mesh_edges(triangles), np.ones(len(MARKERS), dtype=bool)),
             ((1, 2), mesh_edges(profile_mesh(neutral)), near)]
    for row, (name, low, high) in enumerate(extremes):
        for column, (view, edges, shown) in enumerate(views):
            axes = figure.axes[2 * row + column]
            collections = collections_by_label(axes)
            lines = marker_lines(axes)
            for label, points in (("minimum score", low), ("maximum score", high), ("neutral", neutral)):
                centred = points - origin
                np.testing.assert_allclose(np.array(collections[label].get_segments()),
                                           centred[edges][:, :, list(view)], atol=ATOL)
                np.testing.assert_allclose(lines[f"_{label} markers"].get_xdata(), centred[shown, view[0]], atol=ATOL)
                np.testing.assert_allclose(lines[f"_{label} markers"].get_ydata(), centred[shown, view[1]], atol=ATOL)
            # The neutral face is drawn over both extremes, thinner, so it shows where they cover it.
            assert collections["neutral"].get_zorder() > collections["maximum score"].get_zorder()
            assert collections["neutral"].get_zorder() > collections["minimum score"].get_zorder()
            assert lines["_neutral markers"].get_zorder() > lines["_maximum score markers"].get_zorder()
            assert collections["neutral"].get_linewidth()[0] < collections["minimum score"].get_linewidth()[0]
            assert len(axes.texts) == 0  # no marker names unless asked
    # One row per component, titled with its number and name; frontal and profile side by side.
    assert [subfigure.get_suptitle() for subfigure in figure.subfigs] == [
        "component 1: jaw", "component 2: lip protrusion"]
    assert [subfigure.axes for subfigure in figure.subfigs] == [figure.axes[0:2], figure.axes[2:4]]
    assert [axes.get_title() for axes in figure.axes[:2]] == ["frontal", "profile, speaker's left"]
    assert [(axes.get_xlabel(), axes.get_ylabel()) for axes in figure.axes[:2]] == [
        ("lateral (mm, + speaker's left)", "vertical (mm)"), ("anterior (mm)", "vertical (mm)")]
    # The same limits down each column, so movements compare between rows; they hold every point.
    for column, view in enumerate([(0, 2), (1, 2)]):
        limits = {(figure.axes[2 * row + column].get_xlim(), figure.axes[2 * row + column].get_ylim())
                  for row in range(len(extremes))}
        assert len(limits) == 1
        (x_limits, y_limits), = limits
        everything = np.concatenate([neutral] + [p for _, low, high in extremes for p in (low, high)]) - origin
        assert x_limits[0] < everything[:, view[0]].min() and everything[:, view[0]].max() < x_limits[1]
        assert y_limits[0] < everything[:, view[1]].min() and everything[:, view[1]].max() < y_limits[1]
    assert legend_texts(figure) == ["minimum score", "maximum score", "neutral (every score zero)"]
    assert origin_note(figure) == "mm from the origin: centroid of the head reference markers FHL, FHR"
    assert figure.get_suptitle() == "test model"


def test_extremes_are_the_model_decoded_at_its_extreme_scores_minus_the_origin():
    rng = np.random.default_rng(5)
    moves = rng.normal(size=(2, *FACE.shape))
    moves[:, [0, 1]] = 0.0  # the head reference markers are still after alignment
    weights = rng.normal(size=(300, 2)) * [3.0, 1.0]
    coords = FACE + np.einsum("fk,kmd->fmd", weights, moves) + rng.normal(scale=0.01, size=(300, *FACE.shape))
    model = Model(2, degree=3).fit(coords.reshape(300, -1))
    neutral, extremes = extreme_positions(model, len(MARKERS), components=2)
    figure = plot_extremes(neutral, extremes, face_mesh(neutral[:, [0, 2]]), title="t", markers=MARKERS,
                           reference_markers=REFERENCE)
    zero = model.inverse_transform(np.zeros((1, 2)))[0].reshape(FACE.shape)
    origin = zero[[0, 1]].mean(axis=0)
    for k in range(2):
        scores = np.zeros((2, 2))
        scores[:, k] = [model.score_min_[k], model.score_max_[k]]
        low, high = (face.reshape(FACE.shape) - origin for face in model.inverse_transform(scores))
        lines = marker_lines(figure.axes[2 * k])
        for label, points in (("_minimum score markers", low), ("_maximum score markers", high),
                              ("_neutral markers", zero - origin)):
            np.testing.assert_allclose(lines[label].get_xdata(), points[:, 0], atol=1e-9)
            np.testing.assert_allclose(lines[label].get_ydata(), points[:, 2], atol=1e-9)
    # Plain component names give plain row titles.
    assert [subfigure.get_suptitle() for subfigure in figure.subfigs] == ["component 1", "component 2"]


@pytest.mark.parametrize("alignment_method, references, reason", [
    ("kabsch", [], "no head reference markers"),
    ("none", REFERENCE, "alignment.method none: head-corrected data"),
])
def test_extremes_without_head_reference_are_centred_on_the_neutral_face(alignment_method, references, reason):
    neutral, extremes, triangles = extremes_input()
    figure = plot_extremes(neutral, extremes, triangles, title="t", markers=MARKERS, reference_markers=references,
                           alignment_method=alignment_method)
    centred = neutral - neutral.mean(axis=0)
    lines = marker_lines(figure.axes[0])
    np.testing.assert_allclose(lines["_neutral markers"].get_xdata(), centred[:, 0], atol=ATOL)
    np.testing.assert_allclose(lines["_neutral markers"].get_ydata(), centred[:, 2], atol=ATOL)
    assert origin_note(figure) == (
        f"mm from the origin: centroid of all markers of the neutral face ({reason})")


def test_extremes_name_the_markers_only_when_asked():
    neutral, extremes, triangles = extremes_input()
    figure = plot_extremes(neutral, extremes, triangles, title="t", markers=MARKERS, reference_markers=REFERENCE,
                           labels=True)
    origin = neutral[[0, 1]].mean(axis=0)
    for row in range(len(extremes)):
        frontal, profile = figure.axes[2 * row: 2 * row + 2]
        assert [text.get_text() for text in frontal.texts] == MARKERS
        # The profile names what it shows: the speaker's left and the midline.
        assert [text.get_text() for text in profile.texts] == [m for m in MARKERS if m not in ("FHL", "LCR")]
        for text in frontal.texts:
            np.testing.assert_allclose(text.xy, (neutral - origin)[MARKERS.index(text.get_text())][[0, 2]], atol=ATOL)
            assert text.get_zorder() > collections_by_label(frontal)["neutral"].get_zorder()


def test_extremes_refuse_bad_input_naming_what_is_wrong():
    neutral, extremes, triangles = extremes_input()
    with pytest.raises(ValueError, match=r"alignment\.reference_markers: marker 'NSB' is not one of the model's "
                                         r"markers \(markers are: FHL, FHR, NOS"):
        plot_extremes(neutral, extremes, triangles, title="t", markers=MARKERS, reference_markers=["FHL", "NSB"])
    with pytest.raises(ValueError, match=r"alignment\.reference_markers name markers, so the marker names are needed"):
        plot_extremes(neutral, extremes, triangles, title="t", reference_markers=REFERENCE)
    with pytest.raises(ValueError, match=r"plot_extremes: labels=True needs the marker names \(pass markers=\)"):
        plot_extremes(neutral, extremes, triangles, title="t", labels=True)
    with pytest.raises(ValueError, match="plot_extremes: markers must name the 8 markers of neutral, got 7 names"):
        plot_extremes(neutral, extremes, triangles, title="t", markers=MARKERS[:-1])
    extremes[1] = ("lip protrusion", extremes[1][1], extremes[1][2][:-1])
    with pytest.raises(ValueError, match=r"plot_extremes: extremes\[1\] \('lip protrusion'\) high must have shape \(8, 3\), got \(7, 3\)"):
        plot_extremes(neutral, extremes, triangles, title="t")
    with pytest.raises(ValueError, match=r"plot_extremes: triangles must index markers 0\.\.7"):
        plot_extremes(neutral, extremes[:1], np.array([[0, 1, 8]]), title="t")
    with pytest.raises(ValueError, match="plot_extremes: extremes is empty"):
        plot_extremes(neutral, [], triangles, title="t")
    shape = r"\(n_markers, 2\) or \(n_markers, 3\), got \(8, 4\)"
    with pytest.raises(ValueError, match=rf"plot_extremes: neutral must have shape {shape}"):
        plot_extremes(np.zeros((8, 4)), extremes, triangles, title="t")


@pytest.mark.parametrize("number, name, title", [
    (1, "jaw open/close", "component 1: jaw open/close"),
    (3, "c3", "component 3"),
    (4, "component 4", "component 4"),
    (2, "c3", "component 2: c3"),
])
def test_row_titles_number_each_component_and_name_guided_ones(number, name, title):
    assert row_title(number, name) == title


@pytest.mark.parametrize("alignment, origin", [
    ({"method": "kabsch", "reference_markers": ["<img src=x onerror=alert(1)>", "*RT* MP", "`x <javascript:y>`_", "a\\b"]},
     "the centroid of the head reference markers (<img src=x onerror=alert(1)>, *RT* MP, `x <javascript:y>`_, a\\b) in the neutral face."),
    ({"method": "none", "reference_markers": ["RTMP"]}, "the centroid of all markers of the neutral face"),
    ({"method": "kabsch", "reference_markers": []}, "the centroid of all markers of the neutral face"),
])
def test_the_figure_3_caption_names_the_origin_as_text(alignment, origin):
    """The caption rendered as Snakemake renders it: Jinja, then docutils to HTML."""
    from html.parser import HTMLParser
    from pathlib import Path

    from docutils.core import publish_parts
    from jinja2 import Environment

    template = (Path(__file__).resolve().parents[2] / "workflow/report/fig3_extremes.rst").read_text()
    config = {"alignment": alignment, "figures": {"extreme_components": 5}}
    text = Environment(trim_blocks=True, lstrip_blocks=True).from_string(template).render(
        snakemake=type("Snakemake", (), {"config": config}))
    tags, words = [], []
    parser = HTMLParser()
    parser.handle_starttag = lambda tag, attrs: tags.append(tag)
    parser.handle_data = words.append
    parser.feed(publish_parts(text, writer="html")["body"])
    assert tags == ["p"]
    assert origin in " ".join("".join(words).split())


def extremes_input_2d():
    neutral = EMA_POSITIONS.copy()
    jaw = np.zeros_like(neutral)
    jaw[[1, 3, 4], 1] = [-6.0, -7.0, -4.0]
    tongue = np.zeros_like(neutral)
    tongue[[4, 5, 6], 1] = [5.0, 7.0, 3.0]
    tongue[[4, 5, 6], 0] = [3.0, 2.0, 1.0]
    lips = np.zeros_like(neutral)
    lips[[2, 3], 0] = 4.0
    extremes = [("jaw", neutral - jaw, neutral + jaw), ("tongue front", neutral - tongue, neutral + 2 * tongue),
                ("lip protrusion", neutral - lips, neutral + lips)]
    return neutral, extremes, face_mesh(neutral)


def test_extremes_of_2d_data_draw_one_midsagittal_panel_per_row():
    neutral, extremes, triangles = extremes_input_2d()
    figure = plot_extremes(neutral, extremes, triangles, title="EMA model", markers=EMA_MARKERS)
    assert len(figure.axes) == len(extremes)
    edges = mesh_edges(triangles)
    origin = neutral.mean(axis=0)  # head-corrected EMA without reference markers: the neutral face's centroid
    for row, (name, low, high) in enumerate(extremes):
        axes = figure.axes[row]
        collections = collections_by_label(axes)
        for label, points in (("minimum score", low), ("maximum score", high), ("neutral", neutral)):
            np.testing.assert_allclose(np.array(collections[label].get_segments()), (points - origin)[edges],
                                       atol=ATOL)
        lines = marker_lines(axes)
        for label, points in (("_minimum score markers", low), ("_maximum score markers", high)):
            np.testing.assert_allclose(lines[label].get_xdata(), points[:, 0] - origin[0], atol=ATOL)
            np.testing.assert_allclose(lines[label].get_ydata(), points[:, 1] - origin[1], atol=ATOL)
        assert figure.subfigs[row].get_suptitle() == f"component {row + 1}: {name}"
        assert axes.get_title() == "midsagittal"
        assert (axes.get_xlabel(), axes.get_ylabel()) == ("anterior (mm)", "vertical (mm)")
        assert axes.get_aspect() == 1.0
    # The same limits in every row, so movements compare between rows.
    assert len({(axes.get_xlim(), axes.get_ylim()) for axes in figure.axes}) == 1
    assert legend_texts(figure) == ["minimum score", "maximum score", "neutral (every score zero)"]
    assert "no head reference markers" in origin_note(figure)
    assert figure.get_suptitle() == "EMA model"
    labelled = plot_extremes(neutral, extremes, triangles, title="EMA model", markers=EMA_MARKERS, labels=True)
    assert all([text.get_text() for text in axes.texts] == EMA_MARKERS for axes in labelled.axes)


def test_extremes_of_2d_data_refuse_3d_extremes():
    neutral, extremes, triangles = extremes_input_2d()
    extremes[0] = ("jaw", extremes[0][1], np.zeros((8, 3)))
    message = r"plot_extremes: extremes\[0\] \('jaw'\) high must have shape \(8, 2\), got \(8, 3\)"
    with pytest.raises(ValueError, match=message):
        plot_extremes(neutral, extremes, triangles, title="t")


# --------------------------------------------------------------------------------------------
# Model comparison
# --------------------------------------------------------------------------------------------


def expected(metrics: pd.DataFrame, model: str, column: str) -> np.ndarray:
    return metrics[metrics["model"] == model].sort_values("components")[column].to_numpy()


def test_cumulative_variance_lines_are_percent_in_component_order():
    metrics = metrics_table()
    figure = plot_cumulative_variance(metrics)
    axes = figure.axes[0]
    lines = lines_by_label(axes)
    assert list(lines) == [MODEL_LABELS[model] for model in MODEL_ORDER]
    for model in MODEL_ORDER:
        line = lines[MODEL_LABELS[model]]
        np.testing.assert_array_equal(line.get_xdata(), np.arange(1, 7))
        np.testing.assert_allclose(line.get_ydata(), 100 * expected(metrics, model, "variance_explained"), atol=ATOL)
        assert matplotlib.colors.same_color(line.get_color(), MODEL_COLORS[model])
    assert "%" in axes.get_ylabel() and "components" in axes.get_xlabel()


def test_extra_models_are_drawn_last_with_their_own_colour():
    metrics = metrics_table(models=("guided-cubic", "zz-other", "plain-linear"))
    lines = lines_by_label(plot_cumulative_variance(metrics).axes[0])
    assert list(lines) == ["PCA", "gnoME", "zz-other"]
    assert not matplotlib.colors.same_color(lines["zz-other"].get_color(), lines["PCA"].get_color())


def test_marker_error_lines_equal_the_input():
    metrics = metrics_table()
    axes = plot_marker_error(metrics).axes[0]
    lines = lines_by_label(axes)
    for model in MODEL_ORDER:
        np.testing.assert_allclose(
            lines[MODEL_LABELS[model]].get_ydata(), expected(metrics, model, "mean_marker_error_mm"), atol=ATOL
        )
    assert "(mm)" in axes.get_ylabel()


def test_marker_error_noise_floor_is_a_dashed_line_at_the_value():
    metrics = metrics_table()
    axes = plot_marker_error(metrics, noise_floor_mm=0.8).axes[0]
    lines = lines_by_label(axes)
    floor = lines["noise floor (0.80 mm)"]
    np.testing.assert_allclose(floor.get_ydata(), [0.8, 0.8], atol=ATOL)
    assert floor.get_linestyle() == "--"
    assert "noise floor (0.80 mm)" in [text.get_text() for text in axes.get_legend().get_texts()]
    # The model lines are those of the figure without a noise floor.
    for model in MODEL_ORDER:
        np.testing.assert_allclose(
            lines[MODEL_LABELS[model]].get_ydata(), expected(metrics, model, "mean_marker_error_mm"), atol=ATOL
        )


def test_marker_error_without_noise_floor_is_unchanged(tmp_path):
    axes = plot_marker_error(metrics_table()).axes[0]
    assert [line for line in axes.get_lines() if line.get_linestyle() == "--"] == []
    save_figure(plot_marker_error(metrics_table()), tmp_path / "a.png", tmp_path / "a.svg")
    save_figure(plot_marker_error(metrics_table(), noise_floor_mm=None), tmp_path / "b.png",
                      tmp_path / "b.svg")
    assert (tmp_path / "a.svg").read_bytes() == (tmp_path / "b.svg").read_bytes()


@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf"), "thin"])
def test_marker_error_refuses_a_bad_noise_floor(value):
    with pytest.raises(ValueError, match="plot_marker_error: noise_floor_mm must be a finite number >= 0"):
        plot_marker_error(metrics_table(), noise_floor_mm=value)


#: Mean error per marker (mm) of one model, in the order of MARKERS.
MARKER_ERRORS = np.array([0.3, 0.35, 0.6, 1.1, 1.8, 1.4, 1.3, 2.6])


def error_scatter(axes):
    return next(collection for collection in axes.collections if collection.get_label() == "marker error")


def test_marker_error_map_draws_each_marker_at_its_position_coloured_and_sized_by_its_error():
    figure = plot_marker_error_map(FACE, MARKER_ERRORS, MARKERS, title="gnoME, 6 components")
    frontal, profile, colorbar = figure.axes
    for axes, view in ((frontal, [0, 2]), (profile, [1, 2])):
        scatter = error_scatter(axes)
        np.testing.assert_allclose(scatter.get_offsets(), FACE[:, view], atol=ATOL)
        np.testing.assert_allclose(scatter.get_array(), MARKER_ERRORS, atol=ATOL)
        # Larger error, larger circle; the same colour scale from 0 mm in both panels.
        sizes = scatter.get_sizes()
        assert np.all(np.diff(sizes[np.argsort(MARKER_ERRORS)]) > 0)
        assert scatter.norm.vmin == 0.0 and scatter.norm.vmax == pytest.approx(MARKER_ERRORS.max())
        assert axes.get_aspect() == 1.0
    # Frontal: every marker named; profile: the speaker's left and the midline only.
    assert sorted(text.get_text() for text in frontal.texts) == sorted(MARKERS)
    assert sorted(text.get_text() for text in profile.texts) == sorted(set(MARKERS) - {"FHL", "LCR"})
    # In profile the near side is drawn again over the far side.
    on_top = next(collection for collection in profile.collections if collection.get_label() == "_near side on top")
    near = [MARKERS.index(name) for name in MARKERS if name not in {"FHL", "LCR"}]
    np.testing.assert_allclose(on_top.get_offsets(), FACE[near][:, [1, 2]], atol=ATOL)
    np.testing.assert_allclose(on_top.get_array(), MARKER_ERRORS[near], atol=ATOL)
    assert "mm" in colorbar.get_ylabel()
    assert figure.get_suptitle().startswith("gnoME, 6 components")
    assert "largest 2.60 mm at CHN" in figure.get_suptitle()


def test_marker_error_map_of_2d_data_is_one_midsagittal_panel():
    figure = plot_marker_error_map(EMA_POSITIONS, MARKER_ERRORS, EMA_MARKERS, title="EMA")
    panel, colorbar = figure.axes
    scatter = error_scatter(panel)
    np.testing.assert_allclose(scatter.get_offsets(), EMA_POSITIONS, atol=ATOL)
    np.testing.assert_allclose(scatter.get_array(), MARKER_ERRORS, atol=ATOL)
    assert [c.get_label() for c in panel.collections if c.get_label() == "_near side on top"] == []
    assert sorted(text.get_text() for text in panel.texts) == sorted(EMA_MARKERS)
    assert panel.get_title() == "midsagittal"
    assert (panel.get_xlabel(), panel.get_ylabel()) == ("anterior (mm)", "vertical (mm)")
    assert panel.get_aspect() == 1.0
    assert "mm" in colorbar.get_ylabel()


def test_marker_error_map_with_all_errors_zero_draws_equal_circles():
    scatter = error_scatter(plot_marker_error_map(FACE, np.zeros(8), MARKERS, title="t").axes[0])
    np.testing.assert_allclose(scatter.get_array(), 0.0)
    assert len(set(scatter.get_sizes().tolist())) == 1


def test_marker_error_map_refuses_bad_input():
    function = "plot_marker_error_map"
    with pytest.raises(ValueError, match=rf"{function}: errors must have shape \(8,\), one per marker, got \(7,\)"):
        plot_marker_error_map(FACE, MARKER_ERRORS[:-1], MARKERS, title="t")
    with pytest.raises(ValueError, match=rf"{function}: errors must have shape \(8,\), one per marker, got \(8, 1\)"):
        plot_marker_error_map(FACE, MARKER_ERRORS[:, None], MARKERS, title="t")
    with pytest.raises(ValueError, match=rf"{function}: positions must have shape \(8, 2\) or \(8, 3\), got \(8, 4\)"):
        plot_marker_error_map(np.zeros((8, 4)), MARKER_ERRORS, MARKERS, title="t")
    with pytest.raises(ValueError, match=rf"{function}: positions must have shape \(7, 2\) or \(7, 3\), got \(8, 3\)"):
        plot_marker_error_map(FACE, MARKER_ERRORS[:-1], MARKERS[:-1], title="t")
    nan = MARKER_ERRORS.copy()
    nan[3] = np.nan
    with pytest.raises(ValueError, match=rf"{function}: errors must be finite; entries \[3\] hold NaN"):
        plot_marker_error_map(FACE, nan, MARKERS, title="t")
    negative = MARKER_ERRORS.copy()
    negative[5] = -0.2
    with pytest.raises(ValueError, match=rf"{function}: errors must be >= 0 \(mm\); entries \[5\] are negative"):
        plot_marker_error_map(FACE, negative, MARKERS, title="t")
    with pytest.raises(ValueError, match=rf"{function}: markers must be unique, repeated: FHL"):
        plot_marker_error_map(FACE, MARKER_ERRORS, ["FHL"] * 2 + MARKERS[2:], title="t")


def test_component_variance_bar_heights_are_percent_of_components_5_and_6():
    metrics = metrics_table()
    axes = plot_component_variance(metrics).axes[0]
    bars = bars_by_label(axes)
    assert list(bars) == [MODEL_LABELS[model] for model in MODEL_ORDER]
    for model in MODEL_ORDER:
        heights = [patch.get_height() for patch in bars[MODEL_LABELS[model]].patches]
        np.testing.assert_allclose(heights, 100 * expected(metrics, model, "component_variance")[[4, 5]], atol=ATOL)
    assert [label.get_text() for label in axes.get_xticklabels()] == ["5", "6"]


def test_component_variance_refuses_absent_components():
    with pytest.raises(ValueError, match=r"plot_component_variance: components \[9\] are not in metrics"):
        plot_component_variance(metrics_table(), components=(5, 9))


def test_relative_variance_bars_and_half_line():
    metrics = metrics_table()
    axes = plot_relative_variance(metrics).axes[0]
    bars = bars_by_label(axes)
    for model in MODEL_ORDER:
        heights = [patch.get_height() for patch in bars[MODEL_LABELS[model]].patches]
        np.testing.assert_allclose(heights, 100 * expected(metrics, model, "relative_variance"), atol=ATOL)
    half = [line for line in axes.get_lines() if line.get_linestyle() == "--"]
    assert len(half) == 1
    np.testing.assert_allclose(half[0].get_ydata(), [50.0, 50.0])


def test_metrics_given_in_percent_are_refused():
    metrics = metrics_table()
    metrics["variance_explained"] *= 100
    with pytest.raises(ValueError, match="plot_cumulative_variance: column 'variance_explained' must hold fractions"):
        plot_cumulative_variance(metrics)


def test_duplicate_metric_rows_are_refused():
    metrics = metrics_table()
    metrics = pd.concat([metrics, metrics.iloc[:1]])
    with pytest.raises(ValueError, match="plot_marker_error: metrics has more than one row for model"):
        plot_marker_error(metrics)


@pytest.mark.parametrize(
    ("function", "column"),
    [
        (plot_cumulative_variance, "variance_explained"),
        (plot_component_variance, "component_variance"),
        (plot_relative_variance, "relative_variance"),
        (plot_marker_error, "mean_marker_error_mm"),
        (plot_marker_error, "components"),
        (plot_cumulative_variance, "model"),
    ],
)
def test_missing_metric_columns_are_named(function, column):
    with pytest.raises(ValueError, match=rf"{function.__name__}: metrics is missing column\(s\) '{column}'"):
        function(metrics_table().drop(columns=column))


# --------------------------------------------------------------------------------------------
# Data quality
# --------------------------------------------------------------------------------------------


def availability_input():
    values = np.array([[1.0, 0.9, 0.2], [0.8, np.nan, 0.1], [1.0, 1.0, 0.0], [0.3, 0.4, 0.5]])
    return pd.DataFrame(values, index=["u1", "u2", "u3", "u4"], columns=["NOS", "ULC", "EXT"])


def test_availability_heatmap_holds_the_values_and_marks_dropped_ones():
    availability = availability_input()
    figure = plot_availability(availability, ["NOS", "ULC"], ["u1", "u2", "u3"])
    axes = figure.axes[0]
    image = axes.get_images()[0]
    drawn = np.ma.filled(image.get_array().astype(float), np.nan)
    np.testing.assert_allclose(drawn, availability.to_numpy(), atol=ATOL)
    red = matplotlib.colors.to_rgba("#C0392B")
    x_colours = {label.get_text(): label.get_color() for label in axes.get_xticklabels()}
    y_colours = {label.get_text(): label.get_color() for label in axes.get_yticklabels()}
    assert [name for name, colour in x_colours.items() if matplotlib.colors.same_color(colour, red)] == ["EXT"]
    assert [name for name, colour in y_colours.items() if matplotlib.colors.same_color(colour, red)] == ["u4"]
    hatched = [patch for patch in axes.patches if patch.get_hatch()]
    assert len(hatched) == 2
    assert "kept 2 markers x 3 utterances" in axes.get_title()


def test_availability_stays_readable_for_100_utterances_and_30_markers():
    values = np.linspace(0, 1, 100 * 30).reshape(100, 30)
    availability = pd.DataFrame(values, index=[f"utt{i:03d}" for i in range(100)],
                                columns=[f"M{j:02d}" for j in range(30)])
    figure = plot_availability(availability, availability.columns[:27], availability.index[:90])
    width, height = figure.get_size_inches()
    # At least one tick label's height (6 pt) per utterance row, within a page.
    assert height * 72 * 0.8 / 100 >= 6 * 0.9
    assert height <= 18 and width <= 16


def test_availability_refuses_unknown_kept_names():
    with pytest.raises(ValueError, match="plot_availability: kept_markers CHN not in the columns of availability"):
        plot_availability(availability_input(), ["CHN"], ["u1"])
    with pytest.raises(ValueError, match="plot_availability: kept_utterances u9 not in the index of availability"):
        plot_availability(availability_input(), ["NOS"], ["u9"])
    with pytest.raises(ValueError, match="plot_availability: availability must hold fractions 0..1"):
        plot_availability(availability_input() * 100, ["NOS"], ["u1"])


def residual_input():
    rows = [
        dict(utterance=utterance, frame=frame, rms_mm=0.1 * (number + 1) + 0.01 * frame)
        for number, utterance in enumerate(["b", "a"])
        for frame in range(5)
    ]
    table = pd.DataFrame(rows)
    # Frames out of order within each utterance; utterances keep their first-appearance order.
    return table.iloc[[4, 2, 0, 1, 3, 9, 5, 6, 8, 7]].reset_index(drop=True)


def test_alignment_residual_draws_frames_in_order_with_threshold_and_summary():
    residual = residual_input()
    figure = plot_alignment_residual(residual, threshold_mm=0.2)
    series, histogram = figure.axes[:2]
    line = lines_by_label(series)["residual"]
    order = residual.assign(first=residual["utterance"].map({"b": 0, "a": 1})).sort_values(["first", "frame"])
    np.testing.assert_allclose(line.get_ydata(), order["rms_mm"].to_numpy(), atol=ATOL)
    np.testing.assert_array_equal(line.get_xdata(), np.arange(10))
    threshold = lines_by_label(series)["threshold 0.2 mm"]
    np.testing.assert_allclose(threshold.get_ydata(), [0.2, 0.2])
    # One boundary between the two utterances.
    boundaries = [line for line in series.get_lines() if line.get_label().startswith("_") and
                  np.allclose(line.get_xdata(), [4.5, 4.5])]
    assert len(boundaries) == 1
    assert sum(patch.get_width() for patch in histogram.patches) == 10
    values = residual["rms_mm"].to_numpy()
    title = figure.get_suptitle()
    assert f"median {np.median(values):.2f} mm" in title
    assert f"95th percentile {np.percentile(values, 95):.2f} mm" in title
    assert f"{100 * np.mean(values > 0.2):.1f} % of frames above 0.2 mm" in title


def test_alignment_residual_refuses_missing_columns_and_bad_threshold():
    with pytest.raises(ValueError, match=r"plot_alignment_residual: residual is missing column\(s\) 'rms_mm'"):
        plot_alignment_residual(residual_input().drop(columns="rms_mm"))
    with pytest.raises(ValueError, match="plot_alignment_residual: threshold_mm must be a finite number"):
        plot_alignment_residual(residual_input(), threshold_mm=-1.0)
    with pytest.raises(ValueError, match="plot_alignment_residual: residual has more than one row"):
        plot_alignment_residual(pd.concat([residual_input(), residual_input().iloc[:1]]))


# --------------------------------------------------------------------------------------------
# The paper's figures as a reviewer reads them: the numbers they show, nothing cut off
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "text"),
    [(0.7342, "0.734"), (1.0, "1.00"), (12.345, "12.3"), (123.4, "123"), (9.996, "10.0"),
     (0.000123456, "0.000123"), (0.0, "0.00"), (-0.04567, "-0.0457")],
)
def test_significant_keeps_three_digits_and_trailing_zeros(value, text):
    assert significant(value) == text


def test_component_variance_bar_labels_are_the_heights_at_three_significant_digits():
    metrics = metrics_table()
    axes = plot_component_variance(metrics).axes[0]
    shown = [text.get_text() for text in axes.texts]
    wanted = [significant(100 * value)
              for model in MODEL_ORDER for value in expected(metrics, model, "component_variance")[[4, 5]]]
    assert shown == wanted
    # Three significant digits, trailing zeros kept ("2.60", not "2.6").
    first = 100 * expected(metrics, "plain-linear", "component_variance")[4]
    assert shown[0] == significant(first) and len(shown[0].replace(".", "").lstrip("0")) == 3


def test_cumulative_variance_has_a_panel_of_differences_from_pca_in_points():
    metrics = metrics_table()
    figure = plot_cumulative_variance(metrics)
    assert len(figure.axes) == 2
    difference = figure.axes[1]
    lines = lines_by_label(difference)
    assert list(lines) == [MODEL_LABELS[model] for model in MODEL_ORDER[1:]]
    pca = expected(metrics, "plain-linear", "variance_explained")
    for model in MODEL_ORDER[1:]:
        line = lines[MODEL_LABELS[model]]
        np.testing.assert_array_equal(line.get_xdata(), np.arange(1, 7))
        np.testing.assert_allclose(line.get_ydata(), 100 * (expected(metrics, model, "variance_explained") - pca),
                                   atol=ATOL)
    zero = [line for line in difference.get_lines() if line.get_label() == "_PCA"]
    assert len(zero) == 1 and np.allclose(zero[0].get_ydata(), 0.0) and zero[0].get_linestyle() == "--"
    assert "percentage points" in difference.get_ylabel()
    assert "PCA" in difference.get_title()


def test_cumulative_variance_differences_use_only_components_pca_has():
    metrics = metrics_table()
    metrics = metrics[~((metrics["model"] == "plain-linear") & (metrics["components"] == 6))]
    line = lines_by_label(plot_cumulative_variance(metrics).axes[1])["gnoME"]
    np.testing.assert_array_equal(line.get_xdata(), np.arange(1, 6))


def test_cumulative_variance_without_pca_has_no_difference_panel():
    figure = plot_cumulative_variance(metrics_table(models=("guided-linear", "guided-cubic")))
    assert len(figure.axes) == 1


def test_relative_variance_marks_the_papers_values():
    metrics = metrics_table()
    axes = plot_relative_variance(metrics).axes[0]
    paper = lines_by_label(axes)[PAPER_LABEL]
    # Figure 6 of the paper: about 60, 60, 34, 25, 25 and 25 % for components 1 to 6.
    np.testing.assert_allclose(paper.get_ydata(), [60.0, 60.0, 34.0, 25.0, 25.0, 25.0], atol=ATOL)
    np.testing.assert_array_equal(paper.get_xdata(), np.arange(6))
    assert paper.get_linestyle() == "None"
    assert PAPER_LABEL in [text.get_text() for text in axes.get_legend().get_texts()]


def test_relative_variance_marks_only_components_in_the_metrics_and_none_on_request():
    metrics = metrics_table(n_components=3)
    paper = lines_by_label(plot_relative_variance(metrics).axes[0])[PAPER_LABEL]
    np.testing.assert_allclose(paper.get_ydata(), [60.0, 60.0, 34.0], atol=ATOL)
    assert PAPER_LABEL not in lines_by_label(plot_relative_variance(metrics, paper=None).axes[0])
    with pytest.raises(ValueError, match="plot_relative_variance: paper must map component numbers to fractions"):
        plot_relative_variance(metrics, paper={1: 60.0})
    with pytest.raises(ValueError, match="plot_relative_variance: paper must map component numbers to fractions"):
        plot_relative_variance(metrics, paper={"first": 0.6})


def _simulated_face():
    from gnome import synth

    names = list(synth.NEUTRAL_FACE)
    positions = np.array([synth.NEUTRAL_FACE[name] for name in names], dtype=float)
    # Lips and mouth corners worst, as in the simulated speaker's maps: the largest circles crowd there.
    errors = np.array([1.3 if name[:2] in ("UL", "LL") or name.endswith("MC") else 0.2 for name in names])
    return positions, errors, names


@pytest.mark.parametrize("sample", ["small face", "simulated face"])
def test_marker_error_map_labels_are_clear_of_every_other_circle(sample):
    positions, errors, names = (FACE, MARKER_ERRORS, MARKERS) if sample == "small face" else _simulated_face()
    figure = plot_marker_error_map(positions, errors, names, title="t")
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    renderer = canvas.get_renderer()
    for axes in figure.axes[:-1]:
        scatter = error_scatter(axes)
        centres = axes.transData.transform(scatter.get_offsets())
        radii = np.sqrt(scatter.get_sizes() / np.pi) * figure.dpi / 72.0  # pixels
        for text in axes.texts:
            box = text.get_window_extent(renderer)
            own = names.index(text.get_text())
            # Distance from each circle's centre to the label's box; a circle overlaps the box
            # when that distance is less than its radius.
            nearest = np.column_stack([np.clip(centres[:, 0], box.x0, box.x1), np.clip(centres[:, 1], box.y0, box.y1)])
            distance = np.linalg.norm(nearest - centres, axis=1)
            covering = [names[i] for i in np.flatnonzero(distance < radii - 0.5) if i != own]
            assert covering == [], f"{axes.get_title()}: label {text.get_text()} under {covering}"
            assert distance[own] >= radii[own] - 0.5, f"{text.get_text()} under its own circle"
    assert {"RMC", "LLL"} <= {text.get_text() for text in figure.axes[0].texts} or sample == "small face"


SIMULATED_REFERENCE = ["RTMP", "LTMP", "FHC", "NSR"]


def _simulated_extremes():
    """The simulated speaker's face moved by six made-up components named as the paper's guides."""
    positions, _, names = _simulated_face()
    rng = np.random.default_rng(11)
    guides = ["jaw open/close", "lip spread/round", "jaw retract/advance", "tongue root lift/drop",
              "lip open/close", "jaw shift left/right"]
    moving = np.array([name not in SIMULATED_REFERENCE for name in names])
    extremes = []
    for number, guide in enumerate(guides):
        move = rng.normal(scale=6.0 / (number + 1), size=positions.shape) * moving[:, None]
        extremes.append((guide, positions - move, positions + 0.7 * move))
    return positions, extremes, face_mesh(positions[:, [0, 2]])


def _figures_the_workflow_draws():
    metrics = metrics_table()
    neutral, extremes, triangles = extremes_input()
    neutral_2d, extremes_2d, triangles_2d = extremes_input_2d()
    positions, errors, names = _simulated_face()
    sweep = pd.DataFrame(
        [dict(alignment="kabsch", guide_set=guide_set, degree=3, components=k, variance_explained=0.5 + 0.07 * k,
              mean_marker_error_mm=2.0 - 0.2 * k) for guide_set in ("paper", "lips first") for k in range(1, 7)]
    )
    return {
        "fig1 marker layout": lambda: plot_marker_layout(FACE, MARKERS, REFERENCE),
        "fig1 marker layout 2-D": lambda: plot_marker_layout(EMA_POSITIONS, EMA_MARKERS, ["UI"]),
        "fig3 extremes": lambda: plot_extremes(neutral, extremes, triangles, title="gnoME: extremes"),
        "fig3 extremes labelled": lambda: plot_extremes(
            neutral, extremes, triangles, title="gnoME: extremes", markers=MARKERS, reference_markers=REFERENCE,
            labels=True),
        "fig3 extremes 6 components": lambda: plot_extremes(*_simulated_extremes(), title="guided-cubic: extreme positions",
                                                            markers=names, reference_markers=SIMULATED_REFERENCE),
        "fig3 extremes 6 components labelled": lambda: plot_extremes(
            *_simulated_extremes(), title="guided-cubic: extreme positions", markers=names,
            reference_markers=SIMULATED_REFERENCE, labels=True),
        "fig3 extremes 2-D": lambda: plot_extremes(neutral_2d, extremes_2d, triangles_2d, title="EMA"),
        "fig3 extremes 2-D labelled": lambda: plot_extremes(neutral_2d, extremes_2d, triangles_2d, title="EMA",
                                                            markers=EMA_MARKERS, labels=True),
        "fig4 variance explained": lambda: plot_cumulative_variance(metrics),
        "fig5 component variance": lambda: plot_component_variance(metrics),
        "fig6 relative variance": lambda: plot_relative_variance(metrics),
        "fig7 marker error": lambda: plot_marker_error(metrics, noise_floor_mm=0.3),
        "availability": lambda: plot_availability(availability_input(), ["NOS", "ULC"], ["u1", "u2"]),
        "alignment residual": lambda: plot_alignment_residual(residual_input(), threshold_mm=0.2),
        "marker error map": lambda: plot_marker_error_map(
            positions, errors, names, title="guided-cubic: mean error per marker, 6 components"),
        "marker error map small": lambda: plot_marker_error_map(FACE, MARKER_ERRORS, MARKERS, title="t"),
        "marker error map 2-D": lambda: plot_marker_error_map(EMA_POSITIONS, MARKER_ERRORS, EMA_MARKERS,
                                                                     title="EMA"),
        "sweep": lambda: plot_sweep(sweep, by="guide_set", fixed={"alignment": "kabsch", "degree": 3}),
    }


def texts_beyond_the_canvas(figure, dpi: float) -> list[str]:
    """Every text drawn by ``figure`` at ``dpi`` whose tight box leaves the canvas.

    Tick labels are taken through their axis' tight box, which counts only the ticks drawn
    (matplotlib keeps text artists for ticks outside the view limits that are never drawn).
    """
    canvas = FigureCanvasAgg(figure)
    figure.set_dpi(dpi)
    canvas.draw()
    renderer = canvas.get_renderer()
    bounds = figure.bbox
    boxes, tick_labels = [], set()
    for axes in figure.axes:
        for name, axis in (("x axis", axes.xaxis), ("y axis", axes.yaxis)):
            tick_labels.update(axis.get_ticklabels(which="both"))
            boxes.append((f"{name} of '{axes.get_title()}'", axis.get_tightbbox(renderer)))
    for text in figure.findobj(matplotlib.text.Text):
        if text not in tick_labels and text.get_visible() and text.get_text().strip():
            boxes.append((repr(text.get_text()), text.get_window_extent(renderer)))
    return [
        f"{name}: {np.round(box.extents).tolist()} beyond {np.round(bounds.extents).tolist()}"
        for name, box in boxes
        if box is not None and (box.x0 < bounds.x0 - 0.5 or box.y0 < bounds.y0 - 0.5
                                or box.x1 > bounds.x1 + 0.5 or box.y1 > bounds.y1 + 0.5)
    ]


@pytest.mark.parametrize("dpi", [100, 150], ids=["screen", "saved PNG"])
@pytest.mark.parametrize("name", list(_figures_the_workflow_draws()))
def test_no_text_of_any_figure_extends_beyond_the_canvas(name, dpi):
    figure = _figures_the_workflow_draws()[name]()
    assert texts_beyond_the_canvas(figure, dpi) == []


def test_the_canvas_check_finds_a_clipped_title():
    figure = plot_marker_error(metrics_table())
    figure.axes[0].set_title("a title far too long for the figure " * 4)
    assert any("a title far too long" in problem for problem in texts_beyond_the_canvas(figure, 150))
