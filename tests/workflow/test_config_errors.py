"""A short session config over recordings of one's own plans every output; a broken one stops
before any work with one readable line per problem."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from samples import REDUCED_CORPUS

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.slow

SHORT = {
    "corpus": {"recordings": ["c3d/*.c3d"]},
    "alignment": {"reference_markers": ["RTMP", "LTMP", "FHC", "NSR"]},
    "guide_sets": {
        "face": [
            {"name": "jaw open/close", "markers": ["CHN", "RCHN", "LCHN"]},
            {"name": "lip spread/round", "markers": ["RMC", "LMC"]},
            {"name": "lip open/close", "markers": ["ULC", "LLC"], "axes": "z"},
        ]
    },
}


def snakemake(directory, *args):
    command = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(directory),
        "--workflow-profile",
        str(REPO / "workflow" / "profiles" / "default"),
        *args,
    ]
    return subprocess.run(command, capture_output=True, text=True, cwd=directory, env={**os.environ, "PYTHONHASHSEED": "0"})


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """C3D files of one's own: the reduced simulated corpus, written as a lab would have them."""
    from gnome.synth import simulate_corpus, write_corpus

    folder = tmp_path_factory.mktemp("recordings")
    write_corpus(simulate_corpus(**REDUCED_CORPUS), folder / "c3d", folder / "unused-truth.csv")
    return folder / "c3d"


def project(tmp_path, recordings, config):
    directory = tmp_path / "project"
    directory.mkdir()
    (directory / "c3d").symlink_to(recordings, target_is_directory=True)
    (directory / "config.yaml").write_text(config if isinstance(config, str) else yaml.safe_dump(config))
    return directory


def stopped_before_work(done, directory):
    assert done.returncode != 0, done.stdout[-3000:]
    # Snakemake prints a WorkflowError on stdout when its output is not a terminal.
    output = done.stdout + done.stderr
    assert "Failed validating" not in output and "Traceback" not in output
    assert not (directory / "results").exists()
    return output


def test_a_short_config_plans_every_output_and_says_what_it_derived(tmp_path, recordings):
    directory = project(tmp_path, recordings, SHORT)
    done = snakemake(directory, "-n")
    assert done.returncode == 0, done.stderr[-5000:]
    notes = [
        "corpus.simulate: false (corpus.recordings names the recordings)",
        "models: plain-linear, guided-linear, plain-cubic, guided-cubic, the guided ones with guide set 'face'",
        "n_components: 3 (the length of guide set 'face')",
        "claims.components: 3 (n_components)",
        "figures.extreme_components: 3 (the smaller of 5 and n_components)",
        "guide_candidates: the 3 components of guide set 'face'",
    ]
    for note in notes:
        assert done.stderr.count(note) == 1, note
    planned = done.stdout + done.stderr
    for rule, count in [("check_session", 1), ("clean_recordings", 1), ("fit_model", 4), ("check_claims", 1),
                        ("order_guides", 1), ("plot_extremes", 2), ("build_explorer", 4), ("render_audit", 1)]:
        assert re.search(rf"^{rule}\s+{count}$", planned, re.M), rule
    assert not (directory / "results").exists()


def test_the_recordings_table_says_what_each_file_holds_and_serves_the_next_start(tmp_path, recordings):
    directory = project(tmp_path, recordings, SHORT)
    done = snakemake(directory, "results/session/recordings.csv")
    assert done.returncode == 0, done.stderr[-5000:]
    table = pd.read_csv(directory / "results/session/recordings.csv", dtype=str)
    assert list(table.columns) == ["file", "utterance", "n_frames", "rate_hz", "n_dims", "markers"]
    assert len(table) == 10 and table["file"].str.startswith("c3d/").all()
    assert table.loc[table["utterance"] == "a-d-a", "file"].item() == "c3d/a-d-a.c3d"
    assert set(table["n_dims"]) == {"3"} and set(table["rate_hz"].astype(float)) == {100.0}
    assert table["markers"].map(json.loads).map(len).eq(30).all()
    assert not (directory / "results/clean").exists()
    # At the next start the markers come from the table (current: newer than the files, same reading).
    table["markers"] = table["markers"].map(lambda cell: json.dumps([m for m in json.loads(cell) if m != "CHN"]))
    table.to_csv(directory / "results/session/recordings.csv", index=False)
    done = snakemake(directory, "-n")
    assert done.returncode != 0
    assert "config guide_sets.face[0] 'jaw open/close': marker 'CHN' is not in the recordings" in done.stdout + done.stderr


BROKEN = {
    "schema": (
        """
corpus:
  recordings: ["c3d/*.c3d"]
  format: posx
  recording: [x]
cleaning:
  drop_markers: [0021]
n_components: six
""",
        [
            "config cleaning.drop_markers[0]: holds 17, a number; expected a string (names must be quoted, e.g. '0021'",
            "config corpus: unknown key 'recording' (did you mean 'recordings'? allowed: simulate, recordings, format",
            "config corpus.format: 'posx' is not one of c3d, trc, vicon-csv, pos, mview, table",
            "config n_components: holds 'six', a string; expected a whole number",
        ],
    ),
    "cross-checks": (
        {**SHORT, "claims": {"components": 4}, "figures": {"extreme_components": 5},
         "sweep": {"guide_sets": ["face", "gone"], "degrees": [1], "alignments": ["kabsch"]},
         "corpus": {"recordings": ["c3d/*.c3d", "takes/*.pos"]}},
        [
            "config claims.components: 4 exceeds n_components (3)",
            "config figures.extreme_components: 5 exceeds n_components (3)",
            "config sweep.guide_sets[1]: 'gone' is not a guide set (guide sets are: plain, face)",
            "config corpus.recordings[1]: the pattern 'takes/*.pos' matches no file",
        ],
    ),
    "models": (
        {"corpus": {"recordings": ["c3d/*.c3d"]}, "guide_sets": {"a": SHORT["guide_sets"]["face"], "b": SHORT["guide_sets"]["face"]}},
        [
            "config models: not given, and guide_sets holds 2 sets (a, b); name the models to fit",
        ],
    ),
    "markers": (
        {**SHORT,
         "alignment": {"reference_markers": ["RTMP", "LTMP", "FHX", "NSR"]},
         "guide_sets": {"face": [{**SHORT["guide_sets"]["face"][0], "markers": ["CHN", "CHIN2"]}, *SHORT["guide_sets"]["face"][1:]]},
         "cleaning": {"keep_utterances": ["o-d-o"], "drop_markers": ["RMC"]},
         "figures": {"mesh_triangles": [["ULC", "LMC", "LLX"]]}},
        [
            "config alignment.reference_markers: marker 'FHX' is not in the recordings (markers are: RTMP, LTMP, FHC,",
            "config guide_sets.face[0] 'jaw open/close': marker 'CHIN2' is not in the recordings (markers are: RTMP,",
            "config guide_sets.face[1] 'lip spread/round': marker 'RMC' is dropped by cleaning.drop_markers",
            "config figures.mesh_triangles[0]: marker 'LLX' is not in the recordings",
            "config cleaning.keep_utterances: utterance 'o-d-o' is not in the recordings (utterances are: a-d-a,",
        ],
    ),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_a_broken_config_stops_before_work_with_one_line_per_problem(tmp_path, recordings, case):
    config, expected = BROKEN[case]
    directory = project(tmp_path, recordings, config)
    output = stopped_before_work(snakemake(directory, "-n"), directory)
    lines = [line for line in output.splitlines() if line.startswith("config ")]
    assert len(lines) == len(expected), "\n".join(lines)
    for line in expected:
        assert any(actual.startswith(line) for actual in lines), (line, lines)


def test_a_marker_missing_from_some_files_names_those_files(tmp_path, recordings):
    from gnome.io import read_recording, write_c3d
    from gnome.recording import Recording

    folder = tmp_path / "c3d"
    folder.mkdir()
    for path in sorted(recordings.glob("*.c3d")):
        recording = read_recording(path)
        if path.stem in ("a-d-a", "i-d-i"):
            keep = [k for k, m in enumerate(recording.markers) if m != "LMC"]
            recording = Recording(recording.coords[:, keep], [recording.markers[k] for k in keep], recording.rate_hz)
        write_c3d(folder / path.name, recording)
    directory = project(tmp_path, folder, SHORT)
    output = stopped_before_work(snakemake(directory, "-n"), directory)
    lines = [line for line in output.splitlines() if line.startswith("config ")]
    assert lines == [
        "config guide_sets.face[1] 'lip spread/round': marker 'LMC' is missing from 2 of 10 recordings: "
        "c3d/a-d-a.c3d, c3d/i-d-i.c3d"
    ]
