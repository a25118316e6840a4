"""The workflow writes the same bytes whatever numba's compiled-code cache, the thread counts,
the BLAS kernels or the CPU that numba compiles for (docs/reproducibility.md).

The runs of the trimmed study share one compiled-code cache, which starts empty. The first is
the session's shared run (tests/conftest.py) and the reference. Where its fits ran
compiled code (each fit's log names its engine), a second run loads it from the cache (warm)
and must give the same bytes; at the study's size the fits take the numpy engine, numba is not
imported, and the cache must stay empty instead (a rerun's bytes are compared with the
reference in test_interruptions.py). The last run changes everything else at once: one thread
for numba, OpenMP and OpenBLAS, OpenBLAS's kernels for an older x86-64 core, and numba
compiling for a generic x86-64 CPU.
"""

import base64
import json
import re
from pathlib import Path

import pytest
from trimmed import REPORT, STUDY, run_trimmed, trimmed_project

# Files about the run, not the study (times, process ids): they differ between any two runs.
RUN_RECORDS = ("results/logs", "results/benchmarks")
# One of each kind of output the workflow writes; every file is compared, these must be there.
KINDS = (
    "results/corpus/truth.csv",
    "results/aligned/frames.npz",
    "results/models/plain-cubic.json",
    "results/models/guided-cubic.json",
    "results/evaluation/metrics.csv",
    "results/evaluation/claims.csv",
    "results/evaluation/bootstrap.csv",
    "results/figures/fig4_variance_explained.svg",
    "results/figures/fig3_extremes/guided-cubic.svg",
    "results/guides/order.csv",
    "results/explorer/guided-cubic.html",
    "results/audit/audit.ipynb",
    "results/audit/audit.html",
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
    trimmed_project(directory)
    done = run_trimmed(directory, cache, *STUDY, **environment)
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
def runs(tmp_path_factory, trimmed_study, numba_cache):
    """The outputs of the shared run (cold), of a run with the cache it filled (warm: made where
    a fit ran compiled code) and of the varied run; the engines the fits ran on."""
    cold, compiled = trimmed_study
    logs = "".join(path.read_text() for path in sorted((cold / "results/logs/fit_model").glob("*.log")))
    folder = tmp_path_factory.mktemp("same-bytes")
    found = {"cold": outputs(cold), "compiled": compiled, "engines": set(re.findall(r"engine: (\w+)", logs))}
    if "compiled" in found["engines"]:
        found["warm"] = outputs(study(folder / "warm", numba_cache))
    found["varied"] = outputs(study(folder / "varied", numba_cache, **ONE_THREAD, **OLDER_CORE, **GENERIC_CPU))
    return found


def differences(files, reference):
    assert sorted(files) == sorted(reference)
    return [path for path in reference if files[path] != reference[path]]


@pytest.mark.slow
def test_the_reference_run_writes_every_kind_of_output(runs):
    files = runs["cold"]
    assert set(KINDS) <= set(files), sorted(set(KINDS) - set(files))
    assert KIND_SUFFIXES <= {Path(path).suffix for path in files}, KIND_SUFFIXES - {Path(path).suffix for path in files}
    assert b"<time>" in files[REPORT]
    # Every recording the corpus simulates, and each animation's three files.
    assert sum(path.startswith("results/corpus/recordings/") and path.endswith(".c3d") for path in files) == 8
    animations = {Path(path).suffix for path in files if path.startswith("results/animations/guided-cubic/")}
    assert {".gif", ".c3d", ".trc"} <= animations


@pytest.mark.slow
def test_a_cold_cache_gives_the_bytes_of_a_warm_one(runs):
    if "warm" not in runs:
        # No fit ran compiled code: numba was not imported and wrote nothing, so no byte can
        # depend on its cache (that a rerun gives the same bytes is checked in test_interruptions.py).
        assert runs["engines"] == {"numpy"} and runs["compiled"] == [], runs["engines"]
        return
    assert runs["compiled"], "the first run's fits ran compiled code and left none in NUMBA_CACHE_DIR"
    assert differences(runs["cold"], runs["warm"]) == []


@pytest.mark.slow
def test_threads_blas_kernels_and_cpu_target_change_no_byte(runs):
    assert differences(runs["varied"], runs["cold"]) == []
