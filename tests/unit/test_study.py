"""The study on the full simulated speaker, through the library calls the rules make."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from gnome.claim_numbers import session_identity
from gnome.claims import heldout_claims, paper_claims
from gnome.evaluate import match_truth, model_metrics, truth_correlations
from gnome.folds import make_folds
from gnome.specs import MODEL_KINDS, fit_study_model
from gnome.synth import SPEAKERS
from gnome.validation import evaluate_combination

REPO = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())


@pytest.fixture(scope="module")
def study(simulated_study):
    session, aligned, fit_residual = simulated_study["session"], simulated_study["aligned"], simulated_study["residual"]
    models, tables = {}, []
    for name, settings in CONFIG["models"].items():
        guides = CONFIG["guide_sets"][settings["guide_set"]] if settings["guide_set"] else None
        models[name], _ = fit_study_model(
            aligned, session.markers, degree=settings["degree"], n_components=6, guide_set=guides
        )
        tables.append(model_metrics(models[name], aligned, name=name))
    truth = simulated_study["truth"]
    return {
        "session": session,
        "aligned": aligned,
        "residual": fit_residual,
        "models": models,
        "metrics": pd.concat(tables, ignore_index=True),
        "truth": match_truth(truth, session.utterance, session.frame),
    }


def test_cleaning_arrives_at_the_studys_27_markers_and_27_vcvs(study):
    session = study["session"]
    assert len(session.markers) == 27
    expected = {f"{v}-{c}-{v}" for v in "aiu" for c in ("d", "g", "j", "l", "p", "r", "sh", "v", "z")}
    assert set(session.selection.utterances) == expected
    assert 5600 <= session.coords.shape[0] <= 5850
    assert set(session.selection.dropped_markers) == {"RFH", "LNOS", "RJWA"}


def test_head_alignment_leaves_only_the_reference_markers_own_motion(study):
    # Each reference marker moves on the skull by noise, slow jitter and its small share of the
    # skin motion (none of these on the easy speaker); 4 markers x 3 axes with 6 parameters
    # fitted leave half of that variance: RMS distance about sqrt(mean of 3 sd^2 / 2).
    speaker = SPEAKERS[CONFIG["simulation"]["speaker"]]
    amplitude = speaker.skin.amplitude_mm if speaker.skin else (0.0, 0.0, 0.0)
    variance = [
        sum((a * (speaker.skin.mobility[m] if speaker.skin else 0.0)) ** 2 for a in amplitude)
        + 3 * (speaker.wobble_mm**2 + CONFIG["simulation"]["noise_mm"] ** 2)
        for m in CONFIG["alignment"]["reference_markers"]
    ]
    expected = np.sqrt(np.mean(variance) * 6 / 12)
    assert np.median(study["residual"]) == pytest.approx(expected, rel=0.15)


def test_guided_components_follow_their_articulators(study):
    truth, articulators = study["truth"]
    X = study["aligned"].reshape(len(study["aligned"]), -1)
    for name in ("guided-linear", "guided-cubic"):
        model = study["models"][name]
        table = truth_correlations(
            model.transform(X), truth, articulators, model=name, component_names=model.component_names_
        )
        r = table.set_index(["component", "articulator"])["r"]
        assert abs(r[(1, "jaw_open")]) >= 0.9, name
        assert abs(r[(2, "lip_round")]) >= 0.9, name


def test_plain_linear_is_pca_on_the_simulated_speaker(study):
    X = study["aligned"].reshape(len(study["aligned"]), -1)
    singular = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
    expected = np.cumsum(singular[:6] ** 2) / np.sum(singular**2)
    np.testing.assert_allclose(study["models"]["plain-linear"].variance_explained_, expected, atol=1e-9)
    assert set(MODEL_KINDS) == set(CONFIG["models"])


def verdict(holds, fails_at):
    """A claims table cell: yes, no (with the components where it fails), or not possible."""
    if str(holds) == "True":
        return "yes"
    if str(holds) == "False":
        return f"no (fails at {fails_at})" if fails_at else "no"
    return str(holds)


def results_table(metrics, claims):
    """The README's table of results: one row per model at 6 components, and one row per claim."""
    lines = [
        "| model | variance explained | mean marker error (mm) | held out: variance explained | held out: error (mm) |",
        "|---|---|---|---|---|",
    ]
    for row in metrics[metrics["components"] == 6].itertuples():
        lines.append(
            f"| {row.model} | {100 * row.variance_explained:.2f} % | {row.mean_marker_error_mm:.3f} "
            f"| {100 * row.heldout_variance_explained:.2f} % | {row.heldout_mean_marker_error_mm:.3f} |"
        )
    lines += ["", "| paper | claim | components | holds in sample | holds held out |", "|---|---|---|---|---|"]
    for row in claims.itertuples():
        lines.append(
            f"| {row.source} | {row.statement} | {row.checked_components} | {verdict(row.holds, row.fails_at)} "
            f"| {verdict(row.heldout_holds, row.heldout_fails_at)} |"
        )
    return "\n".join(lines)


def test_the_readme_shows_the_numbers_this_code_computes(study):
    validation = CONFIG["validation"]
    folds = make_folds(study["session"].utterance, scheme=validation["scheme"], k=validation["k"], seed=validation["seed"])
    tables, heldout = [], []
    for name, settings in CONFIG["models"].items():
        guides = CONFIG["guide_sets"][settings["guide_set"]] if settings["guide_set"] else None
        _, _, table, per_fold = evaluate_combination(
            study["aligned"], study["session"].markers, study["session"].utterance, degree=settings["degree"],
            n_components=6, guide_set=guides, folds=folds, name=name,
        )
        tables.append(table)
        heldout.append(per_fold)
    metrics = pd.concat(tables, ignore_index=True)
    np.testing.assert_allclose(metrics["variance_explained"], study["metrics"]["variance_explained"], rtol=1e-12)
    truth, articulators = study["truth"]
    models = study["models"]
    identity = session_identity(
        study["aligned"], models["plain-linear"], models["guided-linear"], truth[articulators], settings=CONFIG["claims"]
    )
    claims = paper_claims(metrics, identity=identity, settings=CONFIG["claims"])
    claims = heldout_claims(claims, pd.concat(heldout, ignore_index=True), None, settings=CONFIG["claims"])
    study = {**study, "metrics": metrics}
    readme = (REPO / "README.md").read_text()
    shown = re.search(r"<!-- results:start -->\n(.*?)\n<!-- results:end -->", readme, re.S)
    assert shown, "README.md lacks the results block"
    assert shown.group(1).strip() == results_table(study["metrics"], claims), (
        "README.md's results differ from what the code computes; the block should read:\n"
        + results_table(study["metrics"], claims)
    )
