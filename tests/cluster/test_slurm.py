"""The sweeps on a real Slurm cluster: a single-node cluster on localhost, the README's command.

The session fixture starts munged, slurmctld and slurmd (tests/cluster/slurm_cluster.py) with a
partition and an account named as in workflow/profiles/slurm, so the profile is used as a site
would use it. The test runs a reduced sweep with the README's cluster command, checks in
slurmctld's job completion log that every submission ran and completed as a Slurm job, that the
sweep's fits went in groups, and that the metrics equal, byte for byte, those of a local run of
the same sweep (the session's run of it, tests/conftest.py ``trimmed_sweep``). Without Slurm or
root it skips, saying why; with CI=true it fails instead.
"""

import filecmp
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent))
from slurm_cluster import (  # noqa: E402
    SYSTEM_CONF,
    SlurmCluster,
    default_resource,
    group_sizes,
    missing,
    rule_groups,
    submissions,
)
from samples import unavailable  # noqa: E402
from trimmed import SWEEP  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
PROFILE = "workflow/profiles/slurm"
# The README's command for the cluster, run in the project folder.
CLUSTER_COMMAND = ["--executor", "slurm", "--workflow-profile", PROFILE, "sweep"]
# Snakemake checks the jobs' states 10 s (the profile's setting) after a job was submitted or
# finished, and waits 10 s longer after each check that finds none finished. This cluster starts
# a job the moment it is submitted, and a job here takes about 7 to 30 s (a group of fits the
# longest), so the first check comes after 4 s: a single job is seen done within 18 s, a group
# within 42 s.
STATUS_CHECKS = ["--slurm-init-seconds-before-status-checks", "4"]
# The workflow tests' trimmed study (6 reliable VCVs, 2 that cleaning drops, three components)
# with a reduced sweep.
REDUCED = SWEEP


def project(directory):
    directory.mkdir(parents=True)
    shutil.copy(REPO / "config.yaml", directory / "config.yaml")
    (directory / "reduced.yaml").write_text(yaml.safe_dump(REDUCED))
    return directory


def snakemake(directory, command, env=None):
    """Snakemake in ``directory`` on the reduced config: ``command`` with the repository's paths."""
    command = [str(REPO / part) if part.startswith("workflow/profiles/") else part for part in command]
    full = [
        sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"), "--directory", str(directory),
        "--configfile", str(directory / "reduced.yaml"), *command,
    ]
    return subprocess.run(
        full, capture_output=True, text=True, cwd=directory, env={**(env or os.environ), "PYTHONHASHSEED": "0"}
    )


@pytest.fixture(scope="session")
def cluster(tmp_path_factory):
    if missing():
        unavailable(
            "the Slurm test needs Debian's slurm-wlm and munge (apt-get install slurm-wlm munge); "
            f"missing: {', '.join(missing())}"
        )
    if os.geteuid() != 0:
        unavailable("the Slurm test needs root: it starts munged, slurmctld and slurmd, and slurmd runs jobs as their users")
    if SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink():
        unavailable(f"{SYSTEM_CONF} exists: a Slurm cluster (or another test cluster) is configured here, and the test starts its own")
    profile = REPO / PROFILE
    cluster = SlurmCluster(
        tmp_path_factory.mktemp("slurm"),
        partition=default_resource(profile, "slurm_partition"),
        account=default_resource(profile, "slurm_account"),
    )
    cluster.start()
    try:
        yield cluster
    finally:
        cluster.stop()


@pytest.mark.slow
@pytest.mark.cluster
def test_a_sweep_on_slurm_runs_as_slurm_jobs_in_groups_and_equals_a_local_run(cluster, trimmed_sweep, tmp_path):
    local = trimmed_sweep
    remote = project(tmp_path / "cluster")
    plan = snakemake(remote, [*CLUSTER_COMMAND, "--dry-run", "--quiet", "rules"], env=cluster.env())
    assert plan.returncode == 0, plan.stderr[-3000:]
    planned = {rule: int(n) for rule, n in re.findall(r"^(\w+)\s+(\d+)$", plan.stdout, re.M) if rule != "total"}
    done = snakemake(remote, [*CLUSTER_COMMAND, *STATUS_CHECKS], env=cluster.env())
    output = done.stdout + done.stderr
    assert done.returncode == 0, output[-5000:] + "\n" + cluster.logs()

    # Every submission Snakemake reports is a job slurmctld ran to completion, under the
    # profile's partition and account, in the project folder, on this cluster's node.
    run_id, submitted = submissions(output)
    assert run_id and submitted, output[-3000:]
    cluster.wait_idle()
    jobs = {job["JobId"]: job for job in cluster.completed_jobs() if job["Name"] == run_id}
    assert set(jobs) == set(submitted)
    for job in jobs.values():
        assert job["JobState"] == "COMPLETED" and job["ExitCode"] == "0:0", job
        assert job["Partition"] == cluster.partition and job["Account"] == cluster.account, job
        assert job["NodeList"] == cluster.node_name and Path(job["WorkDir"]) == remote, job

    # Local rules ran beside Snakemake; every other job was submitted: one submission per job,
    # except the sweep's fits, which went as groups of the profile's size.
    local_rules = set(re.findall(r"^localrule (\w+):", output, re.M))
    assert {"summarize_sweep", "plot_sweep", "sweep"} <= local_rules
    remote_rules = set(planned) - local_rules
    group = rule_groups(REPO / PROFILE)["evaluate_sweep_model"]
    size = group_sizes(REPO / PROFILE)[group]
    fits = planned["evaluate_sweep_model"]
    singles = sorted(what.removeprefix("rule_") for what in submitted.values() if what.startswith("rule_"))
    grouped = [job for job, what in submitted.items() if what == f"group_{group}_evaluate_sweep_model"]
    assert singles == sorted(rule for rule in remote_rules if rule != "evaluate_sweep_model" for _ in range(planned[rule]))
    assert len(grouped) == math.ceil(fits / size) and len(submitted) == len(singles) + len(grouped)
    assert len(submitted) < sum(planned[rule] for rule in remote_rules)
    # A group asks for as many cores as it runs fits side by side (at most the profile's
    # cores), and memory for each of them.
    threads, memory = declared("evaluate_sweep_model")
    members = [size] * (len(grouped) - 1) + [fits - size * (len(grouped) - 1)]
    widths = [min(profile_cores() // threads, n) for n in members]
    asked = [dict(item.split("=") for item in jobs[job]["Tres"].split(",")) for job in grouped]
    assert sorted((int(t["cpu"]), t["mem"]) for t in asked) == sorted((w * threads, f"{w * memory}M") for w in widths)

    # The same numbers as on one machine, to the byte.
    compared = []
    for path in sorted((local / "results/sweep").rglob("metrics.csv")) + [local / "results/sweep/summary.csv"]:
        relative = path.relative_to(local)
        assert filecmp.cmp(path, remote / relative, shallow=False), relative
        compared.append(relative)
    assert len(compared) == fits + 1


def test_the_manual_gives_the_cluster_command_of_the_test():
    manual = (REPO / "docs" / "cluster.md").read_text()
    assert "snakemake " + " ".join(CLUSTER_COMMAND) in manual


def rule_blocks():
    """Every rule of workflow/rules/*.smk: {name: the text of its declaration}."""
    blocks = {}
    for path in sorted((REPO / "workflow/rules").glob("*.smk")):
        text = path.read_text()
        starts = [m for m in re.finditer(r"^rule (\w+):$", text, re.M)]
        for m, nxt in zip(starts, [*starts[1:], None]):
            blocks[m.group(1)] = text[m.start() : nxt.start() if nxt else len(text)]
    return blocks


def test_every_rule_that_runs_code_declares_threads_memory_and_runtime():
    blocks = rule_blocks()
    assert len(blocks) >= 25
    for name, block in blocks.items():
        if not re.search(r"^    (script|shell|run):", block, re.M):
            continue  # a target rule (sweep): nothing runs, nothing is submitted
        threads = re.search(r"^    threads: (\d+)$", block, re.M)
        memory = re.search(r"^        mem_mb=(?:\w+\(floor_mb=)?(\d+)\b.*,$", block, re.M)
        runtime = re.search(r"^        runtime=(\d+),$", block, re.M)
        assert threads and memory and runtime, f"rule {name} must declare threads and resources mem_mb, runtime"
        # Within what one submission of the profile may ask for, and in minutes.
        assert 1 <= int(threads.group(1)) <= profile_cores(), name
        assert 100 <= int(memory.group(1)) <= 64000 and 1 <= int(runtime.group(1)) <= 24 * 60, name


def declared(rule):
    """The threads and mem_mb a rule declares (the floor of a computed mem_mb: the tiny corpus stays under it)."""
    block = rule_blocks()[rule]
    threads = re.search(r"^    threads: (\d+)$", block, re.M)
    memory = re.search(r"^        mem_mb=(?:\w+\(floor_mb=)?(\d+)\b.*,$", block, re.M)
    return int(threads.group(1)), int(memory.group(1))


def profile_cores():
    return yaml.safe_load((REPO / PROFILE / "config.yaml").read_text())["cores"]


def local_rules():
    """The rules that workflow/rules/*.smk declare in ``localrules:``."""
    names = set()
    for path in sorted((REPO / "workflow/rules").glob("*.smk")):
        for block in re.findall(r"^localrules:\n((?:    \w+,\n)+)", path.read_text(), re.M):
            names.update(re.findall(r"(\w+),", block))
    return names


def test_plots_and_summaries_are_local_rules_and_fits_are_not():
    local = local_rules()
    rules = set(rule_blocks())
    assert local <= rules
    for name in rules:
        if name.startswith(("plot_", "summarize_", "check_")) or name == "sweep":
            assert name in local, f"rule {name} should be a local rule (it plots or summarizes)"
    assert not local & {"fit_model", "evaluate_sweep_model", "validate_models", "clean_recordings", "align_heads"}
