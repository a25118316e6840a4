"""Tests of gnome.mesh: the triangles over the markers, from config or from the neutral face,
and that the geometry loads without matplotlib."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from gnome import Model, synth
from gnome.mesh import (
    PROFILE_DUPLICATE_MM,
    as_triangles,
    face_mesh,
    head_origin,
    mesh_edges,
    mesh_triangles,
    model_triangles,
    near_side_markers,
    neutral_face,
    profile_mesh,
)
from samples import FACE, FACE_MARKERS as MARKERS


def saved_model(tmp_path, n_dims=3):
    """A linear model of the made-up face moved along two directions, saved and loaded as a model file."""
    rng = np.random.default_rng(3)
    neutral = FACE if n_dims == 3 else FACE[:, [0, 2]]
    moves = rng.normal(size=(2, *neutral.shape))
    weights = rng.normal(size=(200, 2))
    coords = neutral + np.einsum("fk,kmd->fmd", weights, moves) + rng.normal(scale=0.01, size=(200, *neutral.shape))
    model = Model(2).fit(coords.reshape(200, -1))
    path = tmp_path / f"model-{n_dims}d.json"
    model.save(path, markers=MARKERS, n_dims=n_dims)
    return Model.load(path)



def test_face_mesh_on_a_grid_links_only_neighbours_and_covers_every_point():
    spacing = 10.0
    x, z = np.meshgrid(np.arange(6) * spacing, np.arange(5) * spacing)
    points = np.column_stack([x.ravel(), z.ravel()])
    triangles = face_mesh(points)
    edges = mesh_edges(triangles)
    lengths = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    assert lengths.max() <= np.sqrt(2) * spacing + 1e-9
    assert set(triangles.ravel().tolist()) == set(range(len(points)))
    # A 6 x 5 grid has 5 x 4 cells of two triangles each.
    assert len(triangles) == 2 * 5 * 4


def test_face_mesh_does_not_bridge_a_concave_gap():
    # A "C" of grid points: columns 0-1 full height, rows 0-1 and 5-6 full width, a gap between.
    points = [(i, j) for i in range(7) for j in range(7) if i <= 1 or j <= 1 or j >= 5]
    points = np.array(points, dtype=float) * 10.0
    triangles = face_mesh(points)
    edges = mesh_edges(triangles)
    lower_arm, upper_arm = points[:, 1] <= 10.0, points[:, 1] >= 50.0
    across = (lower_arm[edges[:, 0]] & upper_arm[edges[:, 1]]) | (upper_arm[edges[:, 0]] & lower_arm[edges[:, 1]])
    assert not across.any()
    centroids = points[triangles].mean(axis=1)
    assert not np.any((centroids[:, 0] > 20.0) & (centroids[:, 1] > 10.0) & (centroids[:, 1] < 50.0))
    assert set(triangles.ravel().tolist()) == set(range(len(points)))


def test_face_mesh_keeps_an_isolated_marker_on_the_mesh():
    x, z = np.meshgrid(np.arange(4) * 10.0, np.arange(4) * 10.0)
    points = np.vstack([np.column_stack([x.ravel(), z.ravel()]), [[15.0, 120.0]]])
    triangles = face_mesh(points)
    assert len(points) - 1 in set(triangles.ravel().tolist())


def test_mesh_edges_are_unique_and_sorted():
    edges = mesh_edges(np.array([[2, 0, 1], [1, 2, 3]]))
    np.testing.assert_array_equal(edges, [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]])
    assert mesh_edges(np.empty((0, 3), dtype=int)).shape == (0, 2)


def test_face_mesh_refuses_bad_points():
    with pytest.raises(ValueError, match=r"face_mesh: points_2d must have shape \(n_markers, 2\), got \(4, 3\)"):
        face_mesh(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="face_mesh: points_2d cannot be triangulated"):
        face_mesh(np.column_stack([np.arange(5.0), 2 * np.arange(5.0)]))
    with pytest.raises(ValueError, match="face_mesh: points_2d needs at least 3 points"):
        face_mesh(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="face_mesh: points_2d holds duplicate points"):
        face_mesh(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]]))


def test_mesh_edges_refuses_bad_shape():
    with pytest.raises(ValueError, match=r"triangles must have shape \(n_triangles, 3\), got \(2, 2\)"):
        mesh_edges(np.zeros((2, 2), dtype=int))


def test_the_mesh_of_a_config_triangle_list_indexes_the_named_markers():
    triangles = mesh_triangles(MARKERS, FACE, [["ULC", "LCL", "LLC"], ["ULC", "LLC", "LCR"], ["LLC", "CHN", "LCL"]])
    np.testing.assert_array_equal(triangles, [[3, 5, 4], [3, 4, 6], [4, 7, 5]])
    assert mesh_triangles(MARKERS, FACE, []).shape == (0, 3)


def test_without_a_triangle_list_the_neutral_face_is_triangulated_in_the_frontal_view():
    np.testing.assert_array_equal(mesh_triangles(MARKERS, FACE), face_mesh(FACE[:, [0, 2]]))
    planar = FACE[:, [0, 2]]
    np.testing.assert_array_equal(mesh_triangles(MARKERS, planar), face_mesh(planar))


def test_a_triangle_list_naming_an_unknown_marker_is_refused_with_the_name():
    with pytest.raises(ValueError, match=r"figures\.mesh_triangles\[1\]: marker 'CHIN2' is not one of the model's markers \(markers are: FHL, FHR"):
        mesh_triangles(MARKERS, FACE, [["ULC", "LCL", "LLC"], ["ULC", "CHIN2", "LCR"]])
    with pytest.raises(ValueError, match=r"figures\.mesh_triangles\[0\]: a triangle names 3 markers, got \['ULC', 'LLC'\]"):
        mesh_triangles(MARKERS, FACE, [["ULC", "LLC"]])
    with pytest.raises(ValueError, match=r"figures\.mesh_triangles\[0\]: a triangle names 3 different markers"):
        mesh_triangles(MARKERS, FACE, [["ULC", "LLC", "ULC"]])


def test_as_triangles_refuses_what_is_not_a_triangle_list_of_the_markers():
    np.testing.assert_array_equal(as_triangles([[0, 1, 2.0]], "f", 3), [[0, 1, 2]])
    assert as_triangles([], "f").shape == (0, 3)
    with pytest.raises(ValueError, match=r"f: triangles must have shape \(n_triangles, 3\), got \(1, 2\)"):
        as_triangles([[0, 1]], "f")
    with pytest.raises(ValueError, match="f: triangles must hold integer marker indices"):
        as_triangles([[0, 1, 1.5]], "f")
    with pytest.raises(ValueError, match=r"f: triangles must index markers 0\.\.2, got indices 0\.\.3"):
        as_triangles([[0, 1, 3]], "f", 3)


@pytest.mark.parametrize("n_dims", [3, 2])
def test_the_model_mesh_is_the_neutral_face_triangulated_or_the_config_list(tmp_path, n_dims):
    model = saved_model(tmp_path, n_dims)
    neutral = neutral_face(model)
    zeros = np.zeros((1, len(model.directions_)))
    np.testing.assert_array_equal(neutral, model.inverse_transform(zeros)[0].reshape(len(MARKERS), n_dims))
    frontal = neutral[:, [0, 2]] if n_dims == 3 else neutral
    np.testing.assert_array_equal(model_triangles(model), face_mesh(frontal))
    config = [["ULC", "LCL", "LLC"], ["ULC", "LLC", "LCR"]]
    np.testing.assert_array_equal(model_triangles(model, config), [[3, 5, 4], [3, 4, 6]])
    mesh_file = tmp_path / "mesh.txt"
    mesh_file.write_text("# lips\nULC LCL LLC\nULC LLC LCR\n")
    np.testing.assert_array_equal(model_triangles(model, str(mesh_file)), [[3, 5, 4], [3, 4, 6]])


def test_the_model_mesh_needs_the_marker_names(tmp_path):
    model = Model(2).fit(np.random.default_rng(0).normal(size=(50, FACE.size)))
    with pytest.raises(ValueError, match="model_triangles: the model names no markers; pass markers="):
        model_triangles(model)
    np.testing.assert_array_equal(model_triangles(model, markers=MARKERS), face_mesh(neutral_face(model)[:, [0, 2]]))


def test_the_mesh_loads_without_matplotlib():
    script = "import json, sys; import gnome.mesh; print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')))"
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert json.loads(completed.stdout) == []


# --------------------------------------------------------------------------------------------
# The profile mesh and the head-centred origin
# --------------------------------------------------------------------------------------------

SIMULATED = np.array([synth.NEUTRAL_FACE[name] for name in synth.MARKERS])


def _orientation(a, b, c):
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def crossing_edges(points, triangles) -> list[tuple[int, int, int, int]]:
    """Pairs of mesh edges without a shared marker that cross each other in the plane of ``points``."""
    edges = mesh_edges(triangles)
    crossings = []
    for i, (a, b) in enumerate(edges):
        for c, d in edges[i + 1:]:
            if len({a, b, c, d}) < 4:
                continue
            p, q, r, s_ = points[a], points[b], points[c], points[d]
            if (_orientation(p, q, r) * _orientation(p, q, s_) < 0) and (_orientation(r, s_, p) * _orientation(r, s_, q) < 0):
                crossings.append((a, b, c, d))
    return crossings


def assert_valid_triangulation(points, triangles, tolerance=1e-9):
    """A valid triangulation of the plane of ``points`` (n, 2): counter-clockwise triangles of positive
    area, no two edges crossing and no used point inside another triangle."""
    corners = points[triangles]
    areas = _orientation(corners[:, 0], corners[:, 1], corners[:, 2]) / 2
    assert np.all(areas > tolerance), f"triangles of zero or negative area: {triangles[areas <= tolerance].tolist()}"
    assert crossing_edges(points, triangles) == []
    used = np.unique(triangles)
    for triangle, (a, b, c) in zip(triangles, corners):
        others = np.setdiff1d(used, triangle)
        inside = ((_orientation(a, b, points[others]) > tolerance) & (_orientation(b, c, points[others]) > tolerance)
                  & (_orientation(c, a, points[others]) > tolerance))
        assert not inside.any(), f"markers {others[inside].tolist()} lie inside triangle {triangle.tolist()}"


def test_the_profile_mesh_triangulates_the_near_side_in_the_profile_plane():
    triangles = profile_mesh(SIMULATED)
    plane = SIMULATED[:, [1, 2]]
    assert_valid_triangulation(plane, triangles)
    used = set(np.unique(triangles).tolist())
    near = set(np.flatnonzero(near_side_markers(SIMULATED)).tolist())
    # Every marker of the left side and the midline is on the mesh, no marker of the right side.
    assert used == near
    assert {synth.MARKERS[i] for i in used} >= {"LTMP", "FHC", "NSR", "ULC", "LLC", "LMC", "CHN", "SUB1", "SUB2"}
    assert not {synth.MARKERS[i] for i in used} & {"RTMP", "RMC", "RJAW", "ULR"}
    # The frontal mesh seen from the side, which Figure 3 drew before, is the tangle this replaces.
    assert crossing_edges(plane, face_mesh(SIMULATED[:, [0, 2]]))


def test_the_profile_mesh_is_the_face_mesh_of_the_near_side_in_marker_order():
    near = np.flatnonzero(near_side_markers(SIMULATED))
    np.testing.assert_array_equal(profile_mesh(SIMULATED), near[face_mesh(SIMULATED[near][:, [1, 2]])])


def test_the_profile_mesh_leaves_out_a_marker_on_top_of_another_and_degenerate_sides():
    points = SIMULATED.copy()
    lcr = synth.MARKERS.index("LLL")
    points[lcr, 1:] = points[synth.MARKERS.index("LLC"), 1:] + PROFILE_DUPLICATE_MM / 4
    triangles = profile_mesh(points)
    assert lcr not in triangles
    assert_valid_triangulation(points[:, [1, 2]], triangles)
    # Fewer than three points, or all on one line, in the profile plane: no mesh, markers only.
    assert profile_mesh(np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 1.0], [-40.0, 5.0, 5.0]])).shape == (0, 3)
    line = np.column_stack([np.zeros(5), np.arange(5.0), 2 * np.arange(5.0)])
    assert profile_mesh(line).shape == (0, 3)
    with pytest.raises(ValueError, match=r"profile_mesh: neutral must have shape \(n_markers, 3\), got \(4, 2\)"):
        profile_mesh(np.zeros((4, 2)))


@settings(max_examples=40, deadline=None)
@given(arrays(np.int64, st.tuples(st.integers(4, 25), st.just(3)), elements=st.integers(-1000, 1000)))
def test_any_profile_mesh_is_a_valid_triangulation_of_the_profile_plane(tenths_mm):
    # Marker positions as motion capture stores them, to 0.1 mm; several may share a line or a point.
    points = tenths_mm / 10.0
    triangles = profile_mesh(points)
    assert set(np.unique(triangles).tolist()) <= set(np.flatnonzero(near_side_markers(points)).tolist())
    assert_valid_triangulation(points[:, [1, 2]], triangles, tolerance=0.0)


def test_the_head_origin_is_the_centroid_of_the_reference_markers():
    markers = list(synth.MARKERS)
    origin, description = head_origin(SIMULATED, markers, ["RTMP", "LTMP", "FHC", "NSR"])
    np.testing.assert_allclose(origin, [0.0, (-55.0 - 55.0 - 6.0 + 0.0) / 4, (10.0 + 10.0 + 48.0 + 0.0) / 4])
    assert description == "centroid of the head reference markers RTMP, LTMP, FHC, NSR"
    # Without reference markers, or for head-corrected data (alignment none), the centroid of the face.
    for references, method, reason in [([], "kabsch", "no head reference markers"),
                                       (["RTMP"], "none", "alignment.method none: head-corrected data")]:
        origin, description = head_origin(SIMULATED, markers, references, alignment_method=method)
        np.testing.assert_allclose(origin, SIMULATED.mean(axis=0))
        assert description == f"centroid of all markers of the neutral face ({reason})"
    np.testing.assert_allclose(head_origin(SIMULATED[:, 1:])[0], SIMULATED[:, 1:].mean(axis=0))


def test_the_head_origin_refuses_a_reference_marker_the_model_lacks():
    markers = list(synth.MARKERS)
    with pytest.raises(ValueError, match=r"head_origin: alignment\.reference_markers: marker 'TMP' is not one of "
                                         r"the model's markers \(markers are: RTMP, LTMP, FHC"):
        head_origin(SIMULATED, markers, ["RTMP", "TMP"])
    with pytest.raises(ValueError, match=r"head_origin: alignment\.reference_markers name markers, so the marker "
                                         r"names are needed \(pass markers=\)"):
        head_origin(SIMULATED, None, ["RTMP"])
    with pytest.raises(ValueError, match=r"head_origin: alignment\.reference_markers must be a list of marker names, got 'RTMP'"):
        head_origin(SIMULATED, markers, "RTMP")
    with pytest.raises(ValueError, match="head_origin: 29 marker names for 30 rows of neutral"):
        head_origin(SIMULATED, markers[:-1], ["RTMP"])
