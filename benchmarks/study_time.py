"""How long the default study takes from a cold start, and where the time goes.

Copies this checkout (without results/, .venv, .git and __pycache__ folders) to a temporary
folder, runs the README's study command there with numba's compiled-code cache empty
(NUMBA_CACHE_DIR pointed at a new empty folder), and prints the wall time from Snakemake's
start to the finished report, the number of jobs, and a per-rule breakdown from the rules'
``benchmark:`` files (results/benchmarks/): jobs, summed and longest wall time, summed CPU
time and the largest resident memory.  The machine's load average before and after is
printed too, since a shared machine slows every job.

    .venv/bin/python benchmarks/study_time.py
    .venv/bin/python benchmarks/study_time.py --keep     # keep the copy to look at its logs

Snakemake and the library are those of the environment this script runs in (the venv's
``snakemake`` beside its Python).
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The README's study command, after the install.
STUDY = ["--workflow-profile", "workflow/profiles/default", "--report-after-run", "--report", "results/report.html"]
LEFT_OUT = {"results", ".venv", ".git", "__pycache__", ".pytest_cache", ".snakemake", ".hypothesis"}


def copy_checkout(target):
    def ignore(folder, names):
        return [name for name in names if name in LEFT_OUT]

    shutil.copytree(ROOT, target, ignore=ignore, symlinks=True)


def per_rule(benchmarks):
    """Rows (rule, jobs, summed s, longest s, summed CPU s, largest max_rss MB) from the benchmark files."""
    rules = defaultdict(list)
    for path in sorted(benchmarks.rglob("*.tsv")):
        relative = path.relative_to(benchmarks)
        rule = relative.parts[0] if len(relative.parts) > 1 else relative.stem
        with path.open(newline="") as handle:
            for row in csv.DictReader(handle, delimiter="\t"):
                rules[rule].append(row)
    table = []
    for rule, rows in rules.items():
        seconds = [float(row["s"]) for row in rows]
        cpu = [float(row.get("cpu_time") or 0.0) for row in rows]
        rss = [float(row["max_rss"]) for row in rows if row.get("max_rss") not in (None, "", "-", "NA")]
        table.append((rule, len(rows), sum(seconds), max(seconds), sum(cpu), max(rss, default=float("nan"))))
    return sorted(table, key=lambda row: -row[2])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--keep", action="store_true", help="keep the temporary copy and print its path")
    args = parser.parse_args()
    snakemake = Path(sys.executable).parent / "snakemake"
    folder = Path(tempfile.mkdtemp(prefix="study-time-"))
    try:
        work = folder / "study"
        copy_checkout(work)
        cache = folder / "numba-cache"
        cache.mkdir()
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
        load_before = os.getloadavg()
        start = time.perf_counter()
        run = subprocess.run([str(snakemake), *STUDY], cwd=work, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        load_after = os.getloadavg()
        if run.returncode != 0 or not (work / "results" / "report.html").is_file():
            sys.stderr.write(run.stderr[-4000:])
            raise SystemExit(f"the study failed (exit {run.returncode}); the copy is kept in {folder}")
        steps = re.findall(r"(\d+) of (\d+) steps", run.stderr)
        jobs = int(steps[-1][1]) if steps else None
        rows = per_rule(work / "results" / "benchmarks")
        print(f"# {os.uname().nodename}, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d %H:%M')}")
        print(f"# load average before {load_before[0]:.2f} (1 min) {load_before[1]:.2f} (5 min); "
              f"after {load_after[0]:.2f} {load_after[1]:.2f}")
        print(f"study from a cold start: {wall:.1f} s wall, {jobs} jobs, to results/report.html")
        print(f"{'rule':>22} {'jobs':>5} {'sum s':>8} {'max s':>7} {'cpu s':>7} {'max rss MB':>10}")
        for rule, count, total, longest, cpu, rss in rows:
            print(f"{rule:>22} {count:5d} {total:8.1f} {longest:7.1f} {cpu:7.1f} {rss:10.0f}")
        benchmarked = sum(row[1] for row in rows)
        print(f"{'all benchmarked':>22} {benchmarked:5d} {sum(row[2] for row in rows):8.1f}")
        if jobs is not None:
            print(f"# {jobs - benchmarked} jobs have no benchmark file (targets, report, small rules)")
    finally:
        if args.keep:
            print(f"# the copy: {folder}")
        else:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
