"""Both engines give the naive algorithm's numbers; the compiled engine's fast paths do so in bounded memory.

Which engine and which route of the least squares a fit took is read from the fitted
attributes ``fit_solver_`` and ``fit_routes_``; data are chosen to take each route.
"""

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


# Every engine and, for the compiled one, both ways of finding plain directions.
ENGINES = {
    "numpy": dict(solver="numpy"),
    "compiled, covariance": dict(solver="compiled", covariance=True),
    "compiled, Lanczos": dict(solver="compiled", covariance=False),
}


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
@pytest.mark.parametrize("engine", ENGINES)
def test_plain_models_far_from_the_origin_equal_the_naive_algorithm(degree, engine):
    X = marker_like(seed=degree)
    model = Model(4, degree=degree, **ENGINES[engine]).fit(X)
    assert model.fit_solver_ == ENGINES[engine]["solver"]
    assert_matches_oracle(model, X)


def with_first_score(distribution, seed):
    """Marker-like data plus a strong first component whose score follows ``distribution``."""
    rng = np.random.default_rng(seed)
    X = marker_like(seed=seed)
    draw = {
        "normal": rng.normal,
        "exponential": rng.exponential,
        "lognormal": lambda size: rng.lognormal(0.0, 1.0, size=size),
    }[distribution]
    X[:, :5] += 6.0 * np.outer(draw(size=X.shape[0]), rng.normal(size=5))
    return X


@pytest.mark.parametrize(
    "distribution,route",
    # A normal score keeps the Hermite basis of the pass nearly orthonormal; a skewed one makes
    # its Gram matrix too ill-conditioned at degree 5; a heavy-tailed one the basis itself.
    [("normal", "gram"), ("exponential", "orthonormalised"), ("lognormal", "second pass")],
)
@pytest.mark.parametrize("covariance", [True, False])
def test_every_route_of_the_polynomial_regression_gives_the_naive_model(distribution, route, covariance):
    X = with_first_score(distribution, seed=0)
    model = Model(3, degree=5, solver="compiled", covariance=covariance).fit(X)
    assert model.fit_routes_[0] == route
    assert_matches_oracle(model, X)
    assert_matches_oracle(Model(3, degree=5, solver="numpy").fit(X), X)


@pytest.mark.parametrize("degree", [1, 3, 5])
@pytest.mark.parametrize("solver", ["numpy", "compiled"])
def test_guided_models_far_from_the_origin_equal_the_naive_algorithm(degree, solver):
    X = marker_like(seed=10 + degree)
    guides = [[0, 1, 2], [6, 7, 8], [3, 4], [9, 10, 11, 12]]
    model = Model(4, degree=degree, guides=guides, solver=solver).fit(X)
    assert model.fit_routes_ == {"numpy": ("qr",) * 4, "compiled": ("guided",) * 4}[solver]
    assert_matches_oracle(model, X, guides)


@pytest.mark.parametrize("solver", ["numpy", "compiled"])
def test_linear_model_with_a_guide_of_most_columns_equals_the_naive_algorithm(solver):
    # The compiled engine fits it from the covariance instead of copying the guide.
    X = marker_like(seed=20)
    guides = [list(range(12)), [12, 13, 14], [0, 5, 9]]
    model = Model(3, guides=guides, solver=solver).fit(X)
    assert model.fit_routes_ == {"numpy": ("qr",) * 3, "compiled": ("covariance",) * 3}[solver]
    assert_matches_oracle(model, X, guides)


@pytest.mark.parametrize("solver", ["numpy", "compiled"])
def test_linear_transform_of_correlated_guides_is_the_sequential_encoding(solver):
    X = marker_like(seed=21)
    guides = [[0, 1, 2], [1, 2, 3], [2, 3, 4, 5]]
    model = Model(3, guides=guides, solver=solver).fit(X[:400])
    new = X[400:]
    residual = new - model.mean_
    for k, columns in enumerate(guides):
        score = residual[:, columns] @ model.directions_[k]
        np.testing.assert_allclose(model.transform(new)[:, k], score, rtol=1e-10, atol=1e-10)
        residual = residual - model._basis(score, k) @ model.coefficients_[k]


def beyond_the_cache(dtype, seed):
    """Marker-like data a little larger than the compiled engine keeps in cache between passes."""
    n_vars = 120
    n_frames = _engine.IN_CACHE_BYTES // (n_vars * np.dtype(dtype).itemsize) + 1000
    X = marker_like(n_frames=n_frames, n_vars=n_vars, seed=seed).astype(dtype)
    assert X.nbytes > _engine.IN_CACHE_BYTES
    return X


@pytest.mark.parametrize("degree", [2, 3, 5])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_the_in_cache_polynomial_pass_equals_the_naive_algorithm(degree, dtype):
    X = marker_like(seed=60 + degree).astype(dtype)
    assert X.nbytes <= _engine.IN_CACHE_BYTES
    assert_matches_oracle(Model(4, degree=degree, solver="compiled").fit(X), X)


@pytest.mark.parametrize("degree", [3, 5])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_the_streaming_polynomial_pass_equals_the_numpy_engine(degree, dtype):
    # X beyond the cache is read from memory once per component, by the fused loop.
    X = beyond_the_cache(dtype, seed=63 + degree)
    streamed = Model(3, degree=degree, solver="compiled").fit(X)
    plain = Model(3, degree=degree, solver="numpy").fit(X)
    np.testing.assert_allclose(streamed.variance_explained_, plain.variance_explained_, rtol=1e-10)
    for ours, theirs in zip(streamed.coefficients_, plain.coefficients_):
        np.testing.assert_allclose(ours, theirs, rtol=1e-8, atol=1e-10 * np.abs(theirs).max())
    for name in ("score_mean_", "score_std_", "score_min_", "score_max_"):
        np.testing.assert_allclose(getattr(streamed, name), getattr(plain, name), rtol=1e-9, atol=1e-9 * plain.score_std_.max())


@pytest.mark.parametrize(
    "degree,guided,engine",
    [
        (1, False, "compiled, covariance"),
        (3, False, "compiled, covariance"),
        (1, True, "compiled, covariance"),
        (3, True, "compiled, covariance"),
        (3, False, "compiled, Lanczos"),
        (3, False, "numpy"),
        (3, True, "numpy"),
    ],
)
def test_strided_and_fortran_ordered_input_gives_the_model_of_its_contiguous_copy(degree, guided, engine):
    # The compiled passes hand C-ordered blocks straight to BLAS and copy all others first.
    wide = marker_like(n_frames=700, n_vars=30, seed=61)
    guides = [[0, 1, 2], [3, 4, 5]] if guided else None
    expected = Model(2, degree=degree, guides=guides, **ENGINES[engine]).fit(np.ascontiguousarray(wide[:, ::2]))
    for X in (wide[:, ::2], np.asfortranarray(wide[:, ::2])):
        assert not X.flags.c_contiguous
        model = Model(2, degree=degree, guides=guides, **ENGINES[engine]).fit(X)
        np.testing.assert_allclose(model.variance_explained_, expected.variance_explained_, rtol=1e-12)
        np.testing.assert_allclose(model.score_max_, expected.score_max_, rtol=1e-10)
        for ours, theirs in zip(model.coefficients_, expected.coefficients_):
            np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-11 * np.abs(theirs).max())


@pytest.mark.parametrize("engine", ENGINES)
def test_a_plain_score_with_too_few_distinct_values_is_refused(engine):
    rng = np.random.default_rng(62)
    X = np.outer(np.repeat([0.0, 1.0], 50), rng.normal(size=5)) + 1600.0
    with pytest.raises(ValueError, match="component 1: its score takes fewer than 4 distinct values"):
        Model(1, degree=3, **ENGINES[engine]).fit(X)


def compile_kernels(dtype):
    """Fit once so the compiled loops exist before memory is traced: compiling is not a fit's memory."""
    X = marker_like(n_frames=50, n_vars=6).astype(dtype)
    for degree in (1, 3):
        for guides in (None, [[0, 1, 2]]):
            Model(1, degree=degree, guides=guides, solver="compiled").fit(X)


@pytest.mark.parametrize("degree,guided", [(1, False), (3, False), (1, True), (3, True)])
def test_float32_input_is_never_upcast_whole(degree, guided):
    X = marker_like(n_frames=4000, n_vars=90, seed=30).astype(np.float32)
    guides = [[0, 1, 2], [3, 4, 5], [6, 7, 8]] if guided else None
    compile_kernels(X.dtype)
    tracemalloc.start()
    model = Model(3, degree=degree, guides=guides, solver="compiled").fit(X)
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
    Model(6, degree=degree, guides=guides, solver="compiled").fit(X)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < X.nbytes


@pytest.mark.parametrize(
    "degree,guided,engine",
    [
        (1, False, "compiled, covariance"),
        (3, False, "compiled, covariance"),
        (3, True, "compiled, covariance"),
        (3, False, "compiled, Lanczos"),
        (3, False, "numpy"),
        (3, True, "numpy"),
    ],
)
def test_fits_are_deterministic_to_the_byte(degree, guided, engine):
    X = marker_like(seed=40)
    guides = [[0, 1, 2], [3, 4, 5], [6, 7, 8]] if guided else None
    first, second = (Model(3, degree=degree, guides=guides, **ENGINES[engine]).fit(X) for _ in range(2))
    for name in ("mean_", "variance_explained_", "score_min_", "score_max_", "score_mean_", "score_std_"):
        assert getattr(first, name).tobytes() == getattr(second, name).tobytes()
    for a, b in zip(first.coefficients_ + first.directions_, second.coefficients_ + second.directions_):
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize(
    "degree,guided,streamed,solver",
    [
        (1, False, False, "compiled"),
        (3, False, False, "compiled"),
        (3, False, True, "compiled"),
        (3, True, False, "compiled"),
        (1, False, False, "numpy"),
        (3, False, False, "numpy"),
        (3, True, False, "numpy"),
    ],
)
def test_fits_are_the_same_to_the_byte_on_one_thread_or_two(degree, guided, streamed, solver):
    # Blocks and chunks are summed in a fixed order (the numpy engine runs BLAS on one
    # thread), so Slurm jobs given one core write the same files as a workstation.
    X = beyond_the_cache(np.float64, seed=41) if streamed else marker_like(n_frames=20000, n_vars=60, seed=41)
    guides = [np.arange(3 * k, 3 * k + 9) for k in range(3)] if guided else None
    with threadpool_limits(limits=2, user_api="blas"):
        if min(library["num_threads"] for library in threadpool_info() if library["user_api"] == "blas") < 2:
            pytest.skip("needs BLAS on two threads (two cores)")
        two = Model(3, degree=degree, guides=guides, solver=solver).fit(X)
    with threadpool_limits(limits=1, user_api="blas"):
        one = Model(3, degree=degree, guides=guides, solver=solver).fit(X)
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
    expected = Model(3, degree=3, solver="compiled").fit(X)
    calls = []

    def failing(matrix, **options):
        calls.append(matrix.shape)
        size = matrix.shape[0]
        return np.zeros(size), np.full((size, size), np.nan), 0, None, 1

    monkeypatch.setattr(_engine, "dsyevr", failing)
    model = Model(3, degree=3, solver="compiled").fit(X)
    assert calls
    assert_matches_oracle(model, X)
    np.testing.assert_allclose(model.variance_explained_, expected.variance_explained_, rtol=1e-12)
