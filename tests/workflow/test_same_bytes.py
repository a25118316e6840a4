"""The workflow writes the same bytes whatever numba's compiled-code cache, the thread counts,
the BLAS kernels or the CPU that numba compiles for (docs/reproducibility.md).

Three runs of a trimmed reduced study share one compiled-code cache, which starts empty: the
first compiles every loop (cold), the second loads them (warm) and is the reference, and the
third changes everything else at once: one thread for numba, OpenMP and OpenBLAS, OpenBLAS's
kernels for an older x86-64 core, and numba compiling for a generic x86-64 CPU.
"""

import base64
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from samples import REDUCED_CORPUS

REPO = Path(__file__).resolve().parents[2]
# The reduced corpus with fewer utterances (6 reliable, 2 that cleaning drops), all four models
# and three components, so that a run is short and still writes every kind of output.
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
REPORT = "results/report.html"
# Files about the run, not the study (times, process ids): they differ between any two runs.
RUN_RECORDS = ("results/logs", "results/benchmarks")
# One of each kind of output the workflow writes; every file is compared, these must be there.
KINDS = (
    "results/corpus/truth.csv",
    "results/aligned/frames.npz",
    "results/models/plain-cubic.json",
    "results/models/guided-cubic.json",
    "results/evaluation/metrics.csv",
    "results/figures/fig4_variance_explained.svg",
)
KIND_SUFFIXES = {".c3d", ".trc", ".gif", ".html", ".csv", ".json", ".npz", ".svg"}
ONE_THREAD = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
# A core OpenBLAS accepts (it reports the kernels it chose), older than any AVX2 machine's.
OLDER_CORE = {"OPENBLAS_CORETYPE": "Sandybridge"}
GENERIC_CPU = {"NUMBA_CPU_NAME": "generic"}



def test_no_compiled_loop_lets_the_compiler_reorder_its_arithmetic():
    # numba's fastmath lets LLVM choose the order of a sum, and it chose differently on a first
    # run than from the cache, and per CPU; fast, so it runs without the slow runs below.
    from gnome import _kernels

    loops = {name: value for name, value in vars(_kernels).items() if hasattr(value, "targetoptions")}
    assert len(loops) > 20
    assert {name: loop.targetoptions["fastmath"] for name, loop in loops.items() if loop.targetoptions.get("fastmath")} == {}


def study(directory, cache, **environment):
    """Run the README's command (the study and its HTML report) in a new project folder."""
    directory.mkdir(parents=True)
    shutil.copy(REPO / "config.yaml", directory / "config.yaml")
    (directory / "trimmed.yaml").write_text(yaml.safe_dump(TRIMMED))
    command = [
        sys.executable, "-m", "snakemake",
        "--snakefile", str(REPO / "Snakefile"),
        "--directory", str(directory),
        "--configfile", str(directory / "trimmed.yaml"),
        "--workflow-profile", str(REPO / "workflow" / "profiles" / "default"),
        "--report-after-run", "--report", REPORT,
    ]
    # Nothing of the caller's own settings leaks in: only the variation differs between runs.
    base = {key: value for key, value in os.environ.items() if not key.startswith(("NUMBA_", "OPENBLAS_", "OMP_"))}
    env = {**base, "PYTHONHASHSEED": "0", "NUMBA_CACHE_DIR": str(cache), **environment}
    done = subprocess.run(command, capture_output=True, text=True, cwd=directory, env=env)
    assert done.returncode == 0, f"run with {environment or 'no change'}:\n{done.stderr[-5000:]}"
    return directory


def without_stamp(report):
    # The report says when it was made ("... 2026-12-16T16:27:36 ..."); nothing else may differ.
    return re.sub(rb"\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}:\d{2}(\.\d+)?", b"<time>", report)


def without_runtimes(report):
    # Its plot of the jobs' run times is about the run too.
    return re.sub(rb'"runtime": [0-9.e+-]+', b'"runtime": <seconds>', report)


# What the audit records of the platform that the variations change, and nothing else may.
PLATFORM_ROWS = (b"target CPU", b"threads", *(name.encode() for name in {**ONE_THREAD, **OLDER_CORE, **GENERIC_CPU}))
AUDIT = ("results/audit/platform.csv", "results/audit/audit.html", "results/audit/audit.ipynb")


def without_platform(audit):
    """An audit file without the rows that name the threads, the CPU target or the variables varied."""
    audit = re.sub(rb"<tr>.*?</tr>", lambda row: b"" if any(name in row[0] for name in PLATFORM_ROWS) else row[0], audit, flags=re.DOTALL)
    return b"\n".join(line for line in audit.split(b"\n") if not any(name in line for name in PLATFORM_ROWS))


def without_embedded_audit(report):
    """The report with every embedded file that holds the audit's platform table left out."""

    def embedded(match):
        try:
            data = base64.b64decode(match.group(2), validate=True)
        except ValueError:
            return match.group(0)
        return match.group(1) + b"<audit page>" if b"target CPU" in data else match.group(0)

    report = re.sub(rb'(data:[\w/+.-]+(?:;[\w-]+=[^;,"]+)*;base64,)([A-Za-z0-9+/=]+)', embedded, report)
    # Its entry also gives the page's size, which the platform rows change.
    return re.sub(rb'("results/audit/audit\.html": \{[^{}]*?"size": ")[^"]*"', rb'\1<size>"', report)


def outputs(directory):
    """Every output of a run by its path, as bytes (the report without its time stamp and run
    times, the audit without the platform rows that the variations change)."""
    found = {}
    for path in sorted((directory / "results").rglob("*")):
        relative = path.relative_to(directory).as_posix()
        if path.is_file() and not relative.startswith(RUN_RECORDS):
            found[relative] = path.read_bytes()
    # The report embeds the audit page whole: it is compared through the page itself.
    found[REPORT] = without_embedded_audit(without_runtimes(without_stamp(found[REPORT])))
    notebook = json.loads(found[AUDIT[2]])
    for cell in notebook["cells"]:
        for output in cell.get("outputs", []):
            text = "".join(output.get("data", {}).get("text/plain", []))
            if "target CPU" in text:
                # The plain-text table's column widths follow its longest value.
                del output["data"]["text/plain"]
    found[AUDIT[2]] = json.dumps(notebook, indent=1).encode()
    for name in AUDIT:
        found[name] = without_platform(found[name])
    return found


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("same-bytes")
    cache = folder / "numba-cache"
    cache.mkdir()
    cold = study(folder / "cold", cache)
    assert any(cache.rglob("*.nbi")), "the first run left no compiled code in NUMBA_CACHE_DIR"
    warm = study(folder / "warm", cache)
    varied = study(folder / "varied", cache, **ONE_THREAD, **OLDER_CORE, **GENERIC_CPU)
    return {"cold": outputs(cold), "warm": outputs(warm), "varied": outputs(varied)}


def differences(files, reference):
    assert sorted(files) == sorted(reference)
    return [path for path in reference if files[path] != reference[path]]


@pytest.mark.slow
def test_the_reference_run_writes_every_kind_of_output(runs):
    files = runs["warm"]
    assert set(KINDS) <= set(files), sorted(set(KINDS) - set(files))
    assert KIND_SUFFIXES <= {Path(path).suffix for path in files}, KIND_SUFFIXES - {Path(path).suffix for path in files}
    assert b"<time>" in files[REPORT]


@pytest.mark.slow
def test_a_cold_cache_gives_the_bytes_of_a_warm_one(runs):
    assert differences(runs["cold"], runs["warm"]) == []


@pytest.mark.slow
def test_threads_blas_kernels_and_cpu_target_change_no_byte(runs):
    assert differences(runs["varied"], runs["warm"]) == []
