"""The trimmed simulated study that several workflow test files read (tests/conftest.py runs it
once per test session, and its reduced sweep): its config, project folder, command and environment."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import yaml
from samples import REDUCED_CORPUS

REPO = Path(__file__).resolve().parents[1]
# The reduced corpus with fewer utterances (6 reliable, 2 that cleaning drops), all four models
# and three components: a run is short and still writes every kind of output.
TRIMMED = {
    "simulation": {
        **REDUCED_CORPUS,
        "consonants": ["d", "p", "l", "t"],
        "reliable_consonants": ["d", "p", "l"],
    },
    "n_components": 3,
    "claims": {"components": 3},
    "figures": {"extreme_components": 2},
    "validation": {"k": 3, "bootstrap": 20},
}
# The trimmed study with a reduced sweep: three guide sets at degrees 1 and 3, one alignment.
SWEEP = {
    **TRIMMED,
    "sweep": {"guide_sets": ["plain", "paper", "chin-only"], "degrees": [1, 3], "alignments": ["kabsch"]},
}
CONFIGFILE = "trimmed.yaml"
REPORT = "results/report.html"
# The README's command: the study and its HTML report.
STUDY = ("--report-after-run", "--report", REPORT)


def trimmed_project(directory, extra=None):
    """A project folder of its own: the study's config, with the trimmed corpus (and ``extra``) on top."""
    directory.mkdir(parents=True, exist_ok=True)
    shutil.copy(REPO / "config.yaml", directory / "config.yaml")
    (directory / CONFIGFILE).write_text(yaml.safe_dump({**TRIMMED, **(extra or {})}))
    return directory


def trimmed_command(directory, *args, configfile=CONFIGFILE):
    return [
        sys.executable, "-m", "snakemake",
        "--snakefile", str(REPO / "Snakefile"),
        "--directory", str(directory),
        "--configfile", str(directory / configfile),
        "--workflow-profile", str(REPO / "workflow" / "profiles" / "default"),
        *args,
    ]


def trimmed_environment(cache, **changes):
    """The environment of every run of the trimmed study: nothing of the caller's numba, OpenMP
    or OpenBLAS settings, hash seed 0, numba's cache in ``cache``, then ``changes``."""
    base = {key: value for key, value in os.environ.items() if not key.startswith(("NUMBA_", "OPENBLAS_", "OMP_"))}
    return {**base, "PYTHONHASHSEED": "0", "NUMBA_CACHE_DIR": str(cache), **changes}


def run_trimmed(directory, cache, *args, configfile=CONFIGFILE, **changes):
    return subprocess.run(
        trimmed_command(directory, *args, configfile=configfile), capture_output=True, text=True, cwd=directory,
        env=trimmed_environment(cache, **changes),
    )


def copy_run(source, target):
    """A copy of a finished project folder, file times kept (so nothing in it is out of date)."""
    return Path(shutil.copytree(source, target, symlinks=True))
