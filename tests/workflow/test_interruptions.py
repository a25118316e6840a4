"""A run killed outright (SIGKILL to Snakemake and its jobs) during a fit or during a plot, then
rerun as docs/interruptions.md says, gives the same bytes as a run that was never interrupted,
and leaves no temporary file under results/."""

import filecmp
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from gnome.files import temporary_owner
from samples import REDUCED_CORPUS

REPO = Path(__file__).resolve().parents[2]
# The reduced corpus trimmed further (6 reliable utterances, 2 that cleaning drops, three
# components), so that a run is shorter and still has every kind of job and output.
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
# Files whose content is about the run, not the study: they differ between any two runs.
RUN_RECORDS = ("results/logs", "results/benchmarks")
REPORT = "results/report.html"
LOCKED = "Directory cannot be locked"
# The longest wait for a job to reach the point where the test kills the run.
PATIENCE_S = 1200

pytestmark = pytest.mark.slow


def command(directory, *args):
    return [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(directory),
        "--configfile",
        str(directory / "trimmed.yaml"),
        "--workflow-profile",
        str(REPO / "workflow" / "profiles" / "default"),
        *args,
    ]


# The README's command: the study and its HTML report.
STUDY = ("--report-after-run", "--report", REPORT)
ENVIRONMENT = {**os.environ, "PYTHONHASHSEED": "0"}


def project(directory):
    directory.mkdir(parents=True, exist_ok=True)
    shutil.copy(REPO / "config.yaml", directory / "config.yaml")
    (directory / "trimmed.yaml").write_text(yaml.safe_dump(TRIMMED))
    return directory


def snakemake(directory, *args):
    return subprocess.run(
        command(directory, *args), capture_output=True, text=True, cwd=directory, env=ENVIRONMENT
    )


def temporaries(folder):
    """The temporary files of atomic writes under ``folder``."""
    return sorted(Path(root) / name for root, _, names in os.walk(folder) for name in names if temporary_owner(name))


def kill_when(directory, ready, what):
    """Start the study in ``directory``, wait until ``ready()`` gives something, then kill
    Snakemake's process group (Snakemake and every job it started) with SIGKILL."""
    log = open(directory / "killed-run.log", "w")
    run = subprocess.Popen(
        command(directory, *STUDY), cwd=directory, env=ENVIRONMENT, stdout=log, stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    deadline = time.monotonic() + PATIENCE_S
    try:
        while True:
            found = ready()
            if found:
                os.killpg(run.pid, signal.SIGKILL)
                break
            if run.poll() is not None:
                pytest.fail(f"the run ended (exit {run.returncode}) before {what}:\n"
                            + (directory / "killed-run.log").read_text()[-3000:])
            if time.monotonic() > deadline:
                pytest.fail(f"no {what} within {PATIENCE_S} s")
            time.sleep(0.002)
        run.wait(timeout=60)
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
            run.wait()
        log.close()
    assert run.returncode == -signal.SIGKILL
    # Every process of the run is gone, its jobs too (once init has reaped them), before the rerun.
    for _ in range(1000):
        try:
            os.killpg(run.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.01)
    else:
        pytest.fail("a job of the killed run is still there 10 s after SIGKILL")
    return found


def rerun_as_documented(directory):
    """docs/interruptions.md: unlock the folder, then the same command again."""
    refused = snakemake(directory, *STUDY)
    assert refused.returncode != 0 and LOCKED in refused.stderr, refused.stderr[-3000:]
    unlocked = snakemake(directory, "--unlock")
    assert unlocked.returncode == 0, unlocked.stderr[-3000:]
    done = snakemake(directory, *STUDY)
    assert done.returncode == 0, done.stderr[-5000:]
    return done


def study_files(directory):
    """Every file under results/ but the run's logs, benchmarks and report, as relative paths."""
    results = directory / "results"
    names = {str(path.relative_to(directory)) for path in results.rglob("*") if path.is_file()}
    return {name for name in names if not name.startswith(RUN_RECORDS) and name != REPORT}


def without_stamp(report):
    # The report says when it was made and when each job ran and for how long
    # ("starttime": "2026-12-16T16:27:36.123", "runtime": 4.38); nothing else may differ.
    report = re.sub(rb"\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}:\d{2}(\.\d+)?", b"<time>", report)
    return re.sub(rb'"runtime": [0-9.e+-]+', b'"runtime": <seconds>', report)


def assert_same_as(rerun, reference):
    files = study_files(reference)
    assert files, "the uninterrupted run wrote nothing"
    assert study_files(rerun) == files
    differ = [name for name in sorted(files) if not filecmp.cmp(rerun / name, reference / name, shallow=False)]
    assert differ == [], f"differ from the uninterrupted run: {differ}"
    assert without_stamp((rerun / REPORT).read_bytes()) == without_stamp((reference / REPORT).read_bytes())
    assert temporaries(rerun / "results") == []


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    directory = project(tmp_path_factory.mktemp("uninterrupted"))
    done = snakemake(directory, *STUDY)
    assert done.returncode == 0, done.stderr[-5000:]
    assert temporaries(directory / "results") == []
    return directory


def test_a_run_killed_during_a_fit_reruns_to_the_same_bytes(reference, tmp_path):
    directory = project(tmp_path / "killed-during-fit")
    logs = directory / "results/logs/fit_model"

    def fitting():
        return sorted(logs.glob("*.log")) if logs.is_dir() else []

    kill_when(directory, fitting, "fit job's log file")
    rerun_as_documented(directory)
    assert_same_as(directory, reference)


def test_a_run_killed_during_a_plot_leaves_no_temporary_file(reference, tmp_path):
    directory = project(tmp_path / "killed-during-plot")
    figures = directory / "results/figures"

    def plotting():
        # A figure being written: its temporary file beside the figure.
        return temporaries(figures)

    caught = kill_when(directory, plotting, "figure's temporary file")
    # The kill left it: no process was there to remove it ...
    left = [path for path in caught if path.exists()]
    assert left, f"the temporary files {caught} were gone at the kill"
    done = rerun_as_documented(directory)
    # ... and the rerun removed it before any job started.
    for path in left:
        assert f"Removed {path.relative_to(directory)}, the temporary file of a job that was killed" in done.stderr
    assert_same_as(directory, reference)
