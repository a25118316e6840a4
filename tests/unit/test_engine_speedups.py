"""The fast paths of the fitting engine give the naive algorithm's numbers, in bounded memory."""

import tracemalloc
from math import factorial

import numpy as np
import pytest
from numpy.polynomial.hermite_e import hermeval
from oracle import naive_fit
from threadpoolctl import threadpool_info, threadpool_limits

from gnome import Model, _engine, _kernels


def marker_like(n_frames=600, n_vars=15, seed=0, offset=1600.0):
    """Correlated, curved data far from the origin, as marker coordinates in mm."""
    rng = np.random.default_rng(seed)
    latent = rng.normal(size=(n_frames, 4))
    mixing = rng.normal(size=(4, n_vars))
    curved = np.column_stack([latent[:, 0] ** 2, latent[:, 1] ** 3]) @ rng.normal(size=(2, n_vars))
    return latent @ mixing + 0.3 * curved + 0.05 * rng.normal(size=(n_frames, n_vars)) + offset


def assert_matches_oracle(model, X, guides=None):
    total, remaining, scores, _ = naive_fit(np.asarray(X, dtype=np.float64), model.n_components, model.degree, guides)
    np.testing.assert_allclose(model.variance_explained_, 1 - remaining / total, rtol=1e-9)
    ours = model.transform(X)
    for k in range(model.n_components):
        sign = np.sign(ours[:, k] @ scores[:, k])
        np.testing.assert_allclose(ours[:, k], sign * scores[:, k], rtol=1e-7, atol=1e-9 * np.abs(scores).max())
    np.testing.assert_allclose(model.score_min_, ours.min(axis=0), rtol=1e-9, atol=1e-9 * np.abs(ours).max())
    np.testing.assert_allclose(model.score_max_, ours.max(axis=0), rtol=1e-9, atol=1e-9 * np.abs(ours).max())


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
@pytest.mark.parametrize("solver", ["covariance", "passes"])
def test_plain_models_far_from_the_origin_equal_the_naive_algorithm(degree, solver):
    X = marker_like(seed=degree)
    assert_matches_oracle(Model(4, degree=degree, solver=solver).fit(X), X)


@pytest.mark.parametrize(
    "gram_limit,basis_limit,route",
    [(np.inf, np.inf, "gram"), (0.0, np.inf, "orthonormalised"), (0.0, 0.0, "second pass")],
)
@pytest.mark.parametrize("degree", [3, 5])
@pytest.mark.parametrize("solver", ["covariance", "passes"])
def test_every_route_of_the_polynomial_regression_gives_the_naive_model(monkeypatch, gram_limit, basis_limit, route, degree, solver):
    # The limits send every component down one route: the Gram matrix of the pass, the
    # orthonormalised basis with the pass's products, or a second pass.
    monkeypatch.setattr(_engine, "GRAM_CONDITION_LIMIT", gram_limit)
    monkeypatch.setattr(_engine, "BASIS_CONDITION_LIMIT", basis_limit)
    taken = []
    project = _engine._Residual.project
    gram_regression = _kernels.gram_regression

    def counted_project(self, Q):
        taken.append("second pass")
        return project(self, Q)

    def counted_gram_regression(*arguments):
        result = gram_regression(*arguments)
        taken.append("orthonormalised" if result[0] else "gram")
        return result

    monkeypatch.setattr(_engine._Residual, "project", counted_project)
    monkeypatch.setattr(_kernels, "gram_regression", counted_gram_regression)
    X = marker_like(seed=7)
    assert_matches_oracle(Model(4, degree=degree, solver=solver).fit(X), X)
    # Every second pass was declined by the Gram route first.
    assert route in taken and len(taken) == 4 * (1 + (route == "second pass"))
    assert set(taken) <= {route, "orthonormalised"}


def test_heavy_tailed_scores_take_the_second_pass_and_stay_exact(monkeypatch):
    rng = np.random.default_rng(3)
    X = marker_like(seed=3)
    # A lognormal first component makes the Hermite basis of its score ill-conditioned at degree 5.
    X[:, :5] += 4.0 * np.outer(rng.lognormal(0.0, 1.0, size=X.shape[0]), rng.normal(size=5))
    passes = []
    project = _engine._Residual.project
    monkeypatch.setattr(_engine._Residual, "project", lambda self, Q: passes.append(Q.shape) or project(self, Q))
    assert_matches_oracle(Model(3, degree=5).fit(X), X)
    assert passes == [(6, X.shape[0])]


@pytest.mark.parametrize("degree", [1, 3])
def test_guided_models_far_from_the_origin_equal_the_naive_algorithm(degree):
    X = marker_like(seed=10 + degree)
    guides = [[0, 1, 2], [6, 7, 8], [3, 4], [9, 10, 11, 12]]
    assert_matches_oracle(Model(4, degree=degree, guides=guides).fit(X), X, guides)


def test_linear_model_with_a_guide_of_most_columns_works_on_the_covariance():
    X = marker_like(seed=20)
    guides = [list(range(12)), [12, 13, 14], [0, 5, 9]]
    assert max(len(g) for g in guides) > _engine.MAX_GUIDE_SHARE * X.shape[1]
    assert_matches_oracle(Model(3, guides=guides).fit(X), X, guides)


def test_linear_transform_of_correlated_guides_is_the_sequential_encoding():
    X = marker_like(seed=21)
    guides = [[0, 1, 2], [1, 2, 3], [2, 3, 4, 5]]
    model = Model(3, guides=guides).fit(X[:400])
    new = X[400:]
    residual = new - model.mean_
    for k, columns in enumerate(guides):
        score = residual[:, columns] @ model.directions_[k]
        np.testing.assert_allclose(model.transform(new)[:, k], score, rtol=1e-10, atol=1e-10)
        residual = residual - model._basis(score, k) @ model.coefficients_[k]


@pytest.mark.parametrize("degree", [2, 3, 5])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_the_in_cache_and_streaming_polynomial_passes_equal_the_naive_algorithm(monkeypatch, degree, dtype):
    X = marker_like(seed=60 + degree).astype(dtype)
    assert X.nbytes <= _engine.IN_CACHE_BYTES
    in_cache = Model(4, degree=degree).fit(X)
    # A limit of 0 sends this small X through the fused loop meant for X read from memory.
    monkeypatch.setattr(_engine, "IN_CACHE_BYTES", 0)
    streamed = Model(4, degree=degree).fit(X)
    for model in (in_cache, streamed):
        assert_matches_oracle(model, X)
    np.testing.assert_allclose(streamed.variance_explained_, in_cache.variance_explained_, rtol=1e-12)


@pytest.mark.parametrize(
    "degree,guided,solver",
    [(1, False, "auto"), (3, False, "auto"), (1, True, "auto"), (3, True, "auto"), (3, False, "passes")],
)
def test_strided_and_fortran_ordered_input_gives_the_model_of_its_contiguous_copy(degree, guided, solver):
    # The compiled passes hand C-ordered blocks straight to BLAS and copy all others first.
    wide = marker_like(n_frames=700, n_vars=30, seed=61)
    guides = [[0, 1, 2], [3, 4, 5]] if guided else None
    expected = Model(2, degree=degree, guides=guides, solver=solver).fit(np.ascontiguousarray(wide[:, ::2]))
    for X in (wide[:, ::2], np.asfortranarray(wide[:, ::2])):
        assert not X.flags.c_contiguous
        model = Model(2, degree=degree, guides=guides, solver=solver).fit(X)
        np.testing.assert_allclose(model.variance_explained_, expected.variance_explained_, rtol=1e-12)
        np.testing.assert_allclose(model.score_max_, expected.score_max_, rtol=1e-10)
        for ours, theirs in zip(model.coefficients_, expected.coefficients_):
            np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-11 * np.abs(theirs).max())


@pytest.mark.parametrize("solver", ["covariance", "passes"])
def test_a_plain_score_with_too_few_distinct_values_is_refused(solver):
    rng = np.random.default_rng(62)
    X = np.outer(np.repeat([0.0, 1.0], 50), rng.normal(size=5)) + 1600.0
    with pytest.raises(ValueError, match="component 1: its score takes fewer than 4 distinct values"):
        Model(1, degree=3, solver=solver).fit(X)


def compile_kernels(dtype):
    """Fit once so the compiled loops exist before memory is traced: compiling is not a fit's memory."""
    X = marker_like(n_frames=50, n_vars=6).astype(dtype)
    for degree in (1, 3):
        for guides in (None, [[0, 1, 2]]):
            Model(1, degree=degree, guides=guides).fit(X)


@pytest.mark.parametrize("degree,guided", [(1, False), (3, False), (1, True), (3, True)])
def test_float32_input_is_never_upcast_whole(degree, guided):
    X = marker_like(n_frames=4000, n_vars=90, seed=30).astype(np.float32)
    guides = [[0, 1, 2], [3, 4, 5], [6, 7, 8]] if guided else None
    compile_kernels(X.dtype)
    tracemalloc.start()
    model = Model(3, degree=degree, guides=guides).fit(X)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # A float64 copy of X alone would be 2 X.nbytes.
    assert peak < X.nbytes
    reference = Model(3, degree=degree, guides=guides).fit(X.astype(np.float64))
    np.testing.assert_allclose(model.variance_explained_, reference.variance_explained_, rtol=1e-10)
    for ours, theirs in zip(model.coefficients_, reference.coefficients_):
        np.testing.assert_allclose(ours, theirs, rtol=1e-7, atol=1e-9 * np.abs(theirs).max())


@pytest.mark.parametrize("degree,guided", [(1, False), (3, False), (1, True), (3, True)])
def test_peak_memory_stays_below_one_copy_of_X(degree, guided):
    X = marker_like(n_frames=20000, n_vars=60, seed=31)
    guides = [np.arange(3 * k, 3 * k + 9) for k in range(6)] if guided else None
    compile_kernels(X.dtype)
    tracemalloc.start()
    Model(6, degree=degree, guides=guides).fit(X)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < X.nbytes


@pytest.mark.parametrize(
    "degree,guided,solver", [(1, False, "auto"), (3, False, "auto"), (3, True, "auto"), (3, False, "passes")]
)
def test_fits_are_deterministic_to_the_byte(degree, guided, solver):
    X = marker_like(seed=40)
    guides = [[0, 1, 2], [3, 4, 5], [6, 7, 8]] if guided else None
    first, second = (Model(3, degree=degree, guides=guides, solver=solver).fit(X) for _ in range(2))
    for name in ("mean_", "variance_explained_", "score_min_", "score_max_", "score_mean_", "score_std_"):
        assert getattr(first, name).tobytes() == getattr(second, name).tobytes()
    for a, b in zip(first.coefficients_ + first.directions_, second.coefficients_ + second.directions_):
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("degree,guided,streamed", [(1, False, False), (3, False, False), (3, False, True), (3, True, False)])
def test_fits_are_the_same_to_the_byte_on_one_thread_or_two(monkeypatch, degree, guided, streamed):
    # Blocks and chunks are summed in a fixed order, so Slurm jobs given one core
    # write the same files as a workstation.
    if streamed:
        monkeypatch.setattr(_engine, "IN_CACHE_BYTES", 0)
    X = marker_like(n_frames=20000, n_vars=60, seed=41)
    guides = [np.arange(3 * k, 3 * k + 9) for k in range(3)] if guided else None
    with threadpool_limits(limits=2, user_api="blas"):
        if min(library["num_threads"] for library in threadpool_info() if library["user_api"] == "blas") < 2:
            pytest.skip("needs BLAS on two threads (two cores)")
        two = Model(3, degree=degree, guides=guides).fit(X)
    with threadpool_limits(limits=1, user_api="blas"):
        one = Model(3, degree=degree, guides=guides).fit(X)
    # Both lanes and several chunks of the compiled loops have work.
    assert _engine._lane_rows(X, buffered=False) < X.shape[0]
    assert X.shape[0] > 4 * _kernels.CHUNK_ROWS
    assert two.variance_explained_.tobytes() == one.variance_explained_.tobytes()
    assert two.score_max_.tobytes() == one.score_max_.tobytes()
    for a, b in zip(two.coefficients_ + two.directions_, one.coefficients_ + one.directions_):
        assert a.tobytes() == b.tobytes()


def test_orthonormal_rows_of_an_ill_conditioned_quintic_basis():
    rng = np.random.default_rng(50)
    z = rng.standard_t(3, size=20000)
    z = (z - z.mean()) / z.std()
    powers = np.vander(z, 6, increasing=True).T.copy()
    assert np.linalg.cond(powers.T) > 1e4
    Q, T = _engine._orthonormal_rows(powers)
    np.testing.assert_allclose(Q @ Q.T, np.eye(6), rtol=0, atol=1e-13)
    np.testing.assert_allclose(T.T @ Q, powers, rtol=0, atol=1e-12 * np.abs(powers).max())
    assert np.allclose(T, np.triu(T))


@pytest.mark.parametrize("degree", [1, 3, 5])
def test_monomials_of_a_shifted_score_in_the_hermite_basis(degree):
    # (slope y + intercept)**j against the normalized Hermite polynomials He_k(y) / sqrt(k!).
    slope, intercept = 1.07, -0.03
    y = np.linspace(-4.0, 4.0, 41)
    hermite = np.array([hermeval(y, np.eye(degree + 1)[k]) / np.sqrt(factorial(k)) for k in range(degree + 1)])
    A = _kernels.hermite_monomials(degree + 1, slope, intercept)
    np.testing.assert_allclose(A @ hermite, np.vander(slope * y + intercept, degree + 1, increasing=True).T, rtol=1e-13, atol=1e-12)
    assert np.array_equal(A, np.tril(A))


@pytest.mark.parametrize("n_frames", [1, 2, 1023, 1025, 2 * _kernels.CHUNK_ROWS + 3])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_score_ranges_are_those_of_the_scores(n_frames, dtype):
    # Odd counts leave a last frame alone in its pair, and chunks end mid-pair.
    rng = np.random.default_rng(n_frames)
    X = rng.normal(size=(n_frames, 7)).astype(dtype)
    rows = rng.normal(size=(3, 7))
    constant = rng.normal(size=3)
    low, high = _kernels.score_ranges(X, rows, constant)
    scores = X.astype(np.float64) @ rows.T - constant
    np.testing.assert_allclose(low, scores.min(axis=0), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(high, scores.max(axis=0), rtol=1e-13, atol=1e-13)


def test_a_failed_subset_eigensolver_falls_back_to_the_full_decomposition(monkeypatch):
    X = marker_like(seed=42)
    expected = Model(3, degree=3).fit(X)
    calls = []

    def failing(matrix, **options):
        calls.append(matrix.shape)
        size = matrix.shape[0]
        return np.zeros(size), np.full((size, size), np.nan), 0, None, 1

    monkeypatch.setattr(_engine, "dsyevr", failing)
    model = Model(3, degree=3).fit(X)
    assert calls
    assert_matches_oracle(model, X)
    np.testing.assert_allclose(model.variance_explained_, expected.variance_explained_, rtol=1e-12)
