"""A session whose file stems look like numbers (0021, 007, 1e3), missing values (nan, NA) or
booleans (true) runs with the README's command, asked for every output that names utterances,
and every one of them names its utterances exactly as the files do."""

import base64
import html
import re

import numpy as np
import pytest
import yaml
from named_session import STEMS, renamed_truth, simulated_takes, snakemake, study_config, write_takes

from gnome.claims import CLAIM_IDS
from gnome.files import read_table
from gnome.frames import Frames

pytestmark = pytest.mark.slow

# The reduced corpus's utterances a-t-a and i-t-i are incomplete (long gaps), and cleaning drops
# them: they are "1e3" and "-1" here. "00" is dropped by config, by name, while "0" (the same
# number) is kept.
INCOMPLETE = ["1e3", "-1"]
DROPPED = {*INCOMPLETE, "00"}
KEPT = [s for s in STEMS if s not in DROPPED]
MODELS = ["plain-linear", "guided-linear", "plain-cubic", "guided-cubic"]
N_COMPONENTS = 3
# Every output that names utterances (the animations, Figure 3 and the marker error maps show
# components and markers only, so the run leaves them out), and the report of them.
NAMED_OUTPUTS = [
    "results/clean/selection.csv",
    "results/aligned/residual.csv",
    "results/aligned/frames.mat",
    "results/evaluation/claims.csv",
    "results/evaluation/ground_truth.csv",
    *[f"results/figures/{name}.png" for name in ("availability", "alignment_residual", "fig4_variance_explained")],
    "results/audit/audit.html",
    *[f"results/explorer/{model}.html" for model in MODELS],
    *[f"results/scores/{model}.csv" for model in MODELS],
]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    directory = tmp_path_factory.mktemp("named")
    recordings, truth = simulated_takes()
    complete = [u for u in recordings if "-t-" not in u]
    incomplete = [u for u in recordings if "-t-" in u]
    stems = dict(zip(complete + incomplete, [s for s in STEMS if s not in INCOMPLETE] + INCOMPLETE))
    write_takes(directory, [stems[u] for u in recordings], list(recordings.values()))
    renamed_truth(truth, stems).to_csv(directory / "truth.csv", index=False, float_format="%.6f")
    config = study_config(
        corpus={"simulate": False, "recordings": ["c3d/*.c3d"], "truth": "truth.csv"},
        validation={"scheme": "k-fold", "k": 4, "seed": 0, "bootstrap": 10},
        n_components=N_COMPONENTS,
        claims={**study_config()["claims"], "components": N_COMPONENTS},
        figures={**study_config()["figures"], "extreme_components": 2},
    )
    # Names in YAML are quoted: unquoted, 0021 would be the number 17 (octal) and true a boolean.
    config["cleaning"]["keep_utterances"] = ["0021", "true"]
    config["cleaning"]["drop_utterances"] = ["00"]
    (directory / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    assert "- '0021'" in (directory / "config.yaml").read_text()
    done = snakemake(directory, *NAMED_OUTPUTS, "--report-after-run", "--report", "results/report.html")
    assert done.returncode == 0, done.stderr[-5000:]
    return {"directory": directory, "stems": stems}


def first_fields(path):
    """The first field of every data line of a CSV, as text (no parser in between)."""
    return [line.split(",")[0] for line in path.read_text().splitlines()[1:]]


def test_cleaning_names_every_utterance_as_its_file(run):
    directory = run["directory"]
    assert sorted(first_fields(directory / "results/clean/availability.csv")) == sorted(STEMS)
    assert sorted(first_fields(directory / "results/clean/filled.csv")) == sorted(STEMS)
    selection = read_table(directory / "results/clean/selection.csv")
    utterances = selection[selection["kind"] == "utterance"].set_index("name")
    assert sorted(utterances.index) == sorted(STEMS)
    assert sorted(utterances.index[utterances["kept"]]) == sorted(KEPT)
    assert all(utterances.loc[name, "reason"] != "" for name in DROPPED)
    assert utterances.loc["0", "reason"] == ""
    frames = Frames.load(directory / "results/aligned/frames.npz")
    assert sorted(set(frames.utterance.tolist())) == sorted(KEPT)
    residual = read_table(directory / "results/aligned/residual.csv")
    assert sorted(set(residual["utterance"])) == sorted(KEPT)


def test_the_models_metrics_claims_and_ground_truth_are_made(run):
    directory = run["directory"]
    metrics = read_table(directory / "results/evaluation/metrics.csv")
    assert len(metrics) == len(MODELS) * N_COMPONENTS and np.isfinite(metrics["variance_explained"]).all()
    claims = read_table(directory / "results/evaluation/claims.csv")
    assert claims["claim"].tolist() == list(CLAIM_IDS) and claims["heldout_holds"].notna().all()
    # The truth file's utterances 0021, nan, NA ... matched the frames' (as 21, NaN, NaN they would not).
    truth = read_table(directory / "results/evaluation/ground_truth.csv")
    best = truth[(truth["model"] == "guided-cubic") & truth["best"]].set_index("component")
    assert best.loc[1, "articulator"] == "jaw_open" and abs(best.loc[1, "r"]) >= 0.9
    for name in ("availability", "alignment_residual", "fig4_variance_explained"):
        assert (directory / f"results/figures/{name}.png").stat().st_size > 1000


def test_the_audit_lists_the_utterances_by_their_names(run):
    directory = run["directory"]
    page = (directory / "results/audit/audit.html").read_text()
    assert "error" not in re.findall(r'class="[^"]*output_(\w+)', page)
    for stem in STEMS:
        assert f"c3d/{html.escape(stem)}.c3d" in page
    # The dropped utterances by name in the cleaning table, with the reason.
    dropped = dict(re.findall(r"<td>utterance</td>\s*<td>([^<]*)</td>\s*<td>([^<]*)</td>", page))
    assert set(map(html.unescape, dropped)) == DROPPED
    assert dropped["00"] == "dropped by configuration (drop_utterances)"
    # The utterances where the head fit is worst, by name, as the index of their table.
    residual = read_table(directory / "results/aligned/residual.csv")
    worst = residual.groupby("utterance")["rms_mm"].mean().sort_values(ascending=False).index[:5]
    for name in worst:
        assert f"<th>{html.escape(name)}</th>" in page, name


def embedded_file(report, name):
    """The text of the file ``name`` that the self-contained report embeds (base64 data URIs)."""
    payloads = re.findall(rf"data:[^\"]*?;filename={re.escape(name)};base64,([A-Za-z0-9+/=]+)", report)
    assert payloads, f"the report embeds no {name}"
    return [base64.b64decode(payload).decode("utf-8") for payload in payloads]


def test_the_report_shows_the_tables_with_the_names(run):
    directory = run["directory"]
    report = (directory / "results/report.html").read_text(errors="replace")
    # The report holds the tables as the workflow wrote them, names and all.
    for name in ("availability.csv", "selection.csv"):
        written = (directory / "results/clean" / name).read_text()
        assert written in embedded_file(report, name)
    availability = (directory / "results/clean/availability.csv").read_text()
    assert all(f"\n{stem}," in availability for stem in STEMS)
