import json
import subprocess
import sys

import numpy as np
import pytest
from oracle import naive_fit

from gnome import Model
from gnome.model import NUMPY_MAX_GUIDE_COLUMNS, NUMPY_MAX_VALUES, guide_columns

# Every engine and, for the compiled one, both ways of finding plain directions.
ENGINES = {
    "numpy": dict(solver="numpy"),
    "compiled, covariance": dict(solver="compiled", covariance=True),
    "compiled, Lanczos": dict(solver="compiled", covariance=False),
}


def correlated_data(n_frames=400, n_vars=12, seed=0):
    rng = np.random.default_rng(seed)
    latent = rng.normal(size=(n_frames, 3))
    mixing = rng.normal(size=(3, n_vars))
    # A quadratic and a cubic term make the polynomial models matter.
    nonlinear = np.column_stack([latent[:, 0] ** 2, latent[:, 1] ** 3]) @ rng.normal(size=(2, n_vars))
    return latent @ mixing + 0.3 * nonlinear + 0.05 * rng.normal(size=(n_frames, n_vars))


def test_plain_linear_equals_pca_by_svd():
    X = correlated_data()
    model = Model(6).fit(X)
    centred = X - X.mean(axis=0)
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    expected = np.cumsum(singular[:6] ** 2) / np.sum(singular**2)
    np.testing.assert_allclose(model.variance_explained_, expected, rtol=0, atol=1e-9)
    for k in range(6):
        assert abs(abs(model.directions_[k] @ vt[k]) - 1) < 1e-9


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("degree", [1, 2, 3, 5])
@pytest.mark.parametrize("guided", [False, True])
def test_model_equals_naive_algorithm(degree, guided, engine):
    X = correlated_data(seed=degree)
    guides = [[0, 1, 2], [3, 4], [5, 6, 7, 8], [9, 10, 11]] if guided else None
    model = Model(4, degree=degree, guides=guides, **ENGINES[engine]).fit(X)
    assert model.fit_solver_ == ENGINES[engine]["solver"]
    total, remaining, scores, _ = naive_fit(X, 4, degree, guides)
    np.testing.assert_allclose(model.variance_explained_, 1 - remaining / total, rtol=1e-9)
    ours = model.transform(X)
    for k in range(4):
        sign = np.sign(ours[:, k] @ scores[:, k])
        np.testing.assert_allclose(ours[:, k], sign * scores[:, k], rtol=1e-7, atol=1e-9 * np.abs(scores).max())


@pytest.mark.parametrize("guided", [False, True])
def test_cubic_never_below_linear_in_sample(guided):
    X = correlated_data(seed=3)
    guides = [[0, 1, 2], [3, 4, 5], [6, 7], [8, 9, 10]] if guided else None
    linear = Model(4, degree=1, guides=guides).fit(X)
    cubic = Model(4, degree=3, guides=guides).fit(X)
    # Component 1 shares its direction, so the cubic fit is a superset of the linear one.
    assert cubic.variance_explained_[0] >= linear.variance_explained_[0] - 1e-12
    assert cubic.variance_explained_[0] > linear.variance_explained_[0] + 1e-3
    assert np.all(cubic.variance_explained_ >= linear.variance_explained_ - 1e-9)


def test_guided_direction_depends_only_on_guide_columns():
    X = correlated_data(seed=4)
    guides = [[0, 1, 2]]
    base = Model(1, degree=3, guides=guides).fit(X)
    changed = X.copy()
    rng = np.random.default_rng(9)
    changed[:, 3:] = rng.normal(size=(X.shape[0], X.shape[1] - 3)) * 10
    other = Model(1, degree=3, guides=guides).fit(changed)
    np.testing.assert_allclose(base.directions_[0], other.directions_[0], atol=1e-12)
    # The regression on the score reaches the other columns, so those differ.
    assert not np.allclose(base.coefficients_[0], other.coefficients_[0])


def test_transform_then_inverse_gives_the_reconstruction_of_fit():
    X = correlated_data(seed=5)
    model = Model(3, degree=3, guides=[[0, 1], [2, 3, 4], [5, 6]]).fit(X)
    reconstruction = model.inverse_transform(model.transform(X))
    residual = X - reconstruction
    centred = X - X.mean(axis=0)
    ve = 1 - np.sum(residual**2) / np.sum(centred**2)
    assert ve == pytest.approx(model.variance_explained_[-1], abs=1e-10)


def test_save_and_load_give_the_same_model(tmp_path):
    X = correlated_data(seed=6)
    model = Model(3, degree=3, guides=[[0, 1, 2], [3, 4, 5], [6, 7, 8]], component_names=["a", "b", "c"]).fit(X)
    path = tmp_path / "model.json"
    model.save(path, markers=["m1", "m2", "m3", "m4"], guide_axes=["xyz", "xyz", "xyz"])
    loaded = Model.load(path)
    new = correlated_data(n_frames=50, seed=7)
    np.testing.assert_allclose(loaded.transform(new), model.transform(new), rtol=0, atol=1e-12)
    scores = model.transform(new)
    np.testing.assert_allclose(loaded.inverse_transform(scores), model.inverse_transform(scores), atol=1e-12)
    document = json.loads(path.read_text())
    assert document["markers"] == ["m1", "m2", "m3", "m4"]
    assert document["components"][1]["guide_markers"] == ["m2"]
    assert document["components"][0]["name"] == "a"


def test_load_refuses_other_files(tmp_path):
    path = tmp_path / "model.json"
    path.write_text('{"format": "other"}')
    with pytest.raises(ValueError, match="not a gnome-model file"):
        Model.load(path)
    path.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        Model.load(path)


def test_bad_input_is_refused_before_work():
    X = correlated_data()
    bad = X.copy()
    bad[5, 2] = np.nan
    with pytest.raises(ValueError, match="NaN or inf values .first at frame 5, column 2"):
        Model(2).fit(bad)
    with pytest.raises(ValueError, match="component 1: guide columns are empty"):
        Model(1, guides=[[]]).fit(X)
    with pytest.raises(ValueError, match=r"component 2: guide columns \[40\] are out of range"):
        Model(2, guides=[[0], [40]]).fit(X)
    with pytest.raises(ValueError, match="degree must be an integer from 1 to 5"):
        Model(2, degree=6).fit(X)
    with pytest.raises(ValueError, match="n_components=20 is larger than possible"):
        Model(20).fit(X)
    with pytest.raises(ValueError, match="frames, but a degree-3 regression needs at least 5"):
        Model(1, degree=3).fit(X[:4])
    constant = X.copy()
    constant[:, 0] = 1.0
    with pytest.raises(ValueError, match="component 1 .'jaw'.: the guide columns \\[0\\] have no variance"):
        Model(1, guides=[[0]], component_names=["jaw"]).fit(constant)


def test_guide_columns_name_the_missing_marker():
    assert guide_columns(["A", "B", "C"], ["B", "C"], "yz").tolist() == [4, 5, 7, 8]
    with pytest.raises(ValueError, match="guide set 'paper', component 'jaw': marker 'CHN' is not in the data"):
        guide_columns(["A", "B"], ["CHN"], context="guide set 'paper', component 'jaw'")
    with pytest.raises(ValueError, match="names no markers"):
        guide_columns(["A"], [], context="jaw")
    with pytest.raises(ValueError, match="axis 'w' is not one of"):
        guide_columns(["A"], ["A"], "w", context="jaw")


@pytest.mark.parametrize("degree", [1, 3])
def test_float32_input_gives_the_float64_result_of_its_values(degree):
    X = (correlated_data(seed=11) + 1600.0).astype(np.float32)
    model = Model(3, degree=degree, guides=[[0, 1, 2], [3, 4, 5], [6, 7]]).fit(X)
    total, remaining, _, _ = naive_fit(X.astype(np.float64), 3, degree, [[0, 1, 2], [3, 4, 5], [6, 7]])
    np.testing.assert_allclose(model.variance_explained_, 1 - remaining / total, rtol=1e-9)


def test_new_frames_are_encoded_as_in_fitting():
    X = correlated_data(seed=12)
    guides = [[0, 1, 2], [3, 4], [5, 6, 7]]
    model = Model(3, degree=3, guides=guides).fit(X[:300])
    new = X[300:]
    # The naive encoding: score on the residual, subtract the score polynomial, next.
    residual = new - model.mean_
    for k, columns in enumerate(guides):
        score = residual[:, columns] @ model.directions_[k]
        np.testing.assert_allclose(model.transform(new)[:, k], score, rtol=1e-10, atol=1e-10)
        residual = residual - model._basis(score, k) @ model.coefficients_[k]


@pytest.mark.parametrize("other", ["compiled, covariance", "compiled, Lanczos"])
def test_plain_directions_of_every_engine_agree(other):
    X = correlated_data(n_frames=300, n_vars=60, seed=13)
    by_numpy = Model(4, degree=3, solver="numpy").fit(X)
    by_other = Model(4, degree=3, **ENGINES[other]).fit(X)
    np.testing.assert_allclose(by_other.variance_explained_, by_numpy.variance_explained_, rtol=1e-10)
    for a, b in zip(by_other.directions_, by_numpy.directions_):
        np.testing.assert_allclose(a, b, atol=1e-8)


def test_auto_takes_the_numpy_engine_up_to_the_threshold_and_the_compiled_one_above():
    n_vars = 20
    small = correlated_data(n_frames=NUMPY_MAX_VALUES // n_vars, n_vars=n_vars, seed=18)
    large = correlated_data(n_frames=NUMPY_MAX_VALUES // n_vars + 1, n_vars=n_vars, seed=18)
    assert Model(2).fit(small).fit_solver_ == "numpy"
    assert Model(2).fit(large).fit_solver_ == "compiled"
    # A plain model decomposes all columns' covariance: wide data go to the compiled engine,
    # while a guided model of the same data, whose guides are narrow, stays with numpy.
    wide = correlated_data(n_frames=200, n_vars=NUMPY_MAX_GUIDE_COLUMNS + 1, seed=18)
    assert Model(2).fit(wide).fit_solver_ == "compiled"
    assert Model(2, guides=[[0, 1, 2], [3, 4, 5]]).fit(wide).fit_solver_ == "numpy"
    # Without the covariance only the compiled engine can fit, whatever the size.
    assert Model(2, covariance=False).fit(small[:100]).fit_solver_ == "compiled"
    # Asked for, either engine fits at any size.
    assert Model(2, solver="compiled").fit(small[:100]).fit_solver_ == "compiled"
    assert Model(2, solver="numpy").fit(large).fit_solver_ == "numpy"


def test_a_loaded_model_does_not_know_its_engine(tmp_path):
    model = Model(2, degree=3).fit(correlated_data(seed=19))
    assert model.fit_routes_ == ("qr", "qr")
    model.save(tmp_path / "model.json")
    loaded = Model.load(tmp_path / "model.json")
    assert loaded.fit_solver_ is None and loaded.fit_routes_ is None


def test_solver_and_covariance_are_checked_before_any_work():
    X = correlated_data()
    with pytest.raises(ValueError, match="solver must be one of 'auto', 'numpy', 'compiled', got 'covariance'"):
        Model(2, solver="covariance").fit(X)
    with pytest.raises(ValueError, match="solver must be one of .*, got None"):
        Model(2, solver=None).fit(X)
    with pytest.raises(ValueError, match="covariance must be 'auto', True or False, got 'yes'"):
        Model(2, covariance="yes").fit(X)
    with pytest.raises(ValueError, match="covariance must be 'auto', True or False, got 1"):
        Model(2, covariance=1).fit(X)
    with pytest.raises(ValueError, match="covariance=False needs solver='compiled'"):
        Model(2, solver="numpy", covariance=False).fit(X)
    # Refused before the data are read: the same error for data that are no array at all.
    with pytest.raises(ValueError, match="solver must be one of"):
        Model(2, solver="fast").fit("not data")


def test_a_fit_of_the_studys_size_never_imports_numba():
    # A fresh process: the study's size (frames x 27 markers x 3 axes), guided and cubic.
    code = """
import sys
import numpy as np
from gnome import Model
rng = np.random.default_rng(0)
X = rng.normal(size=(5661, 81)) + 1600.0
model = Model(6, degree=3, guides=[list(range(3 * k, 3 * k + 9)) for k in range(6)]).fit(X)
Model(6, degree=3).fit(X)
print(model.fit_solver_, "numba" in sys.modules, "gnome._engine" in sys.modules)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["numpy", "False", "False"]


def test_degree_one_is_the_linear_model_and_higher_degrees_never_explain_less():
    X = correlated_data(seed=14)
    guides = [[0, 1, 2], [3, 4, 5], [6, 7], [8, 9, 10]]
    by_degree = {d: Model(4, degree=d, guides=guides).fit(X) for d in range(1, 6)}
    linear = Model(4, guides=guides).fit(X)
    np.testing.assert_allclose(by_degree[1].variance_explained_, linear.variance_explained_, rtol=0, atol=0)
    for d in range(1, 5):
        # The first component shares its direction, so a higher degree is a superset.
        assert by_degree[d + 1].variance_explained_[0] >= by_degree[d].variance_explained_[0] - 1e-12
        # At every later step, on the same residual, the higher degree explains at least as
        # much; cumulative totals of different degrees follow different residuals.
        scores = by_degree[d].transform(X)
        for k in range(1, 4):
            residual = X - by_degree[d].inverse_transform(scores[:, :k])
            lower = Model(1, degree=d, guides=[guides[k]]).fit(residual)
            higher = Model(1, degree=d + 1, guides=[guides[k]]).fit(residual)
            assert higher.variance_explained_[0] >= lower.variance_explained_[0] - 1e-12


def test_a_score_with_too_few_distinct_values_is_refused():
    rng = np.random.default_rng(15)
    X = rng.normal(size=(100, 4))
    X[:, 0] = np.repeat([0.0, 1.0], 50)  # the guide takes two values only
    with pytest.raises(ValueError, match="component 1: its score takes fewer than 4 distinct values"):
        Model(1, degree=3, guides=[[0]]).fit(X)
    Model(1, degree=1, guides=[[0]]).fit(X)  # a line through two values is fine


def test_a_guide_fully_explained_by_earlier_components_is_refused():
    rng = np.random.default_rng(16)
    latent = rng.normal(size=200)
    X = np.column_stack([latent, 2 * latent, rng.normal(size=200)])
    with pytest.raises(ValueError, match=r"component 2: the guide columns \[1\] have no variance left"):
        Model(2, guides=[[0], [1]]).fit(X)


def test_beyond_the_training_range_a_component_continues_linearly():
    X = correlated_data(seed=17)
    cubic = Model(1, degree=3, guides=[[0, 1, 2]]).fit(X)
    low, high = cubic.score_min_[0], cubic.score_max_[0]
    inside = np.linspace(low, high, 7)
    z = (inside - cubic.score_mean_[0]) / cubic.score_std_[0]
    np.testing.assert_array_equal(cubic._basis(inside, 0), np.vander(z, 4, increasing=True))
    # Past the end, the reconstruction moves along a straight line: equal steps, equal moves.
    beyond = high + cubic.score_std_[0] * np.array([1.0, 2.0, 3.0])
    positions = cubic.inverse_transform(beyond[:, None])
    np.testing.assert_allclose(positions[2] - positions[1], positions[1] - positions[0], atol=1e-9)
    step = cubic.coefficients_[0][1]  # the linear coefficient, per unit of z
    np.testing.assert_allclose(positions[1] - positions[0], step, atol=1e-9)
    # A linear model is its own continuation.
    linear = Model(1, degree=1, guides=[[0, 1, 2]]).fit(X)
    far = np.array([[10 * linear.score_max_[0]]])
    expected = linear.mean_ + linear.coefficients_[0][0] + linear.coefficients_[0][1] * (
        (far[0, 0] - linear.score_mean_[0]) / linear.score_std_[0]
    )
    np.testing.assert_allclose(linear.inverse_transform(far)[0], expected, atol=1e-9)
