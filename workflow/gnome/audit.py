"""The audit of a run: what went in, with which software, and what each stage made of it.

The tables of the audit notebook (``workflow/notebooks/audit.py.ipynb``) are computed here, so
the notebook stays a sequence of readable calls and every table is tested: checksums of files
(:func:`file_checksums`), the software (:func:`package_versions`, every installed distribution;
:func:`platform_table`, the Python build, the OS, numba's target CPU, the BLAS and OpenMP
libraries and their threads), the counts of cleaning (:func:`selection_counts`,
:func:`marker_cleaning`), the head fit's residual (:func:`residual_summary`,
:func:`worst_utterances`), the data the models were fitted on (:func:`frames_summary`), the
claims and the ground truth in short form, and the guide design sessions named in the config
(:func:`design_record_markdown`).

:func:`clean_notebook` and :func:`notebook_html` turn the executed notebook into the files a
reviewer reads: the notebook without the parts that change from run to run (execution times,
the job's own paths in Snakemake's preamble cell), and an HTML page that needs no network.

Names in the notebook's text (markers, files) come from the recordings and the config, so they
pass through :func:`markdown_text` before they reach Markdown; tables are rendered by pandas,
which escapes their cells, index and header for HTML.
"""

from __future__ import annotations

import hashlib
import html
import os
import re
import platform
import sys
from collections.abc import Iterable, Sequence
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd
import threadpoolctl

__all__ = [
    "PREAMBLE_NOTE",
    "claims_summary",
    "clean_notebook",
    "design_record_markdown",
    "file_checksums",
    "frames_summary",
    "ground_truth_summary",
    "marker_cleaning",
    "markdown_text",
    "notebook_errors",
    "notebook_html",
    "package_versions",
    "platform_table",
    "residual_summary",
    "selection_counts",
    "sha256_file",
    "worst_utterances",
]

#: Environment variables that set the thread counts or the target CPU of the compiled code.
THREAD_AND_TARGET_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_CORETYPE",
    "NUMBA_NUM_THREADS",
    "NUMBA_THREADING_LAYER",
    "NUMBA_CPU_NAME",
    "NUMBA_CPU_FEATURES",
)

#: What replaces the source of Snakemake's preamble cell in the cleaned notebook.
PREAMBLE_NOTE = (
    "# Snakemake's preamble cell: it defined `snakemake` (this job's input, output, params, config\n"
    "# and log files) and changed to the folder the workflow ran in. Its code, which holds this\n"
    "# machine's paths and temporary files, is left out so that reruns give the same notebook."
)
#: The tag Snakemake gives its preamble cell.
PREAMBLE_TAG = "snakemake-job-properties"


#: Markdown's punctuation (CommonMark lets a backslash escape any ASCII punctuation).
_MARKDOWN_PUNCTUATION = re.compile(r"([\\`*_{}\[\]()#+\-.!|~:])")


def markdown_text(value) -> str:
    """``str(value)`` as Markdown that renders as exactly that text: no markup, no HTML.

    Markdown passes HTML through, so ``& < > " '`` become character references (which it
    renders as the characters themselves); the rest of its punctuation is escaped with a
    backslash, so that a star, underscore, backquote, bracket or hash in a name starts no
    emphasis, code, link or heading; line breaks become spaces (a name is one line of text).
    """
    text = " ".join(str(value).splitlines())
    return html.escape(_MARKDOWN_PUNCTUATION.sub(r"\\\1", text), quote=True)


# --------------------------------------------------------------------------------------------
# Files and software
# --------------------------------------------------------------------------------------------


def sha256_file(path: str | os.PathLike, *, chunk_bytes: int = 1 << 20) -> str:
    """The SHA-256 checksum of a file's bytes, as 64 lower-case hexadecimal digits."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as stream:
            while block := stream.read(chunk_bytes):
                digest.update(block)
    except FileNotFoundError:
        raise ValueError(f"sha256_file: no such file: {path}") from None
    return digest.hexdigest()


def _shown_path(path: str | os.PathLike, root: Path | None) -> str:
    """``path`` relative to ``root`` when it lies inside it, else as given; always with '/'."""
    path = Path(path)
    if root is not None:
        try:
            path = path.resolve().relative_to(root)
        except ValueError:
            pass
    return path.as_posix()


def file_checksums(paths: Iterable[str | os.PathLike], *, root: str | os.PathLike | None = None) -> pd.DataFrame:
    """Size and SHA-256 checksum of each file, in the order given (repeats listed once).

    Parameters
    ----------
    paths : iterable of path-like
    root : path-like, optional
        Files inside this folder are named relative to it (so the table does not depend on
        where the project folder lies); others keep the path as given.

    Returns
    -------
    DataFrame with columns ``file`` (str), ``bytes`` (int), ``sha256`` (str).
    """
    root = Path(root).resolve() if root is not None else None
    rows = []
    for path in dict.fromkeys(os.fspath(path) for path in paths):
        if not Path(path).is_file():
            raise ValueError(f"file_checksums: no such file: {path}")
        rows.append({"file": _shown_path(path, root), "bytes": Path(path).stat().st_size, "sha256": sha256_file(path)})
    return pd.DataFrame(rows, columns=["file", "bytes", "sha256"]).astype({"bytes": "int64"})


def _normalized(name: str) -> str:
    """A distribution's name as pip and the lock file write it (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def package_versions() -> pd.DataFrame:
    """Every installed distribution and its version, sorted by name.

    Versions come from the distributions' metadata (:func:`importlib.metadata.distributions`);
    names are normalized as in the lock file ``constraints.txt`` (lower case, ``-`` for runs of
    ``-_.``). A distribution found twice on ``sys.path`` is listed once, as the first found, which
    is the one Python imports.

    Returns
    -------
    DataFrame with columns ``package`` and ``version`` (both str).
    """
    found = {}
    for distribution in metadata.distributions():
        name = distribution.metadata["Name"]
        if name:  # a metadata folder without a name (a broken install) names nothing importable
            found.setdefault(_normalized(name), str(distribution.version))
    return pd.DataFrame(sorted(found.items()), columns=["package", "version"])


def _shown_library(path: str) -> str:
    """A loaded library's file, relative to the environment (``sys.prefix``) when it lies in it."""
    try:
        return "sys.prefix/" + Path(path).resolve().relative_to(Path(sys.prefix).resolve()).as_posix()
    except ValueError:
        return path


def platform_table() -> pd.DataFrame:
    """The machine, the Python build and the compiled libraries the numbers are computed with.

    Sections (rows in this order):

    - ``python``: version, implementation, build (:func:`platform.python_build`), compiler.
    - ``os``: :func:`platform.platform`, the C library (:func:`platform.libc_ver`), the machine,
      the processors this process may run on.
    - ``numba``: the target CPU of its compiled code (``NUMBA_CPU_NAME``, else llvmlite's host CPU)
      and the features it compiles for (``NUMBA_CPU_FEATURES``, else the host's), llvmlite's host
      CPU, the threading layer and the threads it launched.
    - ``blas 1``, ``blas 2``, ..., ``openmp 1``, ...: each BLAS and OpenMP library loaded once
      numpy, scipy.linalg and numba's threads are (:func:`threadpoolctl.threadpool_info`): the
      library, its version, its threads now, its threading layer and CPU kernels (for OpenBLAS), its
      file (relative to ``sys.prefix`` when it lies in the environment), sorted by kind and file.
    - ``environment``: each of :data:`THREAD_AND_TARGET_VARIABLES`, ``unset`` when not set.

    Thread counts are this process's: a job of the workflow may set its own.

    Returns
    -------
    DataFrame with columns ``section``, ``name``, ``value`` (all str).
    """
    # Imported here because loading them is part of what is recorded: scipy.linalg loads the
    # BLAS the fits call, numba's first thread query starts its threading layer (OpenMP or other).
    import llvmlite
    import llvmlite.binding
    import numba
    import numba.core.codegen
    import scipy.linalg  # noqa: F401

    threads = numba.get_num_threads()
    cpu_name = numba.config.CPU_NAME
    cpu_features = numba.config.CPU_FEATURES
    build = platform.python_build()
    usable = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else range(os.cpu_count() or 0)
    libc = " ".join(part for part in platform.libc_ver() if part)
    rows = [
        ("python", "version", platform.python_version()),
        ("python", "implementation", platform.python_implementation()),
        ("python", "build", ", ".join(build)),
        ("python", "compiler", platform.python_compiler()),
        ("os", "platform", platform.platform()),
        ("os", "libc", libc or "unknown"),
        ("os", "machine", platform.machine()),
        ("os", "processors available", str(len(usable))),
        ("numba", "version", numba.__version__),
        ("numba", "llvmlite version", llvmlite.__version__),
        ("numba", "target CPU", cpu_name if cpu_name is not None else llvmlite.binding.get_host_cpu_name()),
        ("numba", "target CPU from", "NUMBA_CPU_NAME" if cpu_name is not None else "host"),
        ("numba", "target CPU features",
         cpu_features if cpu_features is not None else numba.core.codegen.get_host_cpu_features()),
        ("numba", "host CPU (llvmlite)", llvmlite.binding.get_host_cpu_name()),
        ("numba", "threading layer", numba.threading_layer()),
        ("numba", "threads launched", str(numba.config.NUMBA_NUM_THREADS)),
        ("numba", "threads in use", str(threads)),
    ]
    libraries = sorted(threadpoolctl.threadpool_info(), key=lambda info: (info["user_api"], info["filepath"]))
    count = {}
    for info in libraries:
        count[info["user_api"]] = count.get(info["user_api"], 0) + 1
        section = f"{info['user_api']} {count[info['user_api']]}"
        rows += [
            (section, "library", str(info["internal_api"])),
            (section, "version", str(info.get("version") or "unknown")),
            (section, "threads", str(info["num_threads"])),
        ]
        rows += [(section, label, str(info[key])) for key, label in
                 (("threading_layer", "threading layer"), ("architecture", "CPU kernels")) if info.get(key)]
        rows.append((section, "file", _shown_library(info["filepath"])))
    rows += [("environment", name, os.environ.get(name, "unset")) for name in THREAD_AND_TARGET_VARIABLES]
    return pd.DataFrame(rows, columns=["section", "name", "value"])


# --------------------------------------------------------------------------------------------
# The stages
# --------------------------------------------------------------------------------------------


def _require(table: pd.DataFrame, columns: Sequence[str], name: str) -> None:
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"{name} must be a pandas DataFrame, got {type(table).__name__}")
    missing = [column for column in columns if column not in table.columns]
    if missing:
        raise ValueError(f"{name} lacks the column(s) {missing} (columns are: {', '.join(map(str, table.columns))})")


def _as_bool(values: pd.Series) -> pd.Series:
    return values.map(lambda value: str(value).strip().lower() in ("true", "1"))


def selection_counts(selection: pd.DataFrame) -> pd.DataFrame:
    """How many markers and utterances cleaning kept and dropped (``clean/selection.csv``).

    Returns
    -------
    DataFrame indexed by kind (``marker``, ``utterance``) with columns ``kept``, ``dropped``,
    ``total``.
    """
    _require(selection, ["kind", "name", "kept"], "selection")
    kept = _as_bool(selection["kept"])
    counts = pd.DataFrame({"kind": selection["kind"].astype(str), "kept": kept})
    table = counts.groupby("kind", sort=True)["kept"].agg(kept="sum", total="size")
    table["dropped"] = table["total"] - table["kept"]
    return table[["kept", "dropped", "total"]].astype("int64")


def marker_cleaning(
    availability: pd.DataFrame, filled: pd.DataFrame, spikes: pd.DataFrame, selection: pd.DataFrame
) -> pd.DataFrame:
    """Per marker: kept or not (and why), mean availability, filled samples, removed spikes.

    Parameters
    ----------
    availability, filled, spikes : DataFrame
        ``clean/availability.csv``, ``clean/filled.csv``, ``clean/spikes.csv``: a row per
        utterance (column ``utterance``), a column per marker.
    selection : DataFrame
        ``clean/selection.csv`` (columns ``kind``, ``name``, ``kept``, ``reason``).

    Returns
    -------
    DataFrame indexed by marker, in the column order of ``availability``, with columns ``kept``
    (bool), ``reason`` (str, empty when kept), ``mean_availability`` (share of frames present
    after gap filling, averaged over utterances), ``filled_samples`` and ``removed_spikes``
    (summed over utterances).
    """
    for table, name in ((availability, "availability"), (filled, "filled"), (spikes, "spikes")):
        _require(table, ["utterance"], name)
    _require(selection, ["kind", "name", "kept"], "selection")
    markers = [column for column in availability.columns if column != "utterance"]
    for table, name in ((filled, "filled"), (spikes, "spikes")):
        _require(table, markers, name)
    rows = selection[selection["kind"].astype(str) == "marker"].set_index("name")
    unknown = [marker for marker in markers if marker not in rows.index]
    if unknown:
        raise ValueError(f"selection names no marker(s) {unknown}")
    reasons = rows["reason"] if "reason" in rows.columns else pd.Series("", index=rows.index)
    return pd.DataFrame(
        {
            "kept": _as_bool(rows.loc[markers, "kept"]).to_numpy(),
            "reason": reasons.loc[markers].fillna("").astype(str).to_numpy(),
            "mean_availability": availability[markers].astype(float).mean().to_numpy(),
            "filled_samples": filled[markers].astype("int64").sum().to_numpy(),
            "removed_spikes": spikes[markers].astype("int64").sum().to_numpy(),
        },
        index=pd.Index(markers, name="marker"),
    )


def residual_summary(residual: pd.DataFrame, flagged: pd.DataFrame | None = None) -> pd.DataFrame:
    """The head fit's residual over all frames (``aligned/residual.csv``), and the flagged frames.

    Parameters
    ----------
    residual : DataFrame with columns ``utterance``, ``frame``, ``rms_mm``
    flagged : DataFrame with a bool column ``flagged`` (``aligned/flagged.csv``), optional

    Returns
    -------
    DataFrame with columns ``statistic`` and ``value`` (objects: int counts, float mm): frames,
    utterances, mean, median, 95th percentile and maximum of ``rms_mm`` (mm), and the number of
    flagged frames.
    """
    _require(residual, ["utterance", "frame", "rms_mm"], "residual")
    values = residual["rms_mm"].astype(float).to_numpy()
    if values.size == 0:
        raise ValueError("residual has no rows")
    rows = [
        ("frames", int(values.size)),
        ("utterances", int(residual["utterance"].nunique())),
        ("mean residual (mm)", float(np.mean(values))),
        ("median residual (mm)", float(np.median(values))),
        ("95th percentile (mm)", float(np.percentile(values, 95))),
        ("maximum (mm)", float(np.max(values))),
    ]
    if flagged is not None:
        _require(flagged, ["flagged"], "flagged")
        rows.append(("flagged frames", int(_as_bool(flagged["flagged"]).sum())))
    # Counts stay integers beside the distances in mm.
    return pd.DataFrame(rows, columns=["statistic", "value"], dtype=object)


def worst_utterances(residual: pd.DataFrame, n: int = 5) -> pd.DataFrame:
    """The ``n`` utterances with the largest mean head-fit residual, worst first.

    Returns
    -------
    DataFrame indexed by utterance with columns ``frames``, ``mean_mm``, ``max_mm``.
    """
    _require(residual, ["utterance", "rms_mm"], "residual")
    table = residual.groupby("utterance", sort=True)["rms_mm"].agg(frames="size", mean_mm="mean", max_mm="max")
    return table.sort_values(["mean_mm"], ascending=False, kind="stable").head(int(n))


def frames_summary(frames) -> pd.DataFrame:
    """Size of a frames file (:class:`gnome.frames.Frames`): frames, markers, utterances, dimensions.

    Returns
    -------
    DataFrame with columns ``quantity`` and ``value`` (int).
    """
    coords = frames.coords
    rows = [
        ("frames", coords.shape[0]),
        ("markers", coords.shape[1]),
        ("dimensions per marker", coords.shape[2]),
        ("utterances", len(np.unique(frames.utterance))),
    ]
    return pd.DataFrame(rows, columns=["quantity", "value"])


def claims_summary(claims: pd.DataFrame) -> pd.DataFrame:
    """The claims (``evaluation/claims.csv``) in short: where in the paper (when the table has it),
    statement, whether it holds in sample (and at which components it fails) and held out (when
    the table has these), and the numbers behind it."""
    _require(claims, ["statement", "holds", "numbers"], "claims")
    shown = ("source", "statement", "checked_components", "holds", "fails_at", "heldout_holds", "share_holds", "numbers")
    return claims[[c for c in shown if c in claims.columns]].reset_index(drop=True)


def ground_truth_summary(ground_truth: pd.DataFrame) -> pd.DataFrame:
    """Each component's closest true articulator (``evaluation/ground_truth.csv``, rows ``best``):
    model, component, its name, the articulator and the correlation ``r``."""
    _require(ground_truth, ["model", "component", "component_name", "articulator", "r", "best"], "ground_truth")
    best = ground_truth[_as_bool(ground_truth["best"])]
    return best[["model", "component", "component_name", "articulator", "r"]].reset_index(drop=True)


_DEGREE_NAMES = {1: "linear", 2: "quadratic", 3: "cubic", 4: "quartic", 5: "quintic"}


def design_record_markdown(record, problems: Sequence[str] = ()) -> str:
    """A design session's record (:class:`gnome.design_record.DesignRecord`) in a few lines of
    Markdown: the guide set's name, what it was replayed from, the degree, the steps and the
    data; then each of ``problems`` (:func:`gnome.design_record.record_problems`). Every name
    from the file passes through :func:`markdown_text`."""
    name = markdown_text(record.guide_set) if record.guide_set is not None else "without a valid name"
    replayed = f", replayed from the guide set {markdown_text(record.replayed_from)}" if record.replayed_from else ""
    steps = len(record.steps)
    first = (
        f"Guide set {name}{replayed}: {steps} step{'' if steps == 1 else 's'} of degree {record.degree} "
        f"({_DEGREE_NAMES.get(record.degree, 'degree ' + str(record.degree))}), designed on {record.n_frames} "
        f"frames of {len(record.markers)} markers in {record.n_dims}-D."
    )
    if not problems:
        return first + " Its markers are all in this run's frames."
    return first + "\n\nIt does not fit this run's data:\n\n" + "\n".join(f"- {markdown_text(p)}" for p in problems)


# --------------------------------------------------------------------------------------------
# The executed notebook
# --------------------------------------------------------------------------------------------

#: Notebook and cell metadata that record when or where the notebook was run.
_VOLATILE_METADATA = ("execution", "papermill", "widgets", "collapsed", "scrolled")


def clean_notebook(notebook):
    """The executed notebook without what changes from run to run, as a new notebook.

    Snakemake's preamble cell (tag ``snakemake-job-properties``) keeps its place and tag but its
    source becomes :data:`PREAMBLE_NOTE` and its id ``snakemake-preamble``: its code holds the
    job's absolute paths and temporary file names. Execution times (cell metadata
    ``execution``) and papermill's records are removed. Every other cell, with its outputs and
    execution count, stays as executed.

    Parameters
    ----------
    notebook : nbformat.NotebookNode or dict
        An nbformat 4 notebook, e.g. ``nbformat.read(path, as_version=4)``.

    Returns
    -------
    nbformat.NotebookNode
    """
    import nbformat

    notebook = nbformat.from_dict(nbformat.from_dict(notebook))  # a deep copy
    if notebook.get("nbformat") != 4:
        raise ValueError(f"clean_notebook: expected an nbformat 4 notebook, got version {notebook.get('nbformat')!r}")
    for key in _VOLATILE_METADATA:
        notebook.metadata.pop(key, None)
    for cell in notebook.cells:
        for key in _VOLATILE_METADATA:
            cell.metadata.pop(key, None)
        if PREAMBLE_TAG in cell.metadata.get("tags", []):
            cell.source = PREAMBLE_NOTE
            cell.id = "snakemake-preamble"
            if cell.cell_type == "code":
                cell.outputs = []
    return notebook


def notebook_errors(notebook) -> list[str]:
    """The error outputs of a notebook's cells, as "cell N: Name: message" (empty if none)."""
    errors = []
    for number, cell in enumerate(notebook["cells"]):
        for output in cell.get("outputs", []):
            if output.get("output_type") == "error":
                errors.append(f"cell {number}: {output.get('ename')}: {output.get('evalue')}")
    return errors


#: Jinja template of the HTML page: JupyterLab's look, without the scripts it would load from a
#: CDN (require.js, MathJax, mermaid); the audit has no widgets, formulas or diagrams to need them.
_OFFLINE_TEMPLATE = """{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{%- block html_head_js_mathjax -%}{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
"""


def notebook_html(notebook, *, title: str = "audit") -> str:
    """The notebook as one self-contained HTML page (nbconvert's JupyterLab look, inline CSS).

    No script or style is loaded from the network; the page is the same for the same notebook.
    """
    import nbformat
    from jinja2 import DictLoader
    from nbconvert import HTMLExporter

    notebook = nbformat.from_dict(notebook)
    exporter = HTMLExporter(extra_loaders=[DictLoader({"gnome_audit.html.j2": _OFFLINE_TEMPLATE})],
                            template_file="gnome_audit.html.j2")
    body, _ = exporter.from_notebook_node(notebook, resources={"metadata": {"name": title}})
    return body
