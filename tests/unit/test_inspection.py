"""The guide inspection sheets: the numbers behind each step of a guided model, and their figure."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.text
import numpy as np
import pytest
import yaml

from gnome import synth
from gnome.figures.inspection import PLAIN_LABEL, plot_inspection_step, share_label
from gnome.figures.style import save_figure
from gnome.guides import order_guides
from gnome.inspection import CANDIDATE_COLUMNS, PLAIN, SOURCES, inspect_guides, residual_before
from gnome.mesh import model_triangles, neutral_face, profile_mesh
from gnome.model import Model, fit_models
from gnome.specs import fit_study_model
from sessions import POS_CHANNEL_NAMES, POS_CONFIG, POS_MOVING_SENSORS, pos_session
from test_plots import texts_beyond_the_canvas

REPO = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())
PAPER = CONFIG["guide_sets"]["paper"]
CANDIDATES = CONFIG["guide_candidates"]
REFERENCE = CONFIG["alignment"]["reference_markers"]
MARKERS = list(synth.MARKERS)
#: Shares are compared to this: the same least squares on the same residual, solved twice.
TOLERANCE = 1e-10


def simulated_face(n_frames=500, seed=3):
    """Face-frame coordinates of the simulated speaker's articulatory model, random poses plus noise."""
    rng = np.random.default_rng(seed)
    scale = np.array([6.0, 1.5, 0.8, 0.6, 3.0, 1.0, 2.0])
    articulators = rng.normal(size=(n_frames, len(synth.ARTICULATORS))) * scale + np.array([8, 0, 0, 0, 5, 0, 0])
    return synth.articulate(articulators) + rng.normal(scale=0.15, size=(n_frames, len(MARKERS), 3))


@pytest.fixture(scope="module")
def face():
    return simulated_face()


@pytest.fixture(scope="module", params=[1, 3], ids=["linear", "cubic"])
def inspected(request, face):
    model, _ = fit_study_model(face, MARKERS, degree=request.param, n_components=6, guide_set=PAPER)
    inspection = inspect_guides(model, face, MARKERS, PAPER, candidates=CANDIDATES, guide_set_name="paper")
    return model, inspection


def component_shares(model):
    """The share of what the earlier components leave that each of the model's components explains."""
    cumulative = model.variance_explained_
    before = np.concatenate([[0.0], cumulative[:-1]])
    return (cumulative - before) / (1.0 - before)


# ----------------------------------------------------------------------------- the numbers
def test_step_one_plain_component_is_the_first_principal_component(face, inspected):
    model, inspection = inspected
    X = face.reshape(len(face), -1)
    centred = X - X.mean(axis=0)
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    first = inspection.steps[0]
    assert abs(float(first.direction @ vt[0])) == pytest.approx(1.0, abs=1e-9)
    plain = Model(1, degree=model.degree_).fit(X)  # plain PCA's, or plain cubic's, first component
    assert first.plain_share == pytest.approx(float(plain.variance_explained_[0]), abs=TOLERANCE)
    if model.degree_ == 1:
        assert first.plain_share == pytest.approx(singular[0] ** 2 / np.sum(singular**2), abs=TOLERANCE)
        # Linear: the extremes are the mean shape moved along the direction by the extreme scores.
        low, high = first.score_range
        assert np.allclose(first.low, inspection.neutral + low * first.direction.reshape(-1, 3), atol=1e-9)
        assert np.allclose(first.high, inspection.neutral + high * first.direction.reshape(-1, 3), atol=1e-9)
    assert np.allclose(inspection.neutral, X.mean(axis=0).reshape(-1, 3), rtol=0, atol=1e-12 * np.abs(X).max())


def test_the_chosen_guides_share_is_what_the_models_component_explains(inspected):
    model, inspection = inspected
    table = inspection.table()
    chosen = table[table["chosen_by_config"]]
    assert list(chosen["name"]) == [component["name"] for component in PAPER]
    assert np.abs(chosen["explained"].to_numpy() - component_shares(model)).max() < TOLERANCE
    remaining = np.concatenate([[1.0], 1.0 - model.variance_explained_[:-1]])
    assert np.allclose([step.remaining for step in inspection.steps], remaining, atol=TOLERANCE)
    # A plain component explains at least what any guided one does, for a linear model.
    if model.degree_ == 1:
        for step in inspection.steps:
            assert step.plain_share >= np.nanmax(step.candidates["explained"]) - TOLERANCE


@pytest.mark.parametrize("step", [1, 2, 4, 6])
def test_the_residual_at_step_k_is_what_the_first_k_minus_1_components_leave(face, inspected, step):
    model, _ = inspected
    X = face.reshape(len(face), -1)
    residual = residual_before(model, X, step)
    if step == 1:
        expected = X - X.mean(axis=0)
    else:
        # The residual the fit itself leaves after step - 1 components (not through transform).
        again = Model(6, degree=model.degree_, guides=model.guide_columns_)
        (expected,) = fit_models([again], X, residual_components=step - 1)
    assert np.abs(residual - expected).max() < 1e-9 * np.abs(X).max()


def test_candidates_are_the_unused_guides_and_the_pool(inspected):
    _, inspection = inspected
    names = [component["name"] for component in PAPER]
    for step in inspection.steps:
        rows = step.candidates
        assert list(rows["name"]) == names[step.step - 1 :] + ["upper lip raise"]
        # The pool repeats the paper's guides (same markers and axes): one row each.
        assert set(rows["source"][:-1]) == {"guide set and candidates"}
        assert rows["source"].iloc[-1] == "candidates"
        assert list(rows["chosen_by_config"]) == [True] + [False] * (len(rows) - 1)
        assert rows["markers"].iloc[0] == PAPER[step.step - 1]["markers"]


def test_candidate_shares_are_the_automatic_orders(face, inspected):
    """Step 1 of order_guides fits the same components on the same data."""
    model, inspection = inspected
    _, shares = order_guides(face, MARKERS, CANDIDATES, n_components=1, degree=model.degree_)
    ours = inspection.steps[0].candidates.set_index("name")["explained"]
    theirs = shares.set_index("candidate")["explained"]
    assert np.abs(ours[theirs.index] - theirs).max() < TOLERANCE


def test_a_pool_candidate_with_a_used_guides_columns_is_left_out_later(face):
    guide_set = [{"name": "jaw", "markers": ["CHN", "RCHN", "LCHN"]}, {"name": "lips", "markers": ["RMC", "LMC"]}]
    pool = {"chin again": {"markers": ["CHN", "RCHN", "LCHN"]}, "lower lip": {"markers": ["LLC"]}}
    model, _ = fit_study_model(face, MARKERS, degree=1, n_components=2, guide_set=guide_set)
    inspection = inspect_guides(model, face, MARKERS, guide_set, candidates=pool)
    first, second = (step.candidates for step in inspection.steps)
    assert list(zip(first["name"], first["source"])) == [
        ("jaw", "guide set and candidates"), ("lips", "guide set"), ("lower lip", "candidates")
    ]
    assert list(second["name"]) == ["lips", "lower lip"]


def test_the_table_holds_every_step(inspected):
    model, inspection = inspected
    table = inspection.table()
    assert tuple(table.columns) == CANDIDATE_COLUMNS
    assert set(table["source"]) <= set(SOURCES)
    assert list(table["step"].unique()) == [1, 2, 3, 4, 5, 6]
    plain = table[table["name"] == PLAIN]
    assert list(plain["step"]) == [1, 2, 3, 4, 5, 6] and set(plain["source"]) == {"plain"}
    assert np.allclose(plain["explained"], [step.plain_share for step in inspection.steps])
    remaining = table["step"].map({step.step: step.remaining for step in inspection.steps})
    assert np.allclose(table["explained_of_total"], table["explained"] * remaining)
    first = table[(table["step"] == 1) & (table["name"] == "jaw retract/advance")].iloc[0]
    assert json.loads(first["markers"]) == ["CHN", "RCHN", "LCHN"] and first["axes"] == "y"
    assert inspection.degree == model.degree_ and inspection.guide_set == "paper"


def pos_frames():
    """The .pos session's moving sensors as anatomical coordinates (x lateral, y anterior, z up)."""
    takes = pos_session()
    channels = [number - 1 for number, name in POS_CHANNEL_NAMES.items() if name in POS_MOVING_SENSORS]
    names = [POS_CHANNEL_NAMES[index + 1] for index in channels]
    coords = np.concatenate([take[:, channels, :3].astype(np.float64) for take in takes.values()])
    return coords[:, :, [1, 0, 2]], names  # AG501 x anterior, y lateral


def test_a_guide_set_of_four_on_the_pos_session():
    coords, markers = pos_frames()
    guide_set = yaml.safe_load(POS_CONFIG)["guide_sets"]["tongue-and-lips"]
    model, _ = fit_study_model(coords, markers, degree=3, n_components=4, guide_set=guide_set)
    inspection = inspect_guides(model, coords, markers, guide_set, guide_set_name="tongue-and-lips")
    assert [step.chosen for step in inspection.steps] == ["tongue tip", "tongue body", "lower lip", "upper lip"]
    assert [len(step.candidates) for step in inspection.steps] == [4, 3, 2, 1]
    assert np.abs(inspection.table().query("chosen_by_config")["explained"] - component_shares(model)).max() < TOLERANCE
    last = inspection.steps[-1]
    figure = draw(model, inspection, last, title="guide set 'tongue-and-lips'", reference=())
    assert texts_beyond_the_canvas(figure, 150) == []
    assert "step 4 of 4: the configuration chose 'upper lip'" in figure._suptitle.get_text()


def test_2d_data_give_one_midsagittal_panel(face):
    coords = face[:, :, 1:]  # anterior, vertical: the midsagittal plane
    guide_set = [
        {"name": "jaw open/close", "markers": ["CHN", "RCHN", "LCHN"], "axes": "z"},
        {"name": "lip protrusion", "markers": ["ULC", "LLC"], "axes": "y"},
        {"name": "tongue root", "markers": ["SUB1", "SUB2"]},
    ]
    model, _ = fit_study_model(coords, MARKERS, degree=3, n_components=3, guide_set=guide_set)
    model.n_dims_ = 2
    inspection = inspect_guides(model, coords, MARKERS, guide_set)
    assert inspection.neutral.shape == (len(MARKERS), 2) and inspection.steps[0].low.shape == (len(MARKERS), 2)
    assert np.abs(inspection.table().query("chosen_by_config")["explained"] - component_shares(model)).max() < TOLERANCE
    figure = draw(model, inspection, inspection.steps[1], title="2-D", markers=MARKERS, reference=())
    assert len(figure.axes) == 2 and figure.axes[0].get_title() == "midsagittal"
    assert texts_beyond_the_canvas(figure, 150) == []


# ----------------------------------------------------------------------------- the figure
def draw(model, inspection, step, *, title="guide set 'paper': guided-cubic (degree 3)", markers=None,
         reference=None):
    markers = inspection.markers if markers is None else markers
    three_d = inspection.neutral.shape[1] == 3
    return plot_inspection_step(
        inspection.neutral, step.low, step.high, step.candidates, model_triangles(model, markers=markers),
        step=step.step, n_steps=len(inspection.steps), plain_share=step.plain_share, remaining=step.remaining,
        title=title, previous=[s.chosen for s in inspection.steps[: step.step - 1]], score_range=step.score_range,
        markers=markers, reference_markers=(REFERENCE if three_d else ()) if reference is None else reference,
        profile_triangles=profile_mesh(neutral_face(model)) if three_d else None,
    )


def bars_by_label(axes):
    return {container.get_label(): container.patches[0] for container in axes.containers}


@pytest.mark.parametrize("number", [1, 2, 6])
def test_the_sheet_draws_the_numbers_and_names_the_step_and_the_choice(inspected, number):
    model, inspection = inspected
    step = inspection.steps[number - 1]
    figure = draw(model, inspection, step)
    title = figure._suptitle.get_text()
    assert f"step {number} of 6: the configuration chose {step.chosen!r}" in title
    assert ("the centred data" in title) == (number == 1)
    if number == 2:
        assert "what jaw open/close leaves" in title
    shares_axes = figure.axes[-1]
    bars = bars_by_label(shares_axes)
    expected = {PLAIN_LABEL: step.plain_share, **dict(zip(step.candidates["name"], step.candidates["explained"]))}
    assert set(bars) == set(expected)
    for name, share in expected.items():
        assert bars[name].get_width() == pytest.approx(100.0 * share, abs=1e-9)
    # Largest first under the plain component, each labelled with its share.
    widths = [bars[name].get_width() for name in step.candidates["name"]]
    tops = sorted(step.candidates["name"], key=lambda name: bars[name].get_y())
    assert tops[0] == max(step.candidates["name"], key=lambda name: bars[name].get_width())
    assert bars[PLAIN_LABEL].get_y() < min(bars[name].get_y() for name in tops)
    assert sorted(text.get_text() for text in shares_axes.texts) == sorted(share_label(v) for v in expected.values())
    assert len(widths) == len(step.candidates)
    chosen = [tick for tick in shares_axes.get_yticklabels() if "[chosen by the configuration]" in tick.get_text()]
    assert len(chosen) == 1 and chosen[0].get_text().startswith(step.chosen)
    assert chosen[0].get_fontweight() == "bold"
    # The faces: the mean shape and the two extremes in head-centred mm, frontal and profile.
    frontal, profile = figure.axes[0], figure.axes[1]
    assert (frontal.get_title(), profile.get_title()) == ("frontal", "profile, speaker's left")
    origin = inspection.neutral[[inspection.markers.index(m) for m in REFERENCE]].mean(axis=0)
    lines = {line.get_label(): line for line in frontal.lines}
    assert np.allclose(lines["_neutral markers"].get_xydata(), (inspection.neutral - origin)[:, [0, 2]])
    assert np.allclose(lines["_minimum score markers"].get_xydata(), (step.low - origin)[:, [0, 2]])
    assert np.allclose(lines["_maximum score markers"].get_xydata(), (step.high - origin)[:, [0, 2]])
    texts = [t.get_text() for t in figure.findobj(matplotlib.text.Text)]
    assert f"plain first component of the residual ({share_label(step.plain_share)} of its variance)" in texts


@pytest.mark.parametrize("dpi", [100, 150], ids=["screen", "saved PNG"])
def test_no_text_of_a_sheet_leaves_the_canvas(face, cubic, dpi):
    inspection = inspect_guides(cubic, face, MARKERS, PAPER, candidates=CANDIDATES, guide_set_name="paper")
    # The first sheet, and the last, whose title lists the most components before it.
    for step in (inspection.steps[0], inspection.steps[-1]):
        assert texts_beyond_the_canvas(draw(cubic, inspection, step), dpi) == []


def test_the_sheet_has_the_same_bytes_every_time(face, tmp_path):
    pngs = []
    for attempt in range(2):
        model, _ = fit_study_model(face, MARKERS, degree=3, n_components=6, guide_set=PAPER)
        inspection = inspect_guides(model, face, MARKERS, PAPER, candidates=CANDIDATES)
        png = tmp_path / f"{attempt}.png"
        save_figure(draw(model, inspection, inspection.steps[2]), png, tmp_path / f"{attempt}.svg")
        pngs.append(png.read_bytes())
    assert pngs[0] == pngs[1]
    assert (tmp_path / "0.svg").read_bytes() == (tmp_path / "1.svg").read_bytes()


# ----------------------------------------------------------------------------- errors
@pytest.fixture(scope="module")
def cubic(face):
    model, _ = fit_study_model(face, MARKERS, degree=3, n_components=6, guide_set=PAPER)
    return model


def test_a_guide_marker_not_in_the_data_is_named_with_its_guide_set_and_guide(face, cubic):
    renamed = [dict(component) for component in PAPER]
    renamed[1] = {**renamed[1], "markers": ["RMC", "LMK"]}
    with pytest.raises(
        ValueError, match=r"guide set 'paper', component 'lip spread/round': marker 'LMK' is not in the data"
    ):
        inspect_guides(cubic, face, MARKERS, renamed, guide_set_name="paper")


def test_a_candidate_marker_not_in_the_data_is_named(face, cubic):
    pool = {"nose": {"markers": ["NOSE"]}}
    message = r"config guide_candidates, candidate 'nose': marker 'NOSE' is not in the data \(markers are: RTMP"
    with pytest.raises(ValueError, match=message):
        inspect_guides(cubic, face, MARKERS, PAPER, candidates=pool, guide_set_name="paper")


def test_a_model_fitted_with_another_guide_set_is_refused(face, cubic):
    other = CONFIG["guide_sets"]["lips-first"]
    with pytest.raises(
        ValueError, match=r"guide set 'lips-first', component 'lip spread/round': the model's component 1 is guided"
    ):
        inspect_guides(cubic, face, MARKERS, other, guide_set_name="lips-first")


def test_a_plain_model_and_data_of_another_shape_are_refused(face, cubic):
    plain = Model(6, degree=3).fit(face.reshape(len(face), -1))
    with pytest.raises(ValueError, match="model is a plain model"):
        inspect_guides(plain, face, MARKERS, PAPER)
    with pytest.raises(ValueError, match=r"coords has 29 markers x 3 dimensions, the model was fitted on 90 columns"):
        inspect_guides(cubic, face[:, 1:], MARKERS[1:], PAPER)
    broken = face.copy()
    broken[7, 2, 1] = np.nan
    with pytest.raises(ValueError, match="coords holds NaN or inf \\(first in frame 7\\)"):
        inspect_guides(cubic, broken, MARKERS, PAPER)
    with pytest.raises(ValueError, match="residual_before: step must be an integer from 1 to 6, got 7"):
        residual_before(cubic, face.reshape(len(face), -1), 7)


def test_the_figure_refuses_shares_without_one_choice_and_a_wrong_history(face, cubic):
    inspection = inspect_guides(cubic, face, MARKERS, PAPER)
    step = inspection.steps[1]
    triangles = model_triangles(cubic, markers=MARKERS)
    arguments = dict(step=2, n_steps=6, plain_share=step.plain_share, remaining=step.remaining, title="t")
    none_chosen = step.candidates.assign(chosen_by_config=False)
    with pytest.raises(ValueError, match="shares must mark exactly one candidate chosen_by_config, got 0"):
        plot_inspection_step(inspection.neutral, step.low, step.high, none_chosen, triangles,
                             previous=["jaw open/close"], **arguments)
    with pytest.raises(ValueError, match="previous must name the 1 components before step 2, got 0 names"):
        plot_inspection_step(inspection.neutral, step.low, step.high, step.candidates, triangles, **arguments)
    with pytest.raises(ValueError, match=r"shares lacks columns \['source'\]"):
        plot_inspection_step(inspection.neutral, step.low, step.high, step.candidates.drop(columns="source"),
                             triangles, previous=["jaw open/close"], **arguments)
