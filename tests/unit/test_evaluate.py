import numpy as np
import pandas as pd
import pytest
from oracle import naive_metrics

from gnome import Model
from gnome.claims import paper_claims
from gnome.evaluate import match_truth, model_metrics, truth_correlations


def face_like(n_frames=300, n_markers=5, seed=0):
    rng = np.random.default_rng(seed)
    opening = rng.uniform(0, 0.3, n_frames)
    base = rng.normal(scale=30, size=(n_markers, 3))
    coords = base + np.zeros((n_frames, 1, 1))
    # Markers rotate on arcs about an axis: non-linear in the coordinates.
    coords[:, 2:, 1] = base[2:, 1] * np.cos(opening[:, None]) - base[2:, 2] * np.sin(opening[:, None])
    coords[:, 2:, 2] = base[2:, 1] * np.sin(opening[:, None]) + base[2:, 2] * np.cos(opening[:, None])
    coords += rng.normal(scale=0.2, size=coords.shape)
    return coords


@pytest.mark.parametrize("degree", [1, 3])
def test_metrics_equal_the_naive_algorithm(degree):
    coords = face_like()
    guides = [[6, 7, 8], [9, 10, 11], [12, 13, 14]]
    model = Model(3, degree=degree, guides=guides).fit(coords.reshape(len(coords), -1))
    table = model_metrics(model, coords, name="m")
    expected = naive_metrics(coords, 3, degree, guides)
    for column, values in expected.items():
        np.testing.assert_allclose(table[column], values, rtol=1e-9, err_msg=column)
    assert table["components"].tolist() == [1, 2, 3]


def metrics_table(ve, error):
    rows = []
    for model in ve:
        previous = 0.0
        for k, (v, e) in enumerate(zip(ve[model], error[model]), start=1):
            rows.append(
                {
                    "model": model,
                    "components": k,
                    "variance_explained": v,
                    "component_variance": v - previous,
                    "relative_variance": (v - previous) / (1 - previous),
                    "mean_marker_error_mm": e,
                }
            )
            previous = v
    return pd.DataFrame(rows)


def test_claims_report_what_holds_and_what_fails():
    ve = {
        "plain-linear": [0.6, 0.85, 0.90],
        "guided-linear": [0.55, 0.70, 0.80],
        "plain-cubic": [0.65, 0.88, 0.95],
        "guided-cubic": [0.6, 0.80, 0.89],
    }
    error = {
        "plain-linear": [2.0, 1.5, 1.2],
        "guided-linear": [2.2, 1.8, 1.5],
        "plain-cubic": [1.9, 1.4, 1.3],  # worse than plain linear at 3: this claim fails there
        "guided-cubic": [2.1, 1.6, 1.1],
    }
    settings = {"components": 3, "variance_tolerance": 0.05}
    claims = paper_claims(metrics_table(ve, error), settings=settings).set_index("claim")
    assert claims.loc["guided_linear_explains_least", "holds"]
    assert claims.loc["plain_cubic_explains_most", "holds"]
    assert claims.loc["guided_cubic_explains_about_as_much_as_plain_linear", "holds"]
    assert not claims.loc["cubic_beats_linear_error_plain", "holds"]
    assert claims.loc["cubic_beats_linear_error_plain", "fails_at"] == "3"
    assert claims.loc["cubic_beats_linear_error_guided", "holds"]
    assert claims.loc["guided_cubic_lower_error_than_plain_linear", "fails_at"] == "1, 2"
    # guided-linear's second component explains 0.15 / 0.45 = 1/3 of the remaining variance.
    assert not claims.loc["first_two_components_half_remaining", "holds"]
    assert claims.loc["first_two_components_half_remaining", "fails_at"] == "2"
    # Three components: component 6 against 5 cannot be checked, and the plain components'
    # articulators need scores that a metrics table does not have.
    assert claims.loc["guided_component_6_explains_more_than_5", "holds"] == "not possible"
    assert claims.loc["plain_components_jaw_and_lips", "holds"] == "not possible"
    tight = paper_claims(metrics_table(ve, error), settings={**settings, "variance_tolerance": 0.005}).set_index("claim")
    assert tight.loc["guided_cubic_explains_about_as_much_as_plain_linear", "fails_at"] == "2, 3"


def test_claims_need_the_four_models():
    table = metrics_table({"plain-linear": [0.5, 0.7]}, {"plain-linear": [1.0, 0.5]})
    with pytest.raises(ValueError, match="metrics lack: \\['guided-cubic', 'guided-linear', 'plain-cubic'\\]"):
        paper_claims(table, settings={"components": 2})


def test_truth_correlations_find_the_articulator_each_score_follows():
    rng = np.random.default_rng(0)
    truth = pd.DataFrame({"jaw": rng.normal(size=500), "lips": rng.normal(size=500)})
    scores = np.column_stack([-2 * truth["jaw"] + 0.01 * rng.normal(size=500), truth["lips"]])
    table = truth_correlations(scores, truth, ["jaw", "lips"], model="m", component_names=["a", "b"])
    best = table[table["best"]].set_index("component")
    assert best.loc[1, "articulator"] == "jaw" and best.loc[1, "r"] < -0.999
    assert best.loc[2, "articulator"] == "lips" and best.loc[2, "r"] > 0.999


def test_match_truth_names_missing_frames():
    truth = pd.DataFrame({"utterance": ["a", "a"], "frame": [0, 1], "jaw": [0.1, 0.2], "head_rx": [0, 0]})
    matched, articulators = match_truth(truth, ["a", "a"], [1, 0])
    assert articulators == ["jaw"]
    assert matched["jaw"].tolist() == [0.2, 0.1]
    with pytest.raises(ValueError, match="truth.csv: has no values for 1 of the aligned frames .first: utterance 'b', frame 0"):
        match_truth(truth, ["a", "b"], [0, 0], source="truth.csv")
