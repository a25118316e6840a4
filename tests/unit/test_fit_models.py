"""Several models fitted on the same X share its preparation and get what each gets alone.

gnome.model.fit_models centres X once for the numpy engine (and forms a plain model's
first cross products once); each model must still be the one Model.fit gives, to the
byte, and the residual it hands back must be the in-sample residual of the model.
"""

import numpy as np
import pytest
from oracle import naive_fit

from gnome import Model, _numpy_engine
from gnome.model import fit_models
from gnome.specs import fit_study_models

ATTRIBUTES = ("mean_", "variance_explained_", "score_mean_", "score_std_", "score_min_", "score_max_")


def marker_like(n_frames=500, n_vars=15, seed=0, offset=1600.0):
    rng = np.random.default_rng(seed)
    latent = rng.normal(size=(n_frames, 4))
    curved = np.column_stack([latent[:, 0] ** 2, latent[:, 1] ** 3]) @ rng.normal(size=(2, n_vars))
    return latent @ rng.normal(size=(4, n_vars)) + 0.3 * curved + 0.05 * rng.normal(size=(n_frames, n_vars)) + offset


def study_like_models():
    guides = [[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10, 11]]
    return [
        Model(4, degree=1),
        Model(4, degree=1, guides=guides),
        Model(4, degree=3),
        Model(4, degree=3, guides=guides),
    ]


def assert_same_model(a, b):
    for name in ATTRIBUTES:
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    for x, y in zip(a.coefficients_ + a.directions_, b.coefficients_ + b.directions_):
        assert x.tobytes() == y.tobytes()


def test_models_fitted_together_are_those_fitted_alone_to_the_byte():
    X = marker_like()
    together = study_like_models()
    assert fit_models(together, X) is None
    for model, alone in zip(together, study_like_models()):
        assert_same_model(model, alone.fit(X))
        assert model.fit_solver_ == "numpy"


@pytest.mark.parametrize("components", [1, 3, 4])
def test_the_residual_handed_back_is_the_in_sample_residual(components):
    X = marker_like(seed=1)
    models = study_like_models()
    residuals = fit_models(models, X, residual_components=components)
    for model, alone, residual in zip(models, study_like_models(), residuals):
        expected = X - model.inverse_transform(model.transform(X)[:, :components])
        np.testing.assert_allclose(residual, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
        # ... and asking for it changes nothing in the model.
        assert_same_model(model, alone.fit(X))


def test_residuals_go_to_the_buffers_given_and_x_may_be_centred_in_place():
    X = marker_like(seed=2)
    alone = [model.fit(X) for model in study_like_models()]
    expected = [X - m.inverse_transform(m.transform(X)[:, :2]) for m in alone]
    overwritten = X.copy()
    out = [np.full(X.shape, np.nan) for _ in alone]
    models = study_like_models()
    residuals = fit_models(models, overwritten, residual_components=2, out=out, overwrite_x=True)
    for model, model_alone, residual, buffer, wanted in zip(models, alone, residuals, out, expected):
        assert residual is buffer
        np.testing.assert_allclose(buffer, wanted, rtol=0, atol=1e-9 * np.abs(wanted).max())
        assert_same_model(model, model_alone)
    # X itself was the centred data: its columns now have (near) zero mean.
    assert np.abs(overwritten.mean(axis=0)).max() < 1e-9 * np.abs(X).max()


def test_x_is_left_alone_unless_overwrite_is_asked_for():
    X = marker_like(seed=3)
    before = X.copy()
    fit_models(study_like_models(), X, residual_components=1)
    assert X.tobytes() == before.tobytes()


def test_a_compiled_fit_in_the_batch_keeps_x_and_still_hands_back_its_residual():
    X = marker_like(n_frames=200, n_vars=9, seed=4)
    before = X.copy()
    models = [Model(2, degree=1), Model(2, degree=1, solver="compiled")]
    residuals = fit_models(models, X, residual_components=2, overwrite_x=True)
    assert X.tobytes() == before.tobytes()
    assert [m.fit_solver_ for m in models] == ["numpy", "compiled"]
    np.testing.assert_allclose(residuals[0], residuals[1], rtol=0, atol=1e-8 * np.abs(residuals[0]).max())


def test_study_models_share_their_frames_and_give_residuals_in_marker_shape():
    coords = marker_like(n_frames=300, n_vars=12, seed=5).reshape(300, 4, 3)
    markers = ["A", "B", "C", "D"]
    guide_set = [{"name": f"g{k}", "markers": [m]} for k, m in enumerate(markers)]
    settings = {"plain": (3, None), "guided": (3, guide_set)}
    models, residuals = fit_study_models(coords, markers, settings, n_components=4, residual_components=4)
    for name, model in models.items():
        expected = coords.reshape(300, -1) - model.inverse_transform(model.transform(coords.reshape(300, -1)))
        assert residuals[name].shape == coords.shape
        np.testing.assert_allclose(residuals[name].reshape(300, -1), expected, atol=1e-9 * np.abs(expected).max())
    assert models["guided"].component_names_ == ["g0", "g1", "g2", "g3"]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"residual_components": 0}, r"residual_components must be an integer from 1 to the models' fewest "
                                     r"components, got 0"),
        ({"residual_components": 5}, r"residual_components must be an integer from 1 .* got 5"),
        ({"residual_components": 1, "out": [np.empty((10, 3))]}, r"out must give one array per model \(2\)"),
        ({"out": [np.empty((50, 6))] * 2}, r"out must give one array per model \(2\) with residual_components"),
        (
            {"residual_components": 1, "out": [np.empty((50, 6)), np.empty((50, 6), dtype=np.float32)]},
            r"out: each array must be float64, C-ordered, of shape \(50, 6\), got float32 \(50, 6\)",
        ),
    ],
)
def test_fit_models_refuses_bad_arguments(kwargs, message):
    X = marker_like(n_frames=50, n_vars=6, seed=6)
    with pytest.raises(ValueError, match=message):
        fit_models([Model(2), Model(2, degree=3)], X, **kwargs)


def test_study_models_refuse_an_output_buffer_of_the_wrong_shape():
    coords = marker_like(n_frames=40, n_vars=6, seed=7).reshape(40, 2, 3)
    with pytest.raises(ValueError, match=r"out\['plain'\] must be float64, C-ordered, of shape \(40, 2, 3\)"):
        fit_study_models(
            coords, ["A", "B"], {"plain": (1, None)}, n_components=2, residual_components=1,
            out={"plain": np.empty((40, 6))},
        )


@pytest.mark.parametrize("guided", [False, True])
def test_a_residual_far_below_the_data_has_the_sum_of_squares_of_the_residual(guided):
    # Nearly exact low-rank data far from the origin: after two components the residual is
    # 1e-13 of the total, far below the share where the updated sum of squares is trusted
    # (its rounding, of the order of 1e-16 of the total, would be 1e-3 of what is left), so
    # it is recomputed from the residual itself.  (Read from the engine: the variance
    # explained, 1 - 4e-13, cannot hold what is left to better than 1e-3 of it.)
    rng = np.random.default_rng(8)
    latent = rng.normal(size=(400, 2))
    X = latent @ rng.normal(size=(2, 12)) * 10 + 1e-5 * rng.normal(size=(400, 12)) + 1000.0
    guides = [np.arange(12)] * 4 if guided else None
    for k in range(1, 5):
        fitted = _numpy_engine.fit_components(X, guides=guides, n_components=4, degree=1, label=str, residual_after=k)
        assert fitted.remaining[1] < _numpy_engine.DOWNDATE_SHARE * 1e-6 * fitted.total
        np.testing.assert_allclose(fitted.remaining[k - 1], np.sum(fitted.residual**2), rtol=1e-6)
