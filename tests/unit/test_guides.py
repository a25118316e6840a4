"""Guides that choose themselves: the automatic order and marker suggestions."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from gnome.evaluate import match_truth
from gnome.guides import guide_set_from_order, order_guides, suggest_guides, suggestion_to_yaml
from gnome.specs import fit_study_model
from gnome.synth import articulator_variance

REPO = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())
CHIN = ["CHN", "RCHN", "LCHN"]
CANDIDATES = {
    "jaw": {"markers": CHIN},
    "lips": {"markers": ["RMC", "LMC"]},
    "jaw_protrusion": {"markers": CHIN, "axes": "y"},
    "tongue_root": {"markers": ["SUB1", "SUB2"]},
    "lip_aperture": {"markers": ["ULC", "LLC"], "axes": "z"},
    "jaw_shift": {"markers": CHIN, "axes": "x"},
}
#: The simulated articulator each candidate stands for.
ARTICULATOR = {
    "jaw": "jaw_open",
    "lips": "lip_round",
    "jaw_protrusion": "jaw_protrusion",
    "tongue_root": "tongue_root",
    "lip_aperture": "lip_aperture",
    "jaw_shift": "jaw_shift",
}
#: Markers carried by the jaw in gnome.synth (jaw weight 1) other than the lower lip:
#: chin, jaw line and under the chin.
JAW_BORNE = {"CHN", "RCHN", "LCHN", "RJAW", "LJAW", "RJWA", "LJWA", "SUB1", "SUB2"}


def shuffled(candidates, seed):
    names = list(candidates)
    order = np.random.default_rng(seed).permutation(len(names))
    return {names[i]: candidates[names[i]] for i in order}


@pytest.fixture(scope="module")
def speaker(simulated_study):
    """The full simulated speaker, as the study's rules read, clean and align it."""
    session, aligned, truth = simulated_study["session"], simulated_study["aligned"], simulated_study["truth"]
    assert simulated_study["reference"] == ["RTMP", "LTMP", "FHC", "NSR"]
    variance = articulator_variance(truth, utterances=session.selection.utterances)
    matched, _ = match_truth(truth, session.utterance, session.frame)
    return {"coords": aligned, "markers": session.markers, "variance": variance, "truth": matched}


@pytest.fixture(scope="module")
def ordered(speaker):
    candidates = shuffled(CANDIDATES, seed=7)
    assert next(iter(candidates)) != "jaw"  # the pool's own order gives no hint
    order, shares = order_guides(speaker["coords"], speaker["markers"], candidates, n_components=6)
    return candidates, order, shares


def test_automatic_order_recovers_the_articulators_that_carry_most_variance(speaker, ordered):
    _, order, _ = ordered
    true_order = list(speaker["variance"][list(ARTICULATOR.values())].sort_values(ascending=False).index)
    assert true_order == ["jaw_open", "lip_round", "jaw_protrusion", "tongue_root", "lip_aperture", "jaw_shift"]
    found = [ARTICULATOR[name] for name in order["chosen"]]
    assert found == true_order
    # The simulated speaker is calibrated to the paper's Figure 6: about 60 % each.
    assert order["explained"].iloc[0] > 0.5 and order["explained"].iloc[1] > 0.5
    # The choice is by more than noise: on the calibrated speaker the closest call, at step 3,
    # still separates the candidates by half a point of the remaining variance.
    assert (order["margin"].iloc[1:5] > 0.005).all()  # the last step has no runner-up


def test_the_order_is_the_guided_model_and_does_not_depend_on_the_pool_order(speaker, ordered):
    candidates, order, shares = ordered
    guide_set = guide_set_from_order(order, candidates)
    assert [c["name"] for c in guide_set] == list(order["chosen"])
    assert guide_set[0] == {"name": "jaw", "markers": CHIN}
    assert {"name": "jaw_shift", "markers": CHIN, "axes": "x"} in guide_set
    model, _ = fit_study_model(speaker["coords"], speaker["markers"], degree=1, n_components=6, guide_set=guide_set)
    np.testing.assert_allclose(order["cumulative"], model.variance_explained_, rtol=0, atol=1e-9)
    relative = np.diff(np.concatenate([[0.0], model.variance_explained_])) / (
        1 - np.concatenate([[0.0], model.variance_explained_[:-1]])
    )
    np.testing.assert_allclose(order["explained"], relative, rtol=0, atol=1e-9)
    # Every step chose the best of the candidates left, and each candidate once.
    for step, table in shares.groupby("step"):
        assert table.loc[table["selected"], "candidate"].item() == table.loc[table["explained"].idxmax(), "candidate"]
        assert len(table) == 7 - step
    assert sorted(order["chosen"]) == sorted(CANDIDATES)
    other, _ = order_guides(speaker["coords"], speaker["markers"], shuffled(CANDIDATES, seed=11), n_components=6)
    assert list(other["chosen"]) == list(order["chosen"])


def known_example():
    """Three orthogonal sources with variances 9, 4 and 1, each moving its own markers only."""
    rng = np.random.default_rng(0)
    raw = rng.normal(size=(200, 3))
    sources, _ = np.linalg.qr(raw - raw.mean(axis=0))  # orthonormal, zero mean
    directions = rng.normal(size=(6, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    amplitude = np.array([3.0, 3.0, 2.0, 2.0, 1.0, 1.0]) / np.sqrt(2)  # per marker; sources by pairs
    source_of = [0, 0, 1, 1, 2, 2]
    coords = np.stack(
        [amplitude[m] * sources[:, [source_of[m]]] * directions[m] for m in range(6)], axis=1
    ) + np.arange(18).reshape(6, 3)
    return coords, ["A", "B", "C", "D", "E", "F"]


def test_rule_on_a_known_example():
    coords, markers = known_example()
    candidates = {"small": ["E", "F"], "middle": {"markers": ["C"]}, "big": ["A", "B"], "big_again": ["A"]}
    order, shares = order_guides(coords, markers, candidates, n_components=3)
    assert list(order["chosen"]) == ["big", "middle", "small"]
    # Variances 9 : 4 : 1, each component takes all of its source.
    np.testing.assert_allclose(order["explained"], [9 / 14, 4 / 5, 1.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(order["cumulative"], [9 / 14, 13 / 14, 1.0], rtol=0, atol=1e-12)
    first = shares[shares["step"] == 1].set_index("candidate")["explained"]
    np.testing.assert_allclose(
        first[["small", "middle", "big", "big_again"]], [1 / 14, 4 / 14, 9 / 14, 9 / 14], atol=1e-12
    )
    # The tie between big and big_again goes to the first in candidate order ...
    assert order["runner_up"].iloc[0] == "big_again" and order["margin"].iloc[0] == pytest.approx(0, abs=1e-12)
    swapped, _ = order_guides(coords, markers, dict(reversed(list(candidates.items()))), n_components=1)
    assert swapped["chosen"].iloc[0] == "big_again"
    # ... and once big is chosen, big_again has nothing left to guide: it cannot be chosen.
    assert shares[(shares["step"] == 2) & (shares["candidate"] == "big_again")]["explained"].isna().all()
    with pytest.raises(ValueError, match=r"step 4: no candidate left \(big_again\) has variance in its guide columns"):
        order_guides(coords, markers, candidates, n_components=4)


def closest_articulator(score, truth):
    """The simulated articulator whose true values correlate most with ``score``."""
    return max(ARTICULATOR.values(), key=lambda name: abs(np.corrcoef(score, truth[name])[0, 1]))


def test_suggestions_start_with_the_jaw_on_the_simulated_speaker(speaker):
    coords, markers = speaker["coords"], speaker["markers"]
    X = coords.reshape(len(coords), -1)
    for method, group_size in (("qr", 1), ("loadings", 1), ("loadings", 2)):
        table = suggest_guides(coords, markers, n_groups=3, method=method, group_size=group_size)
        assert list(table.columns) == ["rank", "markers", "score", "explained"]
        assert set(table["markers"].iloc[0]) <= JAW_BORNE, (method, table)
        # The first group guides a jaw component and the second a lip component.
        guide_set = [{"name": f"g{k}", "markers": group} for k, group in enumerate(table["markers"])]
        model, _ = fit_study_model(coords, markers, degree=1, n_components=3, guide_set=guide_set)
        scores = model.transform(X)
        truth = speaker["truth"]
        assert closest_articulator(scores[:, 0], truth) == "jaw_open", (method, table)
        assert closest_articulator(scores[:, 1], truth) == "lip_round", (method, table)
        np.testing.assert_allclose(
            table["explained"],
            model.variance_explained_[:1].tolist()
            + list(np.diff(model.variance_explained_) / (1 - model.variance_explained_[:-1])),
            atol=1e-9,
        )
    qr = suggest_guides(coords, markers, n_groups=6)
    # Pivoting takes the largest remaining movement first: scores never increase.
    assert np.all(np.diff(qr["score"]) <= 1e-12)
    assert [group[0] for group in qr["markers"]][:3] == ["SUB1", "RMC", "LLC"]
    excluded = suggest_guides(coords, markers, n_groups=2, exclude=["SUB1"])
    assert "SUB1" not in excluded["markers"].iloc[0] and set(excluded["markers"].iloc[0]) <= JAW_BORNE


def test_suggestion_to_yaml_is_a_guide_set_for_config():
    table = pd.DataFrame({"rank": [2, 1], "markers": [["RMC", "LMC"], ["on"]], "score": [0.5, 1.0]})
    snippet = suggestion_to_yaml(table)
    assert snippet.startswith("  suggested:\n    - name: ")
    assert yaml.safe_load(snippet) == {
        "suggested": [{"name": "on", "markers": ["on"]}, {"name": "RMC LMC", "markers": ["RMC", "LMC"]}]
    }
    coords, markers = known_example()
    table = suggest_guides(coords, markers, n_groups=2, method="loadings", group_size=2)
    guide_set = yaml.safe_load(suggestion_to_yaml(table, name="mine", indent=0))["mine"]
    model, _ = fit_study_model(coords, markers, degree=1, n_components=2, guide_set=guide_set)
    np.testing.assert_allclose(model.variance_explained_, [9 / 14, 13 / 14], atol=1e-12)


def test_guides_refuse_bad_input():
    coords, markers = known_example()
    with pytest.raises(
        ValueError, match=r"n_components=3 but candidates holds only 2 \(a, b\), and each is chosen at most once"
    ):
        order_guides(coords, markers, {"a": ["A"], "b": ["C"]}, n_components=3)
    with pytest.raises(
        ValueError, match=r"candidate 'a': marker 'Z' is not in the data \(markers are: A, B, C, D, E, F\)"
    ):
        order_guides(coords, markers, {"a": ["A", "Z"]}, n_components=1)
    with pytest.raises(ValueError, match=r"candidate 'a': axis 'w' is not one of \['x', 'y', 'z'\]"):
        order_guides(coords, markers, {"a": {"markers": ["A"], "axes": "w"}}, n_components=1)
    with pytest.raises(ValueError, match=r"candidate 'a': unknown keys \['marker'\]"):
        order_guides(coords, markers, {"a": {"marker": ["A"]}}, n_components=1)
    with pytest.raises(ValueError, match="candidates must be a non-empty dict"):
        order_guides(coords, markers, {}, n_components=1)
    with pytest.raises(ValueError, match="n_components must be a positive integer, got 0"):
        order_guides(coords, markers, {"a": ["A"]}, n_components=0)
    with pytest.raises(ValueError, match="degree must be an integer from 1 to 5, got 7"):
        order_guides(coords, markers, {"a": ["A"]}, n_components=1, degree=7)
    with pytest.raises(ValueError, match="markers names 5 markers but coords has 6"):
        order_guides(coords, markers[:5], {"a": ["A"]}, n_components=1)
    with pytest.raises(ValueError, match=r"order chose 'c', which is not among the candidates \(a, b\)"):
        guide_set_from_order(["a", "c"], {"a": ["A"], "b": ["C"]})
    with pytest.raises(ValueError, match="method must be one of 'qr', 'loadings', got 'pca'"):
        suggest_guides(coords, markers, n_groups=1, method="pca")
    with pytest.raises(
        ValueError, match="n_groups=4 groups of 2 marker\\(s\\) need 8 markers, but only 6 may be suggested"
    ):
        suggest_guides(coords, markers, n_groups=4, method="loadings", group_size=2)
    with pytest.raises(ValueError, match="group_size applies to method 'loadings'"):
        suggest_guides(coords, markers, n_groups=1, group_size=2)
    with pytest.raises(ValueError, match=r"exclude names markers not in the data: \['Z'\]"):
        suggest_guides(coords, markers, n_groups=1, exclude=["Z"])
    with pytest.raises(ValueError, match="table must be the DataFrame of suggest_guides with a 'markers' column"):
        suggestion_to_yaml(pd.DataFrame({"rank": [1]}))
