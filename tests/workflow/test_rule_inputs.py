"""Every file that changes a result is an input of the rules that read it: editing the intervals
CSV, the truth CSV, the mesh triangle file or a recording of a finished run makes `snakemake -n`
plan exactly the rules that read that file (and, after them, what depends on their outputs).

The finished run is the session's copy of the checkout with a small own session run inside it
(tests/checkout_run.py), which test_code_dependencies.py reads too; each test edits a copy."""

import json
import os
import re

import pytest
from checkout_run import MESH, PIECE, STEMS, copy_run, snakemake

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def finished(checkout_with_run):
    return checkout_with_run


def planned_jobs(directory):
    """The dry run's jobs: (rule, its input files, the reason it is planned) for each."""
    plan = snakemake(directory, "--dry-run")
    assert plan.returncode == 0, plan.stderr[-3000:]
    text = plan.stdout + plan.stderr
    jobs = []
    for block in re.split(r"^(?:local)?(?:rule|checkpoint) ", text, flags=re.M)[1:]:
        rule = block.split(":", 1)[0].strip()
        inputs = re.search(r"^\s+input: (.*)$", block, re.M)
        reason = re.search(r"^\s+reason: (.*)$", block, re.M)
        jobs.append(
            (
                rule,
                [name.strip() for name in inputs.group(1).split(",")] if inputs else [],
                reason.group(1) if reason else "",
            )
        )
    return jobs, text


def rule_names(directory):
    listed = snakemake(directory, "--list-rules")
    assert listed.returncode == 0, listed.stderr[-3000:]
    return set(listed.stdout.split())


@pytest.fixture(scope="module")
def expected(finished):
    """Which rules read each file (check_session, the first rule, where the workflow has it)."""
    check = {"check_session"} & rule_names(finished)
    return {
        "intervals.csv": {"clean_recordings"} | check,
        "truth.csv": {"compare_ground_truth", "audit_study"},
        "mesh.txt": {"animate_model", "build_explorer", "build_designer", "plot_extremes", "plot_inspection"},
        "c3d/0021.c3d": {"clean_recordings", "audit_study"} | check,
    }


def edit(directory, path):
    """Change the content of one input file, as a user would."""
    target = directory / path
    if path == "intervals.csv":
        text = target.read_text().splitlines()
        # End the first take's utterance one frame (10 ms at 100 Hz) earlier.
        fields = text[1].split(",")
        fields[3] = f"{float(fields[3]) - 0.01:.6f}"
        text[1] = ",".join(fields)
        target.write_text("\n".join(text) + "\n")
    elif path == "truth.csv":
        text = target.read_text().splitlines()
        fields = text[1].split(",")
        fields[2] = f"{float(fields[2]) + 0.5:.6f}"
        text[1] = ",".join(fields)
        target.write_text("\n".join(text) + "\n")
    elif path == "mesh.txt":
        target.write_text(MESH + "LMC LLC RMC\n")
    else:
        from gnome.io import read_c3d, write_c3d

        recording = read_c3d(target)
        write_c3d(target, type(recording)(recording.coords + 0.01, recording.markers, recording.rate_hz))


def test_a_finished_run_has_nothing_to_do(finished):
    jobs, text = planned_jobs(finished)
    assert not jobs and "Nothing to be done" in text, text[-3000:]


@pytest.mark.parametrize("path", ["intervals.csv", "truth.csv", "mesh.txt", "c3d/0021.c3d"])
def test_editing_a_file_plans_exactly_the_rules_that_read_it(finished, expected, tmp_path, path):
    run = copy_run(finished, tmp_path / "run")
    edit(run, path)
    # Newer than every output, whatever the file system's time resolution.
    newest = max(output.stat().st_mtime for output in (run / "results").rglob("*") if output.is_file())
    os.utime(run / path, (newest + 5, newest + 5))
    jobs, text = planned_jobs(run)
    # The planned jobs that read the file (Snakemake gives one reason per job: a job that reads
    # it and also follows another that does is planned for the other's output).
    readers = {rule for rule, inputs, _ in jobs if path in inputs}
    assert readers == expected[path], text[-4000:]
    for rule, inputs, reason in jobs:
        if path in inputs:
            assert re.search(r"(Updated input files|Input files updated by another job): ", reason), (rule, reason)
        else:
            # Every other job is downstream of those: nothing is planned for a parameter or code.
            assert reason.startswith("Input files updated by another job"), (rule, reason)
    assert any(f"Updated input files: {path}" in reason for _, _, reason in jobs), text[-3000:]
    planned = [rule for rule, _, _ in jobs]
    if path in ("intervals.csv", "c3d/0021.c3d"):
        # New utterances: everything after cleaning follows.
        assert {"align_heads", "fit_model", "evaluate_models", "render_audit"} <= set(planned)
    else:
        # The truth reruns no figure and the mesh no fit.
        assert not {"clean_recordings", "fit_model", "evaluate_models"} & set(planned)
    if path == "mesh.txt":
        # Every model's animations and explorer page, and Figure 3 and the inspection sheets of
        # the guided model (its guide set).
        assert planned.count("build_explorer") == 2 and planned.count("plot_extremes") == 1
        assert planned.count("animate_model") == 2 and planned.count("plot_inspection") == 1


def test_a_mesh_file_that_names_an_unknown_marker_stops_the_rule_naming_the_line(finished, tmp_path):
    run = copy_run(finished, tmp_path / "bad-mesh")
    (run / "mesh.txt").write_text(MESH + "LMC LLC CHIN2\n")
    done = snakemake(run, "--until", "plot_extremes")
    assert done.returncode != 0
    logs = "".join(path.read_text() for path in (run / "results/logs/plot_extremes").glob("*.log"))
    assert "mesh.txt, line 4: marker 'CHIN2' is not one of the model's markers" in logs + done.stderr


def test_the_run_used_the_mesh_file_and_the_intervals(finished):
    from gnome.frames import Frames

    frames = Frames.load(finished / "results/aligned/frames.npz")
    assert sorted(set(frames.utterance.tolist())) == sorted(f"{stem}-{PIECE}" for stem in STEMS)
    log = (finished / "results/logs/animate_model/guided-linear.log").read_text()
    assert "2 triangles" in log
    page = (finished / "results/explorer/guided-linear.html").read_text()
    mesh = re.search(r'<script type="application/json" id="gnome-mesh">(.*?)</script>', page, re.S)
    markers = frames.markers.tolist()
    lips = [[markers.index(m) for m in triangle] for triangle in (["ULC", "LMC", "LLC"], ["ULC", "RMC", "LLC"])]
    assert json.loads(mesh.group(1))["triangles"] == lips
