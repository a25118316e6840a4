"""A session too small to hold anything out: one C3D recording, run with the README's command.

The project folder holds one simulated utterance (gnome.synth, written as a Vicon session
writes it) and the study's config reading it instead of simulating. The README's command plans
the run with -n (and makes no report), then runs it: every output is made, the held-out
evaluation is reported as not possible with the reason, and the run ends with its summary.
A guide marker that cleaning dropped stops the fit with a message naming it as dropped.
"""

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from gnome.claims import CLAIM_IDS
from gnome.files import read_table
from gnome.io import write_c3d
from gnome.synth import BAD_MARKERS, simulate_corpus

REPO = Path(__file__).resolve().parents[2]
UTTERANCE = "a-d-a"
MODELS = ["plain-linear", "guided-linear", "plain-cubic", "guided-cubic"]
# The README's command for the study and its report, run from the project folder.
README_COMMAND = [
    sys.executable,
    "-m",
    "snakemake",
    "--snakefile",
    str(REPO / "Snakefile"),
    "--workflow-profile",
    str(REPO / "workflow" / "profiles" / "default"),
    "--report-after-run",
    "--report",
    "results/report.html",
]
NOT_POSSIBLE = "not possible: the session has one utterance ('a-d-a') after cleaning"
# Three components (of the study's six): every kind of output, fewer animations to make.
N_COMPONENTS = 3
STUDY = yaml.safe_load((REPO / "config.yaml").read_text())
FEWER_COMPONENTS = {
    "n_components": N_COMPONENTS,
    "claims": {**STUDY["claims"], "components": N_COMPONENTS},
    "figures": {**STUDY["figures"], "extreme_components": 2},
}

pytestmark = pytest.mark.slow


def snakemake(directory, *args):
    """The README's command in ``directory``: (return code, stdout and stderr together)."""
    done = subprocess.run(
        [*README_COMMAND, *args], cwd=directory, capture_output=True, text=True,
        env={**os.environ, "PYTHONHASHSEED": "0"},
    )
    return done.returncode, done.stdout + done.stderr


def one_utterance_project(directory, *, stem=UTTERANCE, **changes):
    """A project folder with one simulated C3D recording (``{stem}.c3d``) and the study's config reading it."""
    (directory / "recordings").mkdir(parents=True)
    corpus = simulate_corpus(vowels=["a"], consonants=["d"], reliable_vowels=["a"], reliable_consonants=["d"])
    write_c3d(directory / "recordings" / f"{stem}.c3d", corpus.recordings[UTTERANCE])
    config = yaml.safe_load((REPO / "config.yaml").read_text())
    config["corpus"].update(simulate=False, recordings=[f"recordings/{stem}.c3d"])
    for key, value in changes.items():
        config[key] = value
    (directory / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return directory


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    directory = one_utterance_project(tmp_path_factory.mktemp("small") / "one", **FEWER_COMPONENTS)
    planned = snakemake(directory, "-n")
    done = snakemake(directory)
    return directory, planned, done


def test_the_readme_command_with_n_plans_the_run_and_makes_no_report(run):
    directory, (code, output), _ = run
    assert code == 0, output[-5000:]
    assert "marked for report but does not exist" not in output
    assert "Dry run: no report is made; the run without -n writes it." in output
    for rule in ("clean_recordings", "validate_models", "check_claims", "render_audit"):
        assert rule in output, rule
    assert "What this run found" not in output  # a dry run has nothing to summarise


def test_a_session_of_one_utterance_runs_to_the_end_with_every_output(run):
    directory, _, (code, output) = run
    assert code == 0, output[-8000:]
    results = directory / "results"
    selection = read_table(results / "clean/selection.csv")
    kept = selection[selection["kept"]]
    assert kept[kept["kind"] == "utterance"]["name"].tolist() == [UTTERANCE]
    assert set(selection[~selection["kept"]]["name"]) <= set(BAD_MARKERS)
    metrics = read_table(results / "evaluation/metrics.csv")
    assert metrics.groupby("model").size().to_dict() == {m: N_COMPONENTS for m in MODELS}
    for path in ["report.html", "audit/audit.html", "guides/suggested.csv", "figures/fig7_marker_error.svg",
                 *[f"explorer/{m}.html" for m in MODELS], *[f"models/{m}.json" for m in MODELS]]:
        assert (results / path).stat().st_size > 0, path


def test_held_out_evaluation_is_reported_as_not_possible_with_the_reason(run):
    directory, _, (code, output) = run
    assert code == 0, output[-8000:]
    results = directory / "results"
    heldout = read_table(results / "evaluation/heldout.csv")
    assert (heldout["n_folds"] == 0).all() and (heldout["fold"] == "pooled").all()
    assert heldout["variance_explained"].isna().all()
    assert heldout["note"].str.startswith(NOT_POSSIBLE).all()
    claims = read_table(results / "evaluation/claims.csv")
    assert claims["claim"].tolist() == list(CLAIM_IDS)
    # In sample as always, except claims that need more components than the session has.
    assert set(claims["holds"].astype(str)) <= {"True", "False", "not possible"}
    assert (claims["holds"].astype(str) != "not possible").any()
    assert (claims["heldout_holds"] == "not possible").all()
    assert claims["heldout_numbers"].str.startswith(NOT_POSSIBLE).all()
    assert (claims["bootstrap_n_boot"] == 0).all() and claims["share_holds"].isna().all()
    log = (results / "logs/validate_models.log").read_text()
    assert f"held-out evaluation: {NOT_POSSIBLE}" in log


def test_the_run_ends_with_a_summary_of_what_it_found(run):
    directory, _, (code, output) = run
    assert code == 0, output[-8000:]
    summary = output[output.index("What this run found:"):]
    frames = read_table(directory / "results/evaluation/metrics.csv")
    n_markers = 30 - len(BAD_MARKERS)
    assert f"session: 1 recording file, {n_markers} of 30 markers kept, 1 of 1 utterance kept, " in summary
    for model in MODELS:
        row = frames[(frames["model"] == model) & (frames["components"] == N_COMPONENTS)].iloc[0]
        assert (
            f"{100 * row['variance_explained']:6.2f} % variance explained, "
            f"{row['mean_marker_error_mm']:.3f} mm mean marker error ({N_COMPONENTS} components)"
        ) in summary, model
    holds = read_table(directory / "results/evaluation/claims.csv")["holds"].astype(str)
    line = f"claims: {(holds == 'True').sum()} of {len(CLAIM_IDS)} hold in sample"
    not_possible = (holds == "not possible").sum()
    assert line + (f", {not_possible} not possible" if not_possible else "") in summary
    assert f"held out: {NOT_POSSIBLE}" in summary
    assert "report: results/report.html" in summary
    assert f"results: {(directory / 'results').resolve()}" in summary


def test_a_guide_marker_dropped_by_selection_is_named_as_dropped(tmp_path):
    # RJWA is in the recording but badly tracked: cleaning's selection drops it.
    study = yaml.safe_load((REPO / "config.yaml").read_text())
    paper = [dict(component) for component in study["guide_sets"]["paper"]]
    paper[0]["markers"] = [*paper[0]["markers"], "RJWA"]
    directory = one_utterance_project(tmp_path / "dropped", guide_sets={**study["guide_sets"], "paper": paper})
    code, output = snakemake(directory, "results/models/guided-linear.json")
    assert code != 0
    log = (directory / "results/logs/fit_model/guided-linear.log").read_text()
    reason = read_table(directory / "results/clean/selection.csv").set_index("name").loc["RJWA", "reason"]
    expected = (
        "guide set 'paper', component 'jaw open/close': marker 'RJWA' is in the recordings but was dropped by "
        f"cleaning's selection (results/clean/selection.csv: {reason}); to keep it, set cleaning.keep_markers: [RJWA]"
    )
    assert expected in log
    assert "not in the data" not in log
    assert expected in output  # shown by the run (show-failed-logs)
    assert not pd.isna(reason) and reason


def test_leave_one_vowel_out_on_names_that_are_not_vcv_stops_before_any_job(tmp_path):
    directory = one_utterance_project(
        tmp_path / "takes", stem="0021", validation={"scheme": "leave-one-vowel-out", "k": 5, "seed": 0, "bootstrap": 20}
    )
    code, output = snakemake(directory, "-n")
    assert code != 0
    assert (
        "config validation.scheme: leave-one-vowel-out needs utterances named vowel-consonant-vowel (like 'a-sh-a'), "
        "and utterance '0021' is not; choose validation.scheme k-fold or leave-one-utterance-out"
    ) in output
    assert not (directory / "results/clean").exists()
