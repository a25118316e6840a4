"""Wall time of a sweep of N combinations on this machine and on the test Slurm cluster, and how
the number of Slurm submissions grows with N, measured side by side in one run.

For each N it runs the reduced simulated corpus's sweep over N (guide set, degree) combinations
twice from the same prepared folder (corpus simulated and cleaned once, beforehand): locally
with workflow/profiles/default, and with the README's cluster command on the single-node test
cluster of tests/cluster/slurm_cluster.py (started here, or reused with --cluster-dir when one
runs there). It prints the wall times, the jobs Snakemake ran on the cluster, the Slurm
submissions they took (counted in slurmctld's job completion log), and whether the metrics
files are the same bytes. --ungrouped runs each N a third time with one fit per submission.

    python benchmarks/sweep_cluster.py                         # N = 2, 8, 24
    python benchmarks/sweep_cluster.py --sizes 4 12 36 --ungrouped
    python benchmarks/sweep_cluster.py --cluster-dir /tmp/slurm --keep-cluster   # reuse later

Needs root and Debian's slurm-wlm and munge, like the cluster test.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "cluster"))
from slurm_cluster import SlurmCluster, default_resource, group_sizes, missing, submissions  # noqa: E402

PROFILE = REPO / "workflow" / "profiles" / "slurm"
# The README's cluster command, with the repository's profile.
CLUSTER_COMMAND = ["--executor", "slurm", "--workflow-profile", str(PROFILE), "sweep"]
LOCAL_COMMAND = ["--workflow-profile", str(REPO / "workflow" / "profiles" / "default"), "sweep"]
REDUCED = {
    "vowels": ["a", "i"],
    "consonants": ["d", "p", "l", "sh", "t"],
    "reliable_vowels": ["a", "i"],
    "reliable_consonants": ["d", "p", "l", "sh"],
}


def combinations(n, guide_sets, degrees):
    """A sweep of exactly n combinations: the first g guide sets x the first d degrees."""
    for d in range(min(len(degrees), n), 0, -1):
        if n % d == 0 and n // d <= len(guide_sets):
            return {"guide_sets": guide_sets[: n // d], "degrees": degrees[:d], "alignments": ["kabsch"]}
    raise SystemExit(f"N={n} is not a product of at most {len(guide_sets)} guide sets and {len(degrees)} degrees")


def snakemake(directory, *args, env=None):
    command = [
        sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"), "--directory", str(directory),
        "--configfile", str(directory / "reduced.yaml"), *args,
    ]
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=directory, env={**(env or os.environ), "PYTHONHASHSEED": "0"})
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"snakemake failed in {directory}:\n{(done.stdout + done.stderr)[-4000:]}")
    return done.stdout + done.stderr, seconds


def prepare(base, sweep):
    base.mkdir(parents=True)
    shutil.copy(REPO / "config.yaml", base / "config.yaml")
    (base / "reduced.yaml").write_text(yaml.safe_dump({"simulation": REDUCED, "sweep": sweep}))
    snakemake(base, "--workflow-profile", str(REPO / "workflow" / "profiles" / "default"), "results/clean/frames.npz")


def copy_of(base, target, sweep):
    shutil.copytree(base, target, symlinks=True)  # times preserved: the corpus is not redone
    (target / "reduced.yaml").write_text(yaml.safe_dump({"simulation": REDUCED, "sweep": sweep}))
    return target


def metrics_equal(one, other):
    files = sorted((one / "results/sweep").rglob("metrics.csv")) + [one / "results/sweep/summary.csv"]
    return all(filecmp.cmp(path, other / path.relative_to(one), shallow=False) for path in files)


def on_cluster(cluster, directory, *extra):
    output, seconds = snakemake(directory, *CLUSTER_COMMAND, *extra, env=cluster.env())
    run_id, submitted = submissions(output)
    cluster.wait_idle()
    ran = [job for job in cluster.completed_jobs() if job["Name"] == run_id and job["JobState"] == "COMPLETED"]
    if {job["JobId"] for job in ran} != set(submitted):
        raise SystemExit(f"Snakemake submitted {sorted(submitted)} but Slurm completed {[j['JobId'] for j in ran]}")
    jobs = sum(1 for line in output.splitlines() if line.lstrip().startswith("rule "))
    return seconds, jobs, len(submitted)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2, 8, 24], help="numbers of combinations N")
    parser.add_argument("--ungrouped", action="store_true", help="also run each N with one fit per submission")
    parser.add_argument("--cluster-dir", type=Path, help="the test cluster's folder (reused if a cluster runs there)")
    parser.add_argument("--keep-cluster", action="store_true", help="leave the cluster running (for --cluster-dir)")
    parser.add_argument("--stop-cluster", action="store_true", help="stop the cluster running in --cluster-dir, and exit")
    args = parser.parse_args(argv)
    if args.stop_cluster:
        cluster = SlurmCluster(args.cluster_dir).attach() if args.cluster_dir else None
        if cluster is None:
            raise SystemExit(f"no test cluster runs in {args.cluster_dir}")
        cluster.stop()
        return
    if missing() or os.geteuid() != 0:
        raise SystemExit(f"needs root and Debian's slurm-wlm and munge (missing: {', '.join(missing()) or 'none'})")
    config = yaml.safe_load((REPO / "config.yaml").read_text())
    sweeps = {n: combinations(n, ["plain", *config["guide_sets"]], config["sweep"]["degrees"]) for n in args.sizes}

    work = Path(tempfile.mkdtemp(prefix="sweep-cluster-"))
    cluster_dir = args.cluster_dir or work / "slurm"
    cluster = SlurmCluster(
        cluster_dir,
        partition=default_resource(PROFILE, "slurm_partition"),
        account=default_resource(PROFILE, "slurm_account"),
    )
    reused = cluster.attach() is not None
    if not reused:
        cluster.start()
    print(f"# {platform.machine()}, {os.cpu_count()} cores; Slurm node {cluster.node_name}, "
          f"{'reused' if reused else 'started'} in {cluster_dir}; profile groups {group_sizes(PROFILE)}")
    header = f"{'N':>4} {'local s':>8} {'cluster s':>10} {'ratio':>6} {'cluster jobs':>13} {'submissions':>12} {'same bytes':>11}"
    if args.ungrouped:
        header += f" {'ungrouped s':>12} {'submissions':>12}"
    print(header)
    try:
        base = work / "base"
        prepare(base, sweeps[args.sizes[0]])
        for n in args.sizes:
            local = copy_of(base, work / f"local-{n}", sweeps[n])
            _, local_seconds = snakemake(local, *LOCAL_COMMAND)
            remote = copy_of(base, work / f"cluster-{n}", sweeps[n])
            seconds, jobs, submitted = on_cluster(cluster, remote)
            same = metrics_equal(local, remote)
            line = f"{n:>4} {local_seconds:>8.1f} {seconds:>10.1f} {seconds / local_seconds:>6.1f} {jobs:>13} {submitted:>12} {'yes' if same else 'NO':>11}"
            if args.ungrouped:
                ungrouped = copy_of(base, work / f"ungrouped-{n}", sweeps[n])
                group = next(iter(group_sizes(PROFILE)))
                u_seconds, _, u_submitted = on_cluster(cluster, ungrouped, "--group-components", f"{group}=1")
                line += f" {u_seconds:>12.1f} {u_submitted:>12}"
            print(line, flush=True)
    finally:
        if not (args.keep_cluster or reused):
            cluster.stop()
        keep = cluster_dir.resolve().is_relative_to(work) and (args.keep_cluster or reused)
        for path in work.iterdir():
            if not (keep and path == cluster_dir.resolve()):
                shutil.rmtree(path, ignore_errors=True)
        if not keep:
            shutil.rmtree(work, ignore_errors=True)
    if args.keep_cluster and not reused:
        print(f"# the cluster keeps running in {cluster_dir}: reuse it with --cluster-dir {cluster_dir}, "
              f"stop it with --cluster-dir {cluster_dir} --stop-cluster")


if __name__ == "__main__":
    main()
