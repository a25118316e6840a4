"""The trimmed simulated study that several workflow test files read, run once per test session.

test_workflow.py checks its numbers and outputs, test_same_bytes.py compares it with reruns
under other settings, and test_interruptions.py with runs that were killed and rerun. Each
file used to run the study on its own; one run serves them all. A test that changes files
works on a copy (``trimmed.copy_run``), never on the shared folder.
"""

import pytest
from trimmed import STUDY, run_trimmed, trimmed_project


@pytest.fixture(scope="session")
def numba_cache(tmp_path_factory):
    """numba's compiled-code cache of the trimmed study's runs, empty before the first."""
    return tmp_path_factory.mktemp("numba-cache")


@pytest.fixture(scope="session")
def trimmed_study(tmp_path_factory, numba_cache):
    """The README's command (the study and its report) on the trimmed corpus, numba's cache
    empty at its start: (the project folder, the compiled-code files the run left)."""
    directory = trimmed_project(tmp_path_factory.mktemp("trimmed") / "cold")
    done = run_trimmed(directory, numba_cache, *STUDY)
    assert done.returncode == 0, done.stderr[-5000:]
    return directory, sorted(numba_cache.rglob("*.nbi"))
