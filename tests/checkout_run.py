"""A copy of the checkout with a small finished run inside it, which test_code_dependencies.py and
test_rule_inputs.py both start from (tests/conftest.py runs it once per test session).

The project is a lab's own session: four C3D takes under number-like stems, an intervals CSV
naming one utterance in each, a truth CSV and a mesh triangle file, with two models (one plain,
one guided) and two components. It lies in the copy's root, as the checkout's own study does,
so the library inputs are paths relative to it. The simulated corpus's own rule,
``simulate_corpus``, is planned with ``SIMULATED`` on top of the project's config.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import yaml
from named_session import renamed_truth, simulated_takes, study_config, write_takes

REPO = Path(__file__).resolve().parents[1]
IGNORED = shutil.ignore_patterns("__pycache__", "*.egg-info", "*.pyc")

# Four complete takes, each named by the intervals CSV as one utterance: "0021-01", ... (a cut
# elsewhere would leave gaps at the cut that cleaning cannot fill).
STEMS = ["0021", "0022", "007", "1e3"]
PIECE = "01"
MESH = "# lips\nULC LMC LLC\nULC RMC LLC\n"
# On top of the project's config: the simulated corpus instead of the takes, the intervals, the
# truth and the mesh file.
SIMULATED = {
    "corpus": {"simulate": True, "recordings": [], "segments": None, "truth": None},
    "figures": {"mesh_triangles": None},
}
SIMULATED_FILE = "simulated.yaml"
# The project's files: its config and what the config names.
PROJECT_FILES = ("config.yaml", "c3d", "intervals.csv", "truth.csv", "mesh.txt")


def copy_checkout(target):
    """The checkout's workflow as a user has it: the Snakefile and workflow/."""
    target.mkdir(parents=True)
    shutil.copy2(REPO / "Snakefile", target / "Snakefile")
    shutil.copytree(REPO / "workflow", target / "workflow", ignore=IGNORED)
    return target


def write_project(directory):
    """The takes, intervals.csv, truth.csv, mesh.txt and config.yaml, in ``directory``."""
    recordings, truth = simulated_takes()
    takes = [u for u in recordings if "-t-" not in u][: len(STEMS)]
    write_takes(directory, STEMS, [recordings[u] for u in takes])
    intervals = [
        {"recording": stem, "utterance": PIECE, "start_s": 0.0,
         "end_s": recordings[u].coords.shape[0] / recordings[u].rate_hz}
        for stem, u in zip(STEMS, takes)
    ]
    pieces = renamed_truth(truth, {u: f"{stem}-{PIECE}" for stem, u in zip(STEMS, takes)})
    pd.DataFrame(intervals).to_csv(directory / "intervals.csv", index=False, float_format="%.6f")
    pieces.to_csv(directory / "truth.csv", index=False, float_format="%.6f")
    (directory / "mesh.txt").write_text(MESH)
    config = study_config(
        corpus={
            "simulate": False,
            "recordings": ["c3d/*.c3d"],
            "segments": {"intervals": "intervals.csv"},
            "truth": "truth.csv",
        },
        n_components=2,
        models={"plain-linear": {"degree": 1, "guide_set": None}, "guided-linear": {"degree": 1, "guide_set": "paper"}},
        claims={"components": 2, "variance_tolerance": 0.02, "relative_variance_threshold": 0.5},
        figures={"extreme_components": 2, "mesh_triangles": "mesh.txt"},
        validation={"scheme": "k-fold", "k": 2, "seed": 0, "bootstrap": 2},
    )
    (directory / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    (directory / SIMULATED_FILE).write_text(yaml.safe_dump(SIMULATED, sort_keys=False))


def snakemake(directory, *args, checkout=None):
    """Snakemake from ``directory``: the checkout's own (inside it) or a project folder's."""
    command = [sys.executable, "-m", "snakemake"]
    if checkout is not None:
        command += ["--snakefile", str(checkout / "Snakefile")]
    profile = (checkout or directory) / "workflow" / "profiles" / "default"
    command += ["--workflow-profile", str(profile), *args]
    return subprocess.run(
        command, capture_output=True, text=True, cwd=directory,
        env={**os.environ, "PYTHONHASHSEED": "0", "MPLBACKEND": "Agg"},
    )


def copy_run(source, target):
    """A copy of a finished folder, file times kept (so nothing in it is out of date)."""
    return Path(shutil.copytree(source, target, symlinks=True))


def finished_checkout(directory):
    """A copy of the checkout in ``directory`` with the project in it, run as the README's command
    runs the study."""
    checkout = copy_checkout(directory)
    write_project(checkout)
    done = snakemake(checkout)
    assert done.returncode == 0, done.stderr[-5000:]
    return checkout
