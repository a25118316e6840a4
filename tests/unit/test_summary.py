"""The summary a run prints at its end, from the tables it wrote."""

import numpy as np
import pandas as pd
import pytest
from gnome.files import write_csv
from gnome.frames import Frames
from gnome.summary import report_path, run_summary


def write_session(results, *, heldout_holds, heldout_numbers, heldout_note):
    selection = pd.DataFrame(
        [
            {"kind": "marker", "name": "TT", "kept": True, "reason": ""},
            {"kind": "marker", "name": "TB", "kept": True, "reason": ""},
            {"kind": "marker", "name": "CH08", "kept": False, "reason": "dropped by configuration (drop_markers)"},
            {"kind": "utterance", "name": "0021", "kept": True, "reason": ""},
        ]
    )
    write_csv(selection, results / "clean/selection.csv")
    Frames(coords=np.zeros((7, 2, 3)), markers=["TT", "TB"], utterance=["0021"] * 7, frame=np.arange(7)).save(
        results / "aligned/frames.npz"
    )
    metrics = pd.DataFrame(
        {
            "model": ["plain-linear", "plain-linear", "1e3", "1e3"],
            "components": [1, 2, 1, 2],
            "variance_explained": [0.9, 0.99254, 0.8, 0.95],
            "mean_marker_error_mm": [0.5, 0.2881, 0.7, 0.4],
        }
    )
    write_csv(metrics, results / "evaluation/metrics.csv")
    claims = pd.DataFrame(
        {
            "claim": ["a", "b", "c"],
            "holds": [True, False, True],
            "heldout_numbers": heldout_numbers,
            "heldout_holds": heldout_holds,
            "heldout_note": heldout_note,
        }
    )
    write_csv(claims, results / "evaluation/claims.csv")


def test_the_summary_names_the_session_the_models_the_claims_and_where_the_results_are(tmp_path):
    results = tmp_path / "results"
    note = "k-fold: 2 folds of whole utterances (seed 0)"
    write_session(results, heldout_holds=[True, False, False], heldout_numbers=["x", "y", "z"], heldout_note=note)
    text = run_summary(results, files=["pos/0021.pos"], report="results/report.html")
    assert text == (
        "What this run found:\n"
        "session: 1 recording file, 2 of 3 markers kept, 1 of 1 utterance kept, 7 frames\n"
        "models:\n"
        "  plain-linear   99.25 % variance explained, 0.288 mm mean marker error (2 components)\n"
        "  1e3            95.00 % variance explained, 0.400 mm mean marker error (2 components)\n"
        "claims: 2 of 3 hold in sample\n"
        f"        1 of 3 hold held out ({note})\n"
        "report: results/report.html\n"
        f"results: {results.resolve()}\n"
    )


def test_a_session_of_one_utterance_says_why_nothing_was_held_out(tmp_path):
    results = tmp_path / "results"
    reason = "not possible: the session has one utterance ('0021') after cleaning, and held-out evaluation needs 2 or more"
    write_session(results, heldout_holds=["not possible"] * 3, heldout_numbers=[reason] * 3, heldout_note=[reason] * 3)
    lines = run_summary(results).splitlines()
    assert lines[-3:] == ["claims: 2 of 3 hold in sample", f"        held out: {reason}", f"results: {results.resolve()}"]
    assert not any(line.startswith("report:") for line in lines)


def test_missing_files_are_left_out_without_a_word(tmp_path):
    results = tmp_path / "results"
    assert run_summary(results) == ""  # a dry run, or nothing built yet
    write_csv(
        pd.DataFrame({"model": ["m"], "components": [3], "variance_explained": [0.5], "mean_marker_error_mm": [1.0]}),
        results / "evaluation/metrics.csv",
    )
    assert run_summary(results).splitlines() == [
        "What this run found:",
        "models:",
        "  m   50.00 % variance explained, 1.000 mm mean marker error (3 components)",
        f"results: {results.resolve()}",
    ]


def test_a_table_that_cannot_be_read_is_named_and_the_rest_still_summarised(tmp_path):
    results = tmp_path / "results"
    write_session(results, heldout_holds=[True] * 3, heldout_numbers=["x"] * 3, heldout_note=[""] * 3)
    (results / "evaluation/metrics.csv").write_text("model,components\nm,1\n")
    lines = run_summary(results).splitlines()
    assert lines[1].startswith("session: ")
    assert lines[2].startswith(f"(a table of {results} could not be read for this summary: ")
    assert "variance_explained" in lines[2]
    assert lines[3:5] == ["claims: 2 of 3 hold in sample", "        3 of 3 hold held out"]


@pytest.mark.parametrize(
    "argv, path",
    [
        (["snakemake", "--report-after-run", "--report", "results/report.html"], "results/report.html"),
        (["snakemake", "--report=out/r.html", "--report-after-run"], "out/r.html"),
        (["snakemake", "-n", "--cores", "2"], None),
        (["snakemake", "--report"], None),
    ],
)
def test_the_report_path_comes_from_the_command_line(argv, path):
    assert report_path(argv) == path
