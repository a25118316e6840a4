"""The paper's claims, one row per statement: each on hand-built metrics where it holds and where
it fails (at one number of components only, so "each k" means each), the tolerances of config,
claims that short sessions cannot check, margins that agree with holds, held out, the bootstrap
of every margin, and the run's summary of them."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from gnome import Model
from gnome.align import align_heads
from gnome.bootstrap import _component_basis, _errors_and_scores, bootstrap_claims
from gnome.claim_numbers import ClaimSettings, Identity, identity_from_scores, numbers_from_metrics, session_identity
from gnome.claims import (
    CLAIM_COLUMNS,
    CLAIM_IDS,
    CLAIMS,
    HELDOUT_SCORES_REASON,
    PAPER_RELATIVE_VARIANCE,
    claim_results,
    heldout_claims,
    margin_holds,
    paper_claims,
)
from gnome.clean import clean_session
from gnome.evaluate import match_truth, model_metrics
from gnome.files import write_csv
from gnome.specs import fit_study_model
from gnome.summary import claims_lines
from gnome.synth import simulate_corpus

REPO = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())
MODELS = ("plain-linear", "guided-linear", "plain-cubic", "guided-cubic")


def cumulative(shares):
    return list(np.cumsum(shares))


def from_relative(relative):
    """Cumulative variance explained from each component's share of the then remaining variance."""
    remaining, values = 1.0, []
    for share in relative:
        remaining *= 1.0 - share
        values.append(1.0 - remaining)
    return values


# Plain PCA exactly at the paper's Figure 6; guided cubic within 0.02 of it, guided linear below
# every other model and plain cubic above, the guided components descending for 1..5 and the
# sixth above the fifth; errors ordered plain cubic < guided cubic < plain linear < guided linear.
PCA = from_relative([PAPER_RELATIVE_VARIANCE[k] for k in range(1, 7)])
BASE_VE = {
    "plain-linear": PCA,
    "guided-linear": cumulative([0.58, 0.245, 0.05, 0.03, 0.015, 0.018]),
    "plain-cubic": [v + 0.005 for v in PCA],
    "guided-cubic": cumulative([0.59, 0.245, 0.05, 0.03, 0.015, 0.018]),
}
ERROR = np.array([2.0, 1.4, 1.2, 1.0, 0.9, 0.8])
BASE_ERROR = {"plain-linear": ERROR, "guided-linear": ERROR + 0.05, "plain-cubic": ERROR - 0.1, "guided-cubic": ERROR - 0.05}
IDENTITY = Identity(
    source="ground truth", targets=("jaw_open", "lip_round"), r=(-0.9, 0.95), other=("jaw_protrusion", "tongue_root"),
    other_r=(0.5, 0.4),
)


def metrics_table(ve=None, error=None):
    """A metrics table of the four models (the columns the claims read) from per-model lists."""
    ve = {**BASE_VE, **(ve or {})}
    error = {**BASE_ERROR, **(error or {})}
    rows = []
    for model in MODELS:
        for k, (v, e) in enumerate(zip(ve[model], error[model]), start=1):
            rows.append({"model": model, "components": k, "variance_explained": v, "mean_marker_error_mm": e})
    return pd.DataFrame(rows)


def changed(values, k, value):
    values = list(values)
    values[k - 1] = value
    return values


def said(holds):
    """A ``holds`` cell as the CSV writes it: "True", "False" or "not possible"."""
    return str(holds)


def claims_of(metrics, identity=IDENTITY, **settings):
    return paper_claims(metrics, identity=identity, settings=settings).set_index("claim")


def test_the_table_has_one_row_per_statement_with_its_source_quote_and_range():
    claims = paper_claims(metrics_table(), identity=IDENTITY)
    assert list(claims.columns) == list(CLAIM_COLUMNS)
    assert claims["claim"].tolist() == list(CLAIM_IDS)
    rows = claims.set_index("claim")
    assert set(rows["source"]) == {"Section 5 / Figure 4", "Section 4.1 / Figure 5", "Figure 6", "Figure 7", "Section 3.3"}
    assert "with respect to each of the first six components" in rows.loc["plain_cubic_explains_most", "quote"]
    expected = {
        "guided_linear_explains_least": "1-6",
        "guided_components_descending_first_five": "1-5",
        "guided_component_6_explains_more_than_5": "5, 6",
        "relative_variance_first_two_nearly_60": "1-2",
        "relative_variance_third_about_34": "3",
        "relative_variance_others_about_25": "4-6",
        "guided_cubic_lower_error_than_plain_linear": "1-6",
        "plain_components_jaw_and_lips": "1-2",
    }
    assert rows.loc[list(expected), "components"].to_dict() == expected
    assert (rows["checked_components"] == rows["components"]).all()
    assert rows.loc["guided_cubic_explains_about_as_much_as_plain_linear", "tolerance_key"] == "claims.variance_tolerance"
    assert rows.loc["plain_cubic_explains_most", "tolerance"] == 0.0 and rows.loc["plain_cubic_explains_most", "tolerance_key"] == ""


def test_every_claim_holds_on_numbers_built_to_hold_them():
    claims = paper_claims(metrics_table(), identity=IDENTITY)
    assert claims["holds"].tolist() == [True] * len(CLAIMS), claims.loc[~claims["holds"].astype(bool), "claim"].tolist()
    assert (claims["fails_at"] == "").all()
    assert (claims["margin"] >= 0).all()
    numbers = claims.set_index("claim")["numbers"]
    assert numbers["plain_cubic_explains_most"].startswith("variance explained (%): k=1: plain-linear 60.00, ")
    assert "k=6: plain-linear 0.8000, guided-linear 0.8500" in numbers["plain_linear_more_accurate_than_guided_linear"]
    assert numbers["plain_components_jaw_and_lips"] == (
        "plain-linear against the ground truth: component 1: r = -0.900 with jaw_open, next jaw_protrusion r = +0.500; "
        "component 2: r = +0.950 with lip_round, next tongue_root r = +0.400"
    )


GL, PL, PC, GC = (BASE_VE[m] for m in ("guided-linear", "plain-linear", "plain-cubic", "guided-cubic"))


@pytest.mark.parametrize(
    "claim, ve, error, fails_at",
    [
        # Figure 4, each k: one k against the claim is enough for it to fail.
        ("guided_linear_explains_least", {"guided-linear": changed(GL, 4, PL[3] + 0.001)}, None, "4"),
        ("plain_cubic_explains_most", {"plain-cubic": changed(PC, 2, PL[1] - 0.001)}, None, "2"),
        ("guided_cubic_explains_about_as_much_as_plain_linear", {"guided-cubic": changed(GC, 3, PL[2] - 0.021)}, None, "3"),
        # Section 4.1 / Figure 5: component variances from the cumulative ones.
        ("guided_components_descending_first_five",
         {"guided-cubic": cumulative([0.59, 0.245, 0.03, 0.05, 0.015, 0.018])}, None, "3>4"),
        ("guided_components_descending_first_five",
         {"guided-linear": cumulative([0.58, 0.245, 0.05, 0.03, 0.031, 0.032])}, None, "4>5"),
        ("guided_component_6_explains_more_than_5",
         {"guided-linear": cumulative([0.58, 0.245, 0.05, 0.03, 0.018, 0.015])}, None, "6>5"),
        # Figure 6: plain PCA against 60, 60, 34, 25, 25, 25 % within 5 points; every model above half.
        ("relative_variance_first_two_nearly_60", {"plain-linear": from_relative([0.6, 0.66, 0.34, 0.25, 0.25, 0.25])},
         None, "2"),
        ("relative_variance_third_about_34", {"plain-linear": from_relative([0.6, 0.6, 0.28, 0.25, 0.25, 0.25])},
         None, "3"),
        ("relative_variance_others_about_25", {"plain-linear": from_relative([0.6, 0.6, 0.34, 0.25, 0.31, 0.25])},
         None, "5"),
        ("first_two_components_half_remaining", {"guided-linear": cumulative([0.58, 0.18, 0.05, 0.03, 0.015, 0.018])},
         None, "2"),
        # Figure 7, each k.
        ("plain_linear_more_accurate_than_guided_linear", None, {"plain-linear": changed(ERROR, 5, 0.96)}, "5"),
        ("plain_cubic_more_accurate_than_guided_cubic", None, {"plain-cubic": changed(ERROR - 0.1, 1, 1.96)}, "1"),
        ("cubic_beats_linear_error_plain", None, {"plain-cubic": changed(ERROR - 0.1, 6, 0.81)}, "6"),
        ("cubic_beats_linear_error_guided", None, {"guided-cubic": changed(ERROR - 0.05, 3, 1.26)}, "3"),
        ("guided_cubic_lower_error_than_plain_linear", None, {"guided-cubic": changed(ERROR - 0.05, 2, 1.41)}, "2"),
    ],
)
def test_each_claim_fails_where_its_numbers_go_against_it(claim, ve, error, fails_at):
    holding = claims_of(metrics_table())
    assert said(holding.loc[claim, "holds"]) == "True" and holding.loc[claim, "margin"] > 0
    failing = claims_of(metrics_table(ve, error))
    assert said(failing.loc[claim, "holds"]) == "False"
    assert failing.loc[claim, "fails_at"] == fails_at
    assert failing.loc[claim, "margin"] < 0


@pytest.mark.parametrize(
    "identity, settings, fails_at",
    [
        (Identity("ground truth", ("jaw_open", "lip_round"), (-0.6, 0.95), ("a", "b"), (0.1, 0.1)), {}, "1"),
        # Correlated with its articulator, but more with another one: not "mainly" it.
        (Identity("ground truth", ("jaw_open", "lip_round"), (-0.9, 0.8), ("a", "b"), (0.1, -0.85)), {}, "2"),
        (IDENTITY, {"identity_correlation": 0.92}, "1"),
    ],
)
def test_the_plain_components_are_mainly_jaw_and_lips_only_with_a_high_and_highest_correlation(identity, settings, fails_at):
    claims = claims_of(metrics_table(), identity=identity, **settings)
    assert said(claims.loc["plain_components_jaw_and_lips", "holds"]) == "False"
    assert claims.loc["plain_components_jaw_and_lips", "fails_at"] == fails_at


def test_the_tolerances_and_thresholds_of_config_are_honoured():
    # guided cubic - plain PCA: -1.0, -0.5, -0.94, -0.58, -1.06, -0.745 points.
    claims = claims_of(metrics_table(), variance_tolerance=0.0095)
    assert claims.loc["guided_cubic_explains_about_as_much_as_plain_linear", "fails_at"] == "1, 5"
    assert claims.loc["guided_cubic_explains_about_as_much_as_plain_linear", "tolerance"] == 0.0095
    assert said(claims_of(metrics_table(), variance_tolerance=0.011).loc[
        "guided_cubic_explains_about_as_much_as_plain_linear", "holds"]) == "True"
    off = {"plain-linear": from_relative([0.63, 0.6, 0.34, 0.25, 0.25, 0.25])}
    assert said(claims_of(metrics_table(off)).loc["relative_variance_first_two_nearly_60", "holds"]) == "True"
    tight = claims_of(metrics_table(off), relative_variance_tolerance=0.02)
    assert tight.loc["relative_variance_first_two_nearly_60", "fails_at"] == "1"
    assert tight.loc["relative_variance_first_two_nearly_60", "tolerance"] == 0.02
    # guided linear's second component explains 0.245 / 0.42 = 58 % of the remaining variance.
    assert claims_of(metrics_table(), relative_variance_threshold=0.59).loc[
        "first_two_components_half_remaining", "fails_at"] == "1, 2"
    # The study's config carries every key, with the defaults the code has.
    assert ClaimSettings.of(CONFIG["claims"]) == ClaimSettings.of({})


def test_an_ordering_that_ties_does_not_hold_and_a_tolerance_reached_exactly_does():
    tie = claims_of(metrics_table({"plain-cubic": changed(PC, 1, PL[0])}))
    assert said(tie.loc["plain_cubic_explains_most", "holds"]) == "False" and tie.loc["plain_cubic_explains_most", "margin"] == 0
    assert margin_holds("guided_cubic_explains_about_as_much_as_plain_linear", 0.0)
    assert not margin_holds("plain_cubic_explains_most", 0.0)
    assert not margin_holds("plain_cubic_explains_most", float("nan"))


def test_margins_agree_with_holds_on_many_tables():
    rng = np.random.default_rng(7)
    for _ in range(60):
        ve = {m: list(np.clip(np.array(BASE_VE[m]) + rng.normal(scale=0.01, size=6), 0, 0.999)) for m in MODELS}
        error = {m: list(BASE_ERROR[m] + rng.normal(scale=0.05, size=6)) for m in MODELS}
        identity = Identity("ground truth", ("a", "b"), tuple(rng.uniform(-1, 1, 2)), ("c", "d"), tuple(rng.uniform(-1, 1, 2)))
        claims = paper_claims(metrics_table(ve, error), identity=identity)
        for row in claims.itertuples():
            assert row.holds == margin_holds(row.claim, row.margin), row.claim
            assert (row.fails_at == "") == row.holds, row.claim


@pytest.mark.parametrize(
    "components, not_possible, checked",
    [
        (4, {"guided_component_6_explains_more_than_5": 6},
         {"guided_linear_explains_least": "1-4", "guided_components_descending_first_five": "1-4",
          "relative_variance_others_about_25": "4", "plain_components_jaw_and_lips": "1-2"}),
        (3, {"guided_component_6_explains_more_than_5": 6, "relative_variance_others_about_25": 4},
         {"guided_components_descending_first_five": "1-3", "relative_variance_third_about_34": "3"}),
        (2, {"guided_component_6_explains_more_than_5": 6, "relative_variance_others_about_25": 4,
             "relative_variance_third_about_34": 3},
         {"guided_components_descending_first_five": "1-2", "cubic_beats_linear_error_plain": "1-2"}),
    ],
)
def test_a_session_with_fewer_components_checks_what_exists_and_says_what_it_cannot(components, not_possible, checked):
    metrics = metrics_table()
    metrics = metrics[metrics["components"] <= components]
    claims = claims_of(metrics, components=components)
    for claim, needed in not_possible.items():
        assert claims.loc[claim, "holds"] == "not possible"
        assert claims.loc[claim, "numbers"] == (
            f"not possible: needs {needed} components, the claims are checked with {components} (claims.components)"
        )
        assert np.isnan(claims.loc[claim, "margin"]) and claims.loc[claim, "checked_components"] == ""
    assert claims.loc[list(checked), "checked_components"].to_dict() == checked
    others = claims.drop(index=list(not_possible))
    assert others["holds"].map(type).eq(bool).all() and others["holds"].all()


def test_metrics_with_fewer_components_than_the_claims_ask_are_refused():
    metrics = metrics_table()
    with pytest.raises(ValueError, match=r"metrics have no row for model 'plain-linear' with \[5, 6\] components "
                                         r"\(the claims are checked with 1 to 6: claims.components\)"):
        paper_claims(metrics[metrics["components"] <= 4], identity=IDENTITY)
    with pytest.raises(ValueError, match=r"claims need the four models of the study; metrics lack: \['plain-cubic'\]"):
        paper_claims(metrics[metrics["model"] != "plain-cubic"])


def test_section_33_is_not_possible_without_scores_or_without_the_named_articulators():
    claims = claims_of(metrics_table(), identity=None)
    assert claims.loc["plain_components_jaw_and_lips", "holds"] == "not possible"
    assert claims.loc["plain_components_jaw_and_lips", "numbers"] == "not possible: no component scores were given to correlate"
    rng = np.random.default_rng(0)
    missing = identity_from_scores(rng.normal(size=(50, 2)), rng.normal(size=(50, 2)), ["tongue tip", "lower lip"],
                                   ["jaw open/close", "lip spread/round"], source="guided-linear components")
    claims = claims_of(metrics_table(), identity=missing)
    assert claims.loc["plain_components_jaw_and_lips", "numbers"] == (
        "not possible: the guided-linear components have no 'jaw open/close', 'lip spread/round' "
        "(they are: tongue tip, lower lip); name them in claims.plain_articulators"
    )
    assert claims.drop(index="plain_components_jaw_and_lips")["holds"].all()


def test_identity_from_scores_finds_the_target_and_the_next_articulator():
    rng = np.random.default_rng(1)
    jaw, lips, other = rng.normal(size=(3, 400))
    scores = np.column_stack([-3 * jaw + 0.3 * rng.normal(size=400), lips + 0.6 * other, rng.normal(size=400)])
    identity = identity_from_scores(scores, np.column_stack([jaw, lips, other]), ["jaw", "lips", "other"],
                                    ["jaw", "lips"], source="ground truth")
    assert identity.r[0] == pytest.approx(np.corrcoef(scores[:, 0], jaw)[0, 1], abs=1e-12) and identity.r[0] < -0.99
    assert identity.other[1] == "other" and identity.other_r[1] == pytest.approx(np.corrcoef(scores[:, 1], other)[0, 1])
    assert identity.reason == ""


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"variance_tolerance": 1.5}, r"claims.variance_tolerance must be a number from 0 to 1, got 1.5"),
        ({"identity_correlation": "high"}, r"claims.identity_correlation must be a number from 0 to 1, got 'high'"),
        ({"components": 1}, r"claims.components must be an integer of at least 2, got 1"),
        ({"tolerance": 0.1}, r"claims settings: unknown keys \['tolerance'\]"),
        ({"plain_articulators": [{"truth": "jaw_open", "guide": "jaw"}]},
         r"claims.plain_articulators must name the articulators of plain components 1 and 2 \(two entries\), got 1"),
        ({"plain_articulators": [{"truth": "jaw_open"}, {"truth": "lip_round", "guide": "lips"}]},
         r"claims.plain_articulators entry 1 must have exactly the keys truth and guide"),
    ],
)
def test_bad_claim_settings_are_refused(settings, message):
    with pytest.raises(ValueError, match=message):
        paper_claims(metrics_table(), settings=settings)


# ---------------------------------------------------------------------------------- held out


def heldout_table(ve=None, error=None, *, n_folds=3, note="k-fold: 3 folds of whole utterances (seed 0)"):
    pooled = metrics_table(ve, error).assign(fold="pooled", n_folds=n_folds, note=note)
    fold = pooled.assign(fold="0", variance_explained=0.0)  # per-fold rows are not what the claims read
    return pd.concat([fold, pooled], ignore_index=True)


def test_held_out_claims_are_checked_on_the_pooled_measures():
    claims = paper_claims(metrics_table(), identity=IDENTITY)
    worse = {"plain-cubic": changed(PC, 6, PL[5] - 0.002)}  # held out, plain cubic falls below PCA at six
    held = heldout_claims(claims, heldout_table(worse), None).set_index("claim")
    assert said(held.loc["plain_cubic_explains_most", "holds"]) == "True"
    assert said(held.loc["plain_cubic_explains_most", "heldout_holds"]) == "False"
    assert held.loc["plain_cubic_explains_most", "heldout_fails_at"] == "6"
    assert held.loc["plain_cubic_explains_most", "heldout_margin"] == pytest.approx(-0.002)
    assert said(held.loc["guided_linear_explains_least", "heldout_holds"]) == "True"
    # Section 3.3 needs component scores, which the held-out measures do not keep.
    assert held.loc["plain_components_jaw_and_lips", "heldout_holds"] == "not possible"
    assert held.loc["plain_components_jaw_and_lips", "heldout_numbers"] == HELDOUT_SCORES_REASON
    assert (held["heldout_note"] == "k-fold: 3 folds of whole utterances (seed 0)").all()
    assert "margin_p2_5" not in held.columns  # no bootstrap given


def test_held_out_claims_of_a_session_without_folds_are_not_possible_with_the_reason():
    reason = "not possible: the session has one utterance ('a-d-a') after cleaning, and held-out evaluation needs 2 or more"
    claims = paper_claims(metrics_table(), identity=IDENTITY)
    heldout = heldout_table(n_folds=0, note=reason).assign(variance_explained=np.nan, mean_marker_error_mm=np.nan)
    bootstrap = pd.DataFrame({"claim": list(CLAIM_IDS), "margin_p2_5": np.nan, "margin_p97_5": np.nan,
                              "share_holds": np.nan, "n_boot": 0, "note": "no resamples"})
    held = heldout_claims(claims, heldout, bootstrap)
    assert (held["heldout_holds"] == "not possible").all() and (held["heldout_numbers"] == reason).all()
    assert held["holds"].tolist() == claims["holds"].tolist()
    assert (held["bootstrap_n_boot"] == 0).all() and (held["bootstrap_note"] == "no resamples").all()


def test_the_run_summary_counts_claims_that_hold_and_those_not_possible(tmp_path):
    results = tmp_path / "results"
    metrics = metrics_table()
    claims = paper_claims(metrics[metrics["components"] <= 4], identity=IDENTITY, settings={"components": 4})
    held = heldout_claims(claims, heldout_table({"plain-cubic": changed(PC, 2, PL[1] - 0.001)}), None, settings={"components": 4})
    write_csv(held, results / "evaluation/claims.csv")
    assert claims_lines(results) == [
        "claims: 14 of 15 hold in sample, 1 not possible",
        "        12 of 15 hold held out, 2 not possible (k-fold: 3 folds of whole utterances (seed 0))",
    ]


# ---------------------------------------------------------------------------------- a session


@pytest.fixture(scope="module")
def session():
    """Nine VCVs of the simulated speaker, cleaned and head-aligned as the study does, with their truth."""
    vowels, consonants = ["a", "i", "u"], ["d", "p", "l"]
    corpus = simulate_corpus(vowels=vowels, consonants=consonants, reliable_vowels=vowels, reliable_consonants=consonants)
    reference = CONFIG["alignment"]["reference_markers"]
    cleaned = clean_session(corpus.recordings, max_gap=CONFIG["cleaning"]["max_gap_frames"], keep_markers=reference)
    aligned, _, _ = align_heads(cleaned.coords, cleaned.markers, reference, reference="mean")
    truth, articulators = match_truth(corpus.truth, cleaned.utterance, cleaned.frame)
    guides = CONFIG["guide_sets"]["paper"]
    models = {name: {"degree": s["degree"], "guide_set": guides if s["guide_set"] else None}
              for name, s in CONFIG["models"].items()}
    fitted = {name: fit_study_model(aligned, cleaned.markers, n_components=6, **settings)[0]
              for name, settings in models.items()}
    metrics = pd.concat([model_metrics(m, aligned, name=name) for name, m in fitted.items()], ignore_index=True)
    return {"coords": aligned, "markers": cleaned.markers, "utterance": cleaned.utterance, "truth": truth[articulators],
            "models": models, "fitted": fitted, "metrics": metrics}


@pytest.mark.parametrize("with_truth", [True, False])
def test_the_bootstrap_resamples_every_margin_and_agrees_with_the_claims_on_the_session(session, with_truth):
    truth = session["truth"] if with_truth else None
    table = bootstrap_claims(session["coords"], session["markers"], session["utterance"], models=session["models"],
                             n_boot=12, seed=3, truth=truth)
    identity = session_identity(session["coords"], session["fitted"]["plain-linear"], session["fitted"]["guided-linear"],
                                truth)
    assert identity.source == ("ground truth" if with_truth else "guided-linear components")
    claims = paper_claims(session["metrics"], identity=identity)
    assert table["claim"].tolist() == list(CLAIM_IDS)
    np.testing.assert_allclose(table["margin"], claims["margin"], rtol=1e-9, atol=1e-12)
    assert table["holds"].tolist() == claims["holds"].tolist()
    # Every claim is possible with six components, and every margin has an interval.
    assert np.isfinite(table[["margin", "margin_p2_5", "margin_p97_5", "share_holds"]].to_numpy()).all()
    assert (table["margin_p2_5"] < table["margin_p97_5"]).all()
    shares = table["share_holds"] * 12
    np.testing.assert_allclose(shares, np.round(shares), atol=1e-9)


def test_the_bootstrap_gives_no_interval_to_a_claim_the_session_cannot_check(session):
    table = bootstrap_claims(session["coords"], session["markers"], session["utterance"], models=session["models"],
                             n_boot=3, seed=0, settings={"components": 4}).set_index("claim")
    row = table.loc["guided_component_6_explains_more_than_5"]
    assert row["holds"] == "not possible"
    assert np.isnan(row[["margin", "margin_p2_5", "margin_p97_5", "share_holds"]].to_numpy(dtype=float)).all()
    assert table.loc["relative_variance_others_about_25", "checked_components"] == "4"
    assert np.isfinite(table.drop(index="guided_component_6_explains_more_than_5")["margin_p2_5"]).all()


def test_the_bootstrap_refuses_a_truth_of_the_wrong_length_or_with_gaps(session):
    with pytest.raises(ValueError, match=r"truth has 5 rows but the session has \d+ frames"):
        bootstrap_claims(session["coords"], session["markers"], session["utterance"], models=session["models"],
                         n_boot=2, truth=session["truth"].iloc[:5])
    gaps = session["truth"].copy()
    gaps.iloc[3, 0] = np.nan
    with pytest.raises(ValueError, match=r"truth: some articulator values are missing or not finite"):
        bootstrap_claims(session["coords"], session["markers"], session["utterance"], models=session["models"],
                         n_boot=2, truth=gaps)


@pytest.mark.parametrize("degree, n_dims", [(1, 3), (3, 3), (3, 2), (5, 2)])
def test_the_bootstraps_errors_per_component_are_those_of_model_metrics(degree, n_dims):
    rng = np.random.default_rng(degree)
    coords = rng.normal(size=(1300, 7, 3))[:, :, :n_dims] + np.linspace(0, 5, 1300)[:, None, None] ** 2 / 10
    guides = [list(range(n_dims)), list(range(n_dims, 3 * n_dims)), None]
    for guide in (None, guides):
        model = Model(3, degree=degree, guides=None if guide is None else [g or list(range(3 * n_dims, 7 * n_dims))
                                                                         for g in guide])
        X = coords.reshape(len(coords), -1)
        model.fit(X)
        work = (np.empty((512, X.shape[1])), np.empty((512, X.shape[1])), np.empty((512, 7)))
        errors, scores = _errors_and_scores(model, X, n_dims=n_dims, components=3, n_scores=3, work=work)
        expected = model_metrics(model, coords, name="m")["mean_marker_error_mm"].to_numpy()
        np.testing.assert_allclose(errors, expected, rtol=1e-12)
        np.testing.assert_allclose(scores, model.transform(X), rtol=1e-10, atol=1e-10)
        score = model.transform(X)[:, 2]
        out = np.ones((len(score), degree + 1))
        np.testing.assert_array_equal(_component_basis(model, score, 2, out), model._basis(score, 2))


def test_the_claims_of_results_are_made_of_checked_results():
    results = claim_results(numbers_from_metrics(metrics_table(), 6, identity=IDENTITY))
    assert [result.claim.claim for result in results] == list(CLAIM_IDS)
    assert all(result.checked == result.claim.components for result in results)
