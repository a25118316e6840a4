"""Tests of gnome.animate: the sweeps through their numbers, the drawn frames through the
positions the artists hold, the GIF through Pillow, the exports through the project's readers."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from gnome import Model
from gnome.animate import (
    FRAME_DURATION_MS,
    SWEEP_FRAMES,
    SweepFigure,
    animation_images,
    component_slug,
    component_sweep,
    gif_bytes,
    model_animations,
    sweep_recording,
    sweep_scores,
    write_gif,
)
from gnome.io import read_recording, write_c3d, write_trc
from gnome.mesh import mesh_edges, mesh_triangles, model_triangles
from samples import FACE, FACE_MARKERS as MARKERS

#: The markers each made-up articulator moves (lower face: jaw; mouth: lips), mm per unit.
JAW = np.zeros_like(FACE)
JAW[[4, 5, 6, 7]] = [[0.0, -1.0, -8.0], [0.0, -0.5, -3.0], [0.0, -0.5, -3.0], [0.0, -2.0, -12.0]]
LIPS = np.zeros_like(FACE)
LIPS[[3, 4, 5, 6]] = [[0.0, 4.0, 0.0], [0.0, 4.0, 0.0], [-3.0, 1.0, 0.0], [3.0, 1.0, 0.0]]


def fitted_model(n_dims=3, degree=3):
    """A cubic model of a face moved by a jaw (with a quadratic term) and the lips, plus noise."""
    rng = np.random.default_rng(7)
    n_frames = 400
    jaw = rng.uniform(0.0, 1.5, n_frames)
    lips = rng.uniform(-1.0, 1.0, n_frames)
    coords = FACE + jaw[:, None, None] * JAW + (jaw**2)[:, None, None] * 0.3 * JAW + lips[:, None, None] * LIPS
    coords = coords + rng.normal(scale=0.05, size=coords.shape)
    if n_dims == 2:
        coords = coords[:, :, [0, 2]]  # one plane, as 2-D data
    model = Model(3, degree=degree, component_names=["jaw open/close", "lip spread/round", "rest"])
    return model.fit(coords.reshape(n_frames, -1))


@pytest.fixture(scope="module")
def model():
    return fitted_model()


def decoded(model, component, score, n_dims=3):
    """inverse_transform of one component at ``score``, the others at zero, as (n_markers, n_dims)."""
    scores = np.zeros((1, len(model.directions_)))
    scores[0, component] = score
    return model.inverse_transform(scores)[0].reshape(len(MARKERS), n_dims)


# --------------------------------------------------------------------------------------------
# Sweeps
# --------------------------------------------------------------------------------------------


def test_a_sweep_runs_from_the_minimum_to_the_maximum_training_score_and_back(model):
    for component in range(3):
        sweep = component_sweep(model, component, markers=MARKERS, n_dims=3)
        low, high = model.score_min_[component], model.score_max_[component]
        assert sweep.n_frames == SWEEP_FRAMES and sweep.positions.shape == (SWEEP_FRAMES, 8, 3)
        assert sweep.scores[0] == low and sweep.scores[SWEEP_FRAMES // 2] == high
        assert np.all((sweep.scores >= low) & (sweep.scores <= high))
        # Up to the maximum, then back down the same way.
        assert np.all(np.diff(sweep.scores[: SWEEP_FRAMES // 2 + 1]) > 0)
        np.testing.assert_allclose(sweep.scores[1:], sweep.scores[1:][::-1], rtol=0, atol=1e-12 * (high - low))
        # One frame decoded alone or in a batch differs only by rounding (1e-9 mm).
        np.testing.assert_allclose(sweep.positions[0], decoded(model, component, low), rtol=0, atol=1e-9)
        np.testing.assert_allclose(sweep.positions[SWEEP_FRAMES // 2], decoded(model, component, high), rtol=0, atol=1e-9)
        for frame in (3, 17):
            np.testing.assert_allclose(
                sweep.positions[frame], decoded(model, component, sweep.scores[frame]), rtol=0, atol=1e-9
            )
        np.testing.assert_allclose(sweep.neutral, decoded(model, component, 0.0), rtol=0, atol=1e-9)
        assert sweep.name == model.component_names_[component]
        assert sweep.rate_hz == 1000 / FRAME_DURATION_MS


def test_the_jaw_sweep_moves_the_chin_and_leaves_the_forehead(model):
    sweep = component_sweep(model, 0, markers=MARKERS, n_dims=3)
    travel = np.ptp(sweep.positions, axis=0)  # (n_markers, 3): range over the frames
    chin, forehead = MARKERS.index("CHN"), MARKERS.index("FHL")
    assert travel[chin, 2] > 10.0  # the made-up jaw moves the chin about 12 mm down per unit
    assert travel[forehead].max() < 0.5


def test_sweep_scores_and_component_sweep_refuse_bad_arguments(model):
    with pytest.raises(ValueError, match="n_frames must be an even integer >= 2, got 5"):
        sweep_scores(-1.0, 1.0, 5)
    with pytest.raises(ValueError, match="need finite score_min <= score_max"):
        sweep_scores(1.0, -1.0)
    with pytest.raises(ValueError, match=r"component must be an index 0\.\.2, got 3"):
        component_sweep(model, 3, markers=MARKERS)
    with pytest.raises(ValueError, match="7 markers x 3 dimensions do not match the model's 24 columns"):
        component_sweep(model, 0, markers=MARKERS[:7])
    with pytest.raises(ValueError, match="the model names no markers; pass markers="):
        component_sweep(model, 0)


def test_component_slugs_are_safe_file_names():
    assert component_slug(0, "jaw open/close") == "1-jaw-open-close"
    assert component_slug(3, "tongue root lift/drop") == "4-tongue-root-lift-drop"
    assert component_slug(1, "c2") == "2-c2"
    assert component_slug(4, "  Lip (upper) ↑ ") == "5-lip-upper"
    assert component_slug(2, "?!") == "3"
    with pytest.raises(ValueError, match="index must be an integer >= 0"):
        component_slug(-1, "jaw")


# --------------------------------------------------------------------------------------------
# Drawing and the GIF
# --------------------------------------------------------------------------------------------


def test_each_frame_draws_the_sweep_positions_in_the_frontal_and_profile_views(model):
    sweep = component_sweep(model, 0, markers=MARKERS, n_dims=3)
    triangles = mesh_triangles(MARKERS, sweep.neutral)
    edges = mesh_edges(triangles)
    figure = SweepFigure(sweep, triangles, title="test")
    assert [axes.get_title() for axes, *_ in figure.panels] == ["frontal", "profile"]
    assert [(axes.get_xlabel(), axes.get_ylabel()) for axes, *_ in figure.panels] == [
        ("lateral (mm, + speaker's left)", "vertical (mm)"),
        ("anterior (mm)", "vertical (mm)"),
    ]
    for frame in (0, 5, SWEEP_FRAMES // 2, SWEEP_FRAMES - 1):
        figure.show(frame)
        points = sweep.positions[frame]
        for (axes, mesh, markers, view), columns in zip(figure.panels, [(0, 2), (1, 2)]):
            assert markers.get_label() == "markers" and mesh.get_label() == "mesh"
            np.testing.assert_allclose(np.column_stack(markers.get_data()), points[:, columns], rtol=0, atol=1e-12)
            np.testing.assert_allclose(np.asarray(mesh.get_segments()), points[edges][:, :, columns], rtol=0, atol=1e-12)
            neutral = [c for c in axes.collections if c.get_label() == "neutral"][0]
            np.testing.assert_allclose(np.asarray(neutral.get_segments()), sweep.neutral[edges][:, :, columns], atol=1e-12)
            # Every frame fits in the fixed axis limits.
            for values, limits in ((points[:, columns[0]], axes.get_xlim()), (points[:, columns[1]], axes.get_ylim())):
                assert limits[0] < values.min() and values.max() < limits[1]
        assert f"score {sweep.scores[frame]:+.1f}" in " ".join(figure.heading.get_text().split())


def test_two_dimensional_sweeps_are_drawn_in_one_midsagittal_panel():
    model = fitted_model(n_dims=2)
    sweep = component_sweep(model, 0, markers=MARKERS, n_dims=2)
    figure = SweepFigure(sweep, mesh_triangles(MARKERS, sweep.neutral), title="2-D")
    assert len(figure.panels) == 1 and figure.panels[0][0].get_title() == "midsagittal"
    assert (figure.panels[0][0].get_xlabel(), figure.panels[0][0].get_ylabel()) == ("anterior (mm)", "vertical (mm)")
    figure.show(SWEEP_FRAMES // 2)
    np.testing.assert_allclose(np.column_stack(figure.panels[0][2].get_data()), sweep.positions[SWEEP_FRAMES // 2])


def test_the_gif_holds_every_frame_in_order_loops_and_is_reproducible(model, tmp_path):
    sweep = component_sweep(model, 0, markers=MARKERS, n_dims=3)
    images = animation_images(sweep, mesh_triangles(MARKERS, sweep.neutral), title="guided: jaw")
    path = tmp_path / "jaw.gif"
    write_gif(path, images)
    data = path.read_bytes()
    assert len(data) < 500_000
    assert gif_bytes(images) == data  # the same frames give the same bytes
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == SWEEP_FRAMES
        assert gif.size == images[0].size
        assert gif.info["loop"] == 0
        decoded_frames = []
        for frame in range(gif.n_frames):
            gif.seek(frame)
            assert gif.info["duration"] == FRAME_DURATION_MS
            decoded_frames.append(np.asarray(gif.convert("RGB"), dtype=float))
    rendered = [np.asarray(image, dtype=float) for image in images]
    # Each GIF frame, up to the 32-colour palette, is closest to its own rendered frame among the
    # frames of the way up (the way back repeats them: frame k looks like frame n - k).
    half = SWEEP_FRAMES // 2 + 1
    for frame in range(half):
        distances = [np.abs(decoded_frames[frame] - rendered[other]).mean() for other in range(half)]
        assert int(np.argmin(distances)) == frame, (frame, distances)
        np.testing.assert_array_equal(decoded_frames[frame], decoded_frames[(SWEEP_FRAMES - frame) % SWEEP_FRAMES])


def test_a_model_is_animated_component_by_component_over_its_one_mesh(model, tmp_path):
    path = tmp_path / "model.json"
    model.save(path, markers=MARKERS, n_dims=3)
    loaded = Model.load(path)
    animations = list(model_animations(loaded, name="toy", dpi=20))
    assert [animation.slug for animation in animations] == ["1-jaw-open-close", "2-lip-spread-round", "3-rest"]
    assert [animation.title for animation in animations] == [
        "toy: component 1, jaw open/close", "toy: component 2, lip spread/round", "toy: component 3, rest"
    ]
    mesh = model_triangles(loaded)
    for component, animation in enumerate(animations):
        sweep = component_sweep(loaded, component)
        np.testing.assert_array_equal(animation.sweep.positions, sweep.positions)
        assert animation.n_triangles == len(mesh) and len(animation.images) == SWEEP_FRAMES
        # The recording is the sweep, under the animation's title.
        assert animation.recording.source == animation.title and animation.recording.markers == MARKERS
        np.testing.assert_array_equal(animation.recording.coords, sweep.positions)
    # The frames are those drawn over the model's mesh: the neutral face's, or config's.
    drawn = animation_images(component_sweep(loaded, 0), mesh, title=animations[0].title, dpi=20)
    assert gif_bytes(animations[0].images) == gif_bytes(drawn)
    lips = [["ULC", "LCL", "LLC"], ["ULC", "LLC", "LCR"]]
    first = next(model_animations(loaded, name="toy", triangles=lips, dpi=20))
    drawn = animation_images(component_sweep(loaded, 0), [[3, 5, 4], [3, 4, 6]], title=first.title, dpi=20)
    assert first.n_triangles == 2 and gif_bytes(first.images) == gif_bytes(drawn)
    with pytest.raises(ValueError, match=r"figures\.mesh_triangles\[0\]: marker 'CHIN2' is not one of the model's markers"):
        next(model_animations(loaded, name="toy", triangles=[["ULC", "CHIN2", "LLC"]]))


def test_gif_bytes_refuses_images_of_different_sizes():
    with pytest.raises(ValueError, match="the images differ in size"):
        gif_bytes([Image.new("RGB", (10, 10)), Image.new("RGB", (10, 12))])
    with pytest.raises(ValueError, match="duration_ms must be a multiple of 10"):
        gif_bytes([Image.new("RGB", (10, 10))], duration_ms=85)


# --------------------------------------------------------------------------------------------
# Exports
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix, tolerance_mm", [(".c3d", 1e-4), (".trc", 1e-6)])
def test_the_exported_sweep_reads_back_with_the_projects_readers(model, tmp_path, suffix, tolerance_mm):
    sweep = component_sweep(model, 1, markers=MARKERS, n_dims=3)
    path = tmp_path / f"sweep{suffix}"
    (write_c3d if suffix == ".c3d" else write_trc)(path, sweep_recording(sweep))
    recording = read_recording(path)
    assert recording.markers == MARKERS
    assert recording.rate_hz == pytest.approx(sweep.rate_hz)
    np.testing.assert_allclose(recording.coords, sweep.positions, rtol=0, atol=tolerance_mm)


def test_a_two_dimensional_sweep_is_exported_with_z_zero(tmp_path):
    model = fitted_model(n_dims=2)
    sweep = component_sweep(model, 0, markers=MARKERS, n_dims=2)
    write_c3d(tmp_path / "sweep.c3d", sweep_recording(sweep))
    recording = read_recording(tmp_path / "sweep.c3d")
    np.testing.assert_allclose(recording.coords[:, :, :2], sweep.positions, atol=1e-4)
    np.testing.assert_array_equal(recording.coords[:, :, 2], 0.0)
