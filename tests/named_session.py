"""A project folder of "own" C3D recordings under file stems that look like numbers, missing
values or booleans, for the workflow tests of names and of rule inputs."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import yaml
from samples import REDUCED_CORPUS

REPO = Path(__file__).resolve().parents[1]

#: Stems as Carstens software numbers its takes, leading zeros, and strings that pandas or YAML
#: would otherwise read as a float, a missing value, a boolean or a negative number; "0" and "00"
#: are the same number.
STEMS = ["0021", "0022", "007", "1e3", "nan", "NA", "true", "-1", "0", "00"]


def simulated_takes():
    """The reduced simulated corpus: utterance id -> Recording, and its truth table."""
    from gnome.synth import simulate_corpus

    corpus = simulate_corpus(**REDUCED_CORPUS)
    return corpus.recordings, corpus.truth


def write_takes(folder, stems, recordings):
    """Write ``recordings`` (in order) as ``folder/c3d/{stem}.c3d`` with the project's C3D writer."""
    from gnome.io import write_c3d

    (folder / "c3d").mkdir(parents=True, exist_ok=True)
    for stem, recording in zip(stems, recordings):
        write_c3d(folder / "c3d" / f"{stem}.c3d", recording)


def study_config(**sections):
    """The study's config.yaml with the given top-level sections replaced."""
    config = yaml.safe_load((REPO / "config.yaml").read_text())
    config.update(sections)
    return config


def snakemake(directory, *args):
    """The README's command for a project folder, from that folder."""
    command = [
        sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"),
        "--workflow-profile", str(REPO / "workflow" / "profiles" / "default"), *args,
    ]
    return subprocess.run(
        command, capture_output=True, text=True, cwd=directory, env={**os.environ, "PYTHONHASHSEED": "0"}
    )


def run_logs(directory):
    """Snakemake's log files of every run in ``directory``."""
    return "".join(path.read_text() for path in sorted((Path(directory) / ".snakemake/log").glob("*.snakemake.log")))


def copy_run(source, target):
    """A copy of a finished project folder, file times kept (so nothing in it is out of date)."""
    return Path(shutil.copytree(source, target, symlinks=True))


def renamed_truth(truth, names):
    """The truth table with its utterances renamed by ``names`` (old -> new), rows of others left out."""
    rows = truth[truth["utterance"].isin(list(names))].copy()
    rows["utterance"] = rows["utterance"].map(names)
    return pd.DataFrame(rows).reset_index(drop=True)
