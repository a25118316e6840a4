"""Run the whole workflow with Snakemake on a reduced simulated corpus and check its numbers.

Most tests read the session's shared run of the trimmed study (tests/conftest.py);
that a rerun gives the same bytes is checked in test_same_bytes.py, on the same run."""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from gnome.audit import markdown_text
from gnome.claims import CLAIM_IDS
from oracle import naive_metrics
from samples import REDUCED_CORPUS
from trimmed import SWEEP, TRIMMED, run_trimmed

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
REDUCED = {"simulation": REDUCED_CORPUS}
MODELS = ["plain-linear", "guided-linear", "plain-cubic", "guided-cubic"]

pytestmark = pytest.mark.slow


def snakemake(directory, *args):
    command = [
        *SNAKEMAKE,
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(directory),
        "--configfile",
        str(directory / "reduced.yaml"),
        "--workflow-profile",
        str(REPO / "workflow" / "profiles" / "default"),
        *args,
    ]
    return subprocess.run(command, capture_output=True, text=True, cwd=directory, env={**os.environ, "PYTHONHASHSEED": "0"})


# The trimmed study's components (its config's n_components).
N_COMPONENTS = TRIMMED["n_components"]


@pytest.fixture(scope="module")
def run(trimmed_study):
    """The trimmed study's project folder, after the README's command (the study and its report)."""
    directory, _ = trimmed_study
    return directory


def test_cleaning_keeps_the_reliable_markers_and_utterances(run):
    selection = pd.read_csv(run / "results/clean/selection.csv")
    kept = selection[selection["kept"]]
    assert set(kept[kept["kind"] == "utterance"]["name"]) == {
        f"{v}-{c}-{v}" for v in ("a", "i") for c in ("d", "p", "l")
    }
    dropped_markers = set(selection[(selection["kind"] == "marker") & ~selection["kept"]]["name"])
    assert dropped_markers == {"RFH", "LNOS", "RJWA"}
    frames = np.load(run / "results/aligned/frames.npz", allow_pickle=False)
    assert frames["coords"].shape[1:] == (27, 3)
    assert frames["coords"].dtype == np.float64
    assert np.isfinite(frames["coords"]).all()
    assert frames["utterance"].shape == frames["frame"].shape == (frames["coords"].shape[0],)


def test_metrics_equal_an_independent_implementation(run):
    frames = np.load(run / "results/aligned/frames.npz", allow_pickle=False)
    coords = frames["coords"]
    markers = frames["markers"].tolist()
    metrics = pd.read_csv(run / "results/evaluation/metrics.csv")
    assert metrics.groupby("model").size().to_dict() == {m: N_COMPONENTS for m in MODELS}
    for name in MODELS:
        document = json.loads((run / f"results/models/{name}.json").read_text())
        assert document["markers"] == markers
        guides = None
        if document["components"][0]["guide_markers"] is not None:
            guides = []
            for component in document["components"]:
                axes = ["xyz".index(a) for a in component["guide_axes"]]
                guides.append([markers.index(m) * 3 + a for m in component["guide_markers"] for a in axes])
        degree = document["components"][0]["degree"]
        expected = naive_metrics(coords, N_COMPONENTS, degree, guides)
        ours = metrics[metrics["model"] == name].sort_values("components")
        for column, values in expected.items():
            np.testing.assert_allclose(ours[column], values, rtol=1e-6, err_msg=f"{name} {column}")


def test_claims_ground_truth_and_figures_are_made(run):
    claims = pd.read_csv(run / "results/evaluation/claims.csv")
    assert {"claim", "statement", "numbers", "holds"} <= set(claims.columns)
    assert claims["claim"].tolist() == list(CLAIM_IDS)
    truth = pd.read_csv(run / "results/evaluation/ground_truth.csv")
    best = truth[(truth["model"] == "guided-cubic") & truth["best"]].set_index("component")
    assert best.loc[1, "articulator"] == "jaw_open"
    assert abs(best.loc[1, "r"]) >= 0.9
    for name in [
        "availability",
        "alignment_residual",
        "fig1_marker_layout",
        "fig3_extremes/guided-linear",
        "fig3_extremes/guided-cubic",
        "fig4_variance_explained",
        "fig5_component_variance",
        "fig6_relative_variance",
        "fig7_marker_error",
    ]:
        for extension in ("png", "svg"):
            path = run / f"results/figures/{name}.{extension}"
            assert path.stat().st_size > 1000, path
    report = (run / "results/report.html").read_text(errors="replace")
    assert "fig4_variance_explained.png" in report
    # Grouped by stage, in the order the data flow (the sweeps only when they were run).
    stages = ["1 Data", "2 Cleaning", "3 Head alignment", "4 Models", "5 Evaluation", "7 Explorer", "8 Audit"]
    assert all(stage in report for stage in stages), [stage for stage in stages if stage not in report]


COMPONENTS = {
    "guided": ["1-jaw-open-close", "2-lip-spread-round", "3-jaw-retract-advance", "4-tongue-root-lift-drop",
               "5-lip-open-close", "6-jaw-shift-left-right"],
    "plain": [f"{k}-c{k}" for k in range(1, 7)],
}


def test_animations_and_their_exports_show_each_component_from_its_minimum_to_its_maximum(run):
    from PIL import Image

    from gnome import Model
    from gnome.io import read_recording

    for name in MODELS:
        model = Model.load(run / f"results/models/{name}.json")
        for k, component in enumerate(COMPONENTS[name.split("-")[0]][:N_COMPONENTS]):
            stem = run / f"results/animations/{name}/{component}"
            with Image.open(stem.with_suffix(".gif")) as gif:
                assert gif.n_frames == 24 and stem.with_suffix(".gif").stat().st_size < 500_000
            scores = np.zeros((2, N_COMPONENTS))
            scores[:, k] = [model.score_min_[k], model.score_max_[k]]
            low, high = model.inverse_transform(scores).reshape(2, -1, 3)
            for suffix in (".c3d", ".trc"):
                sweep = read_recording(stem.with_suffix(suffix))
                assert sweep.markers == model.markers_ and sweep.n_frames == 24
                # Frame 0 at the minimum score, frame 12 at the maximum (C3D stores float32).
                np.testing.assert_allclose(sweep.coords[[0, 12]], [low, high], rtol=0, atol=2e-4, err_msg=str(stem))


def test_the_audit_notebook_ran_and_traces_the_inputs(run):
    import hashlib

    import nbformat

    notebook = nbformat.read(run / "results/audit/audit.ipynb", as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert len(code) > 10 and all(cell.execution_count for cell in code)
    assert not [output for cell in code for output in cell.outputs if output.output_type == "error"]
    text = nbformat.writes(notebook)
    html = (run / "results/audit/audit.html").read_text()
    recording = run / "results/corpus/recordings/a-d-a.c3d"
    checksum = hashlib.sha256(recording.read_bytes()).hexdigest()
    # The notebook (JSON text) holds each file name as escaped Markdown; the page shows it as written.
    metrics = "results/evaluation/metrics.csv"
    for page, shown in ((text, json.dumps(markdown_text(metrics))[1:-1]), (html, metrics)):
        assert "results/corpus/recordings/a-d-a.c3d" in page and checksum in page
        assert f"<code>{shown}</code>" in page
        assert "jaw_open" in page  # the ground truth section
    assert str(run) not in text and "<script src=" not in html
    inputs = pd.read_csv(run / "results/audit/inputs.csv").set_index("file")
    assert inputs.loc["results/corpus/recordings/a-d-a.c3d", "sha256"] == checksum


def test_a_second_run_has_nothing_to_do(run, numba_cache):
    again = run_trimmed(run, numba_cache, "--dry-run")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "Nothing to be done" in again.stdout + again.stderr


def test_lint_and_format_are_clean():
    lint = subprocess.run(
        [*SNAKEMAKE, "--lint", "--snakefile", str(REPO / "Snakefile")], capture_output=True, text=True, cwd=REPO
    )
    # The software is pinned for the whole workflow (constraints.txt, docs/environment.md), not per
    # rule, so the one lint allowed is the one asking every rule for a conda env or a container.
    output = lint.stdout + lint.stderr
    found = {line.strip() for line in output.splitlines() if line.startswith("    * ")}
    assert found <= {"* Specify a conda environment or container for each rule.:"}, output
    # --lint exits with 1 when it found lints, 0 when none; anything else is an error.
    assert lint.returncode == (1 if found else 0), output
    snakefmt = shutil.which("snakefmt") or str(Path(sys.executable).parent / "snakefmt")
    files = [str(REPO / "Snakefile"), *map(str, sorted((REPO / "workflow/rules").glob("*.smk")))]
    formatted = subprocess.run([snakefmt, "--check", *files], capture_output=True, text=True)
    assert formatted.returncode == 0, formatted.stdout + formatted.stderr


def test_an_explorer_page_per_model_embeds_its_model_and_the_encoded_utterances(run):
    from gnome import Model

    frames = np.load(run / "results/aligned/frames.npz", allow_pickle=False)
    kept = list(dict.fromkeys(frames["utterance"].tolist()))
    for name in MODELS:
        page = (run / f"results/explorer/{name}.html").read_text(encoding="utf-8")
        scripts = dict(re.findall(r'<script type="application/json" id="gnome-(\w+)">(.*?)</script>', page, re.S))
        model_file = run / f"results/models/{name}.json"
        assert json.loads(scripts["model"]) == json.loads(model_file.read_text())
        trajectories = json.loads(scripts["trajectories"])
        assert [t["name"] for t in trajectories] == kept
        model = Model.load(model_file)
        for t in trajectories:
            rows = np.flatnonzero(frames["utterance"] == t["name"])
            assert t["frame"] == frames["frame"][rows].tolist()
            # The workflow's jobs run OpenBLAS with one fixed kernel set, this process with the
            # machine's default, so the last digits may differ (docs/reproducibility.md).
            np.testing.assert_allclose(
                t["scores"], model.transform(frames["coords"][rows].reshape(rows.size, -1)), rtol=0, atol=1e-9
            )
        assert "http://" not in page and "https://" not in page  # nothing to fetch
    report = (run / "results/report.html").read_text(errors="replace")
    assert "results/explorer/guided-cubic.html" in report


def own_session(directory, guide_markers=None):
    """A project folder with C3D files of its own (written by the simulator: the trimmed corpus,
    with its number of components) and no truth."""
    from gnome.synth import simulate_corpus, write_corpus

    directory.mkdir(parents=True)
    corpus = simulate_corpus(**TRIMMED["simulation"])
    write_corpus(corpus, directory / "c3d", directory / "unused-truth.csv")
    shutil.copy(REPO / "config.yaml", directory / "config.yaml")
    own = {key: value for key, value in TRIMMED.items() if key != "simulation"}
    own["corpus"] = {"simulate": False, "recordings": ["c3d/*.c3d"]}
    if guide_markers is not None:
        paper = yaml.safe_load((REPO / "config.yaml").read_text())["guide_sets"]["paper"]
        paper[0]["markers"] = guide_markers
        own["guide_sets"] = {"paper": paper}
    (directory / "reduced.yaml").write_text(yaml.safe_dump(own))
    return directory


def test_own_recordings_run_without_ground_truth(tmp_path):
    directory = own_session(tmp_path / "own")
    # The animations' mesh from config, by marker names.
    own = yaml.safe_load((directory / "reduced.yaml").read_text())
    own["figures"] = {**own["figures"], "mesh_triangles": [["ULC", "LMC", "LLC"], ["ULC", "RMC", "LLC"]]}
    (directory / "reduced.yaml").write_text(yaml.safe_dump(own))
    # Every output is planned, none from a truth or a simulation ...
    plan = snakemake(directory, "--dry-run", "--quiet", "rules")
    assert plan.returncode == 0, plan.stderr[-5000:]
    planned = set(re.findall(r"^(\w+)\s+\d+$", plan.stdout, re.M))
    assert {"render_audit", "build_explorer", "plot_extremes"} <= planned, plan.stdout
    assert not {"compare_ground_truth", "simulate_corpus"} & planned, plan.stdout
    # ... and the run makes what reads the recordings and the mesh (the study's other rules, on
    # recordings of one's own, run in tests/workflow/test_own_sessions.py).
    outputs = ["results/evaluation/metrics.csv", "results/audit/audit.ipynb", "results/explorer/guided-cubic.html",
               "results/figures/fig3_extremes/guided-cubic.png", "results/animations/guided-cubic"]
    done = snakemake(directory, *outputs)
    assert done.returncode == 0, done.stderr[-5000:]
    metrics = pd.read_csv(directory / "results/evaluation/metrics.csv")
    assert len(metrics) == len(MODELS) * N_COMPONENTS
    assert not (directory / "results/evaluation/ground_truth.csv").exists()
    assert not (directory / "results/corpus").exists()
    audit = (directory / "results/audit/audit.ipynb").read_text()
    assert "There is no ground truth for these recordings" in audit and "c3d/a-d-a.c3d" in audit
    assert (directory / "results/animations/guided-cubic/1-jaw-open-close.gif").is_file()
    log = (directory / "results/logs/animate_model/guided-cubic.log").read_text()
    assert "24 frames" in log and "2 triangles" in log


def test_a_guide_marker_missing_from_the_data_stops_the_run_before_work_and_names_it(tmp_path):
    directory = own_session(tmp_path / "bad", guide_markers=["CHN", "CHIN2"])
    done = snakemake(directory)
    assert done.returncode != 0
    assert (
        "config guide_sets.paper[0] 'jaw open/close': marker 'CHIN2' is not in the recordings"
        in done.stdout + done.stderr
    )
    # Checked against the recordings when the workflow starts: nothing ran.
    assert not (directory / "results").exists()


def test_a_guide_set_that_does_not_exist_is_refused_at_start(tmp_path):
    directory = own_session(tmp_path / "unknown")
    (directory / "reduced.yaml").write_text(
        yaml.safe_dump({"corpus": {"simulate": False, "recordings": ["c3d/*.c3d"]}, "models": {"m": {"degree": 1, "guide_set": "nope"}}})
    )
    done = snakemake(directory, "--dry-run")
    assert done.returncode != 0
    assert "config models.m.guide_set: 'nope' is not a guide set" in done.stderr + done.stdout


def test_the_cli_round_trips_recordings_with_the_error_metrics_report(run, tmp_path):
    """gnome encode then gnome decode reproduces the aligned frames with metrics.csv's error."""
    from gnome.cli import main
    from gnome.io import read_recording

    frames = np.load(run / "results/aligned/frames.npz", allow_pickle=False)
    kept = list(dict.fromkeys(frames["utterance"].tolist()))
    recordings = [str(run / f"results/corpus/recordings/{u}.c3d") for u in kept]
    metrics = pd.read_csv(run / "results/evaluation/metrics.csv")
    for name in MODELS:
        model = str(run / f"results/models/{name}.json")
        assert main(["encode", model, *recordings, "-o", str(tmp_path / "parameters.csv")]) == 0
        outputs = [str(tmp_path / "decoded.c3d"), str(tmp_path / "decoded.trc")]
        assert main(["decode", model, str(tmp_path / "parameters.csv"), "-o", outputs[0], "-o", outputs[1]]) == 0
        expected = metrics[(metrics["model"] == name) & (metrics["components"] == N_COMPONENTS)]["mean_marker_error_mm"].item()
        for output in outputs:
            decoded = read_recording(output)
            assert decoded.markers == frames["markers"].tolist()
            error = np.linalg.norm(decoded.coords - frames["coords"], axis=2).mean()
            # C3D stores float32 (about 1e-4 mm at 1.6 m); TRC is written with 5 decimals.
            assert error == pytest.approx(expected, abs=2e-4), (name, output)


HASKINS = REPO.parent / "shared" / "data" / "haskins-ieee-ema"


@pytest.mark.skipif(not HASKINS.is_dir(), reason=f"the Haskins EMA sample recordings are not at {HASKINS}")
def test_the_haskins_example_runs_on_real_ema_recordings(tmp_path):
    """examples/haskins/config.yaml on the two real recordings: head-corrected EMA, 8 sensors."""
    directory = tmp_path / "haskins"
    directory.mkdir()
    config = yaml.safe_load((REPO / "examples/haskins/config.yaml").read_text())
    config["corpus"]["recordings"] = [str(HASKINS / "*.mat")]
    (directory / "config.yaml").write_text(yaml.safe_dump(config))
    (directory / "reduced.yaml").write_text(yaml.safe_dump({}))
    done = snakemake(directory)
    assert done.returncode == 0, done.stderr[-5000:]
    selection = pd.read_csv(directory / "results/clean/selection.csv")
    kept = selection[selection["kept"]]
    assert set(kept[kept["kind"] == "utterance"]["name"]) == {"F01_B01_S01_R01_N", "M01_B01_S01_R01_N"}
    assert len(kept[kept["kind"] == "marker"]) == 8
    metrics = pd.read_csv(directory / "results/evaluation/metrics.csv")
    assert len(metrics) == 4 * 3
    assert (metrics["variance_explained"] > 0).all() and (metrics["variance_explained"] < 1).all()
    document = json.loads((directory / "results/models/guided-cubic.json").read_text())
    assert [c["name"] for c in document["components"]] == ["jaw open/close", "lips", "tongue"]
    assert document["alignment"] is None
    assert not (directory / "results/evaluation/ground_truth.csv").exists()
    assert (directory / "results/figures/fig3_extremes/guided-cubic.png").stat().st_size > 1000


def test_two_dimensional_midsagittal_tables_are_read_fitted_and_drawn(tmp_path):
    """MOCHA-like 2-D data: whitespace tables of time and x, y per coil in 1/100 mm.

    The run makes the frames, the models, their metrics and three figures; every rule runs on
    2-D data in tests/workflow/test_own_sessions.py (a MOCHA track, run end to end).
    """
    from gnome.synth import ARTICULATORS, MARKERS, articulate, simulate_corpus

    directory = tmp_path / "ema2d"
    (directory / "tables").mkdir(parents=True)
    coils = ["ULC", "LLC", "CHN", "SUB1", "SUB2", "NTIP"]
    index = [MARKERS.index(c) for c in coils]
    corpus = simulate_corpus(**TRIMMED["simulation"])
    rng = np.random.default_rng(0)
    for utterance, rows in corpus.truth.groupby("utterance", sort=False):
        face = articulate(rows[list(ARTICULATORS)].to_numpy())[:, index, 1:]  # (y, z): midsagittal
        face = face + rng.normal(scale=0.1, size=face.shape)
        table = np.column_stack([rows["frame"].to_numpy() / 100.0, np.round(face.reshape(len(rows), -1) * 100)])
        np.savetxt(directory / "tables" / f"{utterance}.txt", table, fmt="%.2f")
    config = yaml.safe_load((REPO / "examples/haskins/config.yaml").read_text())
    config["corpus"].update(
        recordings=["tables/*.txt"],
        format="table",
        options={
            "delimiter": "whitespace",
            "time_column": 0,
            "scale_to_mm": 0.01,
            "markers": {c: [1 + 2 * i, 2 + 2 * i] for i, c in enumerate(coils)},
        },
    )
    config["guide_sets"] = {
        "midsagittal": [
            {"name": "jaw", "markers": ["CHN"]},
            {"name": "lips", "markers": ["ULC", "LLC"]},
            {"name": "tongue root", "markers": ["SUB1", "SUB2"]},
        ]
    }
    config["models"] = {
        "plain-linear": {"degree": 1, "guide_set": None},
        "guided-linear": {"degree": 1, "guide_set": "midsagittal"},
        "plain-cubic": {"degree": 3, "guide_set": None},
        "guided-cubic": {"degree": 3, "guide_set": "midsagittal"},
    }
    (directory / "config.yaml").write_text(yaml.safe_dump(config))
    (directory / "reduced.yaml").write_text(yaml.safe_dump({}))
    figures = ("fig1_marker_layout", "fig3_extremes/guided-cubic", "fig4_variance_explained")
    outputs = ["results/evaluation/metrics.csv", *[f"results/figures/{name}.png" for name in figures]]
    done = snakemake(directory, *outputs)
    assert done.returncode == 0, done.stderr[-5000:]
    frames = np.load(directory / "results/aligned/frames.npz", allow_pickle=False)
    assert frames["coords"].shape[1:] == (6, 2)
    metrics = pd.read_csv(directory / "results/evaluation/metrics.csv")
    # The error is the Euclidean distance in the two available dimensions.
    assert len(metrics) == 12 and (metrics["mean_marker_error_mm"] > 0).all()
    document = json.loads((directory / "results/models/guided-cubic.json").read_text())
    assert document["n_dims"] == 2
    order = document["markers"]
    ulc, llc = order.index("ULC"), order.index("LLC")
    assert document["components"][1]["guide_columns"] == [2 * ulc, 2 * ulc + 1, 2 * llc, 2 * llc + 1]
    for name in figures:
        assert (directory / f"results/figures/{name}.png").stat().st_size > 1000


def test_claims_appear_in_sample_and_held_out_with_intervals(run):
    claims = pd.read_csv(run / "results/evaluation/claims.csv")
    assert {"holds", "heldout_holds", "heldout_numbers", "margin_p2_5", "margin_p97_5", "share_holds"} <= set(claims.columns)
    # Claims that need more components than the trimmed study fits have no interval.
    possible = claims["holds"].astype(str) != "not possible"
    assert possible.any()
    assert (claims.loc[possible, "margin_p2_5"] <= claims.loc[possible, "margin_p97_5"]).all()
    assert claims.loc[~possible, ["margin_p2_5", "margin_p97_5"]].isna().all().all()
    heldout = pd.read_csv(run / "results/evaluation/heldout.csv")
    pooled = heldout[heldout["fold"] == "pooled"].set_index(["model", "components"])
    metrics = pd.read_csv(run / "results/evaluation/metrics.csv").set_index(["model", "components"])
    # Frames a model never saw are reconstructed worse than those it was fitted to.
    assert (pooled["mean_marker_error_mm"] > metrics.loc[pooled.index, "mean_marker_error_mm"]).all()


def test_the_full_sweep_is_planned_one_job_per_combination(tmp_path):
    directory = tmp_path / "plan"
    directory.mkdir()
    shutil.copy(REPO / "config.yaml", directory / "config.yaml")
    (directory / "reduced.yaml").write_text(yaml.safe_dump(REDUCED))
    plan = snakemake(directory, "sweep", "--dry-run", "--quiet", "rules")
    assert plan.returncode == 0, plan.stderr[-3000:]
    config = yaml.safe_load((REPO / "config.yaml").read_text())["sweep"]
    combinations = len(config["guide_sets"]) * len(config["degrees"]) * len(config["alignments"])
    assert len(config["guide_sets"]) >= 9 and len(config["degrees"]) >= 3
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", plan.stdout, re.M))
    assert int(counts["evaluate_sweep_model"]) == combinations
    assert int(counts["align_heads_sweep"]) == len(config["alignments"])


def test_a_reduced_sweep_runs_and_adding_a_guide_set_runs_only_its_jobs(run, trimmed_sweep, numba_cache, tmp_path):
    # The session's sweep ran in a copy of the study's folder (times preserved, so the study was not rerun).
    sweep = trimmed_sweep
    summary = pd.read_csv(sweep / "results/sweep/summary.csv")
    assert len(summary) == 3 * 2 * N_COMPONENTS
    assert set(summary["guide_set"]) == {"plain", "paper", "chin-only"}
    assert (summary["heldout_mean_marker_error_mm"] > summary["mean_marker_error_mm"]).all()
    # The sweep's paper guided cubic is the study's guided cubic model.
    metrics = pd.read_csv(run / "results/evaluation/metrics.csv")
    study = metrics[metrics["model"] == "guided-cubic"]["variance_explained"].to_numpy()
    swept = summary[(summary["guide_set"] == "paper") & (summary["degree"] == 3)]["variance_explained"].to_numpy()
    np.testing.assert_allclose(swept, study, rtol=1e-12)
    # Planned with one more guide set (a config beside the test, so the shared folder is unchanged).
    more = {**SWEEP, "sweep": {**SWEEP["sweep"], "guide_sets": [*SWEEP["sweep"]["guide_sets"], "lips-first"]}}
    (tmp_path / "more.yaml").write_text(yaml.safe_dump(more))
    plan = run_trimmed(sweep, numba_cache, "sweep", "--dry-run", "--quiet", "rules", configfile=tmp_path / "more.yaml")
    assert plan.returncode == 0, plan.stderr[-3000:]
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", plan.stdout, re.M))
    assert int(counts["evaluate_sweep_model"]) == 2  # lips-first at degrees 1 and 3
    assert "align_heads_sweep" not in counts and "fit_model" not in counts
