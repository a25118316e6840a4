"""Held-out evaluation: utterance folds, cross-validation without leaks, the bootstrap of the claims."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from gnome import Model
from gnome.align import align_heads
from gnome.clean import clean_session
from gnome.bootstrap import bootstrap_claims
from gnome.claim_numbers import session_identity
from gnome.claims import CLAIM_IDS, heldout_claims, paper_claims
from gnome.evaluate import model_metrics
from gnome.folds import check_scheme_names, plan_folds, utterance_folds, vowel_groups
from gnome.heldout import CROSS_VALIDATION_COLUMNS, POOLED, cross_validate, cross_validate_models, held_out_metrics
from gnome.specs import fit_study_model
from gnome.synth import simulate_corpus
from gnome.validation import HELDOUT_TABLE_COLUMNS, validate_session

REPO = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())
GUIDES = CONFIG["guide_sets"]["paper"]
MODELS = {
    name: {"degree": settings["degree"], "guide_set": GUIDES if settings["guide_set"] else None}
    for name, settings in CONFIG["models"].items()
}


@pytest.fixture(scope="module")
def session():
    """Nine VCVs (a, i, u x d, p, l) of the simulated speaker, cleaned and head-aligned as the study does."""
    vowels, consonants = ["a", "i", "u"], ["d", "p", "l"]
    corpus = simulate_corpus(
        vowels=vowels, consonants=consonants, reliable_vowels=vowels, reliable_consonants=consonants
    )
    reference = CONFIG["alignment"]["reference_markers"]
    cleaned = clean_session(corpus.recordings, max_gap=CONFIG["cleaning"]["max_gap_frames"], keep_markers=reference)
    aligned, _, _ = align_heads(cleaned.coords, cleaned.markers, reference, reference="mean")
    assert len(set(cleaned.utterance)) == 9
    return {"coords": aligned, "markers": cleaned.markers, "utterance": cleaned.utterance}


@pytest.fixture
def fit_spy(monkeypatch):
    """Every X that reaches a fit, in call order (the fit itself runs unchanged).

    Model.fit and gnome.model.fit_models, which fits several models on the same X,
    both fit through Model._fit.
    """
    seen = []
    original = Model._fit

    def spy(self, X, **kwargs):
        seen.append(np.array(X, copy=True))
        return original(self, X, **kwargs)

    monkeypatch.setattr(Model, "_fit", spy)
    return seen


def frame_labels(sizes):
    """Per-frame utterance names: utterance ``name`` repeated ``size`` times."""
    return np.concatenate([[name] * size for name, size in sizes.items()])


# --------------------------------------------------------------------------- folds


def test_leave_one_utterance_out_tests_every_utterance_once():
    labels = frame_labels({"a-d-a": 5, "i-d-i": 3, "u-d-u": 4, "a-p-a": 2})
    folds = utterance_folds(labels, scheme="leave-one-utterance-out")
    names = ["a-d-a", "i-d-i", "u-d-u", "a-p-a"]
    assert [fold.name for fold in folds] == names
    assert [fold.test for fold in folds] == [(name,) for name in names]
    for fold in folds:
        assert set(fold.train) == set(names) - set(fold.test)
        assert list(fold.train) == [n for n in names if n in fold.train]  # order of first appearance


def test_k_fold_partitions_whole_utterances_balanced_in_frames_and_set_by_its_seed():
    rng = np.random.default_rng(1)
    sizes = {f"u{i}": int(n) for i, n in enumerate(rng.integers(150, 260, size=23))}
    labels = frame_labels(sizes)
    folds = utterance_folds(labels, scheme="k-fold", k=5, seed=7)
    assert [fold.name for fold in folds] == [f"fold-{i}" for i in range(1, 6)]
    tested = [name for fold in folds for name in fold.test]
    assert sorted(tested) == sorted(sizes)  # every utterance tested exactly once
    for fold in folds:
        assert not set(fold.train) & set(fold.test)
        assert set(fold.train) | set(fold.test) == set(sizes)
    frames = [sum(sizes[name] for name in fold.test) for fold in folds]
    # Each utterance goes to the lightest fold: the folds differ by at most one utterance.
    assert max(frames) - min(frames) <= max(sizes.values())
    assert utterance_folds(labels, scheme="k-fold", k=5, seed=7) == folds
    others = [utterance_folds(labels, scheme="k-fold", k=5, seed=seed) for seed in (8, 9)]
    assert any(other != folds for other in others)


def test_leave_one_vowel_out_trains_on_the_other_vowel_contexts():
    names = ["a-d-a", "i-d-i", "u-d-u", "a-sh-a", "u-sh-u"]
    groups = vowel_groups(names)
    assert groups == {"a-d-a": "a", "i-d-i": "i", "u-d-u": "u", "a-sh-a": "a", "u-sh-u": "u"}
    folds = {fold.name: fold for fold in utterance_folds(names, scheme="leave-one-group-out", groups=groups)}
    assert list(folds) == ["a", "i", "u"]
    assert folds["u"].train == ("a-d-a", "i-d-i", "a-sh-a")
    assert folds["u"].test == ("u-d-u", "u-sh-u")
    assert folds["a"].test == ("a-d-a", "a-sh-a")
    assert sorted(n for fold in folds.values() for n in fold.test) == sorted(names)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (
            {"scheme": "bootstrap"},
            r"scheme must be one of \['leave-one-utterance-out', 'k-fold', 'leave-one-group-out'\], got 'bootstrap'",
        ),
        ({"scheme": "k-fold", "k": 4}, r"k must be an integer from 2 to the number of utterances \(3\), got 4"),
        ({"scheme": "k-fold", "k": 1}, r"k must be an integer from 2 to the number of utterances \(3\), got 1"),
        ({"scheme": "k-fold"}, r"k: scheme 'k-fold' needs the number of folds k"),
        ({"scheme": "leave-one-utterance-out", "k": 2}, r"k is only for scheme 'k-fold'"),
        ({"scheme": "k-fold", "k": 2, "seed": -1}, r"seed must be a non-negative integer, got -1"),
        (
            {"scheme": "leave-one-group-out", "groups": {"a-d-a": "a", "a-p-a": "a", "a-l-a": "a"}},
            r"groups: all 3 utterances are in one group \('a'\); leave-one-group-out needs at least 2 groups",
        ),
        (
            {"scheme": "leave-one-group-out", "groups": {"a-d-a": "a", "a-p-a": "b"}},
            r"groups: give no group for the utterances \['a-l-a'\]",
        ),
        ({"scheme": "leave-one-group-out"}, r"groups: scheme 'leave-one-group-out' needs a mapping"),
    ],
)
def test_folds_refuse_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        utterance_folds(["a-d-a", "a-p-a", "a-l-a"], **kwargs)


def test_folds_need_two_utterances():
    with pytest.raises(ValueError, match=r"utterances: folds need at least 2 distinct utterances, got \['a-d-a'\]"):
        utterance_folds(["a-d-a"] * 10, scheme="leave-one-utterance-out")


@pytest.mark.parametrize("name", ["session1", "a-d", "s1-a-d-a", "-d-a"])
def test_vowel_groups_refuse_names_that_are_not_vcv(name):
    with pytest.raises(ValueError, match=rf"utterances: '{name}' is not named vowel-consonant-vowel"):
        vowel_groups(["a-d-a", name])


# --------------------------------------------------------------------------- cross-validation


@pytest.mark.parametrize("degree, scheme", [(1, "leave-one-group-out"), (3, "k-fold")])
def test_no_frame_of_a_held_out_utterance_reaches_its_models_fit(session, fit_spy, degree, scheme):
    coords, utterance = session["coords"], session["utterance"]
    if scheme == "k-fold":
        folds = utterance_folds(utterance, scheme=scheme, k=4, seed=3)
    else:
        folds = utterance_folds(utterance, scheme=scheme, groups=vowel_groups(utterance))
    cross_validate(coords, session["markers"], utterance, folds=folds, degree=degree, n_components=6, guide_set=GUIDES)
    assert len(fit_spy) == len(folds)  # one fit per fold, and no other
    X = coords.reshape(len(coords), -1)
    for fold, trained_on in zip(folds, fit_spy):
        train = np.isin(utterance, fold.train)
        test = np.isin(utterance, fold.test)
        assert test.any()
        # The fit saw exactly the training frames...
        np.testing.assert_array_equal(trained_on, X[train])
        # ...and no row of any test frame (rows compared bit for bit).
        test_rows = {row.tobytes() for row in X[test]}
        assert not any(row.tobytes() in test_rows for row in trained_on), fold.name


def test_a_fold_that_shares_an_utterance_is_refused_before_any_fit(session, fit_spy):
    folds = [("leaky", ["a-d-a", "i-d-i"], ["a-d-a", "u-d-u"])]
    with pytest.raises(ValueError, match=r"fold 'leaky': utterances \['a-d-a'\] are in both train and test"):
        cross_validate(
            session["coords"], session["markers"], session["utterance"], folds=folds, degree=1, n_components=3
        )
    assert fit_spy == []


def test_held_out_variance_explained_is_below_in_sample(session):
    coords, markers, utterance = session["coords"], session["markers"], session["utterance"]
    folds = utterance_folds(utterance, scheme="leave-one-utterance-out")
    for name, settings in MODELS.items():
        table = cross_validate(coords, markers, utterance, folds=folds, n_components=6, **settings)
        pooled = table[table["fold"] == POOLED].set_index("components")
        model, _ = fit_study_model(coords, markers, n_components=6, **settings)
        in_sample = model_metrics(model, coords, name=name).set_index("components")
        assert (pooled["variance_explained"] < in_sample["variance_explained"]).all(), name
        assert (pooled["mean_marker_error_mm"] > in_sample["mean_marker_error_mm"]).all(), name
        assert pooled["n_test_frames"].eq(len(coords)).all()


def test_a_cubic_model_stays_finite_on_an_unseen_vowel_context(session):
    coords, markers, utterance = session["coords"], session["markers"], session["utterance"]
    folds = utterance_folds(utterance, scheme="leave-one-group-out", groups=vowel_groups(utterance))
    linear = cross_validate(coords, markers, utterance, folds=folds, degree=1, n_components=6, guide_set=GUIDES)
    cubic = cross_validate(coords, markers, utterance, folds=folds, degree=3, n_components=6, guide_set=GUIDES)
    # Trained on i: and u: only, the jaw opens wider in a: than ever in training; beyond
    # the training range the cubic continues along its tangent instead of running away.
    linear_a = linear[linear["fold"] == "a"].set_index("components")["variance_explained"]
    cubic_a = cubic[cubic["fold"] == "a"].set_index("components")["variance_explained"]
    # In sample six components explain about 95 % of this session.
    assert linear_a[6] > 0.9
    assert np.isfinite(cubic["variance_explained"]).all()
    # A cubic running away on its cubic term would fall far below zero, not a few points.
    assert cubic_a[6] > linear_a[6] - 0.1


@pytest.mark.parametrize("degree", [1, 3])
def test_held_out_measures_on_the_training_frames_are_the_in_sample_ones(session, degree):
    coords = session["coords"]
    model, _ = fit_study_model(coords, session["markers"], degree=degree, n_components=6, guide_set=GUIDES)
    held_out = held_out_metrics(model, coords)
    in_sample = model_metrics(model, coords, name="m")
    for column in ("variance_explained", "mean_marker_error_mm", "rms_error_mm"):
        np.testing.assert_allclose(held_out[column], in_sample[column], rtol=1e-9, err_msg=column)
    np.testing.assert_allclose(held_out["variance_explained"], model.variance_explained_, rtol=1e-9)


def test_pooled_rows_combine_every_test_frame_of_every_fold(session):
    coords, markers, utterance = session["coords"], session["markers"], session["utterance"]
    folds = utterance_folds(utterance, scheme="k-fold", k=3, seed=0)
    table = cross_validate(coords, markers, utterance, folds=folds, degree=3, n_components=4, guide_set=GUIDES)
    assert list(table.columns) == list(CROSS_VALIDATION_COLUMNS)
    assert table["fold"].tolist() == [f for fold in folds for f in [fold.name] * 4] + [POOLED] * 4
    n_markers, n_dims = coords.shape[1:]
    # Held-out residuals computed here by hand, fold by fold, for k = 1..4.
    distances = {k: [] for k in range(1, 5)}
    residual_squares = {k: 0.0 for k in range(1, 5)}
    reference_squares = 0.0
    for fold in folds:
        train, test = np.isin(utterance, fold.train), np.isin(utterance, fold.test)
        X_train, X_test = coords[train].reshape(train.sum(), -1), coords[test].reshape(test.sum(), -1)
        model, _ = fit_study_model(coords[train], markers, degree=3, n_components=4, guide_set=GUIDES)
        fold_reference = np.sum((X_test - X_train.mean(axis=0)) ** 2)
        reference_squares += fold_reference
        rows = table[table["fold"] == fold.name].set_index("components")
        assert rows["n_train_frames"].eq(train.sum()).all() and rows["n_test_frames"].eq(test.sum()).all()
        for k in range(1, 5):
            residual = X_test - model.inverse_transform(model.transform(X_test)[:, :k])
            squares = np.sum(residual**2)
            residual_squares[k] += squares
            distances[k].append(np.linalg.norm(residual.reshape(-1, n_markers, n_dims), axis=2).ravel())
            assert rows.loc[k, "variance_explained"] == pytest.approx(1 - squares / fold_reference, rel=1e-9)
    pooled = table[table["fold"] == POOLED].set_index("components")
    by_fold = table[table["fold"] != POOLED]
    assert pooled["n_train_frames"].isna().all()
    assert pooled["n_test_frames"].eq(len(coords)).all()
    for k in range(1, 5):
        every = np.concatenate(distances[k])
        assert pooled.loc[k, "variance_explained"] == pytest.approx(
            1 - residual_squares[k] / reference_squares, rel=1e-9
        )
        assert pooled.loc[k, "mean_marker_error_mm"] == pytest.approx(every.mean(), rel=1e-9)
        assert pooled.loc[k, "rms_error_mm"] == pytest.approx(np.sqrt(np.mean(every**2)), rel=1e-9)
        rows = by_fold[by_fold["components"] == k]
        weighted = np.average(rows["mean_marker_error_mm"], weights=rows["n_test_frames"])
        assert pooled.loc[k, "mean_marker_error_mm"] == pytest.approx(weighted, rel=1e-12)


def test_cross_validation_works_on_2d_markers(session):
    midsagittal = session["coords"][:, :, 1:]  # y (anterior) and z (vertical)
    utterance = session["utterance"]
    table = cross_validate(
        midsagittal,
        session["markers"],
        utterance,
        folds=utterance_folds(utterance, scheme="k-fold", k=3),
        degree=1,
        n_components=3,
    )
    pooled = table[table["fold"] == POOLED]["variance_explained"]
    assert (pooled.diff().dropna() > 0).all() and 0.5 < pooled.iloc[-1] < 1


def test_a_training_set_too_small_for_the_model_is_named(fit_spy):
    rng = np.random.default_rng(0)
    coords = rng.normal(size=(43, 4, 3))
    utterance = np.array(["tiny"] * 3 + ["long"] * 40)
    folds = [("big-test", ["tiny"], ["long"]), ("fine", ["long"], ["tiny"])]
    with pytest.raises(ValueError, match=r"fold 'big-test': its training set has 3 frames from 1 utterances, too few"):
        cross_validate(coords, list("ABCD"), utterance, folds=folds, degree=3, n_components=2)
    assert fit_spy == []  # refused before any fit


def test_several_models_share_each_folds_frames_and_get_what_each_gets_alone(session, fit_spy):
    coords, markers, utterance = session["coords"], session["markers"], session["utterance"]
    folds = utterance_folds(utterance, scheme="k-fold", k=3, seed=0)
    tables = cross_validate_models(
        coords, markers, utterance, folds=folds, n_components=3, models=MODELS,
        guide_set_names={"guided-cubic": "guide set 'paper'"},
    )
    assert list(tables) == list(MODELS) and len(fit_spy) == 3 * len(MODELS)
    # Fold by fold, every model is fitted on the same training frames.
    for fold, fits in zip(folds, np.split(np.array(fit_spy, dtype=object), len(folds))):
        train = np.isin(utterance, fold.train)
        for X in fits:
            np.testing.assert_array_equal(X, coords[train].reshape(int(train.sum()), -1))
    for name, settings in MODELS.items():
        alone = cross_validate(
            coords, markers, utterance, folds=folds, degree=settings["degree"], n_components=3,
            guide_set=settings["guide_set"],
        )
        pd.testing.assert_frame_equal(tables[name], alone, check_exact=True)


def test_several_models_are_all_checked_before_any_fit(session, fit_spy):
    coords, markers, utterance = session["coords"], session["markers"], session["utterance"]
    folds = utterance_folds(utterance, scheme="k-fold", k=3, seed=0)
    models = {**MODELS, "guided-cubic": {"degree": 3, "guide_set": [{"name": "jaw", "markers": ["NOSE"]}]}}
    with pytest.raises(ValueError, match=r"^guide set 'broken', component 'jaw': marker 'NOSE' is not in the data"):
        cross_validate_models(
            coords, markers, utterance, folds=folds, n_components=1, models=models,
            guide_set_names={"guided-cubic": "guide set 'broken'"},
        )
    assert fit_spy == []  # the last model's guide set is refused before the first model is fitted


@pytest.mark.parametrize(
    "change, message",
    [
        ({"folds": [("f", ["a"], ["zz"])]}, r"fold 'f': test utterances \['zz'\] are not in utterance"),
        ({"folds": [("pooled", ["a"], ["b"])]}, r"fold 'pooled': the name is taken by the pooled rows"),
        ({"folds": [("f", "a", ["b"])]}, r"fold 'f': train must be a list of utterance names, got the string 'a'"),
        ({"utterance": np.array(["a"] * 10)}, r"utterance must have shape \(n_frames,\) = \(20,\)"),
        ({"markers": ["A", "B"]}, r"markers names 2 markers but coords have 4"),
        ({"degree": 7}, r"degree must be an integer from 1 to 5, got 7"),
        ({"guide_set": [{"name": "jaw", "markers": ["CHN"]}]}, r"component 'jaw': marker 'CHN' is not in the data"),
        (
            {"guide_set": [{"name": "jaw", "markers": ["CHN"]}], "guide_set_name": "guide set 'paper'"},
            r"^guide set 'paper', component 'jaw': marker 'CHN' is not in the data",
        ),
    ],
)
def test_cross_validate_refuses_bad_input(change, message):
    coords = np.random.default_rng(0).normal(size=(20, 4, 3))
    arguments = {
        "markers": list("ABCD"),
        "utterance": np.array(["a"] * 10 + ["b"] * 10),
        "folds": utterance_folds(["a", "b"], scheme="leave-one-utterance-out"),
        "degree": 1,
        "n_components": 1,
        "guide_set": None,
    }
    arguments.update(change)
    markers, utterance = arguments.pop("markers"), arguments.pop("utterance")
    with pytest.raises(ValueError, match=message):
        cross_validate(coords, markers, utterance, **arguments)


def test_cross_validate_refuses_missing_coordinates():
    coords = np.random.default_rng(0).normal(size=(20, 4, 3))
    coords[3, 1, 2] = np.nan
    with pytest.raises(ValueError, match=r"coords: 1 values are not finite"):
        cross_validate(
            coords,
            list("ABCD"),
            np.array(["a"] * 10 + ["b"] * 10),
            folds=[("a", ["b"], ["a"])],
            degree=1,
            n_components=1,
        )


# --------------------------------------------------------------------------- bootstrap


def session_metrics(coords, markers):
    """The four models fitted on ``coords`` the slow way, their metrics through gnome.evaluate, and
    Section 3.3's correlations against the guided-linear components (the session has no truth here)."""
    fitted = {name: fit_study_model(coords, markers, n_components=6, **settings)[0] for name, settings in MODELS.items()}
    metrics = pd.concat([model_metrics(model, coords, name=name) for name, model in fitted.items()], ignore_index=True)
    return metrics, session_identity(coords, fitted["plain-linear"], fitted["guided-linear"])


def test_bootstrap_percentiles_bracket_the_sessions_margins(session):
    coords, markers, utterance = session["coords"], session["markers"], session["utterance"]
    table = bootstrap_claims(coords, markers, utterance, models=MODELS, n_boot=20, seed=0)
    metrics, identity = session_metrics(coords, markers)
    claims = paper_claims(metrics, identity=identity)
    assert table["claim"].tolist() == claims["claim"].tolist() == list(CLAIM_IDS)
    np.testing.assert_allclose(table["margin"], claims["margin"], rtol=1e-9, atol=1e-12)
    assert table["holds"].tolist() == claims["holds"].tolist()
    ve = metrics.pivot(index="components", columns="model", values="variance_explained")
    least = min((ve[m] - ve["guided-linear"]).min() for m in ve.columns if m != "guided-linear")
    assert table.set_index("claim").loc["guided_linear_explains_least", "margin"] == pytest.approx(least, rel=1e-9)
    assert (table["margin_p2_5"] < table["margin_p97_5"]).all()  # the resamples differ
    shares = table["share_holds"] * 20
    np.testing.assert_allclose(shares, np.round(shares), atol=1e-9)
    assert table["share_holds"].between(0, 1).all() and (table["n_boot"] == 20).all()
    # A claim whose interval lies above zero holds in at least 95 % of the resamples.
    for row in table.itertuples():
        if row.margin_p2_5 > 0:
            assert row.share_holds >= 0.95, row.claim


def test_bootstrap_is_set_by_its_seed(session):
    arguments = (session["coords"], session["markers"], session["utterance"])
    first = bootstrap_claims(*arguments, models=MODELS, n_boot=4, seed=11)
    pd.testing.assert_frame_equal(first, bootstrap_claims(*arguments, models=MODELS, n_boot=4, seed=11))
    other = bootstrap_claims(*arguments, models=MODELS, n_boot=4, seed=12)
    assert not np.array_equal(first["margin_p2_5"], other["margin_p2_5"])
    np.testing.assert_array_equal(first["margin"], other["margin"])  # the session itself is not resampled


@pytest.mark.parametrize(
    "models, kwargs, message",
    [
        (
            {m: s for m, s in MODELS.items() if m != "plain-cubic"},
            {},
            r"models must be exactly the study's four .*missing: \['plain-cubic'\], unexpected: none",
        ),
        (
            {**MODELS, "guided-linear": {"degree": 1, "guide_set": "paper"}},
            {},
            r"models\['guided-linear'\]: guide_set must be the guide set itself .* not its name 'paper'",
        ),
        (
            {**MODELS, "plain-linear": {"degree": 1, "guides": None}},
            {},
            r"models\['plain-linear'\]: unknown keys \['guides'\]",
        ),
        (
            {**MODELS, "plain-cubic": {"degree": 9, "guide_set": None}},
            {},
            r"models\['plain-cubic'\] degree must be an integer from 1 to 5, got 9",
        ),
        (MODELS, {"n_boot": 0}, r"n_boot must be an integer of at least 1, got 0"),
        (MODELS, {"seed": 1.5}, r"seed must be a non-negative integer, got 1.5"),
    ],
)
def test_bootstrap_refuses_bad_arguments(session, fit_spy, models, kwargs, message):
    with pytest.raises(ValueError, match=message):
        bootstrap_claims(session["coords"], session["markers"], session["utterance"], models=models, **kwargs)
    assert fit_spy == []


# --------------------------------------------------------------------------- a session as config asks


def test_k_larger_than_the_utterances_gives_one_fold_per_utterance_and_says_so():
    labels = frame_labels({"0021": 40, "0022": 35, "1e3": 30})
    plan = plan_folds(labels, scheme="k-fold", k=5, seed=0)
    assert plan.possible and len(plan.folds) == 3
    assert sorted(name for fold in plan.folds for name in fold.test) == ["0021", "0022", "1e3"]
    assert all(len(fold.test) == 1 for fold in plan.folds)
    assert plan.note == (
        "k-fold: 3 folds of one utterance each (validation.k is 5, but the session has 3 utterances after cleaning)"
    )
    # k within the utterances: the folds of utterance_folds, unchanged.
    exact = plan_folds(labels, scheme="k-fold", k=2, seed=4)
    assert list(exact.folds) == utterance_folds(labels, scheme="k-fold", k=2, seed=4)
    assert exact.note == "k-fold: 2 folds of whole utterances (seed 4)"


@pytest.mark.parametrize("scheme", ["k-fold", "leave-one-utterance-out", "leave-one-vowel-out"])
def test_a_session_of_one_utterance_has_no_folds_and_says_why(scheme):
    plan = plan_folds(["a-d-a"] * 50, scheme=scheme, k=5)
    assert not plan.possible and plan.folds == ()
    assert plan.note == (
        "not possible: the session has one utterance ('a-d-a') after cleaning, and held-out evaluation needs 2 or more"
    )


def test_leave_one_vowel_out_refuses_names_that_are_not_vcv_before_any_work():
    message = (
        r"config validation.scheme: leave-one-vowel-out needs utterances named vowel-consonant-vowel "
        r"\(like 'a-sh-a'\), and utterance '0021' is not; choose validation.scheme k-fold or leave-one-utterance-out"
    )
    with pytest.raises(ValueError, match=message):
        plan_folds(["a-d-a", "0021"], scheme="leave-one-vowel-out")
    with pytest.raises(ValueError, match=message):
        check_scheme_names(["a-d-a", "0021"], "leave-one-vowel-out")
    check_scheme_names(["0021", "0022"], "k-fold")  # other schemes ask nothing of the names
    with pytest.raises(ValueError, match=r"config validation.scheme: 'bootstrap' is not one of k-fold, "):
        check_scheme_names(["a-d-a"], "bootstrap")


def test_leave_one_vowel_out_with_one_vowel_context_is_not_possible_and_names_the_remedy():
    plan = plan_folds(["a-d-a", "a-p-a", "a-l-a"], scheme="leave-one-vowel-out")
    assert not plan.possible
    assert plan.note.startswith("not possible: leave-one-vowel-out needs 2 or more vowel contexts, and all 3 ")
    assert "context 'a'" in plan.note and "choose validation.scheme k-fold" in plan.note
    two = plan_folds(["a-d-a", "i-d-i", "a-p-a"], scheme="leave-one-vowel-out")
    assert [fold.name for fold in two.folds] == ["a", "i"]
    assert two.note == "leave-one-vowel-out: 2 folds, one per vowel context (a, i)"


def test_plan_folds_refuses_a_bad_k():
    with pytest.raises(ValueError, match=r"config validation.k must be an integer of at least 2, got 1"):
        plan_folds(["a-d-a", "i-d-i"], scheme="k-fold", k=1)


@pytest.fixture(scope="module")
def one_utterance(session):
    keep = session["utterance"] == "a-d-a"
    return {"coords": session["coords"][keep], "markers": session["markers"], "utterance": session["utterance"][keep]}


def test_validate_session_of_one_utterance_reports_held_out_as_not_possible(one_utterance):
    coords, markers, utterance = one_utterance["coords"], one_utterance["markers"], one_utterance["utterance"]
    plan = plan_folds(utterance, scheme="k-fold", k=5)
    heldout, bootstrap = validate_session(
        coords, markers, utterance, models=MODELS, plan=plan, n_components=6, n_boot=50, seed=0
    )
    assert list(heldout.columns) == list(HELDOUT_TABLE_COLUMNS)
    assert len(heldout) == 4 * 6 and (heldout["fold"] == POOLED).all()
    assert heldout["model"].tolist() == [m for m in MODELS for _ in range(6)]
    assert (heldout["n_folds"] == 0).all() and (heldout["n_test_frames"] == 0).all()
    assert heldout["variance_explained"].isna().all() and heldout["mean_marker_error_mm"].isna().all()
    assert (heldout["note"] == plan.note).all()
    # No resamples, but the margins of the claims on the session itself, as the metrics give them.
    assert (bootstrap["n_boot"] == 0).all()
    assert bootstrap[["margin_p2_5", "margin_p97_5", "share_holds"]].isna().all().all()
    assert bootstrap["note"].iloc[0].startswith("not possible: the session has one utterance ('a-d-a')")
    metrics, identity = session_metrics(coords, markers)
    in_sample = paper_claims(metrics, identity=identity)
    np.testing.assert_allclose(bootstrap["margin"], in_sample["margin"], rtol=1e-9, atol=1e-12)

    # The claims: in-sample columns as always, held-out columns saying why there are none.
    claims = heldout_claims(in_sample, heldout, bootstrap)
    assert claims["holds"].tolist() == in_sample["holds"].tolist()
    assert claims["numbers"].tolist() == in_sample["numbers"].tolist()
    assert (claims["heldout_holds"] == "not possible").all()
    assert (claims["heldout_numbers"] == plan.note).all()
    assert claims["heldout_numbers"].str.startswith("not possible: the session has one utterance").all()
    assert (claims["bootstrap_n_boot"] == 0).all() and claims["share_holds"].isna().all()
    assert claims["bootstrap_note"].str.contains("a bootstrap over utterances needs 2 or more").all()


def test_validate_session_with_too_large_a_k_cross_validates_on_one_fold_per_utterance(session):
    keep = np.isin(session["utterance"], ["a-d-a", "i-p-i", "u-l-u"])
    coords, markers, utterance = session["coords"][keep], session["markers"], session["utterance"][keep]
    plan = plan_folds(utterance, scheme="k-fold", k=5, seed=0)
    models = {name: MODELS[name] for name in MODELS}
    heldout, bootstrap = validate_session(
        coords, markers, utterance, models=models, plan=plan, n_components=6, n_boot=3, seed=1
    )
    assert (heldout["n_folds"] == 3).all() and (heldout["scheme"] == "k-fold").all()
    expected = cross_validate(coords, markers, utterance, folds=plan.folds, n_components=6, **MODELS["guided-cubic"])
    ours = heldout[heldout["model"] == "guided-cubic"].reset_index(drop=True)
    pd.testing.assert_frame_equal(ours[list(CROSS_VALIDATION_COLUMNS)], expected)
    pd.testing.assert_frame_equal(
        bootstrap.drop(columns="note"), bootstrap_claims(coords, markers, utterance, models=MODELS, n_boot=3, seed=1)
    )
    assert bootstrap["note"].iloc[0] == "3 resamples of the session's 3 utterances (seed 1)"
    metrics, identity = session_metrics(coords, markers)
    claims = heldout_claims(paper_claims(metrics, identity=identity), heldout, bootstrap).set_index("claim")
    # Every claim is checked held out, but Section 3.3's, which needs component scores.
    assert claims.drop(index="plain_components_jaw_and_lips")["heldout_holds"].map(type).eq(bool).all()
    assert claims.loc["plain_components_jaw_and_lips", "heldout_holds"] == "not possible"
    assert (claims["heldout_note"] == plan.note).all()
