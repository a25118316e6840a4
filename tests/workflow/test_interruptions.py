"""A run killed outright (SIGKILL to Snakemake and its jobs) during a fit, rerun and killed
again during a plot, then rerun as docs/interruptions.md says, gives the same bytes as the run
that was never interrupted (the session's shared trimmed study, tests/conftest.py)
and leaves no temporary file under results/. It is also the check that a second run of the
README's command, in another folder, gives the same bytes."""

import filecmp
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from gnome.files import temporary_owner
from trimmed import REPORT, STUDY, trimmed_command, trimmed_environment, trimmed_project

# Files whose content is about the run, not the study: they differ between any two runs.
RUN_RECORDS = ("results/logs", "results/benchmarks")
LOCKED = "Directory cannot be locked"
# The longest wait for a job to reach the point where the test kills the run.
PATIENCE_S = 1200

pytestmark = pytest.mark.slow


def snakemake(directory, cache, *args):
    return subprocess.run(
        trimmed_command(directory, *args), capture_output=True, text=True, cwd=directory,
        env=trimmed_environment(cache),
    )


def temporaries(folder):
    """The temporary files of atomic writes under ``folder``."""
    return sorted(Path(root) / name for root, _, names in os.walk(folder) for name in names if temporary_owner(name))


def kill_when(directory, cache, ready, what):
    """Start the study in ``directory``, wait until ``ready()`` gives something, then kill
    Snakemake's process group (Snakemake and every job it started) with SIGKILL."""
    log = open(directory / "killed-run.log", "w")
    run = subprocess.Popen(
        trimmed_command(directory, *STUDY), cwd=directory, env=trimmed_environment(cache), stdout=log,
        stderr=subprocess.STDOUT, start_new_session=True,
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


def unlock_as_documented(directory, cache):
    """docs/interruptions.md: the same command is refused while the folder is locked; unlock it."""
    refused = snakemake(directory, cache, *STUDY)
    assert refused.returncode != 0 and LOCKED in refused.stderr, refused.stderr[-3000:]
    unlocked = snakemake(directory, cache, "--unlock")
    assert unlocked.returncode == 0, unlocked.stderr[-3000:]


def rerun_as_documented(directory, cache):
    """docs/interruptions.md: unlock the folder, then the same command again."""
    unlock_as_documented(directory, cache)
    done = snakemake(directory, cache, *STUDY)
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
def interrupted(tmp_path_factory, trimmed_study, numba_cache):
    """The study killed during a fit, started again and killed during a plot, then rerun as
    documented: the folder, the temporary files the second kill left, and the rerun."""
    reference, _ = trimmed_study
    assert temporaries(reference / "results") == []
    directory = trimmed_project(tmp_path_factory.mktemp("interrupted") / "killed")
    logs = directory / "results/logs/fit_model"

    def fitting():
        return sorted(logs.glob("*.log")) if logs.is_dir() else []

    fit_logs = kill_when(directory, numba_cache, fitting, "fit job's log file")
    unlock_as_documented(directory, numba_cache)
    figures = directory / "results/figures"
    # The first kill may have left a figure's temporary file too; the next start removes it.
    leftovers = set(temporaries(figures))

    def plotting():
        # A figure being written: its temporary file beside the figure.
        return [path for path in temporaries(figures) if path not in leftovers]

    caught = kill_when(directory, numba_cache, plotting, "figure's temporary file")
    # The kill left them: no process was there to remove them ...
    left = [path for path in caught if path.exists()]
    done = rerun_as_documented(directory, numba_cache)
    return {"directory": directory, "reference": reference, "fit_logs": fit_logs, "caught": caught,
            "left": left, "rerun": done}


def test_a_run_killed_during_a_fit_reruns_to_the_same_bytes(interrupted):
    assert interrupted["fit_logs"], "the run was not killed during a fit"
    assert_same_as(interrupted["directory"], interrupted["reference"])


def test_a_run_killed_during_a_plot_leaves_no_temporary_file(interrupted):
    directory, left = interrupted["directory"], interrupted["left"]
    assert left, f"the temporary files {interrupted['caught']} were gone at the kill"
    # ... and the rerun removed them before any job started.
    for path in left:
        assert f"Removed {path.relative_to(directory)}, the temporary file of a job that was killed" in interrupted["rerun"].stderr
    assert_same_as(directory, interrupted["reference"])
