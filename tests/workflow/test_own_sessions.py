"""A lab's own session, run as the README says: a project folder with the recordings and a short config.

Two sessions written as labs' files are (tests/sessions.py): two Carstens AG501 takes named
0021.pos and 0022.pos with the issue's minimal config, and a single 2-D MOCHA-like .ema table
with a minimal table config; and the configs `gnome init` writes for each, planned for every
output and run up to the report.
"""

import base64
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from sessions import (
    MOCHA_COILS,
    MOCHA_GUIDES,
    MOCHA_OPTIONS,
    POS_CONFIG,
    POS_GUIDES,
    POS_MOVING_SENSORS,
    POS_RATE_HZ,
    POS_TAKES,
    mocha_config,
    write_mocha_session,
    write_pos_session,
)

REPO = Path(__file__).resolve().parents[2]
MODELS = ["plain-linear", "guided-linear", "plain-cubic", "guided-cubic"]
GUIDED = ["guided-linear", "guided-cubic"]
# The README's command for your own recordings.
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

pytestmark = pytest.mark.slow


def snakemake(directory, *args):
    """The README's command, run from the project folder; stdout and stderr together."""
    done = subprocess.run(
        [*README_COMMAND, *args],
        cwd=directory,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONHASHSEED": "0"},
    )
    return done.returncode, done.stdout + done.stderr


def run_logs(directory):
    return "".join(path.read_text() for path in (directory / ".snakemake/log").glob("*.snakemake.log"))


def report_text(path):
    """The report's text with its embedded files (base64 data) decoded, to search in."""
    html = path.read_text(errors="replace")
    decoded = []
    for match in re.finditer(r"base64,([A-Za-z0-9+/=]{8,})", html):
        try:
            decoded.append(base64.b64decode(match.group(1)).decode("utf-8", errors="replace"))
        except ValueError:
            continue
    return html + "\n".join(decoded)


def read_selection(directory):
    return pd.read_csv(directory / "results/clean/selection.csv", dtype={"name": str}, keep_default_na=False)


def kept(selection, kind):
    rows = selection[(selection["kind"] == kind) & (selection["kept"].astype(str) == "True")]
    return set(rows["name"])


def pos_project(directory):
    directory.mkdir(parents=True)
    write_pos_session(directory / "pos")
    return directory


def mocha_project(directory):
    directory.mkdir(parents=True)
    write_mocha_session(directory / "mocha")
    return directory


@pytest.fixture(scope="module")
def pos_run(tmp_path_factory):
    directory = pos_project(tmp_path_factory.mktemp("own") / "ag501")
    (directory / "config.yaml").write_text(POS_CONFIG)
    # The README's steps: -n first lists what it will do.
    planned = snakemake(directory, "-n")
    done = snakemake(directory)
    return directory, planned, done


@pytest.fixture(scope="module")
def table_run(tmp_path_factory):
    directory = mocha_project(tmp_path_factory.mktemp("own") / "mocha")
    (directory / "config.yaml").write_text(mocha_config())
    return directory, snakemake(directory)


def assert_study_outputs(directory, *, n_components):
    """Every output the study produces is there: models, metrics, claims, figures, explorer, audit, report."""
    results = directory / "results"
    for name in MODELS:
        assert (results / f"models/{name}.json").is_file(), name
        assert (results / f"explorer/{name}.html").stat().st_size > 1000, name
        assert (results / f"figures/marker_error_map/{name}.png").stat().st_size > 1000, name
        assert len(list((results / f"animations/{name}").glob("*.gif"))) == n_components, name
    for name in GUIDED:
        assert (results / f"figures/fig3_extremes/{name}.png").stat().st_size > 1000, name
    for name in [
        "availability",
        "fig1_marker_layout",
        "fig4_variance_explained",
        "fig5_component_variance",
        "fig6_relative_variance",
        "fig7_marker_error",
    ]:
        for extension in ("png", "svg"):
            assert (results / f"figures/{name}.{extension}").stat().st_size > 1000, name
    for name in [
        "evaluation/metrics.csv",
        "evaluation/claims.csv",
        "audit/audit.ipynb",
        "audit/audit.html",
        "report.html",
    ]:
        assert (results / name).stat().st_size > 0, name
    assert not (results / "corpus").exists()  # recordings named: read, not simulated
    assert not (results / "evaluation/ground_truth.csv").exists()


def assert_sane_metrics(directory, *, n_components):
    metrics = pd.read_csv(directory / "results/evaluation/metrics.csv")
    assert metrics.groupby("model").size().to_dict() == {name: n_components for name in MODELS}
    for name, rows in metrics.groupby("model"):
        rows = rows.sort_values("components")
        assert rows["components"].tolist() == list(range(1, n_components + 1))
        explained = rows["variance_explained"].to_numpy()
        assert (np.diff(explained) > 0).all(), (name, explained)
        assert 0.3 < explained[0] and explained[-1] <= 1.0, (name, explained)
        assert (np.diff(rows["mean_marker_error_mm"].to_numpy()) < 0).all(), name
    return metrics


# ---------------------------------------------------------------- the AG501 .pos session


def test_the_minimal_pos_config_plans_and_runs_end_to_end(pos_run):
    directory, (planned_code, planned), (code, output) = pos_run
    assert planned_code == 0, planned[-5000:]
    assert code == 0, output[-5000:]
    assert_study_outputs(directory, n_components=len(POS_GUIDES))


def test_the_pos_utterances_are_the_file_stems_as_written(pos_run):
    directory, _, _ = pos_run
    selection = read_selection(directory)
    assert kept(selection, "utterance") == {"0021", "0022"}
    frames = np.load(directory / "results/aligned/frames.npz", allow_pickle=False)
    assert sorted(set(frames["utterance"].tolist())) == ["0021", "0022"]
    n_frames = {name: round(duration * POS_RATE_HZ) for name, duration in POS_TAKES.items()}
    assert {u: int((frames["utterance"] == u).sum()) for u in n_frames} == n_frames
    availability = pd.read_csv(directory / "results/clean/availability.csv", dtype=str, keep_default_na=False)
    assert set(availability.iloc[:, 0]) == {"0021", "0022"}


def test_the_pos_models_hold_the_articulators_and_the_configured_guides(pos_run):
    directory, _, _ = pos_run
    frames = np.load(directory / "results/aligned/frames.npz", allow_pickle=False)
    assert sorted(frames["markers"].tolist()) == sorted(POS_MOVING_SENSORS)
    assert frames["coords"].shape[1:] == (5, 3) and np.isfinite(frames["coords"]).all()
    for name in MODELS:
        document = json.loads((directory / f"results/models/{name}.json").read_text())
        assert sorted(document["markers"]) == sorted(POS_MOVING_SENSORS), name  # no HL, HR, CH08, ch9...
        assert document["alignment"] is None
        assert len(document["components"]) == len(POS_GUIDES)
        if name in GUIDED:
            assert document["guide_set"] == "tongue-and-lips"
            assert [c["guide_markers"] for c in document["components"]] == POS_GUIDES
            assert [c["name"] for c in document["components"]] == [
                "tongue tip",
                "tongue body",
                "lower lip",
                "upper lip",
            ]
        else:
            assert document["guide_set"] is None
    assert_sane_metrics(directory, n_components=len(POS_GUIDES))
    # The candidate guides of the automatic order are the guide set's own components.
    order = pd.read_csv(directory / "results/guides/order.csv", dtype=str, keep_default_na=False)
    names = ["tongue tip", "tongue body", "lower lip", "upper lip"]
    assert sorted(order["chosen"]) == sorted(names) and order["hand_made"].tolist() == names


def test_the_pos_data_are_turned_into_the_anatomical_frame(pos_run):
    """AG501: x anterior, y lateral, z vertical; the workflow's frame: x lateral, y anterior, z vertical."""
    directory, _, _ = pos_run
    frames = np.load(directory / "results/aligned/frames.npz", allow_pickle=False)
    mean = dict(zip(frames["markers"].tolist(), frames["coords"].mean(axis=0)))
    assert all(abs(position[0]) < 2.0 for position in mean.values()), mean  # midsagittal sensors: lateral ~ 0
    assert mean["UL"][1] > mean["TT"][1] > mean["TB"][1] > mean["TD"][1]  # anterior
    assert mean["UL"][2] > mean["LL"][2] + 15  # vertical
    layout = (directory / "results/figures/fig1_marker_layout.svg").read_text()
    assert "anterior" in layout and "vertical" in layout and "lateral" in layout


def test_the_pos_claims_are_checked_in_sample_and_held_out(pos_run):
    directory, _, _ = pos_run
    claims = pd.read_csv(directory / "results/evaluation/claims.csv", dtype=str, keep_default_na=False)
    assert {"claim", "holds", "heldout_holds"} <= set(claims.columns)
    # A session of four guides has no component 6, and its guide names name no jaw or lips.
    answers = {"True", "False", "not possible"}
    assert set(claims["holds"]) <= answers and set(claims["heldout_holds"]) <= answers
    assert {"True", "False"} & set(claims["holds"]) and {"True", "False"} & set(claims["heldout_holds"])
    heldout = pd.read_csv(directory / "results/evaluation/heldout.csv", dtype={"fold": str})
    # k = min(5, the 2 utterances kept): each take is held out once.
    assert len(set(heldout["fold"]) - {"pooled"}) == 2


def test_the_pos_run_says_what_it_derived_and_what_it_found(pos_run):
    directory, _, (_, output) = pos_run
    text = output + run_logs(directory)
    assert re.search(r"n_components\D{0,80}4", text), "the run does not say n_components was derived as 4"
    assert re.search(r"guide.?set\D{0,80}tongue-and-lips", text)
    # The summary at the end of the run: the session, the models, the claims, the report.
    n_frames = sum(round(duration * POS_RATE_HZ) for duration in POS_TAKES.values())
    assert re.search(
        rf"2 recording files.*5 of 8 markers kept.*2 of 2 utterances kept.*{n_frames} frames", output
    ), output[-3000:]
    assert re.search(r"report\W.*results/report\.html", output), output[-3000:]


def test_the_pos_audit_and_report_name_the_takes(pos_run):
    directory, _, _ = pos_run
    audit = (directory / "results/audit/audit.ipynb").read_text()
    assert "pos/0021.pos" in audit and "pos/0022.pos" in audit
    report = (directory / "results/report.html").read_text(errors="replace")
    assert "fig4_variance_explained.png" in report


def test_a_workflow_model_encodes_the_sessions_takes_with_the_session_config(pos_run, tmp_path, monkeypatch):
    """gnome encode --config reads the takes as the workflow did (channels, dropped sensors, axes)."""
    from gnome.cli import main
    from gnome.io import read_recording

    directory, _, _ = pos_run
    monkeypatch.chdir(directory)
    frames = np.load("results/aligned/frames.npz", allow_pickle=False)
    metrics = pd.read_csv("results/evaluation/metrics.csv")
    parameters, decoded = tmp_path / "parameters.csv", tmp_path / "decoded.trc"
    model = "results/models/guided-cubic.json"
    assert (
        main(["encode", model, "pos/0021.pos", "pos/0022.pos", "--config", "config.yaml", "-o", str(parameters)]) == 0
    )
    table = pd.read_csv(parameters, dtype={"recording": str})
    assert table["recording"].tolist() == frames["utterance"].tolist()
    assert [c for c in table.columns if c not in ("recording", "frame", "time_s")] == [
        "tongue tip",
        "tongue body",
        "lower lip",
        "upper lip",
    ]
    assert main(["decode", model, str(parameters), "-o", str(decoded)]) == 0
    recording = read_recording(decoded)
    assert recording.markers == frames["markers"].tolist() and recording.rate_hz == POS_RATE_HZ
    error = np.linalg.norm(recording.coords - frames["coords"], axis=2).mean()
    expected = metrics[(metrics["model"] == "guided-cubic") & (metrics["components"] == len(POS_GUIDES))]
    # TRC holds 5 decimals.
    assert error == pytest.approx(expected["mean_marker_error_mm"].item(), abs=2e-4)


# ---------------------------------------------------------------- the 2-D MOCHA-like table


def test_the_minimal_table_config_runs_end_to_end_on_one_file(table_run):
    directory, (code, output) = table_run
    assert code == 0, output[-5000:]
    assert_study_outputs(directory, n_components=len(MOCHA_GUIDES))
    frames = np.load(directory / "results/aligned/frames.npz", allow_pickle=False)
    assert frames["coords"].shape[1:] == (len(MOCHA_COILS), 2)
    assert set(frames["utterance"].tolist()) == {"0001"}
    assert kept(read_selection(directory), "utterance") == {"0001"}
    assert_sane_metrics(directory, n_components=len(MOCHA_GUIDES))
    document = json.loads((directory / "results/models/guided-cubic.json").read_text())
    assert document["n_dims"] == 2
    assert [c["guide_markers"] for c in document["components"]] == MOCHA_GUIDES
    assert sorted(document["markers"]) == sorted(MOCHA_OPTIONS["markers"])


def test_the_table_session_draws_one_midsagittal_panel(table_run):
    directory, _ = table_run
    layout = (directory / "results/figures/fig1_marker_layout.svg").read_text()
    assert len(re.findall(r'<g id="axes_\d+"', layout)) == 1
    assert "midsagittal" in layout and "frontal" not in layout and "profile" not in layout
    extremes = (directory / "results/figures/fig3_extremes/guided-cubic.svg").read_text()
    assert len(re.findall(r'<g id="axes_\d+"', extremes)) == len(MOCHA_GUIDES)


def test_held_out_evaluation_of_one_utterance_is_reported_as_not_possible(table_run):
    directory, (_, output) = table_run
    claims = pd.read_csv(directory / "results/evaluation/claims.csv", dtype=str, keep_default_na=False)
    assert set(claims["holds"]) <= {"True", "False", "not possible"} and "True" in set(claims["holds"])
    held_out = claims[[column for column in claims.columns if column.startswith("heldout")]]
    text = " ".join(held_out.to_numpy().ravel())
    assert re.search(r"not possible", text, re.IGNORECASE), held_out.head().to_dict()
    assert re.search(r"one utterance|1 utterance|single utterance", text, re.IGNORECASE), text[:500]
    # The report holds the reason itself, not only the caption that explains the column.
    reason = next(cell for cell in held_out.to_numpy().ravel() if cell.startswith("not possible:"))
    fragment = max(re.split(r"['\"()]", reason), key=len).strip()
    assert len(fragment) > 20 and fragment in report_text(directory / "results/report.html"), fragment


# ---------------------------------------------------------------- gnome init


# What a config `gnome init` writes is run for, once `-n` has planned every output: reading,
# cleaning, alignment, the fits, their evaluation and the report. The figures, animations and
# pages of the same takes are made by the runs of the minimal configs above.
INIT_OUTPUTS = ("results/clean/selection.csv", "results/evaluation/metrics.csv")


def init_and_run(directory, arguments, monkeypatch):
    from gnome.cli import main

    monkeypatch.chdir(directory)
    assert main(["init", *arguments]) == 0
    config = directory / "config.yaml"
    assert config.is_file(), "gnome init wrote no config.yaml"
    code, output = snakemake(directory, "-n")
    assert code == 0, config.read_text() + "\n" + output[-5000:]
    assert "render_audit" in output and "build_explorer" in output, output[-5000:]
    code, output = snakemake(directory, *INIT_OUTPUTS)
    assert code == 0, config.read_text() + "\n" + output[-5000:]
    return yaml.safe_load(config.read_text())


def test_gnome_init_on_the_pos_takes_writes_a_config_that_runs(tmp_path, monkeypatch):
    directory = pos_project(tmp_path / "ag501")
    config = init_and_run(directory, ["pos/0021.pos", "pos/0022.pos"], monkeypatch)
    assert config["corpus"]["format"] == "pos"
    assert kept(read_selection(directory), "utterance") == {"0021", "0022"}
    assert (directory / "results/report.html").is_file()
    assert_sane_metrics(directory, n_components=config.get("n_components") or _guide_length(config))


def test_gnome_init_on_the_table_writes_a_config_that_runs(tmp_path, monkeypatch):
    directory = mocha_project(tmp_path / "mocha")
    (directory / "options.yaml").write_text(yaml.safe_dump(MOCHA_OPTIONS))
    config = init_and_run(directory, ["--format", "table", "--options", "options.yaml", "mocha/0001.ema"], monkeypatch)
    assert config["corpus"]["format"] == "table"
    assert config["alignment"]["method"] == "none"  # 2-D coils, none of them rigid
    assert kept(read_selection(directory), "utterance") == {"0001"}
    assert (directory / "results/report.html").is_file()


def _guide_length(config):
    (guide_set,) = config["guide_sets"].values()
    return len(guide_set)
