import os
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from hypothesis import settings

# The oracle module lives beside the tests.
sys.path.insert(0, str(Path(__file__).parent))

from hypothesis_profiles import DEFAULT_PROFILE, register  # noqa: E402

# Quick by default; .ci/run selects the full counts. --hypothesis-profile, read later by
# hypothesis' pytest plugin, overrides this.
register()
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", DEFAULT_PROFILE))

from checkout_run import finished_checkout  # noqa: E402
from trimmed import STUDY, SWEEP, copy_run, run_trimmed, trimmed_project  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())

# Under pytest-xdist (pyproject.toml runs two workers, --dist loadgroup) each worker has its own
# session fixtures, so every test that reads one of these runs on the worker that made it: a
# test is in the group of the first of them it uses, else in the group of its module (whose
# module fixtures it may share).
SHARED_FIXTURES = ("trimmed_study", "checkout_with_run", "simulated_study")
# The groups that take longest (CPU time measured in docs/testing.md), started first so that
# the two workers end together; the other groups follow, slow ones first, in file order.
LONGEST_FIRST = (
    "trimmed_study",
    "tests/unit/test_engine_speedups.py",
    "tests/workflow/test_own_sessions.py",
    "checkout_with_run",
    "tests/browser/test_hostile_names.py",
    "tests/workflow/test_small_sessions.py",
    "tests/workflow/test_workflow.py",
)


def worker_group(item):
    """The group a test runs in under pytest-xdist (``--dist loadgroup``)."""
    shared = next((name for name in SHARED_FIXTURES if name in item.fixturenames), None)
    return shared or item.nodeid.split("::")[0]


def pytest_collection_modifyitems(config, items):
    # xdist reads each test's group when collection has finished.
    for item in items:
        if not any(item.iter_markers("xdist_group")):
            item.add_marker(pytest.mark.xdist_group(worker_group(item)))
    groups = [worker_group(item) for item in items]
    first_seen = {group: index for index, group in reversed(list(enumerate(groups)))}

    def rank(group):
        if group in LONGEST_FIRST:
            return (0, LONGEST_FIRST.index(group))
        slow = any(item.get_closest_marker("slow") for item, g in zip(items, groups) if g == group)
        return (1 if slow else 2, first_seen[group])

    ranks = {group: rank(group) for group in first_seen}
    order = sorted(range(len(items)), key=lambda index: (ranks[groups[index]], index))
    items[:] = [items[index] for index in order]


@pytest.fixture(scope="session")
def simulated_study(tmp_path_factory):
    """The full simulated speaker as the study's rules read, clean and align it (config.yaml's settings)."""
    from gnome.align import align_heads
    from gnome.clean import clean_session
    from gnome.io import read_c3d
    from gnome.synth import simulate_corpus, write_corpus

    folder = tmp_path_factory.mktemp("corpus")
    corpus = simulate_corpus(**CONFIG["simulation"])
    paths = write_corpus(corpus, folder / "recordings", folder / "truth.csv")
    recordings = {path.stem: read_c3d(path) for path in paths}
    reference = CONFIG["alignment"]["reference_markers"]
    session = clean_session(recordings, max_gap=CONFIG["cleaning"]["max_gap_frames"], keep_markers=reference)
    aligned, fit, _ = align_heads(session.coords, session.markers, reference, reference="mean")
    return {
        "session": session,
        "aligned": aligned,
        "residual": fit.residual,
        "truth": pd.read_csv(folder / "truth.csv"),
        "reference": reference,
    }


@pytest.fixture(scope="session")
def numba_cache(tmp_path_factory):
    """numba's compiled-code cache of the trimmed study's runs, empty before the first."""
    return tmp_path_factory.mktemp("numba-cache")


@pytest.fixture(scope="session")
def trimmed_study(tmp_path_factory, numba_cache):
    """The README's command (the study and its report) on the trimmed corpus (tests/trimmed.py),
    numba's cache empty at its start: (the project folder, the compiled-code files the run left).

    test_workflow.py checks its numbers and outputs, test_same_bytes.py and test_interruptions.py
    compare other runs with it, test_designer_run.py drives its designer page. A test that
    changes files works on a copy (``trimmed.copy_run``), never on this folder.
    """
    directory = trimmed_project(tmp_path_factory.mktemp("trimmed") / "cold")
    done = run_trimmed(directory, numba_cache, *STUDY)
    assert done.returncode == 0, done.stderr[-5000:]
    return directory, sorted(numba_cache.rglob("*.nbi"))


@pytest.fixture(scope="session")
def trimmed_sweep(tmp_path_factory, trimmed_study, numba_cache):
    """The reduced sweep (``trimmed.SWEEP``) run in a copy of the trimmed study's folder: the
    folder. test_workflow.py checks it, and the Slurm test compares its metrics with those of the
    same sweep on the cluster."""
    directory = copy_run(trimmed_study[0], tmp_path_factory.mktemp("sweep") / "sweep")
    (directory / "sweep.yaml").write_text(yaml.safe_dump(SWEEP))
    done = run_trimmed(directory, numba_cache, "sweep", configfile="sweep.yaml")
    assert done.returncode == 0, done.stderr[-5000:]
    return directory


@pytest.fixture(scope="session")
def checkout_with_run(tmp_path_factory):
    """A copy of the checkout with a small own session finished inside it (tests/checkout_run.py),
    read by test_code_dependencies.py and test_rule_inputs.py. A test that changes a file of it
    restores the file, bytes and times, or works on a copy."""
    return finished_checkout(tmp_path_factory.mktemp("inside") / "checkout")
